"""``rpud tradeoff STAGE --ship``: the stage's accuracy-table entry is rewritten from the
measured (here: a synthetic ensemble) tradeoff, the other entries are kept, and rpud.accuracy /
chips.accuracy read the new entry back; the ensemble chart is drawn."""
from __future__ import annotations

import dataclasses
import json
import math
import sys
from pathlib import Path

import pytest

from rpud import accuracy, tradeoff

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "chips"))
from test_ensemble import fake_ensemble  # noqa: E402


def toy_chips_sweep(quick: bool = False, cache_dir=None, echo=print) -> dict:
    from chips import tradeoff as CT
    res = CT.analyse(fake_ensemble(shift_dt=0.1, shift_dmin=0.0))
    for r in res["rows"]:
        r["runs_wall_this_call_s"] = 0.0          # nothing was run in this call
    res["ensemble"] = {"figure": "K_re(t_end)", "level": 0.95, "interval": "t",
                       "seeds": res["seeds"], "t_end_s": res["t_end_s"]}
    return res


def test_ship_writes_an_entry_that_accuracy_reads(tmp_path, monkeypatch):
    from chips import Params as CP
    from chips.accuracy import error_estimates, options

    table = tmp_path / "table.json"
    table.write_text(json.dumps({"about": "x", "impact": {"source": "kept"}}))
    monkeypatch.setenv("RPUD_ACCURACY_TABLE", str(table))
    monkeypatch.setitem(tradeoff.SWEEPS, "chips", (__name__, "toy_chips_sweep"))
    monkeypatch.setitem(tradeoff.SHIPS, "chips", ("chips.tradeoff", "table_entry"))
    out = tradeoff.run(["chips"], tmp_path / "t", ship=True, echo=lambda s: None)
    assert out["chips"]["shipped"] == str(table)
    assert (tmp_path / "t" / "chips_tradeoff.png").stat().st_size > 0
    tab = accuracy.load_table()
    assert tab["impact"] == {"source": "kept"} and tab["about"] == "x"
    ch = tab["chips"]
    fam = {r["value"]: r for r in ch["families"]["dt_fraction"]}
    assert fam[0.2]["resolved"] and not fam[0.05]["resolved"]
    # the estimate of a default run: scatter of one run (+) the resolved dt difference
    p0 = CP(dt_fraction=0.2)
    p = dataclasses.replace(p0, transport=dataclasses.replace(p0.transport, d_min=0.4e-3))
    e = error_estimates(p, None, ch)["K_re_final"]
    assert e["resolved"] is True
    assert e["value"] == pytest.approx(math.hypot(ch["scatter"]["value"], fam[0.2]["diff"]))
    # the finer dt is offered and, its bias being the reference's, has the scatter alone
    opt = {o["label"]: o for o in options(p, ch)}
    assert opt["dt_fraction 0.05"]["error"]["K_re_final"] == pytest.approx(ch["scatter"]["value"])


def test_stage_without_ship_function_is_reported(tmp_path, monkeypatch):
    monkeypatch.setenv("RPUD_ACCURACY_TABLE", str(tmp_path / "table.json"))
    monkeypatch.setitem(tradeoff.SWEEPS, "toy", (__name__, "toy_rows"))
    out = tradeoff.run(["toy"], tmp_path / "t", ship=True, echo=lambda s: None)
    assert out["toy"]["shipped"] is None
    assert any("no ship function" in w for w in out["toy"]["warnings"])
    assert not (tmp_path / "table.json").exists()


def test_quick_sweep_is_not_shipped(tmp_path, monkeypatch):
    monkeypatch.setenv("RPUD_ACCURACY_TABLE", str(tmp_path / "table.json"))
    monkeypatch.setitem(tradeoff.SWEEPS, "chips", (__name__, "toy_chips_sweep"))
    monkeypatch.setitem(tradeoff.SHIPS, "chips", ("chips.tradeoff", "table_entry"))
    out = tradeoff.run(["chips"], tmp_path / "t", ship=True, quick=True, echo=lambda s: None)
    assert out["chips"]["shipped"] is None and not (tmp_path / "table.json").exists()


def toy_rows(quick: bool = False) -> list[dict]:
    import time
    t0 = time.perf_counter()
    sum(range(10000))
    return [{"label": "a", "wall_s": time.perf_counter() - t0, "error": 0.1, "default": True}]
