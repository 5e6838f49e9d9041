"""K_re of the `fast` transport run (prescribed tool: 0.3 mm at 50 Hz, 120 r/min, spheres
0.4-0.8 mm, 0.5 s) with the crushing rule (chips/crushing.py) against the crushing strength
(x0.3, x1, x3) and against the stiffness reduction of the chips (G = 1e7 Pa - the reference,
3e7, 1e8), and the rule off: K_re of the initial charge and of the intact chips, the crushed
mass fraction by cause, the largest overlap and the fastest chip (docs/chips_crushing.md).

    python benchmarks/chips_crushing.py [--out docs/img] [--t-end 0.5] [--chart-only]

Writes <out>/chips_crushing_kre.csv and <out>/chips_crushing_kre.png.
"""
from __future__ import annotations

import argparse
import csv
import dataclasses
import time
from pathlib import Path

import chips
from chips.materials import Material
from chips.params import Crushing, Tool, Transport

FAST = dict(d_min=0.4e-3, d_max=0.8e-3, sample_dt=5e-3)
TOOL = Tool(source="prescribed", amplitude=0.3e-3, frequency=50.0, speed_rpm=120.0)


def case(label, t_end, strength_x=1.0, g=1e7, rule="strength"):
    ref = Crushing()
    p = chips.Params(threads=1, tool=TOOL, transport=Transport(t_end=t_end, **FAST),
                     chip=Material(2900.0, 2 * g * 1.3, 0.3),
                     crushing=dataclasses.replace(ref, rule=rule,
                                                  strength=ref.strength * strength_x))
    t0 = time.perf_counter()
    s = chips.solve(p).summary()
    by = s["crushed_by_cause"]
    m = s["charge_mass_kg"]
    row = {"case": label, "rule": rule, "strength_x": strength_x, "G_chip_pa": g,
           "K_re_charge": s["K_re_final"], "K_re_intact": s["K_re_intact_final"],
           "fines_fraction": s["fines_fraction"],
           **{f"fines_{c}": by[c]["mass_kg"] / m for c in ("pinch", "collision", "load")},
           "max_overlap_ratio": s["max_overlap_ratio"], "v_max_m_s": s["v_max_m_s"],
           "wall_s": time.perf_counter() - t0}
    print({k: (f"{v:.4g}" if isinstance(v, float) else v) for k, v in row.items()}, flush=True)
    return row


def chart(rows, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(1, 2, figsize=(10, 4), sharey=True)
    off = [r for r in rows if r["rule"] == "off"]
    for a, key, xs, xl in ((ax[0], "strength_x", [r for r in rows if r["case"].startswith("s")],
                            "crushing strength / reference (10 MPa at 50 mm)"),
                           (ax[1], "G_chip_pa", [r for r in rows if r["case"].startswith("g")],
                            "chip shear modulus G (Pa; real rock 3e10)")):
        xs = sorted(xs, key=lambda r: r[key])
        x = [r[key] for r in xs]
        a.plot(x, [r["K_re_charge"] for r in xs], "o-", label="K_re, initial charge")
        a.plot(x, [r["K_re_intact"] for r in xs], "s--", label="K_re, intact chips")
        a.plot(x, [r["fines_fraction"] for r in xs], "^:", label="fines (crushed mass fraction)")
        for r, ls in zip(off, ("-", "-.")):
            a.axhline(r["K_re_charge"], color="grey", lw=0.9, ls=ls,
                      label=f"K_re, rule off, G {r['G_chip_pa']:.0e} Pa")
        a.set_xscale("log")
        a.set_xticks(x, [f"{v:g}" for v in x])
        a.minorticks_off()
        a.set_xlabel(xl)
        a.grid(alpha=0.3)
    ax[0].set_ylabel("mass fraction at t_end")
    ax[0].legend(fontsize=8)
    fig.suptitle("fast transport run (prescribed 0.3 mm, 50 Hz, 120 r/min) with the crushing rule")
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--out", default="docs/img")
    ap.add_argument("--t-end", type=float, default=0.5)
    ap.add_argument("--chart-only", action="store_true",
                    help="redraw the chart from <out>/chips_crushing_kre.csv")
    a = ap.parse_args()
    out = Path(a.out)
    if a.chart_only:
        with open(out / "chips_crushing_kre.csv") as fh:
            rows = [{k: (v if k in ("case", "rule") else float(v)) for k, v in r.items()}
                    for r in csv.DictReader(fh)]
        chart(rows, out / "chips_crushing_kre.png")
        return
    rows = [case("off", a.t_end, rule="off"), case("off_g1e8", a.t_end, g=1e8, rule="off")]
    rows += [case(f"s{x:g}", a.t_end, strength_x=x) for x in (0.3, 1.0, 3.0)]
    rows += [case(f"g{g:.0e}", a.t_end, g=g) for g in (1e7, 3e7, 1e8)]
    out.mkdir(parents=True, exist_ok=True)
    with open(out / "chips_crushing_kre.csv", "w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    chart(rows, out / "chips_crushing_kre.png")


if __name__ == "__main__":
    main()
