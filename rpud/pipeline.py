"""The pipeline: run the registered stages in order, cache and time each, fill the run folder.

Run folder (DESIGN.md s9)::

    RUN/config.toml         resolved config (re-runnable: ``rpud run RUN/config.toml``)
    RUN/run.log             what happened, with timings and warnings
    RUN/<stage>/result.npz  each stage's result (``<Stage>.Result.from_npz``), plus its
                            exported CSV/PNG/VTU files
    RUN/summary.json        key figures with units in the key names - written LAST and
                            atomically: a folder without it is not a finished run
    RUN/FAILED.txt          only when the run stopped on an error (with the traceback)

Stage cache: each result is stored under ``$RPUD_CACHE`` (default ``~/.cache/rpud``) by the
SHA-256 of (stage name, its resolved config section, the cache keys of the upstream results it
is coupled to, and a digest of the stage's source code). A rerun with the same config reuses
it; a changed key reruns that stage and the stages downstream of it.
"""
from __future__ import annotations

import dataclasses
import datetime as _dt
import hashlib
import json
import logging
import os
import platform
import shutil
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from . import __version__
from .config import Config, ConfigError, digest, in_section, to_dict
from .io import atomic_write_json, atomic_write_text
from .progress import Progress
from .stages import ORDER, Stage, in_default_run

log = logging.getLogger("rpud")


class RunError(RuntimeError):
    """The run cannot start or was stopped (message says why and what to do)."""


# --------------------------------------------------------------------------- cache
def cache_dir() -> Path:
    return Path(os.environ.get("RPUD_CACHE", Path.home() / ".cache" / "rpud"))


_CODE_DIGESTS: dict[Path, str] = {}


def code_digest(stage: Stage) -> str:
    """Digest of the stage package's .py files: a code change invalidates its cache. Kept per
    package folder (not per stage name: a stand-in stage of the same name, as the tests
    register, must not take the real package's digest or give it its own)."""
    root = Path(stage.module.__file__).resolve().parent
    if root not in _CODE_DIGESTS:
        h = hashlib.sha256()
        for p in sorted(root.rglob("*.py")):
            h.update(str(p.relative_to(root)).encode())
            h.update(p.read_bytes())
        _CODE_DIGESTS[root] = h.hexdigest()
    return _CODE_DIGESTS[root]


def wiring_digest() -> str:
    """Digest of the coupling code (rpud/stages.py: the adapters that turn upstream results
    into a stage's inputs). Part of a coupled stage's key: the stage's own package digest does
    not see a change in how its inputs are made (the impact -> chips frame change did not)."""
    from . import stages
    root = Path(stages.__file__).resolve()
    if root not in _CODE_DIGESTS:
        _CODE_DIGESTS[root] = hashlib.sha256(root.read_bytes()).hexdigest()
    return _CODE_DIGESTS[root]


def stage_key(stage: Stage, params: Any, upstream_keys: dict[str, str]) -> str:
    """Cache key: the stage's params, its upstream stages' keys and code; a stage that takes
    upstream results also carries the coupling code's digest (:func:`wiring_digest`); an
    uncoupled stage's key does not depend on it."""
    key = {"stage": stage.name, "params": to_dict(params), "upstream": upstream_keys,
           "code": code_digest(stage), "rpud": __version__}
    if upstream_keys:
        key["wiring"] = wiring_digest()
    return digest(key)


# --------------------------------------------------------------------------- provenance
def versions() -> dict[str, str]:
    out = {"rpud": __version__, "python": platform.python_version(), "platform": platform.platform()}
    for mod in ("numpy", "scipy", "numba", "skfem", "meshio", "PySpice", "matplotlib"):
        try:
            out[mod] = getattr(__import__(mod), "__version__", "?")
        except Exception:  # noqa: BLE001 - provenance must never stop a run
            out[mod] = "not installed"
    out["cpu"] = cpu_model()
    out["cpu_target"] = cpu_target()
    out["nproc"] = str(os.cpu_count())
    out["numba_threading_layer_requested"] = os.environ.get("NUMBA_THREADING_LAYER", "default")
    return out


def cpu_model() -> str:
    """The CPU model name (/proc/cpuinfo), for provenance and the benchmarks' machine line."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "?"


def cpu_target() -> str:
    """What numba compiles the kernels for: LLVM's host CPU name and its widest vector
    extensions, e.g. ``znver3 (avx2, fma)``. The chips kernels are fastmath for the host CPU
    (chips/_jit.py), so two machines with one ``cpu`` model name but other targets give other
    bits, and a DEM case another realisation of its packing (docs/performance.md)."""
    try:
        import llvmlite.binding as llvm
        name = os.environ.get("NUMBA_CPU_NAME") or llvm.get_host_cpu_name()
        feats = llvm.get_host_cpu_features()
        simd = [f for f in ("avx512f", "avx2", "fma") if feats.get(f)]
    except Exception:  # noqa: BLE001 - provenance must never stop a run
        return "?"
    return f"{name} ({', '.join(simd) or 'no avx2'})"


# --------------------------------------------------------------------------- the run
@dataclass
class StageRun:
    name: str
    result: Any
    key: str
    wall_s: float
    cached: bool
    files: list[Path] = field(default_factory=list)


@dataclass
class RunOutcome:
    folder: Path
    summary: dict
    stages: dict[str, StageRun]


def plan(stages: dict[str, Stage], config: Config, only: list[str] | None) -> list[str]:
    """Which stages to run, in order: ``only`` plus every upstream they are coupled to."""
    if only:
        bad = [s for s in only if s not in stages]
        if bad:
            known = ", ".join(stages) or "none"
            raise RunError(f"--only {bad[0]!r}: no such stage built; available stages: {known}")
        wanted = set(only)
    else:
        wanted = {n for n, st in stages.items() if in_default_run(st, config.sections[n])}
    changed = True
    while changed:
        changed = False
        for name in list(wanted):
            for up in stages[name].needs(config.sections[name]):
                if up not in stages:
                    raise RunError(f"{name} is coupled to {up}, which is not built yet; "
                                   f"set its inputs to 'prescribed' in the {name} section")
                if up not in wanted:
                    wanted.add(up)
                    changed = True
    return [n for n in ORDER if n in wanted]


def check_folder(folder: Path, flag: str = "--out", *, force: bool = True) -> None:
    """Refuse a folder that cannot be made before anything is written: a file at its place or
    at one of its parents, or a nearest existing folder (itself or a parent) not writable;
    without ``force``, also a finished run (``summary.json``) in it."""
    folder = Path(folder)
    if not force and (folder / "summary.json").exists():
        raise RunError(f"{folder} holds a finished run (summary.json exists); "
                       "use --force to overwrite it or --out to pick another folder")
    for p in (folder, *folder.parents):
        if not p.exists():
            continue
        if not p.is_dir():
            where = "is a file" if p == folder else f"lies below the file {p}"
            raise RunError(f"{flag} = {folder}: {where}; allowed: a folder, or a new path whose "
                           "existing parents are folders")
        if not os.access(p, os.W_OK | os.X_OK):
            raise RunError(f"{flag} = {folder}: the folder {p} is not writable; allowed: a "
                           "writable folder, or a new path inside one")
        return


def preflight(config: Config, stages: dict[str, Stage], names: list[str] | None = None) -> None:
    """Every selected stage's cross-field checks, before any stage runs (DESIGN.md s10).

    A stage may export ``preflight(params) -> None`` raising ``ValueError("key = value unit:
    ...; allowed: ...")`` for what its Params alone decide (geometry that does not fit, an
    unstable time step); the key gets its section prefixed and the error is a ConfigError.
    ``names``: the stages to check (default: every built stage)."""
    for name in stages if names is None else names:
        check = getattr(stages[name].module, "preflight", None)
        if check is None:
            continue
        try:
            check(config.sections[name])
        except ValueError as exc:
            raise ConfigError(in_section(name, str(exc))) from exc


def check_run(config: Config, stages: dict[str, Stage], folder: Path,
              only: list[str] | None = None, force: bool = False) -> list[str]:
    """What :func:`run` refuses before it writes anything: the plan, the folder, the stages'
    preflight checks. Returns the stages to run, in order."""
    names = plan(stages, config, only)
    if not names:
        raise RunError("no stage to run; available stages: " + (", ".join(stages) or "none"))
    check_folder(folder, force=force)
    preflight(config, stages, names)
    return names


def prepare_folder(folder: Path, force: bool) -> None:
    check_folder(folder, force=force)
    folder.mkdir(parents=True, exist_ok=True)
    for stale in ("summary.json", "FAILED.txt"):
        (folder / stale).unlink(missing_ok=True)


def _setup_log(folder: Path) -> logging.Handler:
    handler = logging.FileHandler(folder / "run.log", mode="w")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(handler)
    log.setLevel(logging.INFO)
    return handler


def run(config: Config, stages: dict[str, Stage], folder: Path, *, only: list[str] | None = None,
        force: bool = False, quiet: bool = False, use_cache: bool = True,
        command: list[str] | None = None, echo=print, accuracy: float | None = None) -> RunOutcome:
    """Run the pipeline into ``folder``; see the module docstring for what it writes.
    Everything :func:`check_run` refuses is refused before the folder is made.
    ``accuracy`` (default: the config's ``run.accuracy``; 0 = off): each stage's setting is
    chosen first by :func:`rpud.accuracy.choose` and the choice goes into the summary."""
    folder = Path(folder)
    names = check_run(config, stages, folder, only, force)
    tol = accuracy if accuracy is not None else getattr(config.sections.get("run"), "accuracy", 0.0)
    choice = None
    if tol:
        from .accuracy import choose, lines
        config, choice = choose(config, stages, names, tol)
        preflight(config, stages, names)
        if not quiet:
            for line in lines(choice):
                echo(line)
    prepare_folder(folder, force)
    handler = _setup_log(folder)
    t_start = time.perf_counter()
    started = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    done: dict[str, StageRun] = {}
    try:
        atomic_write_text(folder / "config.toml", config.to_toml())
        log.info("rpud %s; stages available: %s; running: %s", __version__, ", ".join(stages), ", ".join(names))
        if choice is not None:
            from .accuracy import lines
            for line in lines(choice):
                log.info("%s", line)
        for name in names:
            done[name] = _run_stage(stages[name], config, done, folder, quiet=quiet,
                                    use_cache=use_cache, echo=echo)
        summary = _summary(config, stages, done, command, started, time.perf_counter() - t_start,
                           folder)
        if choice is not None:
            summary["accuracy"] = choice
        atomic_write_json(folder / "summary.json", summary)
        log.info("finished in %.2f s", time.perf_counter() - t_start)
        return RunOutcome(folder, summary, done)
    except BaseException as exc:
        atomic_write_text(folder / "FAILED.txt", "".join(traceback.format_exception(exc)))
        log.error("run failed: %s", exc)
        raise
    finally:
        log.removeHandler(handler)
        handler.close()


def _run_stage(stage: Stage, config: Config, done: dict[str, StageRun], folder: Path, *,
               quiet: bool, use_cache: bool, echo) -> StageRun:
    params = config.sections[stage.name]
    coupled = stage.needs(params)
    upstream = {u: done[u].result for u in coupled}
    key = stage_key(stage, params, {u: done[u].key for u in coupled})
    cache_file = _cache_file(stage, key)
    meta_file = cache_file.with_suffix(".json")
    out_dir = folder / stage.name
    out_dir.mkdir(parents=True, exist_ok=True)
    result, cached, wall = None, False, 0.0
    if use_cache and cache_file.is_file() and meta_file.is_file():
        try:
            result = stage.result_cls.from_npz(cache_file)
            wall = float(json.loads(meta_file.read_text()).get("wall_s", 0.0))
            cached = True
        except Exception as exc:  # noqa: BLE001 - a corrupt cache entry is rerun, never trusted
            log.warning("%s: cache entry %s unreadable (%s); recomputing", stage.name, cache_file, exc)
            result = None
    if result is None:
        if not quiet:
            echo(f"[{stage.name}] running ...")
        kwargs = stage.adapter(params, upstream) if coupled else {}
        run_params = params
        if getattr(params, "output_dir", None) == "":
            # frames/checkpoints go into this run folder; not part of the cache key
            run_params = dataclasses.replace(params, output_dir=str(out_dir.resolve()))
        t0 = time.perf_counter()
        with Progress(stage.name, enabled=None if not quiet else False) as progress:
            result = stage.module.solve(run_params, progress=progress, **kwargs)
        wall = time.perf_counter() - t0
        if use_cache:
            _store_cache(stage, key, result, out_dir, wall)
    elif cached:
        _restore_artifacts(cache_file.with_suffix(".files"), out_dir)
    result.to_npz(out_dir / "result.npz")
    files = list(result.export(out_dir) or [])
    log.info("%s: %s in %.3f s%s", stage.name, "reused from cache" if cached else "solved", wall,
             f" (coupled to {', '.join(coupled)})" if coupled else "")
    for w in result.summary().get("warnings", []) or []:
        log.warning("%s: %s", stage.name, w)
    return StageRun(stage.name, result, key, wall, cached, files)


def _store_artifacts(out_dir: Path, store: Path) -> None:
    """Keep the folders a solve wrote into the run folder (e.g. chips' VTU ``frames/``) beside
    the cache entry, so a cached stage result brings them into the next run folder too.
    Copied to a temporary name and renamed: a half-copied store never stands as complete."""
    dirs = [d for d in out_dir.iterdir() if d.is_dir()] if out_dir.is_dir() else []
    if store.exists():
        shutil.rmtree(store)
    if not dirs:
        return
    tmp = store.with_name(store.name + f".tmp{os.getpid()}")
    shutil.rmtree(tmp, ignore_errors=True)
    for d in dirs:
        shutil.copytree(d, tmp / d.name)
    os.replace(tmp, store)


def _restore_artifacts(store: Path, out_dir: Path) -> None:
    if not store.is_dir():
        return
    for d in store.iterdir():
        if d.is_dir() and not (out_dir / d.name).exists():
            shutil.copytree(d, out_dir / d.name)


def _summary(config: Config, stages: dict[str, Stage], done: dict[str, StageRun],
             command: list[str] | None, started: str, total_s: float, folder: Path) -> dict:
    out: dict[str, Any] = {
        "design": config.sections["design"].name,
        "config_hash": config.hash(),
        "seed": config.sections["design"].seed,
        "started_utc": started,
        "command": command or [],
        "stages_available": list(stages),
        "stages_run": list(done),
        "timings_s": {n: r.wall_s for n, r in done.items()},
        "total_wall_s": total_s,
        "versions": versions(),
        "warnings": [],
    }
    for name, r in done.items():
        s = dict(r.result.summary())
        s["wall_s"] = r.wall_s
        s["cached"] = r.cached
        s["coupled_to"] = list(stages[name].needs(config.sections[name]))
        s["files"] = [_relative(f, folder) for f in r.files]
        est, warns = accuracy_estimates(name, config.sections[name], r.result)
        s["error_estimates"] = est
        s["warnings"] = list(s.get("warnings", []) or []) + warns
        out[name] = s
        out["warnings"].extend(f"{name}: {w}" for w in s.get("warnings", []) or [])
    return out


def accuracy_estimates(name: str, params: Any, result: Any) -> tuple[dict, list]:
    """The stage's error estimates and range warnings (rpud/accuracy.py)."""
    from .accuracy import estimates
    return estimates(name, params, result)


def _cache_file(stage: Stage, key: str) -> Path:
    """The stage cache entry of ``key`` (its .json meta and .files beside it)."""
    return cache_dir() / stage.name / f"{key}.npz"


def _store_cache(stage: Stage, key: str, result, out_dir: Path, wall: float) -> None:
    """Write a finished stage result (and the files it exported into out_dir) to the stage
    cache under ``key``; a cache that cannot be written is a warning, not an error."""
    cache_file = _cache_file(stage, key)
    try:
        cache_file.parent.mkdir(parents=True, exist_ok=True)
        result.to_npz(cache_file)
        _store_artifacts(out_dir, cache_file.with_suffix(".files"))
        atomic_write_json(cache_file.with_suffix(".json"), {"wall_s": wall, "stage": stage.name})
    except OSError as exc:
        log.warning("%s: could not write the cache (%s)", stage.name, exc)


def resume(stage: Stage, checkpoint: Path, folder: Path, *, force: bool = False,
           quiet: bool = False, command: list[str] | None = None,
           cache_key: str | None = None) -> RunOutcome:
    """Continue an interrupted run of ``stage`` from its checkpoint into ``folder``. With
    ``cache_key`` (the :func:`stage_key` of the config the checkpointed run was started from -
    only the caller knows it; the checkpoint does not carry upstream keys) the finished result
    also goes to the stage cache, as an uninterrupted run's does; its cached wall time is the
    resumed part's."""
    checkpoint = Path(checkpoint)
    if not checkpoint.exists():
        raise RunError(f"--resume {checkpoint}: no such checkpoint")
    if not hasattr(stage.module, "resume"):
        raise RunError(f"stage {stage.name} cannot resume from a checkpoint")
    folder = Path(folder)
    prepare_folder(folder, force)
    handler = _setup_log(folder)
    started = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    try:
        out_dir = folder / stage.name
        out_dir.mkdir(parents=True, exist_ok=True)
        t0 = time.perf_counter()
        with Progress(stage.name, enabled=None if not quiet else False) as progress:
            result = stage.module.resume(checkpoint, progress=progress, output_dir=str(out_dir.resolve()))
        wall = time.perf_counter() - t0
        result.to_npz(out_dir / "result.npz")
        files = list(result.export(out_dir) or [])
        if cache_key:
            _store_cache(stage, cache_key, result, out_dir, wall)
        s = dict(result.summary())
        s.update(wall_s=wall, cached=False, coupled_to=[], resumed_from=str(checkpoint),
                 files=[_relative(f, folder) for f in files])
        summary = {"design": f"resumed {stage.name} run", "config_hash": "", "seed": None,
                   "started_utc": started, "command": command or [], "stages_available": [stage.name],
                   "stages_run": [stage.name], "timings_s": {stage.name: wall}, "total_wall_s": wall,
                   "versions": versions(), stage.name: s,
                   "warnings": [f"{stage.name}: {w}" for w in s.get("warnings", []) or []]}
        atomic_write_json(folder / "summary.json", summary)
        return RunOutcome(folder, summary, {stage.name: StageRun(stage.name, result, "", wall, False, files)})
    except BaseException as exc:
        atomic_write_text(folder / "FAILED.txt", "".join(traceback.format_exception(exc)))
        raise
    finally:
        log.removeHandler(handler)
        handler.close()


def _relative(path: Path | str, folder: Path) -> str:
    try:
        return str(Path(path).resolve().relative_to(Path(folder).resolve()))
    except ValueError:
        return str(path)


def default_folder(base: Path | None = None) -> Path:
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    root = Path(base) if base else Path.cwd() / "runs"
    folder = root / stamp
    n = 1
    while folder.exists():
        n += 1
        folder = root / f"{stamp}-{n}"
    return folder


def clear_cache(stage: str | None = None) -> None:
    target = cache_dir() / stage if stage else cache_dir()
    shutil.rmtree(target, ignore_errors=True)


__all__ = ["run", "plan", "check_run", "check_folder", "preflight", "RunError", "RunOutcome",
           "default_folder", "cache_dir", "versions", "clear_cache", "ORDER"]
