"""The production case runner on a toy chips stage (in-process): resolve -> pipeline.run -> K_re."""
from __future__ import annotations

import json
import types
from dataclasses import dataclass, field

import numpy as np
import pytest

import rpud.stages
from rpud.stages import Stage
from rpud.studies import PipelineRunner, factors as F
from rpud.studies.cases import Case


@dataclass(frozen=True)
class Tool:
    source: str = field(default="coupled", metadata={"choices": ("coupled", "prescribed")})
    amplitude: float = field(default=0.1e-3, metadata={"ge": 0.0})
    frequency: float = field(default=10.0, metadata={"ge": 0.0})
    speed_rpm: float = field(default=60.0, metadata={"ge": 0.0})


@dataclass(frozen=True)
class Auger:
    lift_angle_deg: float = field(default=30.0, metadata={"gt": 0.0, "lt": 90.0})


@dataclass(frozen=True)
class ToyChipsParams:
    tool: Tool = Tool()
    auger: Auger = Auger()
    gravity: float = field(default=9.81, metadata={"ge": 0.0})
    seed: int = field(default=0, metadata={"ge": 0})
    threads: int = 0
    scene: str = field(default="box_settle", metadata={"choices": ("box_settle", "transport")})


@dataclass(frozen=True)
class ToyChipsResult:
    k: float

    def summary(self):
        t = np.linspace(0.0, 1.0, 11)
        return {"K_re_final": self.k, "K_re_t": {"t_s": t.tolist(), "value": (self.k * t).tolist()},
                "warnings": []}

    def to_npz(self, path):
        np.savez(path, k=self.k)

    @classmethod
    def from_npz(cls, path):
        with np.load(path) as z:
            return cls(float(z["k"]))

    def export(self, folder):
        return []


def _solve(params, *, progress=None, **up):
    # K_re = speed / 240 * amplitude / 0.6 mm + seed / 1000: a closed form of the inputs
    return ToyChipsResult(params.tool.speed_rpm / 240.0 * params.tool.amplitude / 0.6e-3 + params.seed / 1000.0)


@pytest.fixture
def toy_chips(monkeypatch, tmp_path):
    mod = types.ModuleType("chips")
    mod.__file__ = __file__
    mod.Params, mod.Result, mod.solve = ToyChipsParams, ToyChipsResult, _solve
    stage = Stage("chips", mod, ("impact", "rotary"), lambda p, up: {})
    assert set(F.PRESCRIBED) <= {"chips.scene", "chips.tool.source", "chips.threads"}
    monkeypatch.setattr(rpud.stages, "available", lambda: {"chips": stage})
    monkeypatch.setenv("RPUD_CACHE", str(tmp_path / "cache"))
    return stage


def test_pipeline_runner_resolves_runs_and_reads_k_re(toy_chips, tmp_path):
    r = PipelineRunner(sets=("chips.gravity=2.0",))
    case = Case.make("x", F.factor_overrides({"speed": 240.0, "amplitude": 0.3e-3}), 7)
    cfg, _ = r.config(case)
    assert cfg.chips.tool.source == "prescribed"           # studies prescribe the motion
    assert cfg.chips.scene == "transport" and cfg.chips.threads == 1
    assert cfg.chips.tool.speed_rpm == 240.0 and cfg.chips.seed == 7
    assert cfg.chips.auger.lift_angle_deg == 20.0           # the study reference, not the default
    assert cfg.chips.gravity == 2.0                         # --set moves the reference point
    over = PipelineRunner(sets=("chips.tool.speed_rpm=7.0",)).config(case)[0]
    assert over.chips.tool.speed_rpm == 240.0               # ... but a case's own factor wins
    assert r.case_id(case) == cfg.hash()
    out = r.run(case, tmp_path / "run")
    assert out["K_re_final"] == pytest.approx(0.5 + 0.007)
    assert out["K_re_t"]["t_s"][-1] == 1.0
    assert json.loads((tmp_path / "run" / "summary.json").read_text())["chips"]["K_re_final"] == \
        pytest.approx(0.507)
    assert "chips" in r.code_version()


def test_pipeline_runner_errors_name_the_key(toy_chips):
    r = PipelineRunner()
    bad = Case.make("bad", F.factor_overrides({"chips.auger.lift_angle_deg": 95.0}), 1)
    with pytest.raises(ValueError, match="lift_angle_deg"):
        r.case_id(bad)


def test_pipeline_runner_says_when_chips_is_missing(monkeypatch):
    monkeypatch.setattr(rpud.stages, "available", lambda: {})
    with pytest.raises(RuntimeError, match="chips stage is not built"):
        PipelineRunner().case_id(Case.make("x", {}, 1))
