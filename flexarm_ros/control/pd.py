"""The joint PD law, once: TrackingPD, in process (control.protocol) and hosted by the `pd_controller` node.

    τ = K_p (θ_d − θ) + K_d (θ̇_d − θ̇) − K_tip · v̇_tip / L          (N,) N m

about its reference: a target, a minimum-jerk move to it, the paper's manoeuvre, a trajectory, or (JointPD)
each Measurement's set-point with θ̇_d = 0 — a replay's recorded set-points, a sweep's target. A run with
the in-process law equals the node in lockstep bit for bit (tested).
"""
from __future__ import annotations

import numpy as np

from .protocol import Measurement


def pd_torque(kp, kd, theta_d, theta_dot_d, theta, theta_dot, k_tip=0.0, tip_rate_per_length=0.0) -> np.ndarray:
    """τ (N,) N m: kp (N,) N m/rad, kd (N,) N m s/rad, θ_d, θ (rad), θ̇_d, θ̇ (rad/s), k_tip (N,) N m s and
    v̇_tip/L (N,) 1/s (the tip term: 0 when off)."""
    return kp * (theta_d - theta) + kd * (theta_dot_d - theta_dot) - k_tip * tip_rate_per_length


def JointPD(kp, kd, period: float = 0.001, effort_limit=0.0) -> "TrackingPD":
    """The PD about the Measurement's set-point (a replay's recorded one, a sweep's target): kp (N,) N m/rad,
    kd (N,) N m s/rad, period s, effort_limit (N,) N m (0: none)."""
    return TrackingPD(kp, kd, None, period=period, effort_limit=effort_limit)


class TrackingPD:
    """`pd_controller`'s law, the one object the node hosts (and any harness can): pd_torque about a
    reference θ_d(t), θ̇_d(t) — the target (rad; None: each Measurement's set-point); a minimum-jerk move to it from the first state (move_time s
    > 0); the paper's manoeuvre from the first state (mode "paper": joint 1 deploys θ0 → 0, joint 2 spins
    up to ω_s over T_s, the others hold); or a trajectory handed in by :meth:`follow` (from the next state
    on, as joint_trajectory_controller starts one). The tip term −k_tip·v̇_tip/L takes the tip rate as the
    difference quotient of the tip samples handed to :meth:`tip_sample` (k_tip 0: off). period s: the
    sample period it is called at (a host may call it at every state it gets); effort_limit (N,) N m: a clamp
    (0: none)."""

    output = "torque"

    def __init__(self, kp, kd, target, move_time: float = 0.0, mode: str = "target", Ts: float = 15.0,
                 omega_s: float = 1.0, k_tip=0.0, link_lengths=1.0, period: float = 0.001, effort_limit=0.0):
        if mode not in ("target", "paper"):
            raise ValueError(f"mode: must be target or paper, got {mode!r}")
        if move_time < 0 or (move_time > 0 and target is None):
            raise ValueError(f"move_time: must be >= 0 s (and 0 without a target), got {move_time}")
        self.target = None if target is None else np.asarray(target, dtype=float)
        N = self.n_joints = np.atleast_1d(np.asarray(kp)).size if target is None else self.target.size
        self.kp, self.kd, self.k_tip, self.lengths, self.limit = (
            np.broadcast_to(np.asarray(v, dtype=float), (N,)).copy() for v in (kp, kd, k_tip, link_lengths, effort_limit))
        self.mode, self.move_time, self.Ts, self.omega_s = mode, float(move_time), Ts, omega_s
        self.period = float(period)
        self.reads = ("tip_v",) if np.any(self.k_tip != 0) else ()
        self.pending = None  #: (start stamp s or None, core.trajectories.PreparedTrajectory), from follow()
        self.signals: dict = {}
        self._fresh()

    def _fresh(self) -> None:
        self.t0 = self.motion = self.theta0 = self.reference = None
        self.tip, self.tip_rate = np.zeros(self.n_joints), np.zeros(self.n_joints)
        self._tip_t = [None] * self.n_joints

    def reset(self, m: Measurement) -> None:
        """Start again: the reference starts at the next call's state (a pending trajectory is kept)."""
        self._fresh()

    def follow(self, prepared, stamp: float | None = None) -> None:
        """Track `prepared` (core.trajectories.PreparedTrajectory) from `stamp` s (None: the next state's time)."""
        self.pending = (stamp, prepared)

    def tip_sample(self, i: int, t: float, v: float) -> None:
        """Link i's tip deflection v m sampled at t s: the tip rate from the previous sample."""
        if self._tip_t[i] is not None and t > self._tip_t[i]:
            self.tip_rate[i] = (v - self.tip[i]) / (t - self._tip_t[i])
        self.tip[i], self._tip_t[i] = v, t

    def reference_at(self, m: Measurement):
        """(θ_d, θ̇_d) at m.t; the first call (and the one after a follow()) starts the reference from m."""
        t, th, thd = m.t, m.theta, m.theta_dot
        if self.pending is not None:
            stamp, prepared = self.pending
            self.pending = None
            self.reference = prepared.start(t if stamp is None else stamp, th, thd)
        if self.t0 is None:
            from ..core.trajectories import min_jerk_move, paper_maneuver

            self.t0 = t
            if self.mode == "paper":
                self.motion = paper_maneuver(len(th), self.Ts, self.omega_s, theta0=float(th[0]), theta_s=0.0)
                self.theta0 = np.array(th, dtype=float)
            elif self.move_time > 0:
                self.motion = min_jerk_move(th, self.target, self.move_time)
        if self.mode == "paper":
            th_d, thd_d, _ = self.motion(t - self.t0)
            return th_d + np.r_[0.0, self.theta0[1:]], thd_d
        if self.reference is not None:
            th_d, thd_d, _ = self.reference(t)
            return th_d, thd_d
        if self.motion is not None:
            th_d, thd_d, _ = self.motion(t - self.t0)
            return th_d, thd_d
        return (m.setpoint if self.target is None else self.target), np.zeros(self.n_joints)

    def __call__(self, m: Measurement) -> np.ndarray:
        th_d, thd_d = self.reference_at(m)
        tau = pd_torque(self.kp, self.kd, th_d, thd_d, m.theta, m.theta_dot, self.k_tip, self.tip_rate / self.lengths)
        return np.where(self.limit > 0, np.clip(tau, -self.limit, self.limit), tau) if self.limit.any() else tau
