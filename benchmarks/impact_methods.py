"""Impact stage speed: event (1 s simulated, after JIT), penalty, ivp; ratios to ivp.

Run: python benchmarks/impact_methods.py

* event: prescribed reference case (20 kHz, 5 um), t_end 1 s (target <= 0.1 s wall after JIT),
  and the coupled-like drive 20 kHz / 17 um;
* penalty: at its accuracy-equivalent dt = the largest dt it accepts (contact duration /
  steps_per_contact; there an isolated free-mass/tool hit is within 0.2 % of the Newton closed
  form, see ``impact.tradeoff.penalty_breakdown``) and at the default dt; 0.1 s simulated,
  scaled to 1 s;
* ivp: 0.05 s simulated (rtol 1e-10 default and 1e-7), scaled to 1 s (it is the slow
  reference).
"""
import dataclasses as dc
import os
import time

import impact
from impact.params import Drive, IvpOptions, Params
from impact.penalty import dt_limit
from impact.result import HornDrive


def timed(p, **kw):
    t = time.perf_counter()
    r = impact.solve(p, **kw)
    return time.perf_counter() - t, r


def line(name, w, sim, r):
    per = w / sim
    print(f"{name:44s} {sim:5.3g} s simulated: {w:8.3f} s wall -> {per:9.3f} s per simulated s; "
          f"rate {r.impact_rate_hz:7.1f} Hz, E/hit {r.energy_per_hit_j:.3g} J, "
          f"{len(r.warnings)} warnings")
    return per


def main():
    cpu = next((ln.split(":", 1)[1].strip() for ln in open("/proc/cpuinfo")
                if ln.startswith("model name")), "?")
    print(f"nproc {os.cpu_count()}, CPU {cpu}")
    pre = Params(drive=Drive(source="prescribed"))          # 20 kHz, 5 um, t_end 1 s
    timed(dc.replace(pre, t_end=0.01, settle=0.001))         # JIT warm-up
    timed(dc.replace(pre, t_end=0.001, settle=0.0001, method="penalty"))
    per = {}
    w, r = timed(pre)
    per["event"] = line("event, prescribed 20 kHz 5 um", w, pre.t_end, r)
    w, r = timed(Params(), drive=HornDrive(20000.0, 17e-6, 0.0))
    line("event, coupled-like drive 20 kHz 17 um", w, 1.0, r)
    pen = dc.replace(pre, method="penalty", t_end=0.1, settle=0.02)
    lim, why = dt_limit(pen, impact.build_model(pen))
    for dt, name in ((lim, "penalty_acc"), (pen.penalty.dt, "penalty_default")):
        pp = dc.replace(pen, penalty=dc.replace(pen.penalty, dt=dt))
        w, r = timed(pp)
        per[name] = line(f"penalty dt {dt:.3g} s" + (" (limit)" if dt == lim else " (default)"),
                         w, pp.t_end, r)
    print(f"  (penalty limit: {why})")
    iv = dc.replace(pre, method="ivp", t_end=0.05, settle=0.01)
    for rt in (iv.ivp.rtol, 1e-7):
        q = dc.replace(iv, ivp=IvpOptions(rtol=rt, atol=min(iv.ivp.atol, rt * 1e-4)))
        w, r = timed(q)
        per[f"ivp_{rt:g}"] = line(f"ivp rtol {rt:g}", w, q.t_end, r)
    ref = per[f"ivp_{iv.ivp.rtol:g}"]
    print("ratios (wall per simulated second, ivp rtol "
          f"{iv.ivp.rtol:g} / method):")
    for k, v in per.items():
        print(f"  {k:16s} {ref / v:10.1f}x faster than ivp")


if __name__ == "__main__":
    main()
