"""``Raw``: what every method (``event``, ``penalty``, ``ivp``) hands to the post-processing
(``impact.post.finish``), in SI units."""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass
class Raw:
    """What every method hands to the post-processing (SI)."""

    t: np.ndarray
    X: np.ndarray          # (n, 11) states at t
    ev_t: np.ndarray
    ev_pair: np.ndarray
    ev_kind: np.ndarray
    ev_v: np.ndarray
    ev_P: np.ndarray
    ev_loss: np.ndarray
    ev_dke: np.ndarray
    ev_vb: np.ndarray      # tool velocity just after each event
    x0: np.ndarray
    x_end: np.ndarray
    acc: np.ndarray        # [W_drive_cont, W_rock, W_hdamp, loss x4, W_drive_imp]
    acc_settle: np.ndarray
    x_settle: np.ndarray
    n_steps: int
    extra_energy_j: float = 0.0     # energy stored in compliant contacts at the end (penalty)
    warnings: list = field(default_factory=list)
