"""Study cases: what a case is, how it runs, and how its result is cached under the study folder.

A case is the study's base config (file, preset, ``--set``) plus dotted overrides (the factor
levels, :mod:`rpud.studies.factors`) plus a packing seed. Its id is the SHA-256 of the
*resolved* config (``rpud.config.Config.hash``), so two cases that resolve to the same config
(e.g. the reference point that every sweep passes through) are one case, and any change that
matters - a preset, a default, a ``--set`` - gives a new id.

Case folder ``STUDY/cases/<id[:16]>/``::

    case.json      label, overrides, seed, the full id  (written before the case runs)
    run/           the pipeline's run folder (config.toml, chips/, summary.json, ...)
    result.json    {"format", "case_id", "payload", "sha256"} - written atomically, LAST
    error.json     only for a failed case: error type, message, traceback

``result.json`` is trusted only if it parses, names this case id and its SHA-256 of the
canonical JSON payload matches; anything else (a truncated or edited file) is moved aside to
``result.json.corrupt`` and the case is rerun - a corrupted file is never read as a result.
A failed case is recorded and retried on the next run of the study; the other cases go on.

Runners are injectable: :class:`PipelineRunner` is production (``rpud.config.resolve`` +
``rpud.pipeline.run(only=["chips"])``); :class:`SyntheticRunner` is an additive response
with a known answer, used by the tests (no DEM).
"""
from __future__ import annotations

import inspect
import json
import math
import os
import shutil
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..config import digest
from ..io import atomic_write_json
from . import factors as F
from .executors import CaseProgress, default_workers, run_items

RESULT_FORMAT = "rpud-study-case/1"
#: written in a case folder before its run starts: which case and code the run's checkpoint is of
RUN_MARK = "run_started.json"


@dataclass(frozen=True)
class Case:
    """One run of the study: ``overrides`` (dotted key -> value) and ``seed``; ``tags`` describe it."""

    label: str
    overrides: tuple[tuple[str, Any], ...]
    seed: int
    tags: dict = field(default_factory=dict, compare=False, hash=False)

    @classmethod
    def make(cls, label: str, overrides: dict[str, Any], seed: int, **tags) -> "Case":
        return cls(label, tuple(sorted(overrides.items())), int(seed), dict(tags))

    def all_overrides(self) -> dict[str, Any]:
        out = dict(self.overrides)
        out[F.SEED_KEY] = self.seed
        return out


# --------------------------------------------------------------------------- runners
def _toml_value(v: Any) -> str:
    import tomli_w
    return tomli_w.dumps({"v": v}).split("=", 1)[1].strip()


class PipelineRunner:
    """Production runner: resolve with ``rpud.config.resolve``, run ``rpud.pipeline.run(only=["chips"])``."""

    def __init__(self, file: str | None = None, preset: str | None = None,
                 sets: tuple[str, ...] = (), data: dict | None = None):
        self.file = str(file) if file else None
        self.preset, self.sets, self.data = preset, tuple(sets), data

    def config(self, case: Case):
        from ..config import resolve
        from ..stages import available, params_classes, presets
        stages = available()
        if "chips" not in stages:
            raise RuntimeError("the chips stage is not built yet: a study needs the chips transport "
                               f"scene (stages available: {', '.join(stages) or 'none'})")
        from ..config import deep_merge, load_toml, set_key
        # layers: defaults < preset < study reference < config file < --set < the case's factors
        data: dict = {}
        for k, v in F.reference_overrides().items():
            set_key(data, k, v)
        if self.file:
            data = deep_merge(data, load_toml(self.file))
        if self.data:
            data = deep_merge(data, self.data)
        sets = list(self.sets) + [f"{k}={_toml_value(v)}" for k, v in case.all_overrides().items()]
        return resolve(params_classes(stages), preset=self.preset, sets=sets,
                       stage_presets=presets(stages), data=data), stages

    def case_id(self, case: Case) -> str:
        return self.config(case)[0].hash()

    def code_version(self, case: Case | None = None) -> str:
        """Digest of the chips package source (a cached case from older code is stale) and,
        for a case whose chips stage takes upstream results (chips.tool.source coupled or
        coupled_axial), of the coupling code too (`rpud.pipeline.wiring_digest`)."""
        from .. import __version__
        from ..pipeline import code_digest, wiring_digest
        from ..stages import available
        st = available().get("chips")
        out = f"rpud {__version__}; chips {code_digest(st)[:16] if st else 'absent'}"
        if case is not None and st is not None:
            config, _ = self.config(case)
            if st.needs(config.sections["chips"]):
                out += f"; wiring {wiring_digest()[:16]}"
        return out

    def run(self, case: Case, folder: Path) -> dict:
        """Run the case into ``folder`` (the case's ``run/``); a case whose earlier run was
        stopped goes on from its last chips checkpoint (:meth:`_resumable`)."""
        from ..pipeline import resume, run, stage_key
        config, stages = self.config(case)
        folder = Path(folder)
        case_id = config.hash()
        ckpt = self._resumable(folder, case_id, case)
        if ckpt is not None:
            chips, params = stages["chips"], config.sections["chips"]
            # an uncoupled case's stage key is known here, so the resumed result is cached as
            # an uninterrupted one is; a coupled case's key rests on its upstream stages' keys,
            # which a resume does not compute: not cached
            key = None if chips.needs(params) else stage_key(chips, params, {})
            outcome = resume(chips, ckpt, folder, force=True, quiet=True,
                             command=["rpud", "study", case.label, "(resumed)"], cache_key=key)
        else:
            from ..io import atomic_write_json
            folder.parent.mkdir(parents=True, exist_ok=True)
            atomic_write_json(folder.parent / RUN_MARK, {"case_id": case_id,
                                                         "code_version": self.code_version(case)})
            outcome = run(config, stages, folder, only=["chips"], force=True, quiet=True,
                          command=["rpud", "study", case.label])
        s = outcome.summary["chips"]
        if F.K_RE_FINAL_KEY not in s:
            raise RuntimeError(f"the chips summary has no {F.K_RE_FINAL_KEY!r} (keys: {', '.join(s)}); "
                               "is chips.scene = 'transport'?")
        curve = s.get(F.K_RE_CURVE_KEY) or {}
        return {"K_re_final": float(s[F.K_RE_FINAL_KEY]),
                "K_re_t": {"t_s": list(map(float, curve.get("t_s", []))),
                           "value": list(map(float, curve.get("value", [])))},
                "chips_wall_s": float(s.get("wall_s", math.nan)),
                # the case's health (issue 16): deepest contact, fastest chip, fines by cause
                **{k: float(s[k]) for k in ("max_overlap_ratio", "v_max_m_s", "fines_fraction",
                                            "K_re_intact_final", "tool_amplitude_m",
                                            "tool_frequency_hz", "speed_rpm") if k in s},
                # the tool motion the chips saw (coupled_axial cases: the impact stage's)
                **{k: s[k] for k in ("tool_source", "tool_motion_shape") if k in s},
                **({"crushed_by_cause": s["crushed_by_cause"]} if "crushed_by_cause" in s
                   else {}),
                **({"resumed_at_steps": list(s["resumed_at_steps"])}
                   if s.get("resumed_at_steps") else {}),
                # a static tool's bed held at rest from this time (chips transport rest exit)
                **({"rest_exit_t_s": float(s["rest_exit_t_s"])}
                   if s.get("rest_exit_t_s") is not None else {})}

    def _resumable(self, folder: Path, case_id: str, case: Case) -> Path | None:
        """The chips checkpoint an interrupted run of this case left in ``folder/chips/``, moved
        beside the run folder (the resumed run rewrites the folder), or None. Only a run this
        code started for this case id is resumed (``RUN_MARK``, written before every fresh run);
        at the same thread count the resumed run equals the uninterrupted one bit for bit
        (docs/chips_checkpoint.md), so the case's result does not depend on the stop."""
        from chips.checkpoint import CHECKPOINT_NAME
        mark = folder.parent / RUN_MARK
        src = folder / "chips" / CHECKPOINT_NAME
        kept = folder.parent / CHECKPOINT_NAME
        try:
            m = json.loads(mark.read_text())
        except (OSError, ValueError):
            return None
        if m != {"case_id": case_id, "code_version": self.code_version(case)}:
            return None
        if src.is_file():
            os.replace(src, kept)
        return kept if kept.is_file() else None


class SyntheticRunner:
    """An additive response with a known answer (tests, dry runs). Picklable; no DEM.

    K_re = mu + sum_f effects[f][level index of the case's value of f] + noise * u(seed),
    with u(seed) a deterministic number in [-1, 1]; K_re(t) = K_re (1 - exp(-t / tau)).
    ``fail_if = {key: value}`` raises ValueError for cases with that value (an invalid level
    combination); ``log_dir`` gets one file per call (to count which cases really ran).
    """

    def __init__(self, effects: dict[str, tuple[float, ...]] | None = None, mu: float = 0.4,
                 noise: float = 0.0, levels: dict[str, tuple[float, ...]] | None = None,
                 fail_if: dict[str, Any] | None = None, log_dir: str | None = None,
                 sleep_s: float = 0.0, base: dict[str, Any] | None = None, tau_s: float = 0.5,
                 probe_numba: bool = False):
        self.effects = effects or {}
        self.levels = levels or {n: f.taguchi for n, f in F.FACTORS.items()}
        self.mu, self.noise, self.fail_if = mu, noise, dict(fail_if or {})
        self.log_dir, self.sleep_s, self.tau_s = log_dir, sleep_s, tau_s
        self.probe_numba = probe_numba
        self.base = dict(base or {**F.PRESCRIBED, **F.reference_overrides()})
        self.base.setdefault(F.SEED_KEY, 0)

    def resolved(self, case: Case) -> dict:
        out = dict(self.base)
        for k, v in case.all_overrides().items():
            if k not in out:
                raise ValueError(f"unknown key {k!r}; allowed keys: {', '.join(sorted(out))}")
            out[k] = v
        return out

    def case_id(self, case: Case) -> str:
        return digest(self.resolved(case))

    def code_version(self) -> str:
        return "synthetic"

    def value(self, case: Case) -> float:
        cfg = self.resolved(case)
        y = self.mu
        for name, eff in self.effects.items():
            v = cfg[F.key_of(name)]
            lv = list(self.levels[name])
            idx = min(range(len(lv)), key=lambda i: abs(lv[i] - v))
            y += eff[idx]
        u = ((case.seed * 2654435761) % 1000) / 500.0 - 1.0
        return y + self.noise * u

    def run(self, case: Case, folder: Path) -> dict:
        if self.log_dir:
            Path(self.log_dir).mkdir(parents=True, exist_ok=True)
            (Path(self.log_dir) / f"{self.case_id(case)[:16]}-{os.getpid()}-{time.monotonic_ns()}").touch()
        cfg = self.resolved(case)
        for k, v in self.fail_if.items():
            if cfg.get(k) == v:
                raise ValueError(f"{k} = {v}: invalid level combination (synthetic failure)")
        if self.sleep_s:
            time.sleep(self.sleep_s)
        y = self.value(case)
        t = [0.1 * i for i in range(21)]
        out = {"K_re_final": y,
               "K_re_t": {"t_s": t, "value": [y * (1 - math.exp(-ti / self.tau_s)) for ti in t]}}
        if self.probe_numba:     # what a DEM case would get: numba's thread count in this worker
            import numba
            out["worker"] = {"pid": os.getpid(), "numba_threads": int(numba.get_num_threads()),
                             "NUMBA_NUM_THREADS": os.environ.get("NUMBA_NUM_THREADS")}
        return out


# --------------------------------------------------------------------------- the case store
def case_dir(study_dir: Path, case_id: str) -> Path:
    return Path(study_dir) / "cases" / case_id[:16]


def _checksum(case_id: str, payload: dict) -> str:
    return digest({"case_id": case_id, "payload": payload})


def write_result(folder: Path, case_id: str, payload: dict) -> Path:
    from ..io import jsonable
    payload = jsonable(payload)
    return atomic_write_json(folder / "result.json", {
        "format": RESULT_FORMAT, "case_id": case_id, "payload": payload,
        "sha256": _checksum(case_id, payload)})


def read_result(folder: Path, case_id: str) -> tuple[dict | None, str | None]:
    """(payload, None) for a valid result; (None, why) when missing or corrupt."""
    p = Path(folder) / "result.json"
    if not p.is_file():
        return None, "missing"
    try:
        obj = json.loads(p.read_text())
        if obj.get("format") != RESULT_FORMAT:
            return None, f"unknown format {obj.get('format')!r}"
        if obj.get("case_id") != case_id:
            return None, "it names another case id"
        if obj.get("sha256") != _checksum(case_id, obj["payload"]):
            return None, "checksum mismatch"
        payload = obj["payload"]
        if not isinstance(payload.get("K_re_final"), (int, float)):
            return None, "no K_re_final"
        return payload, None
    except (OSError, ValueError, KeyError, TypeError, AttributeError) as exc:
        return None, f"unreadable ({type(exc).__name__}: {exc})"


def execute_case(runner, case: Case, case_id: str, folder: str) -> tuple[bool, dict]:
    """Worker entry point: run one case; never raises (the error is returned)."""
    t0 = time.perf_counter()
    try:
        payload = dict(runner.run(case, Path(folder) / "run"))
        payload["wall_s"] = time.perf_counter() - t0
        return True, payload
    except BaseException as exc:  # noqa: BLE001 - a failed case must not stop the others
        if isinstance(exc, KeyboardInterrupt):
            raise
        return False, {"type": type(exc).__name__, "error": str(exc),
                       "traceback": traceback.format_exc(), "wall_s": time.perf_counter() - t0}


@dataclass
class CaseOutcome:
    case_id: str
    status: str                      # "done" (ran now), "cached", "failed"
    payload: dict | None = None
    error: dict | None = None

    @property
    def ok(self) -> bool:
        return self.payload is not None


@dataclass
class RunReport:
    outcomes: dict[str, CaseOutcome]     # by case id
    ids: list[str]                       # case i -> id (same order as the cases)
    ran: int
    cached: int
    failed: int
    corrupt: list[str]
    wall_s: float


def _code_version(runner, case: Case) -> str | None:
    """The code a case's result rests on (None: the runner does not say); per case, since a
    coupled case also rests on the coupling code (`PipelineRunner.code_version`)."""
    if not hasattr(runner, "code_version"):
        return None
    if inspect.signature(runner.code_version).parameters:
        return runner.code_version(case)
    return runner.code_version()            # a runner whose code does not vary by case


def run_cases(cases: list[Case], runner, study_dir: Path, *, executor: str = "local",
              workers: int | None = None, scheduler: str | None = None, force: bool = False,
              progress: bool | None = None, label: str = "study", echo: Callable = print,
              on_result: Callable[[str, CaseOutcome], None] | None = None) -> RunReport:
    """Run the cases that have no valid result yet; return every case's outcome."""
    t0 = time.perf_counter()
    study_dir = Path(study_dir)
    ids = [runner.case_id(c) for c in cases]
    unique: dict[str, Case] = {}
    for cid, c in zip(ids, cases):
        unique.setdefault(cid, c)
    codes = {cid: _code_version(runner, c) for cid, c in unique.items()}
    outcomes: dict[str, CaseOutcome] = {}
    todo: list[tuple[str, tuple]] = []
    corrupt: list[str] = []
    for cid, c in unique.items():
        folder = case_dir(study_dir, cid)
        payload, why = (None, "forced") if force else read_result(folder, cid)
        code = codes[cid]
        if payload is not None and code is not None and payload.get("code_version") != code:
            payload, why = None, (f"stale: computed by {payload.get('code_version')!r}, "
                                  f"the code is now {code!r}")
        if payload is not None:
            outcomes[cid] = CaseOutcome(cid, "cached", payload)
            continue
        if why not in ("missing", "forced"):
            stale = why.startswith("stale")       # not corrupt, only from older code
            if not stale:
                corrupt.append(cid)
            echo(f"[{label}] case {cid[:16]} ({c.label}): result.json {why}; moved aside, rerunning")
            os.replace(folder / "result.json",
                       folder / ("result.json.stale" if stale else "result.json.corrupt"))
        if force and (folder / "result.json").exists():
            (folder / "result.json").unlink()
        folder.mkdir(parents=True, exist_ok=True)
        atomic_write_json(folder / "case.json", {"case_id": cid, "label": c.label, "seed": c.seed,
                                                 "overrides": dict(c.overrides), "tags": c.tags})
        todo.append((cid, (runner, c, cid, str(folder))))
    n_workers = workers or default_workers()
    bar = CaseProgress(len(todo), n_workers, label=label, enabled=progress)
    if todo:
        echo(f"[{label}] {len(unique)} cases: {len(outcomes)} cached, {len(todo)} to run "
             f"({executor}, {n_workers if not scheduler else 'cluster'} workers)")
    bar.show(force=True)

    def on_done(cid: str, ok: bool, value: dict) -> None:
        folder = case_dir(study_dir, cid)
        if ok:
            if codes[cid] is not None:
                value["code_version"] = codes[cid]
            write_result(folder, cid, value)
            (folder / "error.json").unlink(missing_ok=True)
            out = CaseOutcome(cid, "done", value)
        else:
            atomic_write_json(folder / "error.json", {"case_id": cid, "label": unique[cid].label, **value})
            out = CaseOutcome(cid, "failed", None, value)
            echo(f"\n[{label}] case {cid[:16]} ({unique[cid].label}) FAILED: "
                 f"{value.get('type')}: {value.get('error')}" if bar.enabled else
                 f"[{label}] case {cid[:16]} ({unique[cid].label}) FAILED: {value.get('type')}: {value.get('error')}")
        outcomes[cid] = out
        bar.update(ok)
        if on_result is not None:
            on_result(cid, out)

    try:
        run_items(execute_case, todo, on_done, executor=executor, workers=workers, scheduler=scheduler)
    finally:
        bar.close()
    ran = sum(1 for o in outcomes.values() if o.status == "done")
    failed = sum(1 for o in outcomes.values() if o.status == "failed")
    cached = sum(1 for o in outcomes.values() if o.status == "cached")
    return RunReport(outcomes, ids, ran, cached, failed, corrupt, time.perf_counter() - t0)


def clear_cases(study_dir: Path) -> None:
    shutil.rmtree(Path(study_dir) / "cases", ignore_errors=True)
