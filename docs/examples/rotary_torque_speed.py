"""Rotary API example: the no-load speed of the friction-drive rotor (kinematic V, averaged).

One number: the no-load rotor speed (r/min) of the reference rotary unit (DESIGN.md s5)
driven by a prescribed base motion of 2 um at 20 kHz, with the bearing damping set to 0.

Closed form it must match (docs/rotary.md s3). Kinematic V (half-angle a = 30 deg, leg phase
psi = 90 deg, leg gain 1): A_t = U sin(psi/2) / sin(a), A_n = U cos(psi/2) / cos(a), a quarter
period apart. Preload balance for the contact half-angle theta_a:
(k_c A_n / pi) (sin theta_a - theta_a cos theta_a) = N, rotor offset h = A_n cos theta_a.
No-load: drive and brake balance at the stick angle theta_0,
2 (A_n sin theta_0 - h theta_0) = A_n sin theta_a - h theta_a, and Omega_0 = (A_t w / R) cos theta_0.
Physical bounds: the end of the torque plateau (A_t w / R) cos theta_a <= Omega_0 <= A_t w / R
(the rotor surface cannot outrun the tip's peak tangential speed).
With N = 20 N, k_c = 5e7 N/m, R = 20 mm this is about 151 r/min.

    python docs/examples/rotary_torque_speed.py       # prints the speed and plots T(Omega)
"""
import rotary

BASE_AMPLITUDE_M = 2.0e-6
FREQUENCY_HZ = 20000.0


def example_params() -> rotary.Params:
    """Reference rotary unit, prescribed base motion, no bearing damping."""
    return rotary.Params(
        fidelity="kinematic", method="averaged",
        base=rotary.BaseMotion(source="prescribed", frequency=FREQUENCY_HZ,
                               amplitude=BASE_AMPLITUDE_M, phase=0.0),
        drive=rotary.FrictionDrive(bearing_damping=0.0))


def no_load_speed_rpm() -> float:
    """No-load speed (r/min) from ``rotary.solve`` (the example's one number)."""
    return rotary.solve(example_params()).summary()["no_load_speed_rpm"]


def plot() -> None:
    import matplotlib.pyplot as plt
    r = rotary.solve(example_params())
    rpm = r.omega_curve_rad_s * 60 / (2 * 3.141592653589793)
    fig, ax = plt.subplots()
    ax.plot(rpm, r.torque_curve_nm * 1e3)
    ax.set_xlabel("rotor speed [r/min]")
    ax.set_ylabel("torque [mN m]")
    plt.show()


if __name__ == "__main__":
    print(f"no-load speed: {no_load_speed_rpm():.2f} r/min")
    plot()
