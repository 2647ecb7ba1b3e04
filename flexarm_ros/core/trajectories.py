"""Joint motions: the paper's manoeuvres and joint-trajectory interpolation.

All functions return (θ, θ̇, θ̈) as arrays of shape (N,) in rad, rad/s, rad/s².
Interpolation follows joint_trajectory_controller: positions only → linear,
with velocities → cubic Hermite, with accelerations → quintic; after the
last point the last position is held at rest.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np
from scipy.interpolate import BPoly


def spin_up(t: float, Ts: float, omega_s: float) -> tuple[float, float, float]:
    """Kane–Ryan–Banerjee spin-up law (the paper's θ2): 0 → ω_s over T_s, then constant rate.

    θ = (ω_s/T_s)[t²/2 + (T_s/2π)²(cos(2πt/T_s) − 1)] for t < T_s, ω_s(t − T_s/2) after.
    """
    if t < 0:
        return 0.0, 0.0, 0.0
    if t >= Ts:
        return omega_s * (t - Ts / 2), omega_s, 0.0
    w = 2 * math.pi / Ts
    k = omega_s / Ts
    return (k * (t * t / 2 + (math.cos(w * t) - 1) / (w * w)),
            k * (t - math.sin(w * t) / w),
            k * (1 - math.cos(w * t)))


def deploy(t: float, Ts: float, theta0: float, theta_s: float) -> tuple[float, float, float]:
    """The paper's joint-1 deployment θ0 → θ_s: θ̇ = −((θ0 − θ_s)/T_s)(1 − cos(2πt/T_s)) for t < T_s."""
    if t < 0:
        return theta0, 0.0, 0.0
    if t >= Ts:
        return theta_s, 0.0, 0.0
    w = 2 * math.pi / Ts
    k = (theta0 - theta_s) / Ts
    return (theta0 - k * (t - math.sin(w * t) / w),
            -k * (1 - math.cos(w * t)),
            -k * w * math.sin(w * t))


def paper_maneuver(n_joints: int, Ts: float = 15.0, omega_s: float = 1.0,
                   theta0: float = math.pi / 2, theta_s: float = 0.0):
    """Joint 1 deploys θ0 → θ_s, joint 2 spins up to ω_s; further joints stay at 0."""
    if n_joints < 2:
        raise ValueError("n_joints: the paper manoeuvre needs at least 2 joints")

    def motion(t: float):
        out = np.zeros((3, n_joints))
        out[:, 0] = deploy(t, Ts, theta0, theta_s)
        out[:, 1] = spin_up(t, Ts, omega_s)
        return out[0], out[1], out[2]

    return motion


def spinup_maneuver(n_joints: int, Ts: float = 15.0, omega_s: float = 1.0):
    """Joint 1 follows the spin-up law (the one-link benchmark); other joints stay at 0."""

    def motion(t: float):
        out = np.zeros((3, n_joints))
        out[:, 0] = spin_up(t, Ts, omega_s)
        return out[0], out[1], out[2]

    return motion


class TrajectoryError(ValueError):
    """A joint trajectory is malformed (the message names the field)."""


class JointTrajectory:
    """Piecewise-polynomial joint trajectory through waypoints.

    times: (K,) s, strictly increasing, times[0] is where `start` holds;
    positions (K, N); velocities / accelerations (K, N) or None. The order of
    interpolation follows what is given for *every* point (as
    joint_trajectory_controller): positions → linear, + velocities → cubic,
    + accelerations → quintic.
    """

    def __init__(self, times: Sequence[float], positions, velocities=None, accelerations=None):
        t = np.asarray(times, dtype=float)
        p = np.atleast_2d(np.asarray(positions, dtype=float))
        if t.ndim != 1 or t.size < 2:
            raise TrajectoryError("points: need at least one point after the start")
        if not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
            raise TrajectoryError("points.time_from_start: must be finite and strictly increasing")
        if p.shape[0] != t.size:
            raise TrajectoryError("points.positions: one row per point required")
        if not np.all(np.isfinite(p)):
            raise TrajectoryError("points.positions: NaN or Inf")
        derivs = [p]
        for name, arr in (("velocities", velocities), ("accelerations", accelerations)):
            if arr is None:
                break
            a = np.atleast_2d(np.asarray(arr, dtype=float))
            if a.shape != p.shape:
                raise TrajectoryError(f"points.{name}: shape {a.shape} does not match positions {p.shape}")
            if not np.all(np.isfinite(a)):
                raise TrajectoryError(f"points.{name}: NaN or Inf")
            derivs.append(a)
        self.order = {1: "linear", 2: "cubic", 3: "quintic"}[len(derivs)]
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self.final = p[-1].copy()
        yi = np.stack(derivs, axis=1)  # (K, orders, N)
        self._poly = [BPoly.from_derivatives(t, yi[:, :, j]) for j in range(p.shape[1])]
        self._d1 = [pp.derivative(1) for pp in self._poly]
        self._d2 = [pp.derivative(2) for pp in self._poly]

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if t >= self.t1:
            z = np.zeros_like(self.final)
            return self.final.copy(), z, z.copy()
        tc = max(t, self.t0)
        pos = np.array([pp(tc) for pp in self._poly])
        if t < self.t0:
            z = np.zeros_like(pos)
            return pos, z, z.copy()
        return (pos, np.array([pp(tc) for pp in self._d1]), np.array([pp(tc) for pp in self._d2]))


def from_waypoints(t_start: float, theta0, theta_dot0, times_rel, positions, velocities=None,
                   accelerations=None) -> JointTrajectory:
    """A trajectory starting at t_start from the current state (θ0, θ̇0, θ̈ = 0) through waypoints.

    times_rel (K,) s after t_start, strictly increasing and > 0; positions (K, N) rad; optional
    velocities / accelerations (K, N). This is joint_trajectory_controller's rule: the
    current state is the first point of every new trajectory.
    """
    tr = np.asarray(times_rel, dtype=float)
    if tr.ndim != 1 or tr.size < 1:
        raise TrajectoryError("points: the trajectory is empty")
    if tr[0] <= 0:
        raise TrajectoryError("points[0].time_from_start: must be > 0 (the current state is the start)")
    P = np.vstack([np.asarray(theta0, dtype=float), np.atleast_2d(positions)])
    V = A = None
    if velocities is not None:
        V = np.vstack([np.asarray(theta_dot0, dtype=float), np.atleast_2d(velocities)])
    if accelerations is not None:
        A = np.vstack([np.zeros(P.shape[1]), np.atleast_2d(accelerations)])
    return JointTrajectory(np.concatenate([[t_start], t_start + tr]), P, V, A)
