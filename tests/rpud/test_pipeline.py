"""Pipeline mechanics on two toy stages: caching by input hash, downstream invalidation,
finished-run protection and no half-finished run left standing."""
from __future__ import annotations

import json
import types
from dataclasses import dataclass, field

import numpy as np
import pytest

from rpud import pipeline
from rpud.config import resolve
from rpud.stages import Stage


@dataclass(frozen=True)
class UpParams:
    x: float = field(default=1.0, metadata={"gt": 0.0})


@dataclass(frozen=True)
class DownDrive:
    source: str = "coupled"


@dataclass(frozen=True)
class DownParams:
    y: float = 2.0
    fail: bool = False
    drive: DownDrive = DownDrive()


@dataclass(frozen=True)
class ToyResult:
    value: float

    def summary(self):
        return {"value_m": self.value, "warnings": []}

    def to_npz(self, path):
        np.savez(path, value=self.value)

    @classmethod
    def from_npz(cls, path):
        with np.load(path) as z:
            return cls(float(z["value"]))

    def export(self, folder):
        return []


CALLS = []


def _module(name, params_cls, solve):
    m = types.ModuleType(name)
    m.__file__ = __file__
    m.Params, m.Result, m.solve = params_cls, ToyResult, solve
    return m


def up_solve(p, *, progress=None):
    CALLS.append("up")
    return ToyResult(p.x * 10)


def down_solve(p, *, progress=None, upstream_value=None):
    CALLS.append("down")
    if p.fail:
        raise RuntimeError("deliberate failure")
    return ToyResult(upstream_value + p.y)


def _stages():
    up = Stage("transducer", _module("up", UpParams, up_solve), (), lambda p, u: {})
    down = Stage("impact", _module("down", DownParams, down_solve), ("transducer",),
                 lambda p, u: {"upstream_value": u["transducer"].value})
    return {"transducer": up, "impact": down}


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("RPUD_CACHE", str(tmp_path / "cache"))
    CALLS.clear()


def _cfg(*sets):
    st = _stages()
    return st, resolve({n: s.params_cls for n, s in st.items()}, sets=list(sets))


def test_run_writes_summary_and_reuses_cache(tmp_path):
    st, cfg = _cfg()
    out = pipeline.run(cfg, st, tmp_path / "r1", echo=lambda *a: None)
    s = json.loads((tmp_path / "r1" / "summary.json").read_text())
    assert s["impact"]["value_m"] == 12.0 and s["stages_run"] == ["transducer", "impact"]
    assert (tmp_path / "r1" / "config.toml").is_file() and (tmp_path / "r1" / "impact" / "result.npz").is_file()
    assert CALLS == ["up", "down"] and not out.stages["impact"].cached
    CALLS.clear()
    pipeline.run(cfg, st, tmp_path / "r2", echo=lambda *a: None)
    assert CALLS == []                                   # same config: everything from cache
    st, cfg = _cfg("transducer.x=2.0")
    pipeline.run(cfg, st, tmp_path / "r3", echo=lambda *a: None)
    assert CALLS == ["up", "down"]                       # upstream change reruns downstream
    CALLS.clear()
    st, cfg = _cfg("transducer.x=2.0", "impact.y=3.0")
    pipeline.run(cfg, st, tmp_path / "r4", echo=lambda *a: None)
    assert CALLS == ["down"]                             # downstream change only reruns downstream


def test_finished_run_not_overwritten_and_failure_leaves_no_summary(tmp_path):
    st, cfg = _cfg()
    pipeline.run(cfg, st, tmp_path / "r", echo=lambda *a: None)
    with pytest.raises(pipeline.RunError, match="--force"):
        pipeline.run(cfg, st, tmp_path / "r", echo=lambda *a: None)
    st, bad = _cfg("impact.fail=true")
    with pytest.raises(RuntimeError, match="deliberate"):
        pipeline.run(bad, st, tmp_path / "r", force=True, echo=lambda *a: None)
    assert not (tmp_path / "r" / "summary.json").exists()
    assert "deliberate failure" in (tmp_path / "r" / "FAILED.txt").read_text()


def test_only_pulls_in_coupled_upstream():
    st, cfg = _cfg()
    assert pipeline.plan(st, cfg, ["impact"]) == ["transducer", "impact"]
    st, cfg = _cfg('impact.drive.source="prescribed"')
    assert pipeline.plan(st, cfg, ["impact"]) == ["impact"]
    with pytest.raises(pipeline.RunError, match="available stages"):
        pipeline.plan(st, cfg, ["chips"])


@dataclass(frozen=True)
class FrameParams:
    n: int = 3
    output_dir: str = ""


def frame_solve(p, *, progress=None):
    CALLS.append("frames")
    from pathlib import Path
    d = Path(p.output_dir) / "frames"
    d.mkdir(parents=True)
    for i in range(p.n):
        (d / f"f{i}.vtu").write_text(f"frame {i}")
    return ToyResult(float(p.n))


def test_cached_result_brings_its_frames_into_the_new_run_folder(tmp_path):
    st = {"chips": Stage("chips", _module("fr", FrameParams, frame_solve), (), lambda p, u: {})}
    cfg = resolve({"chips": FrameParams})
    pipeline.run(cfg, st, tmp_path / "a", echo=lambda *a: None)
    out = pipeline.run(cfg, st, tmp_path / "b", echo=lambda *a: None)
    assert CALLS == ["frames"] and out.stages["chips"].cached
    got = sorted(f.name for f in (tmp_path / "b" / "chips" / "frames").iterdir())
    assert got == ["f0.vtu", "f1.vtu", "f2.vtu"]
    assert (tmp_path / "b" / "chips" / "frames" / "f2.vtu").read_text() == "frame 2"
