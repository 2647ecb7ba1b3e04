"""The joint PD law, once: in process (JointPD, control.protocol) and in the `pd_controller` node alike.

    τ = K_p (θ_d − θ) + K_d (θ̇_d − θ̇) − K_tip · v̇_tip / L          (N,) N m

JointPD holds a set-point (θ̇_d = 0, no tip term) over its period; the node adds its references (a
minimum-jerk move, a trajectory, the paper's manoeuvre) and the optional tip-rate feedback. Both call
:func:`pd_torque`, so a run with the in-process law equals the node in lockstep bit for bit (tested).
"""
from __future__ import annotations

import numpy as np

from .protocol import Measurement


def pd_torque(kp, kd, theta_d, theta_dot_d, theta, theta_dot, k_tip=0.0, tip_rate_per_length=0.0) -> np.ndarray:
    """τ (N,) N m: kp (N,) N m/rad, kd (N,) N m s/rad, θ_d, θ (rad), θ̇_d, θ̇ (rad/s), k_tip (N,) N m s and
    v̇_tip/L (N,) 1/s (the tip term: 0 when off)."""
    return kp * (theta_d - theta) + kd * (theta_dot_d - theta_dot) - k_tip * tip_rate_per_length


class JointPD:
    """kp (N,) N m/rad, kd (N,) N m s/rad, period s; effort_limit (N,) N m (0: none)."""

    output = "torque"
    reads = ()  #: the joints only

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
        tau = pd_torque(self.kp, self.kd, m.setpoint, 0.0, m.theta, m.theta_dot)
        return np.where(self.limit > 0, np.clip(tau, -self.limit, self.limit), tau)
