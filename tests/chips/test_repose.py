"""Angle-of-repose fit on synthetic heaps of known angle; calibration on cheap responses."""
import math
import json
import tomllib

import numpy as np
import pytest

from chips import calibrate_repose as CR
from chips import repose as RP
from chips.params import Repose

RP_R = 0.25e-3  # particle radius


def cone_heap(angle_deg, n=30000, height=8e-3, seed=0, wedge=False):
    """Particle centres uniform inside a cone (or a wedge of width 4 mm along y) of the given
    angle whose surface is the envelope of the particle tops: top = centre z + r below it."""
    rng = np.random.default_rng(seed)
    tan = math.tan(math.radians(angle_deg))
    base = height / tan
    pts = []
    while sum(len(p) for p in pts) < n:
        x = rng.uniform(-base, base, 4 * n)
        y = rng.uniform(-base, base, 4 * n) if not wedge else rng.uniform(0, 4e-3, 4 * n)
        z = rng.uniform(0, height, 4 * n)
        s = np.abs(x) if wedge else np.hypot(x, y)
        ok = z + RP_R <= height - s * tan
        pts.append(np.c_[x[ok], y[ok], z[ok]])
    p = np.concatenate(pts)[:n]
    return p[:, 0], p[:, 1], p[:, 2] + 0.0  # plate at z = -r: particles rest on it


@pytest.mark.parametrize("angle", [30.0, 41.5, 50.0])
def test_cone_angle_recovered_within_uncertainty(angle):
    x, y, z = cone_heap(angle, seed=int(angle))
    fit = RP.repose_angle(x, y, z, RP_R, mode="radial", centre=(0.0, 0.0), z_plate=0.0)
    assert abs(fit.angle_deg - angle) <= 3 * fit.sigma_deg
    assert fit.sigma_deg < 1.0          # and the uncertainty is informative
    for side, sig in ((fit.left_deg, fit.left_sigma_deg), (fit.right_deg, fit.right_sigma_deg)):
        assert abs(side - angle) <= 3 * sig + 0.5


def test_wedge_heap_x_mode_and_auto_centre():
    x, y, z = cone_heap(35.0, n=20000, wedge=True, seed=3)
    x = x + 2e-3  # off-centre: the crest is found from the top particles
    fit = RP.repose_angle(x, y, z, RP_R, mode="x", z_plate=0.0)
    assert abs(fit.angle_deg - 35.0) <= 3 * fit.sigma_deg
    assert fit.n_left >= 4 and fit.n_right >= 4


def test_robust_fit_ignores_outliers():
    """A few stray particles far above the surface do not move the Huber fit."""
    rng = np.random.default_rng(4)
    s = np.linspace(0.5e-3, 8e-3, 40)
    z = 8e-3 - s * math.tan(math.radians(40)) + rng.normal(0, 2e-5, s.size)
    z[[5, 17, 30]] += 1e-3
    a, b, se, w = RP.huber_line(s, z)
    assert math.degrees(math.atan(-b)) == pytest.approx(40.0, abs=0.1)
    assert w[[5, 17, 30]].max() < 0.1


def test_asymmetric_heap_reports_sides():
    """Left flank 35 deg, right 45 deg: the mean is 40 and the uncertainty covers the spread."""
    rng = np.random.default_rng(5)
    x = rng.uniform(-12e-3, 12e-3, 60000)
    z = rng.uniform(0, 8e-3, 60000)
    tl, tr = math.tan(math.radians(35)), math.tan(math.radians(45))
    surf = np.where(x < 0, 8e-3 + x * tl, 8e-3 - x * tr)
    ok = z + RP_R <= surf
    fit = RP.repose_angle(x[ok], np.zeros(ok.sum()), z[ok], RP_R, mode="x", centre=(0.0, 0.0))
    assert fit.left_deg == pytest.approx(35.0, abs=3 * fit.left_sigma_deg + 0.3)
    assert fit.right_deg == pytest.approx(45.0, abs=3 * fit.right_sigma_deg + 0.3)
    assert fit.angle_deg == pytest.approx(40.0, abs=0.5) and fit.sigma_deg >= 5.0 - 0.3


def synthetic_response(mu_s, mu_r, noise=0.0, rng=None):
    """A known monotone angle(mu_s, mu_r) with the shape DEM studies report (angle rising with
    both frictions and saturating; e.g. Zhou et al. 2002, Powder Technol. 125:45): the target
    41.5 deg at mu_s = 0.6 is reached at mu_r = 0.12 exactly."""
    a = 20.0 + 30.0 * math.tanh(mu_s) * (1.0 - math.exp(-mu_r / 0.08))
    a0 = 20.0 + 30.0 * math.tanh(0.6) * (1.0 - math.exp(-0.12 / 0.08))
    a += 41.5 - a0
    if noise:
        a += rng.normal(0, noise)
    return a, 0.1


def test_calibration_converges_on_rolling_friction():
    res = RP.calibrate(synthetic_response, 41.5, method="rolling", static_friction=0.6,
                       bounds={"rolling": (0.0, 0.5)}, tol_deg=0.05, max_iter=12)
    assert res.converged and res.n_evals <= 12
    assert res.rolling_friction == pytest.approx(0.12, abs=0.005)
    assert res.static_friction == 0.6
    assert abs(res.angle_deg - 41.5) <= 0.05
    # every evaluation is logged in order, with its bracket
    assert [e["i"] for e in res.log] == list(range(res.n_evals))
    assert all(e["bracket"] is not None for e in res.log)
    assert "angle_deg" in res.log_table()


def test_calibration_static_method_and_noise():
    rng = np.random.default_rng(0)
    res = RP.calibrate(lambda s, r: synthetic_response(s, r, 0.1, rng), 41.5, method="static",
                       rolling_friction=0.12, bounds={"static": (0.2, 1.2)}, tol_deg=0.3,
                       max_iter=15)
    assert res.converged and abs(res.angle_deg - 41.5) <= 0.3
    assert res.static_friction == pytest.approx(0.6, abs=0.15)


def test_calibration_reports_unreachable_target():
    res = RP.calibrate(synthetic_response, 60.0, method="rolling", max_iter=10)
    assert not res.converged and "not bracketed" in res.message and res.n_evals == 2


def test_calibration_nelder_mead_bounded():
    res = RP.calibrate(synthetic_response, 41.5, method="nelder-mead", static_friction=0.5,
                       rolling_friction=0.05, tol_deg=0.1, max_iter=60)
    assert res.converged and abs(res.angle_deg - 41.5) <= 0.1
    assert res.n_evals <= 60 + 5  # scipy may finish the current simplex step
    assert all(0.1 <= e["static_friction"] <= 1.2 and 0.0 <= e["rolling_friction"] <= 0.5
               for e in res.log)


def test_config_fragment_is_valid_toml():
    res = RP.calibrate(synthetic_response, 41.5, tol_deg=0.05)
    text = RP.config_fragment(res, static_key="chips.materials.pairs.chip-chip.friction",
                              rolling_key="chips.materials.pairs.chip-chip.rolling_friction")
    d = tomllib.loads(text)
    pair = d["chips"]["materials"]["pairs"]["chip-chip"]
    assert pair["friction"] == res.static_friction
    assert pair["rolling_friction"] == res.rolling_friction
    with pytest.raises(ValueError, match="key"):
        RP.config_fragment(res, static_key="friction")


def test_bad_input():
    with pytest.raises(ValueError, match="method"):
        RP.calibrate(synthetic_response, method="grid")
    with pytest.raises(ValueError, match="target_deg"):
        RP.calibrate(synthetic_response, 95.0)
    with pytest.raises(ValueError, match="mode"):
        RP.heap_profile(np.zeros(20), np.zeros(20), np.zeros(20), 1.0, mode="polar")


def _poured(angle, sigma):
    """What a fake `chips.scenes.repose.pour` returns: the fit and summary the search reads."""
    from types import SimpleNamespace
    return {"fit": SimpleNamespace(angle_deg=angle, sigma_deg=sigma, left_deg=angle,
                                   right_deg=angle), "summary": {"wall_s": 0.0}}


def test_dem_calibration_resumes_from_its_log(tmp_path, monkeypatch):
    """`chips.calibrate_repose.calibrate(log_path=...)`: a calibration interrupted during its 4th
    pour continues from the evaluation log - the finished pours are not repeated, the search
    ends where the uninterrupted one ends; a log of other settings is not reused."""
    import chips

    calls = []
    stop_at = [None]

    def fake_pour(params, sec, chip_chip=None, progress=None, **checkpoint_kw):
        calls.append((chip_chip.friction, chip_chip.rolling_friction))
        if stop_at[0] is not None and len(calls) == stop_at[0]:
            raise KeyboardInterrupt  # the run is killed during this pour
        a, s = synthetic_response(chip_chip.friction, chip_chip.rolling_friction)
        return _poured(a, s)

    monkeypatch.setattr(CR, "pour", fake_pour)
    p, sec = chips.Params(), Repose(n_chips=50)
    kw = dict(method="rolling", max_iter=12, tol_deg=0.05, bounds={"rolling": (0.0, 0.5)})
    ref = CR.calibrate(p, sec, 41.5, **kw)
    n_ref = len(calls)
    assert ref.converged and n_ref == ref.n_evals >= 4
    log = tmp_path / "cal.log.jsonl"
    calls.clear()
    stop_at[0] = 4
    with pytest.raises(KeyboardInterrupt):
        CR.calibrate(p, sec, 41.5, log_path=log, **kw)
    assert len(log.read_text().splitlines()) == 3          # the finished pours are logged
    calls.clear()
    stop_at[0] = None
    res = CR.calibrate(p, sec, 41.5, log_path=log, **kw)
    assert len(calls) == n_ref - 3                          # only the missing pours are run
    assert (res.rolling_friction, res.angle_deg, res.n_evals) == \
        (ref.rolling_friction, ref.angle_deg, ref.n_evals)
    assert "3 of" in res.message
    # the log by its name: a fragment written from the message records no machine's path
    assert "taken from cal.log.jsonl" in res.message and str(tmp_path) not in res.message
    calls.clear()
    CR.calibrate(p, Repose(n_chips=51), 41.5, log_path=log, **kw)
    assert len(calls) == n_ref                              # other settings: nothing reused


def test_dem_calibration_pours_the_bracket_ends_in_parallel(tmp_path, monkeypatch):
    """`calibrate(jobs=2)`: the two bracket ends are poured at the same time (each waits for
    the other at a barrier - a serial run would time out), each with its own checkpoint file,
    both are logged, and the search ends exactly where the serial one ends."""
    import threading
    from concurrent.futures import ThreadPoolExecutor
    import chips

    calls = []
    barrier = threading.Barrier(2, timeout=10)
    ends = {(0.6, 0.0), (0.6, 0.5)}
    parallel = [False]

    def fake_pour(params, sec, chip_chip=None, progress=None, checkpoint=None, **kw):
        pt = (chip_chip.friction, chip_chip.rolling_friction)
        calls.append((pt, None if checkpoint is None else checkpoint.name))
        if parallel[0] and pt in ends:
            barrier.wait()
        a, s = synthetic_response(*pt)
        return _poured(a, s)

    monkeypatch.setattr(CR, "pour", fake_pour)
    p, sec = chips.Params(), Repose(n_chips=50)
    kw = dict(method="rolling", max_iter=12, tol_deg=0.05, bounds={"rolling": (0.0, 0.5)})
    ref = CR.calibrate(p, sec, 41.5, **kw)
    calls.clear()
    parallel[0] = True
    log = tmp_path / "cal.log.jsonl"
    with ThreadPoolExecutor(2) as ex:
        res = CR.calibrate(p, sec, 41.5, log_path=log, checkpoint=tmp_path / "cal.pour.npz",
                          jobs=2, executor=ex, **kw)
    assert {c[0] for c in calls[:2]} == ends
    own = [c[1] for c in calls[:2]]
    assert len(set(own)) == 2 and all(n.startswith("cal.pour.") and n != "cal.pour.npz"
                                      for n in own)
    assert all(c[1] == "cal.pour.npz" for c in calls[2:])   # serial pours: the one file
    assert res.log_table() == ref.log_table() and res.converged == ref.converged
    assert len(log.read_text().splitlines()) == res.n_evals == len(calls)
    assert "taken from" not in res.message
    with pytest.raises(ValueError, match="jobs"):
        CR.calibrate(p, sec, 41.5, jobs=0, **kw)


def test_dem_calibration_averages_several_packings(tmp_path, monkeypatch):
    """`calibrate(seeds=3)`: every evaluation is the mean of three pours with the packing seeds
    seed, seed + 1, seed + 2, its uncertainty counts their scatter (`evaluation_stats`); all
    pours are logged with their seed, and a resumed search reuses them."""
    import chips

    calls = []
    p, sec = chips.Params(seed=100), Repose(n_chips=50)

    def fake_pour(params, sec, chip_chip=None, progress=None, **kw):
        calls.append((chip_chip.rolling_friction, params.seed))
        a, s = synthetic_response(chip_chip.friction, chip_chip.rolling_friction)
        a += 2.0 * (params.seed - 101)          # packings scatter by +-2 deg about the mean
        return _poured(a, s)

    monkeypatch.setattr(CR, "pour", fake_pour)
    kw = dict(method="rolling", max_iter=12, tol_deg=0.05, bounds={"rolling": (0.0, 0.5)})
    one = CR.calibrate(chips.Params(seed=101), sec, 41.5, **kw)   # the mean packing alone
    calls.clear()
    log = tmp_path / "cal.log.jsonl"
    res = CR.calibrate(p, sec, 41.5, seeds=3, log_path=log, **kw)
    assert len(calls) == 3 * res.n_evals
    assert all(sorted(sd for _, sd in calls[3 * i:3 * i + 3]) == [100, 101, 102]
               for i in range(res.n_evals))
    # the mean of the three packings is the synthetic response: the same search
    assert res.n_evals == one.n_evals and abs(res.rolling_friction - one.rolling_friction) < 1e-9
    a0, s0 = synthetic_response(0.6, 0.0)
    e0 = res.log[0]
    assert abs(e0["angle_deg"] - a0) < 1e-9
    assert abs(e0["sigma_deg"] - math.sqrt(3 * s0 ** 2 / 9 + 4.0 / 3)) < 1e-9
    assert sorted(json.loads(x)["seed"] for x in log.read_text().splitlines()[:3]) == \
        [100, 101, 102]
    calls.clear()
    again = CR.calibrate(p, sec, 41.5, seeds=3, log_path=log, **kw)
    assert calls == [] and again.log_table() == res.log_table()
    assert f"{3 * res.n_evals} of {3 * res.n_evals} pours" in again.message
    with pytest.raises(ValueError, match="seeds"):
        CR.calibrate(p, sec, 41.5, seeds=0, **kw)


def test_heap_chips_counts_the_mirror_copies():
    """The heap a pour stands for (what `rpud calibrate repose` prints): n_chips times the
    mirror copies of the symmetry domain."""
    assert [CR.heap_chips(Repose(n_chips=50, domain=d)) for d in ("full", "half", "quarter")] \
        == [50, 100, 200]
