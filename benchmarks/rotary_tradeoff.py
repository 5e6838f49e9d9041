"""Speed against accuracy of the rotary stage: python benchmarks/rotary_tradeoff.py [--fe3d]

Prints the rows of ``rotary.tradeoff.tradeoff_rows`` (time vs averaged over steps per cycle and
simulated cycles; with --fe3d also the tip ellipse of kinematic / beam / fe3d at several mesh
sizes against the finest fe3d) and the failure points of ``time_breakdown``.
"""
from __future__ import annotations

import math
import sys


def main(argv):
    import rotary
    from rotary.tradeoff import time_breakdown, tradeoff_rows
    p = rotary.Params(base=rotary.BaseMotion(source="prescribed"))
    mesh = (3e-3, 2e-3, 1.5e-3, 1.0e-3) if "--fe3d" in argv else ()
    rows = tradeoff_rows(p, fe3d_mesh=mesh)
    print(f"{'method':12s} {'fidelity':10s} {'knob':16s} {'value':>9s} {'wall_s':>10s} "
          f"{'error':>10s}")
    for r in rows:
        print(f"{r['method']:12s} {r['fidelity']:10s} {r['knob']:16s} {r['value']:>9.4g} "
              f"{r['wall_s']:10.4g} {r['error']:10.3e}")
    b = time_breakdown(p)
    print(f"\ncontact half-angle {math.degrees(b['theta_a_rad']):.1f} deg, contact period "
          f"{b['contact_period_s'] * 1e6:.2f} us; refusal below steps_per_cycle = "
          f"{b['refusal_steps_per_cycle']}; coarsest steps_per_cycle within 1 %: "
          f"{b['coarsest_ok_steps_per_cycle']}")
    print("steps_per_cycle  steps_in_contact  |error|")
    for n, nc, e in b["rows"]:
        print(f"{n:15d} {nc:17.1f} {e:9.2e}")
    print("\nlight rotor (J = 1e-7 kg m^2) - chattering of the explicit friction update")
    print("update     steps/cycle  slip reversals/cycle  stick fraction  speed/averaged(J ref)")
    for u, n, fl, st, sp in b["chatter"]:
        print(f"{u:10s} {n:11d} {fl:21.1f} {st:15.3f} {sp:22.3f}")


if __name__ == "__main__":
    main(sys.argv[1:])
