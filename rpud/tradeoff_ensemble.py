"""The speed-against-accuracy chart of a stage measured from seed ensembles (the chips DEM,
chips/tradeoff.py and chips/ensemble.py): rows that carry ``diff`` (difference of ensemble
means to the family's reference), ``ci_hw`` (its 95 % interval half-width), ``floor_sd`` and
``floor_hw`` (the scatter floor: the sd of one run and the half-width of the reference mean)
and ``resolved``.

Left: the signed difference of each setting against the cost per run (CPU seconds, log axis),
with its interval as an error bar, one panel row per family, the floor drawn as a band around 0
(shaded: the reference mean's half-width; dashed: one run's sd); filled markers are resolved
(beyond the floor), hollow ones are not. Right: the ensemble mean K_re(t) of each setting with
its interval band (``series``).
"""
from __future__ import annotations


def figure(stage: str, rows: list[dict], series: dict | None = None, note: str = ""):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fams = list(dict.fromkeys(r["family"] for r in rows))
    fig, axs = plt.subplots(len(fams), 2, figsize=(11, 2.6 * len(fams) + 1.0), squeeze=False,
                            gridspec_kw={"width_ratios": [1.35, 1]})
    cost = "cpu_s" if all("cpu_s" in r for r in rows) else "wall_s"
    for i, fam in enumerate(fams):
        ax, axt = axs[i]
        mem = [r for r in rows if r["family"] == fam]
        sd, hw = float(mem[0]["floor_sd"]), float(mem[0]["floor_hw"])
        ax.axhspan(-hw, hw, color="0.82", zorder=1,
                   label="floor: 95 % half-width of the reference mean" if i == 0 else None)
        for y in (-sd, sd):
            ax.axhline(y, color="0.35", ls="--", lw=0.8, zorder=1,
                       label="sd of one run (seed scatter)" if i == 0 and y > 0 else None)
        ax.axhline(0.0, color="0.4", lw=0.7)
        for r in mem:
            x = float(r[cost])
            face = "C3" if r.get("resolved") else "none"
            edge = "k" if r.get("reference") else ("C3" if r.get("resolved") else "C0")
            ax.errorbar([x], [float(r["diff"])], yerr=[[float(r["ci_hw"])], [float(r["ci_hw"])]],
                        fmt="o", mfc=face, mec=edge, ecolor=edge, capsize=3, zorder=3,
                        ms=9 if r.get("default") else 6)
            tag = " (ref)" if r.get("reference") else (" (default)" if r.get("default") else "")
            ax.annotate(r["label"].split(": ", 1)[-1] + tag, (x, float(r["diff"])), fontsize=7,
                        xytext=(5, 4), textcoords="offset points")
        ax.set_xscale("log")
        ax.set_ylabel("dK_re(t_end)")
        ax.set_title(f"{fam}: mean difference to the reference, 95 % CI", fontsize=8)
        ax.grid(True, which="both", alpha=0.3)
        cur = (series or {}).get(fam, {})
        t = cur.get("t")
        for j, (lab, c) in enumerate(cur.get("curves", {}).items()):
            import numpy as np
            m, h = np.asarray(c["mean"]), np.asarray(c["hw"])
            axt.plot(t, m, lw=1, color=f"C{j}", label=lab.split(": ", 1)[-1])
            axt.fill_between(t, m - h, m + h, color=f"C{j}", alpha=0.18, lw=0)
        if t is not None:
            axt.legend(fontsize=6, loc="upper left")
        axt.set_ylabel("K_re(t), mean +- 95 % CI")
        axt.grid(True, alpha=0.3)
    axs[-1][0].set_xlabel(f"{'CPU' if cost == 'cpu_s' else 'wall'} time per run [s] "
                          "(mean over the seeds, measured)")
    axs[-1][1].set_xlabel("t [s]")
    handles, labels = axs[0][0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="lower center", fontsize=7, ncol=2, frameon=False)
    fig.suptitle(f"{stage}: speed against accuracy from seed ensembles"
                 + (f"\n{note}" if note else "") + "\nfilled red: resolved (beyond the floor); "
                 "hollow: within the scatter, not resolved", fontsize=9)
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    return fig
