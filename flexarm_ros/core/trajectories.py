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


def spin_up(t, Ts: float, omega_s: float):
    """Kane–Ryan–Banerjee spin-up law (the paper's θ2): 0 → ω_s over T_s, then constant rate.

    θ = (ω_s/T_s)[t²/2 + (T_s/2π)²(cos(2πt/T_s) − 1)] for t < T_s, ω_s(t − T_s/2) after.
    t s, a scalar or an array: (θ, θ̇, θ̈) of t's shape (rad, rad/s, rad/s²).
    """
    t = np.asarray(t, dtype=float)
    w = 2 * math.pi / Ts
    k = omega_s / Ts
    tc = np.clip(t, 0.0, Ts)
    c, s = np.cos(w * tc), np.sin(w * tc)
    before, after = t < 0, t >= Ts
    return (np.where(before, 0.0, np.where(after, omega_s * (t - Ts / 2), k * (tc * tc / 2 + (c - 1) / (w * w)))),
            np.where(before, 0.0, np.where(after, omega_s, k * (tc - s / w))),
            np.where(before | after, 0.0, k * (1 - c)))


def deploy(t, Ts: float, theta0: float, theta_s: float):
    """The paper's joint-1 deployment θ0 → θ_s: θ̇ = −((θ0 − θ_s)/T_s)(1 − cos(2πt/T_s)) for t < T_s.

    t s, a scalar or an array: (θ, θ̇, θ̈) of t's shape (rad, rad/s, rad/s²).
    """
    t = np.asarray(t, dtype=float)
    w = 2 * math.pi / Ts
    k = (theta0 - theta_s) / Ts
    tc = np.clip(t, 0.0, Ts)
    c, s = np.cos(w * tc), np.sin(w * tc)
    before, after = t < 0, t >= Ts
    return (np.where(before, theta0, np.where(after, theta_s, theta0 - k * (tc - s / w))),
            np.where(before | after, 0.0, -k * (1 - c)),
            np.where(before | after, 0.0, -k * w * s))


def _tabulated(n_joints: int, laws):
    """A motion from per-joint laws {joint: law(t) → (θ, θ̇, θ̈)} (other joints at 0): motion(t) → three
    (N,) arrays, and motion.table(t (k,)) → (k, 3, N), the same numbers for many instants in one call."""

    def table(t):
        t = np.asarray(t, dtype=float)
        out = np.zeros((t.size, 3, n_joints))
        for j, law in laws.items():
            out[:, :, j] = np.stack(law(t.ravel()), axis=1)
        return out

    def motion(t: float):
        out = np.zeros((3, n_joints))
        for j, law in laws.items():
            out[:, j] = law(t)
        return out[0], out[1], out[2]

    motion.table = table
    return motion


def paper_maneuver(n_joints: int, Ts: float = 15.0, omega_s: float = 1.0,
                   theta0: float = math.pi / 2, theta_s: float = 0.0):
    """Joint 1 deploys θ0 → θ_s, joint 2 spins up to ω_s; further joints stay at 0."""
    if n_joints < 2:
        raise ValueError("n_joints: the paper manoeuvre needs at least 2 joints")
    return _tabulated(n_joints, {0: lambda t: deploy(t, Ts, theta0, theta_s), 1: lambda t: spin_up(t, Ts, omega_s)})


def min_jerk_move(theta0, target, duration: float):
    """Rest-to-rest minimum-jerk move θ0 → target (rad) in `duration` s: motion(t) → (θ, θ̇, θ̈) per joint.

    θ = θ0 + (target − θ0)(10s³ − 15s⁴ + 6s⁵), s = t/duration clamped to [0, 1].
    """
    theta0 = np.asarray(theta0, dtype=float)
    move = np.asarray(target, dtype=float) - theta0
    T = float(duration)
    if not T > 0:
        raise ValueError(f"duration: must be > 0 s, got {duration}")

    def motion(t: float):
        s = min(max(t / T, 0.0), 1.0)
        p = s**3 * (10 - 15 * s + 6 * s * s)
        v = 30 * s * s * (1 - s) ** 2 / T
        a = 60 * s * (1 - s) * (1 - 2 * s) / T**2
        return theta0 + p * move, v * move, a * move

    return motion


def spinup_maneuver(n_joints: int, Ts: float = 15.0, omega_s: float = 1.0):
    """Joint 1 follows the spin-up law (the one-link benchmark); other joints stay at 0."""
    return _tabulated(n_joints, {0: lambda t: spin_up(t, Ts, omega_s)})


class TrajectoryError(ValueError):
    """A joint trajectory is malformed (the message names the field)."""


def _hermite_bernstein(t: np.ndarray, derivs: list[np.ndarray]) -> np.ndarray:
    """Bernstein coefficients (k+1, K−1, N) of the two-point Hermite interpolant on every interval.

    The same polynomials as scipy's BPoly.from_derivatives for matched orders, in closed form
    and vectorised over intervals and joints (a 2000-point trajectory takes well under a
    millisecond instead of seconds). derivs = [P] (linear), [P, V] (cubic) or [P, V, A]
    (quintic), each (K, N); t (K,).
    """
    h = np.diff(t)[:, None]
    p0, p1 = derivs[0][:-1], derivs[0][1:]
    if len(derivs) == 1:
        return np.stack([p0, p1])
    v0, v1 = derivs[1][:-1], derivs[1][1:]
    if len(derivs) == 2:
        return np.stack([p0, p0 + h * v0 / 3, p1 - h * v1 / 3, p1])
    a0, a1 = derivs[2][:-1], derivs[2][1:]
    h2 = h * h
    return np.stack([p0, p0 + h * v0 / 5, p0 + 2 * h * v0 / 5 + h2 * a0 / 20,
                     p1 - 2 * h * v1 / 5 + h2 * a1 / 20, p1 - h * v1 / 5, p1])


class JointTrajectory:
    """Piecewise-polynomial joint trajectory through waypoints.

    times: (K,) s, strictly increasing, times[0] is where `start` holds;
    positions (K, N); velocities / accelerations (K, N) or None. The order of
    interpolation follows what is given for *every* point (as
    joint_trajectory_controller): positions → linear, + velocities → cubic,
    + accelerations → quintic. One scipy BPoly over all joints (and its two
    derivatives) is evaluated per call.
    """

    def __init__(self, times: Sequence[float], positions, velocities=None, accelerations=None):
        t, derivs = _validated(times, positions, velocities, accelerations)
        self._build(t, derivs, _hermite_bernstein(t, derivs))

    @classmethod
    def _from_parts(cls, t: np.ndarray, derivs: list[np.ndarray], coef: np.ndarray) -> "JointTrajectory":
        self = cls.__new__(cls)
        self._build(t, derivs, coef)
        return self

    def _build(self, t, derivs, coef) -> None:
        self.order = {1: "linear", 2: "cubic", 3: "quintic"}[len(derivs)]
        self.t0, self.t1 = float(t[0]), float(t[-1])
        self.final = derivs[0][-1].copy()
        self._poly = BPoly(coef, t)
        self._d1 = self._poly.derivative(1)
        self._d2 = self._poly.derivative(2)

    def __call__(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        if t >= self.t1:
            z = np.zeros_like(self.final)
            return self.final.copy(), z, z.copy()
        tc = max(t, self.t0)
        pos = self._poly(tc)
        if t < self.t0:
            z = np.zeros_like(pos)
            return pos, z, z.copy()
        return pos, self._d1(tc), self._d2(tc)


def _validated(times, positions, velocities, accelerations) -> tuple[np.ndarray, list[np.ndarray]]:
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
    return t, derivs


class PreparedTrajectory:
    """Waypoints relative to a start not yet known, with everything after the first point built.

    The expensive part (validation, the polynomial pieces between waypoints) is done here, outside
    any lock; :meth:`start` adds only the first piece, from the state at activation (θ0, θ̇0, θ̈ = 0)
    to the first waypoint, which is joint_trajectory_controller's rule: the current state is the
    first point of every new trajectory.
    """

    def __init__(self, times_rel, positions, velocities=None, accelerations=None):
        tr = np.asarray(times_rel, dtype=float)
        if tr.ndim != 1 or tr.size < 1:
            raise TrajectoryError("points: the trajectory is empty")
        if tr[0] <= 0:
            raise TrajectoryError("points[0].time_from_start: must be > 0 (the current state is the start)")
        dummy_start = np.zeros((1, np.atleast_2d(positions).shape[1]))
        opt = [velocities, accelerations]
        t, derivs = _validated(np.concatenate([[0.0], tr]), np.vstack([dummy_start, np.atleast_2d(positions)]),
                               *(None if a is None else np.vstack([dummy_start, np.atleast_2d(a)]) for a in opt))
        self.times_rel = t
        self.derivs = derivs
        self._tail = _hermite_bernstein(t[1:], [d[1:] for d in derivs]) if t.size > 2 else None

    def start(self, t_start: float, theta0, theta_dot0) -> JointTrajectory:
        derivs = [d.copy() for d in self.derivs]
        derivs[0][0] = theta0
        if len(derivs) > 1:
            derivs[1][0] = theta_dot0
        if len(derivs) > 2:
            derivs[2][0] = 0.0
        t = t_start + self.times_rel
        head = _hermite_bernstein(t[:2], [d[:2] for d in derivs])
        coef = head if self._tail is None else np.concatenate([head, self._tail], axis=1)
        return JointTrajectory._from_parts(t, derivs, coef)


def from_waypoints(t_start: float, theta0, theta_dot0, times_rel, positions, velocities=None,
                   accelerations=None) -> JointTrajectory:
    """A trajectory starting at t_start from the current state (θ0, θ̇0, θ̈ = 0) through waypoints.

    times_rel (K,) s after t_start, strictly increasing and > 0; positions (K, N) rad; optional
    velocities / accelerations (K, N). This is joint_trajectory_controller's rule: the
    current state is the first point of every new trajectory.
    """
    return PreparedTrajectory(times_rel, positions, velocities, accelerations).start(t_start, theta0, theta_dot0)
