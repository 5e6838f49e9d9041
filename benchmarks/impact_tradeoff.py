"""Impact speed-vs-accuracy table and failure points (``impact.tradeoff``), full configuration.

Run: python benchmarks/impact_tradeoff.py [--quick]
(``rpud tradeoff impact`` draws the same rows as a chart: impact_tradeoff.png/.svg/.csv.)
"""
import os
import sys
import time

from impact import tradeoff


def main(quick: bool = False):
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo")
                if ln.startswith("model name")), "?")
    print(f"nproc {os.cpu_count()}, CPU {cpu}; config {'quick' if quick else 'full'}: "
          f"{tradeoff.CONFIG['quick' if quick else 'full']}")
    t0 = time.perf_counter()
    rows = tradeoff.sweep(quick=quick)
    print(f"sweep: {len(rows)} rows in {time.perf_counter() - t0:.1f} s")
    r0 = rows[0]
    print(f"reference: {r0['reference']:.6g} (rate) - converged event, see CONFIG")
    print(f"{'label':30s} {'metric':15s} {'wall_s':>9s} {'error':>9s} {'value':>11s} "
          f"{'ref':>11s} {'stat_err':>8s} {'ref_se':>8s} default")
    for r in rows:
        print(f"{r['label']:30s} {r['metric']:15s} {r['wall_s']:9.4g} {r['error']:9.3g} "
              f"{r['value']:11.5g} {r['reference']:11.5g} {r['stat_err']:8.2g} "
              f"{r['ref_stat_err']:8.2g} {'*' if r['default'] else ''}")
    for f in tradeoff.FAILURES:
        print("FAILED:", f)
    t0 = time.perf_counter()
    st = tradeoff.stability(quick=quick)
    print(f"stability ({time.perf_counter() - t0:.1f} s):")
    for r in st:
        print(f"- {r['method']}: {r['what']}\n    limit: {r['limit']}\n    behaviour: "
              f"{r['behaviour']}")


if __name__ == "__main__":
    main("--quick" in sys.argv)
