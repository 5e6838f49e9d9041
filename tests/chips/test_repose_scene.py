"""Scene `repose` (chips/scenes/repose.py): a small DEM heap gives a sane fitted angle."""
import math

import numpy as np
import pytest

import chips
from chips.scenes import repose as R


def test_dem_heap_angle_is_sane():
    p = chips.Params(threads=1, seed=5)
    sec = R.Repose(n_chips=300, tube_radius=1.5e-3, lift_speed=0.03)
    out = R.pour(p, sec)
    s, fit = out["summary"], out["fit"]
    assert s["settled"]
    assert out["r"].size == s["n_chips"] >= 200          # every poured chip is in the heap
    assert np.all(out["x"][:, 2] >= 0.9 * out["r"])       # nothing fell through the plate
    # a heap, not a layer: several chip diameters high, both flanks fitted
    assert fit.height_m > 3 * 2 * out["r"].mean()
    assert fit.n_left >= 4 and fit.n_right >= 4
    # spheres with mu_s 0.6 pile below the sliding limit atan(0.6) = 31 deg and well above 0
    assert 8.0 < fit.angle_deg < math.degrees(math.atan(0.6)) + 3 * fit.sigma_deg
    assert fit.sigma_deg < 6.0
    # the heap's overall slope (height over the radius holding 90 % of the chips) is at least
    # the fitted flank angle's order: a heap, not a flat spread with a bump
    rho = np.hypot(out["x"][:, 0], out["x"][:, 1])
    cone = math.degrees(math.atan(fit.height_m / np.quantile(rho, 0.9)))
    assert cone > 0.5 * fit.angle_deg


def test_bad_input_names_the_key():
    with pytest.raises(ValueError, match="tube_radius"):
        R.Repose(tube_radius=0.3e-3)
    with pytest.raises(ValueError, match="d_max"):
        R.Repose(d_min=0.6e-3, d_max=0.5e-3)
