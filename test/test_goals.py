"""Goal monitoring (core/goals.py) with joint_trajectory_controller's tolerance rules."""
import numpy as np
import pytest

from flexarm_ros.core.goals import (GOAL_TOLERANCE_VIOLATED, PATH_TOLERANCE_VIOLATED, SUCCESSFUL, GoalError,
                                    GoalMonitor, Tolerances, goal_tolerances, resolve)

J = ("joint1", "joint2")


def sample(pos, vel=(0.0, 0.0), acc=(0.0, 0.0)):
    return np.array([pos, vel, acc], dtype=float)


def test_a_tolerance_value_replaces_keeps_or_erases_the_default():
    assert resolve(0.1, 0.3, "x") == 0.3
    assert resolve(0.1, 0.0, "x") == 0.1
    assert resolve(0.1, -1.0, "x") == 0.0
    with pytest.raises(GoalError, match="x: -0.5 is not a tolerance"):
        resolve(0.1, -0.5, "x")
    d = Tolerances.defaults(2, path_position=0.2, goal_position=0.05)
    t = goal_tolerances(d, J, path_tolerance=[("joint2", 0.0, 0.4, -1.0)], goal_tolerance=[("joint1", -1.0, 0, 0)],
                        goal_time_tolerance=0.5)
    np.testing.assert_array_equal(t.path, [[0.2, 0, 0], [0.2, 0.4, 0]])
    np.testing.assert_array_equal(t.goal, [[0.0, 0.01, 0], [0.05, 0.01, 0]])
    assert t.goal_time == 0.5
    with pytest.raises(GoalError, match=r"goal_tolerance\[0\].name: unknown joint 'elbow'"):
        goal_tolerances(d, J, goal_tolerance=[("elbow", 0.1, 0, 0)])


def test_path_tolerance_aborts_before_the_end_and_at_the_first_sample():
    m = GoalMonitor(Tolerances.defaults(2, path_position=0.1), t_end=1.0, joint_names=J)
    assert m.update(0.1, sample([0.5, 0]), sample([0.45, 0])) is None
    out = m.update(0.2, sample([0.5, 0]), sample([0.35, 0]))
    assert out.status == "aborted" and out.error_code == PATH_TOLERANCE_VIOLATED
    assert "joint1 position error 0.15 rad beyond 0.1" in out.error_string
    # a one-point trajectory already at its end: the first sample is still checked against the path
    first = GoalMonitor(Tolerances.defaults(2, path_position=0.1), t_end=0.0, joint_names=J)
    assert first.update(0.0, sample([0.5, 0]), sample([0.0, 0])).error_code == PATH_TOLERANCE_VIOLATED


def test_success_needs_the_goal_position_and_stopped_joints_and_waits_within_goal_time():
    tol = Tolerances.defaults(2, goal_position=0.01, goal_time=0.5)
    m = GoalMonitor(tol, t_end=1.0, joint_names=J)
    assert m.update(0.5, sample([1, 0]), sample([0.2, 0], [3.0, 0])) is None  # no path tolerance: moving freely
    assert m.update(1.1, sample([1, 0]), sample([0.995, 0], [0.02, 0])) is None  # not stopped (0.02 > 0.01)
    out = m.update(1.2, sample([1, 0]), sample([0.995, 0], [0.005, 0]))
    assert (out.status, out.error_code, out.error_string) == ("succeeded", SUCCESSFUL, "Goal successfully reached!")
    late = GoalMonitor(tol, t_end=1.0, joint_names=J)
    assert late.update(1.4, sample([1, 0]), sample([0.9, 0])) is None
    out = late.update(1.6, sample([1, 0]), sample([0.9, 0]))
    assert out.error_code == GOAL_TOLERANCE_VIOLATED and "exceeding by 0.1" in out.error_string
    # goal_time 0: it waits for ever
    patient = GoalMonitor(Tolerances.defaults(2, goal_position=0.01), t_end=1.0, joint_names=J)
    assert patient.update(1e6, sample([1, 0]), sample([0.9, 0])) is None
    # an outcome from outside (cancel) stays the outcome
    assert patient.end("canceled", SUCCESSFUL, "").status == "canceled"
    assert patient.update(1e6 + 1, sample([1, 0]), sample([1, 0])).status == "canceled"
