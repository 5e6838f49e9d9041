"""Parameter sweeps of the impact unit for the report: impact rate and tool energy per hit
against preload, drive voltage (through the horn amplitude U), free-mass mass and restitution.

Every sweep runs ``impact.solve`` once per value (method of the base params, ``event`` by
default) and returns a plain dict of numpy arrays::

    {"name", "label", "unit", "values", "impact_rate_hz", "energy_per_hit_j",
     "horn_impact_rate_hz", "power_w", "tool_amplitude_m", "drive_amplitude_m",
     "drive_frequency_hz", "energy_drive_j", "wall_s", "method", "t_end_s", "settle_s", "warnings"}

``save(sweep, folder)`` writes ``impact_sweep_<name>.png`` and ``.csv``; ``figure(sweep)`` returns
the matplotlib figure (rate and energy per hit against the swept value).

Voltage: the transducer is linear (DESIGN.md s3: linear piezoelectric stack, linear acoustic
layers), so the horn-tip amplitude scales linearly with the drive voltage at a fixed drive
frequency:  U(V) = U_ref V / V_ref.  With a transducer result ``tr`` the reference is its tip
amplitude at its drive voltage (U_ref = tr.tip_amplitude_m, V_ref = tr.voltage_amplitude_v; the
frequency and phase are taken from it too); otherwise U_ref = ``params.drive.amplitude`` at
V_ref = ``v_ref`` (default 200 V, the reference drive of DESIGN.md s3 /
``transducer.Params().drive.voltage_amplitude``).  Heating, depolarisation and other
non-linearities at high voltage are outside this scaling.
"""
from __future__ import annotations

import csv
import dataclasses as dc
import io
import math
import time
from pathlib import Path

import numpy as np

V_REF_DEFAULT = 200.0      # V, reference drive voltage amplitude (DESIGN.md s3)

_KEYS = ("impact_rate_hz", "energy_per_hit_j", "horn_impact_rate_hz", "power_w",
         "tool_amplitude_m", "drive_amplitude_m", "drive_frequency_hz", "energy_drive_j")
_META = {
    "preload": ("preload F_p", "N"),
    "voltage": ("drive voltage amplitude", "V"),
    "free_mass": ("free mass m_f", "kg"),
    "restitution": ("coefficient of restitution", "-"),
}


def default_base():
    """Reference unit with the prescribed drive (no transducer), t_end 1 s, settle 0.2 s."""
    from .params import Drive, Params
    return Params(drive=Drive(source="prescribed"), t_end=1.0, settle=0.2)


def _run(name: str, values, make, base, progress, drive=None) -> dict:
    from .stage import solve
    vals = np.asarray(list(values), dtype=float)
    if vals.size == 0:
        raise ValueError(f"sweep {name}: values = []: empty; allowed: at least one value")
    out = {k: np.full(vals.size, math.nan) for k in _KEYS}
    wall = np.zeros(vals.size)
    warnings = []
    for i, v in enumerate(vals):
        p, drv = make(base, float(v))
        t0 = time.perf_counter()
        r = solve(p, drive=drv if drv is not None else drive)
        wall[i] = time.perf_counter() - t0
        for k in _KEYS:
            out[k][i] = getattr(r, k)
        warnings.extend(f"{name}={v:g}: {w}" for w in r.warnings)
        if progress is not None:
            progress((i + 1) / vals.size, f"impact sweep {name} {i + 1}/{vals.size}")
    label, unit = _META[name]
    return {"name": name, "label": label, "unit": unit, "values": vals, **out, "wall_s": wall,
            "method": base.method, "t_end_s": base.t_end, "settle_s": base.settle,
            "warnings": warnings}


def preload_sweep(values, base=None, *, progress=None, drive=None) -> dict:
    """Impact statistics against the preload F_p [N]."""
    base = base or default_base()
    return _run("preload", values,
                lambda b, v: (dc.replace(b, body=dc.replace(b.body, preload=v)), None),
                base, progress, drive)


def free_mass_sweep(values, base=None, *, progress=None, drive=None) -> dict:
    """Impact statistics against the free-mass mass m_f [kg]."""
    base = base or default_base()
    return _run("free_mass", values,
                lambda b, v: (dc.replace(b, free_mass=dc.replace(b.free_mass, mass=v)), None),
                base, progress, drive)


def restitution_sweep(values, base=None, *, which: str = "both", progress=None,
                      drive=None) -> dict:
    """Impact statistics against the restitution of horn/free mass, free mass/tool or both."""
    if which not in ("both", "horn_free_mass", "free_mass_tool"):
        raise ValueError(f"which = {which!r}: unknown; allowed: both, horn_free_mass, "
                         "free_mass_tool")
    base = base or default_base()

    def make(b, v):
        kw = ({"horn_free_mass": v, "free_mass_tool": v} if which == "both" else {which: v})
        return dc.replace(b, restitution=dc.replace(b.restitution, **kw)), None
    sw = _run("restitution", values, make, base, progress, drive)
    sw["which"] = which
    return sw


def voltage_amplitude(voltage: float, u_ref: float, v_ref: float) -> float:
    """Horn-tip amplitude of a linear transducer: U = U_ref V / V_ref (module docstring)."""
    if not (v_ref > 0 and math.isfinite(v_ref)):
        raise ValueError(f"v_ref = {v_ref} V: out of range; allowed: > 0 V")
    if not (voltage >= 0 and math.isfinite(voltage)):
        raise ValueError(f"voltage = {voltage} V: out of range; allowed: >= 0 V")
    return u_ref * voltage / v_ref


def voltage_sweep(voltages, base=None, *, transducer=None, v_ref: float | None = None,
                  progress=None) -> dict:
    """Impact statistics against the drive voltage amplitude [V] (U = U_ref V / V_ref).

    ``transducer``: a transducer Result (tip_amplitude_m, voltage_amplitude_v,
    drive_frequency_hz, tip_phase_rad) giving the reference; else U_ref =
    base.drive.amplitude at V_ref = ``v_ref`` (default 200 V)."""
    from .result import HornDrive
    base = base or default_base()
    if transducer is not None:
        u_ref = float(transducer.tip_amplitude_m)
        vr = float(v_ref if v_ref is not None else transducer.voltage_amplitude_v)
        freq = float(transducer.drive_frequency_hz)
        phase = float(getattr(transducer, "tip_phase_rad", 0.0))
        mm = float(getattr(transducer, "modal_mass_kg", math.nan))
        mk = float(getattr(transducer, "modal_stiffness_n_per_m", math.nan))
        base = dc.replace(base, drive=dc.replace(base.drive, source="coupled"))

        def make(b, v):
            return b, HornDrive(freq, voltage_amplitude(v, u_ref, vr), phase, mm, mk)
        src = "transducer result"
    else:
        u_ref = base.drive.amplitude
        vr = float(v_ref if v_ref is not None else V_REF_DEFAULT)
        base = dc.replace(base, drive=dc.replace(base.drive, source="prescribed"))

        def make(b, v):
            return dc.replace(b, drive=dc.replace(b.drive, amplitude=voltage_amplitude(
                v, u_ref, vr))), None
        src = "params.drive.amplitude"
    sw = _run("voltage", voltages, make, base, progress)
    sw.update(u_ref_m=u_ref, v_ref_v=vr, u_ref_source=src,
              amplitude_m=np.array([voltage_amplitude(v, u_ref, vr) for v in sw["values"]]))
    return sw


# ----------------------------------------------------------------------------- output
def figure(sw: dict):
    """Impact rate and energy per tool hit against the swept value (two panels)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    x = sw["values"]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(9, 3.6))
    a1.plot(x, sw["impact_rate_hz"], "o-", label="free mass/tool")
    a1.plot(x, sw["horn_impact_rate_hz"], "s--", label="horn/free mass")
    a1.set_ylabel("impact rate [Hz]")
    a1.legend(fontsize=8)
    a2.plot(x, sw["energy_per_hit_j"] * 1e3, "o-", color="C2")
    a2.set_ylabel("tool energy per hit [mJ]")
    for a in (a1, a2):
        a.set_xlabel(f"{sw['label']} [{sw['unit']}]")
        a.grid(True, alpha=0.3)
    extra = f", U = U_ref V/V_ref, U_ref = {sw['u_ref_m']:.3g} m at {sw['v_ref_v']:g} V" \
        if sw["name"] == "voltage" else ""
    fig.suptitle(f"impact ({sw['method']}, {sw['t_end_s']:g} s, stats t >= "
                 f"{sw['settle_s']:g} s{extra})", fontsize=9)
    fig.tight_layout()
    return fig


def to_csv(sw: dict) -> str:
    out = io.StringIO()
    w = csv.writer(out)
    cols = ["values"] + (["amplitude_m"] if "amplitude_m" in sw else []) + list(_KEYS) + ["wall_s"]
    w.writerow([f"{sw['name']}_{sw['unit']}" if c == "values" else c for c in cols])
    for i in range(sw["values"].size):
        w.writerow([repr(float(sw[c][i])) for c in cols])
    return out.getvalue()


def save(sw: dict, folder, stem: str | None = None) -> list[Path]:
    """Write ``<stem>.png`` and ``<stem>.csv`` (stem default ``impact_sweep_<name>``)."""
    import matplotlib.pyplot as plt
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    stem = stem or f"impact_sweep_{sw['name']}"
    fig = figure(sw)
    png = folder / f"{stem}.png"
    fig.savefig(png, dpi=110)
    plt.close(fig)
    csv_path = folder / f"{stem}.csv"
    csv_path.write_text(to_csv(sw))
    return [png, csv_path]


GRIDS = {
    "preload": (2.0, 5.0, 10.0, 20.0, 40.0, 80.0),
    "voltage": (50.0, 100.0, 150.0, 200.0, 300.0, 400.0),
    "free_mass": (0.001, 0.002, 0.004, 0.008, 0.016),
    "restitution": (0.3, 0.5, 0.7, 0.8, 0.9),
}


def all_sweeps(base=None, *, grids=None, transducer=None, folder=None, progress=None) -> dict:
    """The four report sweeps on ``grids`` (default ``GRIDS``); saves PNG + CSV to ``folder``."""
    grids = {**GRIDS, **(grids or {})}
    base = base or default_base()
    funcs = {"preload": preload_sweep, "free_mass": free_mass_sweep,
             "restitution": restitution_sweep}
    out = {}
    names = list(grids)
    for i, name in enumerate(names):
        sub = None
        if progress is not None:
            sub = lambda f, m, i=i: progress((i + f) / len(names), m)  # noqa: E731
        if name == "voltage":
            out[name] = voltage_sweep(grids[name], base, transducer=transducer, progress=sub)
        else:
            out[name] = funcs[name](grids[name], base, progress=sub)
        if folder is not None:
            save(out[name], folder)
    return out
