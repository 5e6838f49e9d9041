"""Pareto front and chart mechanics (the stages' own sweeps are tested with the stages)."""
from rpud.tradeoff import chart, default_on_front, load_rows, pareto, verdicts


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


def test_front_is_per_metric():
    # an f_r point must not "beat" a tip-amplitude point: errors of different metrics differ
    rows = ROWS + [{"label": "tip-medium", "wall_s": 0.5, "error": 1e-2, "metric": "tip", "default": True},
                   {"label": "tip-fine", "wall_s": 3.0, "error": 1e-4, "metric": "tip", "default": False}]
    assert pareto(rows) == [True, True, False, True, True, True]
    v = verdicts(rows)
    assert [(x["metric"], x["default"], x["status"]) for x in v] == [("f_r", "medium", "on"),
                                                                     ("tip", "tip-medium", "on")]


def test_near_and_off_words():
    # default 'slow' (0.15 s, 2e-3) is beaten by 'medium' (0.1 s, 1e-3): within 2x -> near
    rows = [dict(r) for r in ROWS] + [{"label": "slow", "wall_s": 0.15, "error": 2e-3,
                                       "metric": "f_r", "default": True, "why": "needs no mesh"}]
    rows[1]["default"] = False
    (v,) = verdicts(rows)
    assert v["status"] == "near" and v["dominated_by"] == ["medium"]
    assert "'medium' (0.1 s, error 0.001) is faster and more accurate" in v["text"]
    assert v["text"].endswith("Why the default is kept: needs no mesh.")
    rows[-1]["wall_s"] = 0.5                                   # 5x slower than 'medium' -> off
    (v,) = verdicts([{k: x for k, x in r.items() if k != "why"} for r in rows])
    assert v["status"] == "off" and v["text"].endswith("Why the default is kept: no reason given.")
    (v,) = verdicts([dict(r, default=False) for r in ROWS])
    assert v["status"] == "no default"


def test_csv_round_trip_gives_the_same_verdict(tmp_path):
    rows = [dict(r, default=(r["label"] == "slow-bad")) for r in ROWS]
    rows[2]["why"] = "robust, with commas, and quotes \"x\""
    chart("toy", rows, tmp_path)
    back = load_rows(tmp_path / "toy_tradeoff.csv")
    assert [r["wall_s"] for r in back] == [r["wall_s"] for r in rows]
    assert [r["pareto"] for r in back] == pareto(rows)
    assert verdicts(back) == verdicts(rows)
