"""A joint PD law as an in-process controller (control.protocol): τ = K_p (r − θ) − K_d θ̇, held over its period."""
from __future__ import annotations

import numpy as np

from .protocol import Measurement


class JointPD:
    """kp (N,) N m/rad, kd (N,) N m s/rad, period s; effort_limit (N,) N m (0: none)."""

    output = "torque"

    def __init__(self, kp, kd, period: float = 0.001, effort_limit=0.0):
        self.kp = np.atleast_1d(np.asarray(kp, dtype=float))
        self.kd = np.broadcast_to(np.asarray(kd, dtype=float), self.kp.shape).copy()
        self.limit = np.broadcast_to(np.asarray(effort_limit, dtype=float), self.kp.shape).copy()
        self.n_joints = self.kp.size
        self.period = float(period)
        self.signals: dict = {}

    def reset(self, m: Measurement) -> None:
        self.signals = {}

    def __call__(self, m: Measurement) -> np.ndarray:
        tau = self.kp * (m.setpoint - m.theta) - self.kd * m.theta_dot
        return np.where(self.limit > 0, np.clip(tau, -self.limit, self.limit), tau)
