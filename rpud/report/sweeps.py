"""Which function of each stage produces its speed-vs-accuracy rows (see rpud/tradeoff.py)."""
from __future__ import annotations

from ..tradeoff import register

# Filled in as the stages land; each function takes quick: bool and returns rows
# {"label", "wall_s", "error", "metric", "default"} from real timed runs.

register("rotary", "rotary.tradeoff", "sweep", "stability")


def transducer_sweep(quick: bool = False) -> list[dict]:
    """fe2d over mesh size and order plus tm1d; errors vs the Richardson-extrapolated f_r."""
    import transducer
    from transducer.tradeoff import tradeoff
    sizes = (10e-3, 5e-3, 2.5e-3) if quick else (10e-3, 5e-3, 2.5e-3, 1.25e-3)
    rows, _ = tradeoff(transducer.Params(), sizes=sizes, orders=(1, 2))
    out = []
    for r in rows:
        default = r["fidelity"] == transducer.Params().fidelity
        out.append({"label": r["label"], "wall_s": r["wall_s"], "error": r["f_r_err"], "metric": "f_r",
                    "default": default})
        out.append({"label": r["label"], "wall_s": r["wall_s"], "error": r["tip_err"],
                    "metric": "tip amplitude", "default": False})
    return out


def transducer_stability(quick: bool = False) -> list[dict]:
    """Where fe2d stops resolving the working mode: the coarsest mesh with f_r error <= 0.1 %."""
    rows = [r for r in transducer_sweep(quick) if r["metric"] == "f_r" and r["label"].startswith("fe2d")]
    ok = [r for r in rows if r["error"] <= 1e-3]
    bad = [r for r in rows if r["error"] > 1e-3]
    return [{"method": "fe2d", "what": "mesh too coarse for the wavelength",
             "limit": f"f_r error <= 0.1 % needs {', '.join(r['label'] for r in ok) or 'finer meshes'}",
             "behaviour": "coarser: " + (", ".join(f"{r['label']} {r['error']:.2%}" for r in bad) or "none in sweep")
             + "; flagged in the result's warnings below transducer.fe.min_points_per_wavelength"}]


register("transducer", __name__, "transducer_sweep", "transducer_stability")

register("chips", "chips.tradeoff", "sweep", "stability")
register("impact", "impact.tradeoff", "sweep", "stability")
