"""Result of the ``impact`` stage: frozen dataclass of arrays/floats/strings + I/O and figures.

Statistics (``stats``) are computed over the window t >= settle:

* impact rate: free-mass/tool hits per second; the interval histogram shows that the motion is
  not periodic;
* energy per tool hit: the kinetic-energy jump of the tool at each free-mass/tool impact;
  impulse per hit likewise;
* power into the rock: rock work in the window / window length;
* equivalent tool sinusoid (the input of ``chips``): frequency = dominant peak of the spectrum
  of the detrended z_tool(t) (parabolic peak interpolation), amplitude = sqrt(2) x RMS of the
  detrended z_tool (the sinusoid with the same mean-square displacement).
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from rpud import npz

from .model import PAIR_NAMES

EVENT_KINDS = ("bounce", "stick", "release", "rock_close", "rock_open")


@dataclass(frozen=True)
class HornDrive:
    """Coupled input from the transducer: horn-tip motion at the drive (SI)."""

    frequency_hz: float
    amplitude_m: float
    phase_rad: float
    modal_mass_kg: float = math.nan
    modal_stiffness_n_per_m: float = math.nan


def equivalent_sinusoid(t: np.ndarray, z: np.ndarray, f_min: float = 20.0) -> tuple[float, float]:
    """(amplitude, frequency) of the sinusoid equivalent to z(t) (uniform samples).

    The slow drift below ``f_min`` (the tool/body cluster wandering on its soft springs) is
    removed in the spectrum; frequency = the highest spectral peak above f_min (Hann window,
    parabolic interpolation), amplitude = sqrt(2) x RMS of the remaining displacement.
    """
    from scipy.fft import irfft, next_fast_len, rfft
    if t.size < 8:
        return math.nan, math.nan
    dt = float(np.median(np.diff(t)))
    zd = z - np.polyval(np.polyfit(t - t.mean(), z, 1), t - t.mean())
    n = next_fast_len(zd.size, real=True)
    freq = np.fft.rfftfreq(n, dt)
    Z = rfft(zd, n=n)
    Z[freq < f_min] = 0.0
    zh = irfft(Z, n=n)[:zd.size]
    amp = math.sqrt(2.0) * float(np.sqrt(np.mean(zh ** 2)))
    spec = np.abs(rfft(zd * np.hanning(zd.size), n=n))
    spec[freq < f_min] = 0.0
    if spec.size < 3 or not spec.any():
        return amp, math.nan
    k = int(np.argmax(spec))
    shift = 0.0
    if 1 <= k < spec.size - 1:
        a, b, c = spec[k - 1], spec[k], spec[k + 1]
        den = a - 2 * b + c
        if den < 0:
            shift = min(max(0.5 * (a - c) / den, -0.5), 0.5)
    return amp, float((k + shift) * (freq[1] - freq[0]))


@dataclass(frozen=True)
class Result:
    """Output of ``impact.solve`` (SI)."""

    method: str
    horn_model: str
    drive_frequency_hz: float
    drive_amplitude_m: float
    t_end_s: float
    settle_s: float
    # decimated trajectories
    t_s: np.ndarray
    z_tool_m: np.ndarray
    z_free_mass_m: np.ndarray
    z_body_m: np.ndarray
    z_horn_tip_m: np.ndarray
    v_tool_m_per_s: np.ndarray
    # event log
    event_t_s: np.ndarray
    event_pair: np.ndarray          # 0 horn/free mass, 1 free mass/tool, 2/3 stops, 4 rock
    event_kind: np.ndarray          # index into EVENT_KINDS
    event_v_rel_m_per_s: np.ndarray  # approach speed (impacts) / tool speed (rock events)
    event_impulse_n_s: np.ndarray
    event_energy_lost_j: np.ndarray
    event_tool_dke_j: np.ndarray     # work of the impulse on the tool 0.5 m_b (v+^2 - v-^2)
    event_tool_v_after_m_per_s: np.ndarray  # tool velocity right after the event
    # energy ledger (whole run)
    energy_drive_j: float
    work_preload_j: float
    work_gravity_j: float
    loss_horn_j: float
    loss_tool_j: float
    loss_stops_j: float
    work_rock_j: float
    loss_horn_damping_j: float
    delta_mech_energy_j: float
    ledger_residual_j: float
    # statistics (window t >= settle)
    impact_rate_hz: float
    horn_impact_rate_hz: float
    interval_mean_s: float
    interval_cv: float
    interval_hist_edges_s: np.ndarray
    interval_hist_counts: np.ndarray
    energy_per_hit_j: float          # blow energy, see impact.post.hit_energies
    tool_work_per_hit_j: float       # signed mean impulse work on the tool per hit
    impulse_per_hit_n_s: float
    power_w: float
    tool_amplitude_m: float
    tool_frequency_hz: float
    body_mean_velocity_m_per_s: float
    n_steps: int
    warnings: tuple = ()

    # ---------------------------------------------------------------- summary / io
    def summary(self) -> dict:
        return {
            "method": self.method,
            "horn_model": self.horn_model,
            "impact_rate_hz": self.impact_rate_hz,
            "horn_impact_rate_hz": self.horn_impact_rate_hz,
            "tool_amplitude_m": self.tool_amplitude_m,
            "tool_frequency_hz": self.tool_frequency_hz,
            "energy_per_hit_j": self.energy_per_hit_j,
            "tool_work_per_hit_j": self.tool_work_per_hit_j,
            "impulse_per_hit_n_s": self.impulse_per_hit_n_s,
            "power_w": self.power_w,
            "interval_cv": self.interval_cv,
            "energy_drive_j": self.energy_drive_j,
            "ledger_residual_j": self.ledger_residual_j,
            "n_events": int(self.event_t_s.size),
            "warnings": list(self.warnings),
        }

    def to_npz(self, path) -> Path:
        """Write atomically in the one npz convention of every stage result (``rpud.npz``)."""
        return npz.save(self, path)

    @classmethod
    def from_npz(cls, path) -> "Result":
        return npz.load(cls, path)

    # ---------------------------------------------------------------- figures
    def raster_figure(self):
        """Impact event raster: time of every impact, one row per contact pair."""
        from matplotlib.figure import Figure
        fig = Figure(figsize=(7.0, 3.0))
        ax = fig.add_subplot(1, 1, 1)
        imp = self.event_kind <= 1
        for p, name in enumerate(PAIR_NAMES):
            sel = imp & (self.event_pair == p)
            ax.plot(self.event_t_s[sel], np.full(sel.sum(), p), "|", ms=8, label=name)
        ax.set_yticks(range(len(PAIR_NAMES)), PAIR_NAMES)
        ax.set_xlabel("time (s)")
        ax.set_title(f"impact events ({self.method})")
        fig.tight_layout()
        return fig

    def histogram_figure(self):
        from matplotlib.figure import Figure
        fig = Figure(figsize=(5.0, 3.5))
        ax = fig.add_subplot(1, 1, 1)
        e = self.interval_hist_edges_s
        if e.size > 1:
            ax.bar(e[:-1] * 1e3, self.interval_hist_counts, width=np.diff(e) * 1e3, align="edge")
            if e[0] > 0 and e[-1] > 10 * e[0]:       # log-spaced bins (impact.post.finish)
                ax.set_xscale("log")
        ax.set_xlabel("interval between tool hits (ms)")
        ax.set_ylabel("count")
        ax.set_title(f"mean rate {self.impact_rate_hz:.0f} Hz, CV {self.interval_cv:.2f}")
        fig.tight_layout()
        return fig

    def displacement_figure(self, window_s: float = 0.02):
        from matplotlib.figure import Figure
        fig = Figure(figsize=(7.0, 3.5))
        ax = fig.add_subplot(1, 1, 1)
        t0 = max(self.settle_s, self.t_s[-1] - window_s) if self.t_s.size else 0.0
        s = self.t_s >= t0
        for z, lab in ((self.z_horn_tip_m, "horn tip"), (self.z_free_mass_m, "free mass"),
                       (self.z_tool_m, "tool head")):
            ax.plot(self.t_s[s] * 1e3, z[s] * 1e3, lw=0.8, label=lab)
        ax.set_xlabel("time (ms)")
        ax.set_ylabel("z (mm, + toward rock)")
        ax.legend(loc="best", fontsize=8)
        fig.tight_layout()
        return fig

    def export(self, folder) -> list[Path]:
        folder = Path(folder)
        folder.mkdir(parents=True, exist_ok=True)
        out = []
        p = folder / "impact_events.csv"
        with open(p, "w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(["t_s", "pair", "kind", "v_rel_m_per_s", "impulse_n_s", "energy_lost_j",
                        "tool_dke_j", "tool_v_after_m_per_s"])
            names = list(PAIR_NAMES) + ["rock"]
            for i in range(self.event_t_s.size):
                w.writerow([repr(float(self.event_t_s[i])), names[int(self.event_pair[i])],
                            EVENT_KINDS[int(self.event_kind[i])],
                            float(self.event_v_rel_m_per_s[i]), float(self.event_impulse_n_s[i]),
                            float(self.event_energy_lost_j[i]), float(self.event_tool_dke_j[i]),
                            float(self.event_tool_v_after_m_per_s[i])])
        out.append(p)
        p = folder / "impact_trajectories.csv"
        np.savetxt(p, np.column_stack([self.t_s, self.z_body_m, self.z_horn_tip_m,
                                       self.z_free_mass_m, self.z_tool_m, self.v_tool_m_per_s]),
                   delimiter=",", header="t_s,z_body_m,z_horn_tip_m,z_free_mass_m,z_tool_m,"
                   "v_tool_m_per_s", comments="")
        out.append(p)
        p = folder / "impact_trajectories.npz"
        np.savez(p, t_s=self.t_s, z_body_m=self.z_body_m, z_horn_tip_m=self.z_horn_tip_m,
                 z_free_mass_m=self.z_free_mass_m, z_tool_m=self.z_tool_m,
                 v_tool_m_per_s=self.v_tool_m_per_s)
        out.append(p)
        import matplotlib
        matplotlib.use("Agg", force=False)
        for name, fig in (("impact_raster.png", self.raster_figure()),
                          ("impact_intervals.png", self.histogram_figure()),
                          ("impact_tool_displacement.png", self.displacement_figure())):
            p = folder / name
            fig.savefig(p, dpi=120)
            out.append(p)
        return out
