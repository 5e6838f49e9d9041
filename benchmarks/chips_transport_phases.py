"""Where a transport-scene step goes, by phase of `chips.engine.Simulation._step` (issue 18).

Each phase method of Simulation (and ClumpSimulation's overrides) is wrapped with a timer, the
transport scene runs (tool prescribed, one thread, as in every study case) and the time per call
and share of the step of each phase is printed. The timers add ~1 us per phase call, so read
shares and per-call costs, and take the rate from an untimed run (`--plain`).

    python benchmarks/chips_transport_phases.py                       # fast preset, 0.1 s
    python benchmarks/chips_transport_phases.py --preset paper --t-end 0.01
    python benchmarks/chips_transport_phases.py --plain               # no timers: the rate
"""
from __future__ import annotations

import argparse
import collections
import os
import sys
import time

PHASES = ("_integrate_first", "rebuild", "_pair_and_wall_forces", "_tool_forces", "_bond_forces",
          "_sink_forces", "_integrate_second", "_step")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--preset", default="fast", choices=("fast", "paper"))
    ap.add_argument("--t-end", type=float, default=0.1)
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--plain", action="store_true", help="no phase timers")
    a = ap.parse_args(argv)
    import chips
    from chips import clump_engine, engine
    from chips.scenes import transport as T
    from rpud.config import resolve
    from rpud.stages import available, params_classes, presets
    st = available()
    sets = ['chips.tool.source="prescribed"', f"chips.transport.t_end={a.t_end}",
            "chips.threads=1"] + a.sets
    p = resolve(params_classes(st), preset=a.preset, sets=sets,
                stage_presets=presets(st)).sections["chips"]
    acc, cnt = collections.Counter(), collections.Counter()

    def wrap(cls, name):
        if name not in vars(cls):
            return
        fn = getattr(cls, name)

        def timed(self, *args, **kw):
            t0 = time.perf_counter()
            out = fn(self, *args, **kw)
            acc[name] += time.perf_counter() - t0
            cnt[name] += 1
            return out
        setattr(cls, name, timed)
    if not a.plain:
        for cls in (engine.Simulation, clump_engine.ClumpSimulation):
            for name in PHASES:
                wrap(cls, name)
    tool = p.tool
    print(f"nproc {os.cpu_count()}, load {os.getloadavg()[0]:.1f}; preset {a.preset}, t_end "
          f"{a.t_end} s, fidelity {p.transport.fidelity}, sets {a.sets}", flush=True)
    t0 = time.perf_counter()
    out = T.run(p, p.transport, p.auger, p.gravity,
                chips.ToolMotion(tool.amplitude, tool.frequency, tool.speed_rpm))
    s = out["summary"]
    print(f"wall {time.perf_counter() - t0:.2f} s (packing included), run {s['run_wall_s']:.2f} s, "
          f"{s['n_spheres']} spheres, {s['particle_steps_per_s']:.3g} particle-steps/s "
          f"({'untimed' if a.plain else 'with phase timers'})")
    if a.plain:
        return 0
    step = acc["_step"]
    for name, v in acc.most_common():
        print(f"{name:24s} {v:7.2f} s {1e6 * v / max(cnt[name], 1):9.2f} us/call "
              f"{cnt[name]:8d} calls {100 * v / step:5.1f} % of the step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
