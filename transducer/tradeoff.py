"""Speed against accuracy of the transducer stage: fe2d over mesh size and order, and tm1d.

``sweep``/``stability`` are the rows ``rpud tradeoff transducer`` charts (rpud/report/sweeps.py).

Errors against a converged reference: the f_r of P2 Richardson-extrapolated over three mesh
sizes, the tip amplitude of the finest P2 run. ``plot_tradeoff`` draws error against wall time.
"""
from __future__ import annotations

import time

import numpy as np

from .fe_params import FE2DOutput
from .fe2d import solve_fe2d
from .params import Params
from .transfer_matrix import solve_tm1d


def richardson(h: np.ndarray, f: np.ndarray) -> tuple[float, float]:
    """(f*, p) from three results on a sequence of sizes h1 > h2 > h3, f(h) = f* + C h^p.

    The rate p solves (f1 - f2)/(f2 - f3) = (h1^p - h2^p)/(h2^p - h3^p) (bisection on
    p in [0.3, 12]); Richardson, Phil. Trans. R. Soc. A 210 (1911) 307.
    """
    (h1, h2, h3), (f1, f2, f3) = np.asarray(h, float), np.asarray(f, float)
    ratio = (f1 - f2) / (f2 - f3)
    g = lambda p: (h1 ** p - h2 ** p) / (h2 ** p - h3 ** p) - ratio
    lo, hi = 0.3, 12.0
    if not (g(lo) < 0 < g(hi)):
        raise ValueError(f"richardson: results {f} are not in the asymptotic range "
                         f"(ratio {ratio:.3g}); allowed: monotone convergence")
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if g(mid) < 0 else (lo, mid)
    p = 0.5 * (lo + hi)
    C = (f2 - f3) / (h2 ** p - h3 ** p)
    return float(f3 - C * h3 ** p), float(p)


def tradeoff(params, sizes=(10e-3, 5e-3, 2.5e-3, 1.25e-3), orders=(1, 2), *,
             reference_sizes=(2.5e-3, 1.25e-3, 0.625e-3), include_tm1d: bool = True,
             progress=None):
    """Speed against accuracy of fe2d over mesh size and element order (and tm1d).

    Returns ``(rows, reference)``: rows of dicts ``label, fidelity, mesh_size_m, order,
    n_dofs, wall_s, f_r_hz, f_r_err, tip_m_per_v, tip_err``. The f_r reference is the
    Richardson extrapolation of P2 on ``reference_sizes``; the tip reference is the finest
    P2 run (the tip amplitude at f_r is set by the losses and converges less regularly).
    wall_s times ``solve_fe2d`` (mesh, assembly, both eigenproblems, sweep, fields) or
    ``solve_tm1d`` - the model alone, without the circuit.
    """
    from dataclasses import replace
    say = progress or (lambda frac, msg: None)
    runs = {}
    todo = sorted({(h, o) for h in sizes for o in orders} | {(h, 2) for h in reference_sizes},
                  key=lambda t: (-t[0], t[1]))
    for k, (h, o) in enumerate(todo):
        say(k / (len(todo) + 1), f"tradeoff: P{o} h = {h * 1e3:.3g} mm")
        p = replace(params, fidelity="fe2d",
                    fe=replace(params.fe, mesh_size=h, element_order=o))
        t0 = time.perf_counter()
        out = solve_fe2d(p)
        wall = time.perf_counter() - t0
        n = _count_dofs(out)
        runs[(h, o)] = (wall, out, n)
    ref_f = [runs[(h, 2)][1].f_r_hz for h in reference_sizes]
    f_ref, rate = richardson(np.array(reference_sizes), np.array(ref_f))
    tip_ref = abs(runs[(min(reference_sizes), 2)][1].tip_displacement_per_volt)
    rows = []
    for o in orders:
        for h in sizes:
            wall, out, n = runs[(h, o)]
            tip = abs(out.tip_displacement_per_volt)
            rows.append(dict(label=f"fe2d P{o} h={h * 1e3:.3g} mm", fidelity="fe2d",
                             mesh_size_m=h, order=o, n_dofs=n, wall_s=wall,
                             f_r_hz=out.f_r_hz, f_r_err=abs(out.f_r_hz / f_ref - 1),
                             tip_m_per_v=tip, tip_err=abs(tip / tip_ref - 1)))
    if include_tm1d:
        p = replace(params, fidelity="tm1d")
        t0 = time.perf_counter()
        out = solve_tm1d(p)
        wall = time.perf_counter() - t0
        tip = abs(out.tip_displacement_per_volt)
        rows.append(dict(label="tm1d", fidelity="tm1d", mesh_size_m=float("nan"), order=0,
                         n_dofs=0, wall_s=wall, f_r_hz=out.f_r_hz,
                         f_r_err=abs(out.f_r_hz / f_ref - 1), tip_m_per_v=tip,
                         tip_err=abs(tip / tip_ref - 1)))
    say(1.0, "tradeoff: done")
    return rows, dict(f_r_hz=f_ref, rate=rate, tip_m_per_v=tip_ref,
                      sizes=tuple(reference_sizes), f_r_runs=tuple(ref_f))


def _count_dofs(out: FE2DOutput) -> int:
    """Displacement DOFs (2 per node) of a run, from its output mesh."""
    return 2 * int(out.fe_points.shape[0])


def plot_tradeoff(rows, reference, path=None):
    """Error against wall time (log-log), f_r and tip amplitude; returns the Figure."""
    from matplotlib.figure import Figure
    fig = Figure(figsize=(9, 4))
    axs = fig.subplots(1, 2)
    for ax, key, title in ((axs[0], "f_r_err", "f_r error vs extrapolated P2"),
                           (axs[1], "tip_err", "tip amplitude error vs finest P2")):
        for o, mk in ((1, "s-"), (2, "o-")):
            rr = [r for r in rows if r["fidelity"] == "fe2d" and r["order"] == o]
            if rr:
                ax.loglog([r["wall_s"] for r in rr], [max(r[key], 1e-9) for r in rr], mk,
                          label=f"fe2d P{o}")
                for r in rr:
                    ax.annotate(f"{r['mesh_size_m'] * 1e3:.3g}", (r["wall_s"], max(r[key], 1e-9)),
                                fontsize=7, textcoords="offset points", xytext=(3, 3))
        for r in rows:
            if r["fidelity"] == "tm1d":
                ax.loglog([r["wall_s"]], [max(r[key], 1e-9)], "r*", ms=12, label="tm1d")
        ax.axhline(1e-3, color="0.6", ls=":", lw=0.8)
        ax.set_xlabel("wall time (s)")
        ax.set_ylabel("relative error")
        ax.set_title(title, fontsize=9)
        ax.legend(fontsize=8)
    fig.suptitle(f"transducer speed vs accuracy (reference f_r {reference['f_r_hz']:.1f} Hz, "
                 f"observed P2 rate {reference['rate']:.2f}; labels: h in mm)", fontsize=9)
    fig.tight_layout()
    if path is not None:
        import os
        from pathlib import Path
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp.png")
        fig.savefig(tmp, dpi=120)
        os.replace(tmp, path)
    return fig


def sweep(quick: bool = False) -> list[dict]:
    """Rows ``{label, wall_s, error, metric, default}`` of ``rpud tradeoff transducer``
    (rpud/tradeoff.py): fe2d over mesh size and order plus tm1d; errors vs the
    Richardson-extrapolated f_r and the finest P2 tip amplitude (:func:`tradeoff`, default
    design)."""
    sizes = (10e-3, 5e-3, 2.5e-3) if quick else (10e-3, 5e-3, 2.5e-3, 1.25e-3)
    rows, _ = tradeoff(Params(), sizes=sizes, orders=(1, 2))
    out = []
    for r in rows:
        default = r["fidelity"] == Params().fidelity
        out.append({"label": r["label"], "wall_s": r["wall_s"], "error": r["f_r_err"], "metric": "f_r",
                    "default": default, "order": r.get("order"),
                    "mesh_size_m": r.get("mesh_size_m"), "n_dofs": r.get("n_dofs"),
                    "f_r_err": r["f_r_err"], "tip_err": r["tip_err"]})
        out.append({"label": r["label"], "wall_s": r["wall_s"], "error": r["tip_err"],
                    "metric": "tip amplitude", "default": False})
    return out


def table_entry(result: dict, measured: str = "") -> dict:
    """The transducer entry of rpud/accuracy_table.json (read by transducer.accuracy) from the
    rows of :func:`sweep` (``rpud tradeoff transducer --ship``)."""
    from .accuracy import wavelength_scale
    lam = wavelength_scale(Params())
    rows = [r for r in result["rows"] if r.get("metric") == "f_r"]
    fe = [{"label": r["label"], "order": int(r["order"]), "mesh_size_m": float(r["mesh_size_m"]),
           "h_over_lambda": float(r["mesh_size_m"]) / lam, "n_dofs": int(r["n_dofs"]),
           "wall_s": float(r["wall_s"]), "f_r_err": float(r["f_r_err"]),
           "tip_err": float(r["tip_err"])} for r in rows if int(r["order"]) > 0]
    tm = [r for r in rows if int(r["order"]) == 0]
    return {"source": (f"rpud tradeoff transducer --ship ({measured}): transducer.tradeoff.sweep "
                       "on the reference design; f_r error vs the Richardson extrapolation of "
                       "P2, tip error vs the finest P2 run"),
            "wavelength_m": lam, "tm1d_wall_s": float(tm[0]["wall_s"]) if tm else 0.03,
            "fe2d": sorted(fe, key=lambda r: (r["order"], -r["mesh_size_m"]))}


def stability(quick: bool = False) -> list[dict]:
    """Where fe2d stops resolving the working mode: the coarsest mesh with f_r error <= 0.1 %."""
    rows = [r for r in sweep(quick) if r["metric"] == "f_r" and r["label"].startswith("fe2d")]
    ok = [r for r in rows if r["error"] <= 1e-3]
    bad = [r for r in rows if r["error"] > 1e-3]
    return [{"method": "fe2d", "what": "mesh too coarse for the wavelength",
             "limit": f"f_r error <= 0.1 % needs {', '.join(r['label'] for r in ok) or 'finer meshes'}",
             "behaviour": "coarser: " + (", ".join(f"{r['label']} {r['error']:.2%}" for r in bad) or "none in sweep")
             + "; flagged in the result's warnings below transducer.fe.min_points_per_wavelength"}]
