"""Trajectory goals with joint_trajectory_controller's (Jazzy) tolerance semantics, apart from ROS.

A goal is a trajectory plus tolerances. While it runs, :meth:`GoalMonitor.update` is called with the
reference (desired) and the joints' state after every step and says when the goal ends:

* before the last point: every path tolerance > 0 is enforced on |desired − actual| of position,
  velocity and acceleration (also at the first sample) → PATH_TOLERANCE_VIOLATED;
* from the last point's time on: the goal position tolerance (> 0) and the stopped-velocity
  tolerance (the goal velocity tolerance, default 0.01 rad/s) must hold together → SUCCESSFUL;
  until they do, the goal waits, for at most goal_time_tolerance s past the end (0: for ever)
  → GOAL_TOLERANCE_VIOLATED.

Tolerance values in a goal, per JTC: > 0 replaces the default, 0 keeps the default, −1 erases it
(not enforced); any other negative value is refused. Units: rad, rad/s, rad/s², s.

On a flexible arm "stopped" is about the joints only: JTC checks joint velocities, and so does
this; a tip can still vibrate when the goal succeeds (the tip is not a joint). A goal tolerance on
the tip is not part of the action; watch ~/<link>/tip_deflection, or use the servo mode with a
tight stopped-velocity tolerance, which waits for the joint's share of the vibration to decay.
"""
from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

SUCCESSFUL, INVALID_GOAL, INVALID_JOINTS, OLD_HEADER_TIMESTAMP = 0, -1, -2, -3
PATH_TOLERANCE_VIOLATED, GOAL_TOLERANCE_VIOLATED = -4, -5
ERASE = -1.0
QUANTITIES = ("position", "velocity", "acceleration")


class GoalError(ValueError):
    """A goal cannot be accepted; the message names the field."""


@dataclass(frozen=True)
class Tolerances:
    """path, goal: (N, 3) arrays of position, velocity, acceleration tolerances per joint (0: not enforced)."""

    path: np.ndarray
    goal: np.ndarray
    goal_time: float = 0.0  #: s past the end to reach the goal tolerances (0: no limit)

    @staticmethod
    def defaults(n_joints: int, path_position=0.0, goal_position=0.0, stopped_velocity=0.01,
                 goal_time=0.0) -> "Tolerances":
        """JTC's parameter defaults: constraints.<joint>.trajectory / .goal (0), stopped_velocity_tolerance
        (0.01 rad/s), goal_time (0); scalars or (N,) arrays."""
        path = np.zeros((n_joints, 3))
        goal = np.zeros((n_joints, 3))
        path[:, 0] = path_position
        goal[:, 0] = goal_position
        goal[:, 1] = stopped_velocity
        return Tolerances(path, goal, float(goal_time))


def resolve(default: float, value: float, where: str) -> float:
    """JTC's rule for one tolerance value of a goal: > 0 replaces, 0 keeps the default, −1 erases."""
    if value > 0.0:
        return float(value)
    if abs(value - ERASE) < np.finfo(np.float32).eps:
        return 0.0
    if value < 0.0 or not np.isfinite(value):
        raise GoalError(f"{where}: {value!r} is not a tolerance (> 0, 0 for the default, -1 for none)")
    return float(default)


def goal_tolerances(defaults: Tolerances, joint_names, path_tolerance=(), goal_tolerance=(),
                    goal_time_tolerance: float = 0.0) -> Tolerances:
    """The tolerances of one goal: the defaults, changed by the goal's entries (name, p, v, a) per joint.

    A joint name that is not a joint of the arm refuses the goal (JTC logs it and falls back to the
    defaults; a refusal that names the field is clearer).
    """
    path, goal = defaults.path.copy(), defaults.goal.copy()
    for field_name, entries, table in (("path_tolerance", path_tolerance, path), ("goal_tolerance", goal_tolerance,
                                                                                  goal)):
        for k, (name, *values) in enumerate(entries):
            if name not in joint_names:
                raise GoalError(f"{field_name}[{k}].name: unknown joint {name!r} (joints: {', '.join(joint_names)})")
            j = list(joint_names).index(name)
            for q, v in enumerate(values):
                table[j, q] = resolve(table[j, q], v, f"{field_name}[{k}].{QUANTITIES[q]}")
    gt = resolve(defaults.goal_time, goal_time_tolerance, "goal_time_tolerance")
    return replace(defaults, path=path, goal=goal, goal_time=gt)


@dataclass
class Outcome:
    """How a goal ended: status 'succeeded', 'aborted' or 'canceled', the result's code and text."""

    status: str
    error_code: int
    error_string: str


@dataclass
class GoalMonitor:
    """Watches one running goal (t_end: simulation time of the last point, s)."""

    tolerances: Tolerances
    t_end: float
    joint_names: tuple
    first: bool = True
    outcome: Outcome | None = None
    error: np.ndarray = field(default=None)  #: (3, N) desired − actual of the last update

    def update(self, t: float, desired, actual) -> Outcome | None:
        """desired, actual: (position, velocity, acceleration), each (N,); the outcome once the goal ends."""
        if self.outcome is not None:
            return self.outcome
        d = np.asarray(desired, dtype=float)
        a = np.asarray(actual, dtype=float)
        err = d - a
        self.error = err
        before_end = t < self.t_end - 1e-12
        tol = self.tolerances
        if before_end or self.first:
            bad = self._violations(err, tol.path)
            if bad:
                self.outcome = Outcome("aborted", PATH_TOLERANCE_VIOLATED,
                                       f"Aborted due to path tolerance violation: {bad}")
        self.first = False
        if self.outcome is None and not before_end:
            if not self._violations(err, tol.goal):
                self.outcome = Outcome("succeeded", SUCCESSFUL, "Goal successfully reached!")
            elif tol.goal_time > 0 and t - self.t_end > tol.goal_time:
                self.outcome = Outcome("aborted", GOAL_TOLERANCE_VIOLATED,
                                       f"Aborted due to goal_time_tolerance exceeding by {t - self.t_end - tol.goal_time:.6f}"
                                       f" seconds: {self._violations(err, tol.goal)}")
        return self.outcome

    def _violations(self, err: np.ndarray, table: np.ndarray) -> str:
        """'' if every enforced tolerance holds, else the first one broken, named."""
        for j, name in enumerate(self.joint_names):
            for q in range(3):
                if table[j, q] > 0 and abs(err[q, j]) > table[j, q]:
                    unit = ("rad", "rad/s", "rad/s²")[q]
                    return f"{name} {QUANTITIES[q]} error {err[q, j]:.6g} {unit} beyond {table[j, q]:g}"
        return ""

    def end(self, status: str, error_code: int, text: str) -> Outcome:
        """End the goal from outside (cancel, preemption, a fault, a reset, another command)."""
        if self.outcome is None:
            self.outcome = Outcome(status, error_code, text)
        return self.outcome
