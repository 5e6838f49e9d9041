"""Angle of repose from a settled heap, and the friction calibration that targets it.

Profile. The heap surface is the envelope of the particle tops z_i + r_i. The abscissa s is the
signed horizontal coordinate through the heap centre: mode "x" (s = x - x_c, a heap in a slot
or a cross-section slab |y - y_c| <= slab), "y" likewise, or "radial" (s = +-sqrt((x-x_c)^2 +
(y-y_c)^2), the sign of x - x_c picks the side: an axisymmetric heap on a plate). Bins of
width `bin_width` (default 2 mean radii) along s; in each bin the particle with the highest top
gives one profile point (s_i, top_i) at ITS OWN abscissa (not the bin centre).

Fit. On each side (left s < 0, right s > 0) only the flank is fitted: points whose height above
the plate lies in the band (default 15 % to 85 % of the heap height), excluding the rounded
crest and the toe. Straight line top = a + b s by iteratively re-weighted least squares with
Huber weights (c = 1.345 MAD-scaled residuals; Huber 1981, Robust Statistics, s7.8), standard
error of the slope from the weighted residual variance, SE_b^2 = s^2 / sum w (s - s_w)^2 with
s^2 = sum w r^2 / (sum w - 2). Angle theta = atan |b|, sigma_theta = SE_b / (1 + b^2). The heap
angle is the mean of the two sides; its uncertainty combines both fit errors and half the
left-right difference: sigma = sqrt((sigma_L^2 + sigma_R^2)/4 + ((theta_L - theta_R)/2)^2).
(Residuals of neighbouring surface particles are correlated, so SE_b is a lower bound of the
heap-to-heap scatter; repeat pours with other packing seeds to measure that.)

Calibration. `calibrate(response, target_deg, ...)` adjusts chip-chip friction until
response(mu_s, mu_r) -> angle (or (angle, sigma)) meets the target:
  * method "rolling" (default) / "static": 1-D search on mu_r (mu_s fixed) or on mu_s (mu_r
    fixed) in the given bounds. Both ends are evaluated first; if the target is not bracketed
    the search stops (converged False, the log says why - the angle is then not reachable by
    that parameter in its bounds). Inside the bracket: regula falsi with the Illinois
    modification (Dowell & Jarratt 1971, BIT 11:168): superlinear for a smooth monotone
    response, and the bracket always contains the root. Stops when |angle - target| <= tol_deg,
    or the bracket is narrower than xtol, or after max_iter evaluations (ends included).
  * method "nelder-mead": bounded 2-D Nelder-Mead (scipy) on (angle - target)^2 from the given
    start, stopped at the first evaluation within tol_deg or after max_iter; it stops on any
    point of the iso-angle curve (the problem is under-determined in
    2-D), so the result depends on the start - use it only to move both frictions together.
Every evaluation is logged (index, mu_s, mu_r, angle, sigma, bracket).

Config fragment: `config_fragment(result, static_key=..., rolling_key=...)` writes TOML text
with the calibrated values under the given dotted keys (the coordinator maps them onto the
config schema) and the search summary as comments.
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

import numpy as np

MODES = ("x", "y", "radial")
METHODS = ("rolling", "static", "nelder-mead")


@dataclass(frozen=True)
class HeapProfile:
    s: np.ndarray      # signed abscissa of each profile point (m)
    top: np.ndarray    # top of the highest particle in its bin (m)
    z_plate: float     # plate height (m)


def heap_profile(x, y, z, radius, *, mode: str = "radial", centre=None, bin_width=None,
                 slab=None, z_plate: float = 0.0) -> HeapProfile:
    """Surface profile of a heap (module docstring)."""
    x, y, z = (np.asarray(a, dtype=float) for a in (x, y, z))
    r = np.broadcast_to(np.asarray(radius, dtype=float), x.shape)
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r}: allowed: {MODES}")
    if x.size < 10:
        raise ValueError(f"heap: {x.size} particles; need at least 10")
    if centre is None:
        # the crest: mean position of the highest tenth of the particle tops
        top = z + r
        sel = top >= np.quantile(top, 0.9)
        centre = (float(np.mean(x[sel])), float(np.mean(y[sel])))
    xc, yc = centre
    if mode == "x":
        s, t = x - xc, y - yc
    elif mode == "y":
        s, t = y - yc, x - xc
    else:
        s = np.hypot(x - xc, y - yc) * np.where(x >= xc, 1.0, -1.0)
        t = np.zeros_like(s)
    keep = np.ones(s.shape, bool) if (slab is None or mode == "radial") else np.abs(t) <= slab
    s, tops = s[keep], (z + r)[keep]
    if bin_width is None:
        bin_width = 2.0 * float(np.mean(r))
    if not (np.isfinite(bin_width) and bin_width > 0):
        raise ValueError(f"bin_width = {bin_width} m: must be > 0")
    b = np.floor(s / bin_width).astype(np.int64)
    order = np.lexsort((-tops, b))       # by bin, highest first
    first = np.ones(order.size, bool)
    first[1:] = b[order][1:] != b[order][:-1]
    pick = order[first]
    srt = np.argsort(s[pick])
    return HeapProfile(s[pick][srt], tops[pick][srt], float(z_plate))


def huber_line(s, z, c: float = 1.345, n_iter: int = 50):
    """Robust straight line z = a + b s (Huber IRLS); returns (a, b, se_b, weights)."""
    s = np.asarray(s, float)
    z = np.asarray(z, float)
    if s.size < 4:
        raise ValueError(f"fit: {s.size} profile points on a flank; need at least 4")
    w = np.ones_like(s)
    for _ in range(n_iter):
        sw = np.sum(w * s) / np.sum(w)
        zw = np.sum(w * z) / np.sum(w)
        sxx = np.sum(w * (s - sw) ** 2)
        b = np.sum(w * (s - sw) * (z - zw)) / sxx
        a = zw - b * sw
        res = z - a - b * s
        scale = 1.4826 * np.median(np.abs(res - np.median(res)))
        if scale <= 0:
            break
        w_new = np.minimum(1.0, c * scale / np.maximum(np.abs(res), 1e-300))
        if np.allclose(w_new, w, rtol=1e-10, atol=1e-12):
            w = w_new
            break
        w = w_new
    sw = np.sum(w * s) / np.sum(w)
    sxx = np.sum(w * (s - sw) ** 2)
    res = z - a - b * s
    s2 = np.sum(w * res ** 2) / max(np.sum(w) - 2.0, 1.0)
    return a, b, math.sqrt(s2 / sxx), w


@dataclass(frozen=True)
class ReposeFit:
    angle_deg: float
    sigma_deg: float
    left_deg: float
    left_sigma_deg: float
    right_deg: float
    right_sigma_deg: float
    height_m: float
    n_left: int
    n_right: int


def fit_repose(profile: HeapProfile, *, band=(0.15, 0.85)) -> ReposeFit:
    """Angle of repose of both flanks of a heap profile (module docstring)."""
    lo, hi = band
    if not (0.0 <= lo < hi <= 1.0):
        raise ValueError(f"band = {band}: need 0 <= lo < hi <= 1")
    h = float(profile.top.max() - profile.z_plate)
    if h <= 0:
        raise ValueError("heap: no particle above the plate")
    frac = (profile.top - profile.z_plate) / h
    out = []
    for side in (profile.s < 0, profile.s > 0):
        m = side & (frac >= lo) & (frac <= hi)
        a, b, se, _ = huber_line(profile.s[m], profile.top[m])
        out.append((math.degrees(math.atan(abs(b))), math.degrees(se / (1.0 + b * b)),
                    int(m.sum())))
    (tl, sl, nl), (tr, sr, nr) = out
    sig = math.sqrt((sl ** 2 + sr ** 2) / 4.0 + ((tl - tr) / 2.0) ** 2)
    return ReposeFit(0.5 * (tl + tr), sig, tl, sl, tr, sr, h, nl, nr)


def repose_angle(x, y, z, radius, *, band=(0.15, 0.85), **profile_kw) -> ReposeFit:
    """`heap_profile` then `fit_repose`."""
    return fit_repose(heap_profile(x, y, z, radius, **profile_kw), band=band)


# --- calibration ------------------------------------------------------------------------------

@dataclass(frozen=True)
class CalibrationResult:
    static_friction: float
    rolling_friction: float
    angle_deg: float
    sigma_deg: float
    target_deg: float
    converged: bool
    method: str
    message: str
    log: tuple = field(default_factory=tuple)  # one dict per evaluation

    @property
    def n_evals(self) -> int:
        return len(self.log)

    def log_table(self) -> str:
        """The search log as a fixed-width text table (for docs/ and the run folder)."""
        lines = ["  #      mu_s      mu_r   angle_deg  sigma_deg  bracket"]
        for e in self.log:
            br = e.get("bracket")
            brs = "" if br is None else f"[{br[0]:.5g}, {br[1]:.5g}]"
            lines.append(f"{e['i']:3d} {e['static_friction']:9.5f} {e['rolling_friction']:9.5f}"
                         f" {e['angle_deg']:11.4f} {e['sigma_deg']:10.4f}  {brs}")
        return "\n".join(lines)


def _call(response, mu_s, mu_r):
    out = response(mu_s, mu_r)
    if isinstance(out, (tuple, list)):
        ang, sig = float(out[0]), float(out[1])
    else:
        ang, sig = float(out), float("nan")
    if not math.isfinite(ang):
        raise ValueError(f"response({mu_s}, {mu_r}) = {ang}: the angle must be finite")
    return ang, sig


def search_bounds(bounds=None) -> dict:
    """The search bounds of `calibrate`: the defaults {"static": (0.1, 1.2), "rolling": (0.0,
    0.5)} updated with `bounds`, checked."""
    bnd = {"static": (0.1, 1.2), "rolling": (0.0, 0.5)}
    bnd.update(bounds or {})
    for k, (lo, hi) in bnd.items():
        if k not in ("static", "rolling") or not (0.0 <= lo < hi):
            raise ValueError(f"bounds[{k!r}] = ({lo}, {hi}): need 0 <= lo < hi")
    return bnd


def bracket_ends(method: str, bounds=None, static_friction: float = 0.6,
                 rolling_friction: float = 0.1) -> list[tuple[float, float]]:
    """The two (mu_s, mu_r) points a 1-D `calibrate` evaluates first (both ends of the searched
    parameter's bounds, the other parameter fixed) - so that a caller can evaluate them
    beforehand, e.g. in parallel; [] for nelder-mead."""
    if method not in ("rolling", "static"):
        return []
    lo, hi = search_bounds(bounds)[method]
    if method == "rolling":
        return [(static_friction, lo), (static_friction, hi)]
    return [(lo, rolling_friction), (hi, rolling_friction)]


def calibrate(response, target_deg: float = 41.5, *, method: str = "rolling",
              bounds=None, static_friction: float = 0.6, rolling_friction: float = 0.1,
              max_iter: int = 12, tol_deg: float = 0.5, xtol: float = 1e-4,
              progress=None) -> CalibrationResult:
    """Search chip-chip friction for the target angle of repose (module docstring).

    bounds: {"static": (lo, hi), "rolling": (lo, hi)} (defaults (0.1, 1.2) and (0.0, 0.5));
    static_friction/rolling_friction: the fixed value of the other parameter in the 1-D
    methods, the start point of Nelder-Mead. progress(fraction, message) after each evaluation."""
    if method not in METHODS:
        raise ValueError(f"method = {method!r}: allowed: {METHODS}")
    if not (math.isfinite(target_deg) and 0.0 < target_deg < 90.0):
        raise ValueError(f"target_deg = {target_deg}: allowed: (0, 90)")
    if not (isinstance(max_iter, int) and 2 <= max_iter <= 1000):
        raise ValueError(f"max_iter = {max_iter}: allowed: integer in [2, 1000]")
    if not (tol_deg > 0):
        raise ValueError(f"tol_deg = {tol_deg}: must be > 0")
    bnd = search_bounds(bounds)
    log = []

    def evaluate(mu_s, mu_r, bracket=None):
        ang, sig = _call(response, mu_s, mu_r)
        log.append({"i": len(log), "static_friction": float(mu_s),
                    "rolling_friction": float(mu_r), "angle_deg": ang, "sigma_deg": sig,
                    "bracket": bracket})
        if progress is not None:
            progress(min(1.0, len(log) / max_iter), f"eval {len(log)}: mu_s={mu_s:.4g}"
                     f" mu_r={mu_r:.4g} angle={ang:.3f} deg")
        return ang - target_deg

    def result(converged, message):
        best = min(log, key=lambda e: abs(e["angle_deg"] - target_deg))
        return CalibrationResult(best["static_friction"], best["rolling_friction"],
                                 best["angle_deg"], best["sigma_deg"], float(target_deg),
                                 bool(converged), method, message, tuple(log))

    if method == "nelder-mead":
        from scipy.optimize import minimize

        class _Done(Exception):
            pass

        def fun(p):
            f = evaluate(p[0], p[1])
            if abs(f) <= tol_deg:
                raise _Done  # stop at the first point within tolerance (each eval is a run)
            return f * f

        x0 = np.array([static_friction, rolling_friction], float)
        lo = np.array([bnd["static"][0], bnd["rolling"][0]])
        hi = np.array([bnd["static"][1], bnd["rolling"][1]])
        if np.any(x0 < lo) or np.any(x0 > hi):
            raise ValueError(f"start (static_friction, rolling_friction) = {tuple(x0)}: outside"
                             f" the bounds {bnd}")
        try:
            minimize(fun, x0, method="Nelder-Mead", bounds=list(zip(lo, hi)),
                     options={"maxfev": max_iter, "xatol": xtol, "fatol": tol_deg ** 2})
        except _Done:
            pass
        ok = abs(min(log, key=lambda e: abs(e["angle_deg"] - target_deg))["angle_deg"]
                 - target_deg) <= tol_deg
        return result(ok, "nelder-mead: " + ("within tol_deg" if ok else
                                             f"stopped after {len(log)} evaluations"))

    key = method
    lo, hi = bnd[key]

    def at(p, bracket=None):
        return evaluate(static_friction, p, bracket) if key == "rolling" else \
            evaluate(p, rolling_friction, bracket)

    f_lo = at(lo, (lo, hi))
    if abs(f_lo) <= tol_deg:
        return result(True, "lower bound meets the target")
    f_hi = at(hi, (lo, hi))
    if abs(f_hi) <= tol_deg:
        return result(True, "upper bound meets the target")
    if f_lo * f_hi > 0:
        return result(False, f"target {target_deg} deg not bracketed by {key} friction in"
                      f" [{lo}, {hi}]: angles {f_lo + target_deg:.3f} and"
                      f" {f_hi + target_deg:.3f} deg")
    side = 0
    while len(log) < max_iter:
        p = (lo * f_hi - hi * f_lo) / (f_hi - f_lo)
        f = at(p, (lo, hi))
        if abs(f) <= tol_deg:
            return result(True, f"|angle - target| <= {tol_deg} deg")
        if f * f_hi > 0:      # root in [lo, p]
            hi, f_hi = p, f
            if side == -1:
                f_lo *= 0.5   # Illinois: the same end kept twice
            side = -1
        else:                 # root in [p, hi]
            lo, f_lo = p, f
            if side == 1:
                f_hi *= 0.5
            side = 1
        if hi - lo < xtol:
            return result(False, f"bracket narrower than xtol = {xtol} but |angle - target|"
                          f" > {tol_deg} deg (noisy response?)")
    return result(False, f"max_iter = {max_iter} evaluations reached")


_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _toml_key(part: str) -> str:
    return part if _BARE.match(part) else '"' + part.replace('"', '\\"') + '"'


def config_fragment(res: CalibrationResult, *,
                    static_key: str = "chips.materials.chip_chip.friction",
                    rolling_key: str = "chips.materials.chip_chip.rolling_friction") -> str:
    """TOML text with the calibrated frictions under the given dotted keys (module docstring)."""
    tables: dict[str, list[tuple[str, float]]] = {}
    for key, val in ((static_key, res.static_friction), (rolling_key, res.rolling_friction)):
        parts = key.split(".")
        if len(parts) < 2 or not all(parts):
            raise ValueError(f"key = {key!r}: need a dotted key 'table.name'")
        tables.setdefault(".".join(_toml_key(p) for p in parts[:-1]), []).append(
            (_toml_key(parts[-1]), val))
    lines = [f"# rpud calibrate repose ({res.method}): target {res.target_deg} deg,"
             f" reached {res.angle_deg:.3f} +- {res.sigma_deg:.3f} deg after {res.n_evals}"
             f" evaluations; converged = {str(res.converged).lower()}",
             f"# {res.message}"]
    for table, items in tables.items():
        lines.append(f"[{table}]")
        lines += [f"{k} = {float(v)!r}" for k, v in items]
    return "\n".join(lines) + "\n"
