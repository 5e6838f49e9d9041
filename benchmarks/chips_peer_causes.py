"""Ensembles that separate the candidate causes of rpud-LIGGGHTS differences (issue 15;
docs/chips_peer.md, Causes).

For one motion of benchmarks/chips_peer.py and many packing seeds: rpud variants (any --set,
e.g. the LIGGGHTS-rule diagnostics chips.transport.mesh_history_reset_deg and
chips.transport.wall_rolling) and LIGGGHTS variants of the exported deck (the deck as exported;
`single`: one `run` instead of one per K_re sample, i.e. without the run-setup kicks - valid
while no chip reaches the exit height; `curvature=C`: the mesh's coplanarity angle). Per variant:
K_re at t_end, its mean over [t_end/2, t_end] and the mean height there, as the mean over the
seeds with the standard error of that mean; a CSV of every run.

    python benchmarks/chips_peer_causes.py --motion rotation --seeds 1-20 \\
        --rpud base= --rpud mesh=chips.transport.auger_surface=mesh \\
        --rpud 'ligemu=chips.transport.auger_surface=mesh,chips.transport.mesh_history_reset_deg=0.256235,chips.transport.wall_rolling=absolute' \\
        --liggghts deck --liggghts single --liggghts curvature=5 --out /tmp/peer_runs/causes
"""
from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import chips_peer as B  # noqa: E402


def seeds_of(text):
    a, _, b = text.partition("-")
    return list(range(int(a), int(b or a) + 1))


def liggghts_variant(src: Path, dst: Path, variant: str):
    """Copy the exported case `src` to `dst` as LIGGGHTS variant `variant`; run it; series."""
    from chips.peer import liggghts as L
    from chips.peer import read_back
    from chips.peer import run as R
    dst.mkdir(parents=True, exist_ok=True)
    for f in src.iterdir():
        if f.is_file():
            (dst / f.name).write_bytes(f.read_bytes())
    variables = {}
    deck = (src / L.DECK).read_text()
    if variant == "single":
        head, _ = deck.split("run 0\n", 1)
        deck = head + "run ${nsteps}\nprint \"PEER done\"\n"
    elif variant.startswith("curvature="):
        variables["curvature"] = variant.split("=", 1)[1]
    elif variant != "deck":
        raise ValueError(f"--liggghts {variant!r}: allowed: deck, single, curvature=C")
    (dst / L.DECK).write_text(deck)
    R.run_liggghts(dst, 1, variables)
    return read_back(dst, variables)


def stats(s, t_end):
    t, k, z = (np.asarray(s[key]) for key in ("t", "k_re", "mean_z"))
    w = t >= 0.5 * t_end - 1e-9
    return float(k[-1]), float(k[w].mean()), float(z[w].mean())


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--motion", default="rotation", choices=list(B.MOTIONS))
    ap.add_argument("--t-end", type=float, default=0.2)
    ap.add_argument("--seeds", default="1-8", help="first-last")
    ap.add_argument("--rpud", action="append", default=[], metavar="NAME=KEY=V,KEY=V",
                    help="an rpud variant: name, then its --set list (comma-separated)")
    ap.add_argument("--liggghts", action="append", default=[], metavar="deck|single|curvature=C")
    ap.add_argument("--out", type=Path, default=Path("/tmp/peer_runs/causes"))
    a = ap.parse_args(argv)
    a.out.mkdir(parents=True, exist_ok=True)
    rows = []
    for seed in seeds_of(a.seeds):
        base = B.params_for("fast", B.case_sets(a.motion, seed, a.t_end, []))
        case = a.out / f"{a.motion.replace('+', '_')}_seed{seed}"
        if a.liggghts and not (case / "in.transport").is_file():
            B.export_case(case, base)
        for spec in a.rpud:
            name, _, sets = spec.partition("=")
            p = B.params_for("fast", B.case_sets(a.motion, seed, a.t_end,
                                                 [x for x in sets.split(",") if x]))
            rows.append(("rpud:" + name, seed) + stats(B.run_rpud(p), a.t_end))
            print(*rows[-1], flush=True)
        for v in a.liggghts:
            s = liggghts_variant(case, a.out / f"{case.name}_{v.replace('=', '')}", v)
            rows.append(("liggghts:" + v, seed) + stats(s, a.t_end))
            print(*rows[-1], flush=True)
    with open(a.out / f"causes_{a.motion.replace('+', '_')}.csv", "w", newline="") as fh:
        w = csv.writer(fh)
        w.writerow(["variant", "seed", "K_re_end", "K_re_window_mean", "mean_height_window_m"])
        w.writerows(rows)
    print(f"\n{a.motion}, t_end {a.t_end} s: mean over seeds +- standard error of the mean")
    for var in dict.fromkeys(r[0] for r in rows):
        v = np.array([r[2:] for r in rows if r[0] == var])
        se = v.std(0, ddof=1) / np.sqrt(len(v)) if len(v) > 1 else np.full(3, np.nan)
        print(f"{var:40s} n {len(v):2d}  K_re(t_end) {v[:, 0].mean():.3f} +- {se[0]:.3f}  "
              f"<K_re> {v[:, 1].mean():.3f} +- {se[1]:.3f}  <z> {v[:, 2].mean() * 1e3:.3f} "
              f"+- {se[2] * 1e3:.3f} mm")
    return 0


if __name__ == "__main__":
    sys.exit(main())
