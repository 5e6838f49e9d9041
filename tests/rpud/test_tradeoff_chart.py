"""Pareto front and chart mechanics (the stages' own sweeps are tested with the stages)."""
from rpud.tradeoff import chart, default_on_front, pareto


ROWS = [
    {"label": "coarse", "wall_s": 0.01, "error": 1e-2, "metric": "f_r", "default": False},
    {"label": "medium", "wall_s": 0.1, "error": 1e-3, "metric": "f_r", "default": True},
    {"label": "slow-bad", "wall_s": 1.0, "error": 5e-3, "metric": "f_r", "default": False},
    {"label": "fine", "wall_s": 2.0, "error": 1e-5, "metric": "f_r", "default": False},
]


def test_pareto_front():
    assert pareto(ROWS) == [True, True, False, True]
    ok, why = default_on_front(ROWS)
    assert ok and "medium" in why
    rows = [dict(r, default=(r["label"] == "slow-bad")) for r in ROWS]
    ok, why = default_on_front(rows)
    assert not ok and "medium" in why


def test_chart_files(tmp_path):
    files = chart("toy", ROWS, tmp_path)
    assert {f.suffix for f in files} == {".png", ".svg", ".csv"}
    text = (tmp_path / "toy_tradeoff.csv").read_text().splitlines()
    assert text[0].startswith("label,wall_s,error") and len(text) == 5
