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


# ---------------------------------------------------------------- what mutation testing found unbacked
def test_the_defaults_enforce_only_the_stopped_velocity_and_no_goal_time():
    """JTC's parameter defaults: constraints.<joint>.trajectory and .goal 0 (not enforced), stopped velocity
    0.01 rad/s, goal_time 0 — and a goal that names no goal_time keeps the default's."""
    d = Tolerances.defaults(2)
    np.testing.assert_array_equal(d.path, np.zeros((2, 3)))
    np.testing.assert_array_equal(d.goal, [[0.0, 0.01, 0.0], [0.0, 0.01, 0.0]])
    assert d.goal_time == 0.0
    assert goal_tolerances(Tolerances.defaults(2, goal_time=0.7), ["j1", "j2"]).goal_time == 0.7
    assert goal_tolerances(d, ["j1", "j2"]).goal_time == 0.0


def test_every_refusal_names_its_field_and_the_joints():
    d = Tolerances.defaults(2)
    with pytest.raises(GoalError) as exc:
        goal_tolerances(d, ["j1", "j2"], path_tolerance=[("j3", 0.1)])
    assert str(exc.value) == "path_tolerance[0].name: unknown joint 'j3' (joints: j1, j2)"
    with pytest.raises(GoalError) as exc:
        goal_tolerances(d, ["j1", "j2"], goal_tolerance=[("j2", 0.1, -2.0)])
    assert str(exc.value).startswith("goal_tolerance[0].velocity: -2.0 is not a tolerance")
    with pytest.raises(GoalError) as exc:
        goal_tolerances(d, ["j1", "j2"], goal_time_tolerance=-3.0)
    assert str(exc.value).startswith("goal_time_tolerance: -3.0 is not a tolerance")
    # -1 erases within float32's eps of it (a float32 field carried it), not beyond
    assert goal_tolerances(Tolerances.defaults(2, goal_time=0.5), ["j1", "j2"],
                           goal_time_tolerance=-1.0 + 1e-9).goal_time == 0.0
    with pytest.raises(GoalError, match="goal_time_tolerance: "):
        goal_tolerances(Tolerances.defaults(2, goal_time=0.5), ["j1", "j2"], goal_time_tolerance=-1.0 + 1e-6)


def test_a_violation_is_reported_with_its_quantity_value_unit_and_bound():
    tol = goal_tolerances(Tolerances.defaults(2), ["j1", "j2"],
                          path_tolerance=[("j2", 0.0, 0.2, 3.0)])
    m = GoalMonitor(tol, t_end=1.0, joint_names=("j1", "j2"))
    out = m.update(0.5, ([0, 0], [0, 0.5], [0, 0]), ([0, 0], [0, 0], [0, 0]))
    assert (out.status, out.error_code) == ("aborted", PATH_TOLERANCE_VIOLATED)
    assert out.error_string == "Aborted due to path tolerance violation: j2 velocity error 0.5 rad/s beyond 0.2"
    m = GoalMonitor(tol, t_end=1.0, joint_names=("j1", "j2"))
    out = m.update(0.5, ([0, 0], [0, 0], [0, 4.0]), ([0, 0], [0, 0], [0, 0]))
    assert out.error_string.endswith("j2 acceleration error 4 rad/s² beyond 3")
    np.testing.assert_array_equal(m.error, [[0, 0], [0, 0], [0, 4.0]])
    # exactly at the bound holds (JTC: |error| > tolerance is the violation)
    m = GoalMonitor(tol, t_end=1.0, joint_names=("j1", "j2"))
    assert m.update(0.5, ([0, 0], [0, 0.2], [0, 0]), ([0, 0], [0, 0], [0, 0])) is None


def test_the_goal_time_abort_and_an_outside_end_keep_their_codes_and_text():
    tol = goal_tolerances(Tolerances.defaults(1, goal_position=0.01, goal_time=0.5), ["j1"])
    m = GoalMonitor(tol, t_end=1.0, joint_names=("j1",))
    far = ([1.0], [0.0], [0.0]), ([0.0], [0.0], [0.0])
    assert m.update(1.0, *far) is None          # at the end, not there yet: waits
    assert m.update(1.5, *far) is None          # exactly goal_time past the end: still within it
    out = m.update(1.5001, *far)
    assert (out.status, out.error_code) == ("aborted", GOAL_TOLERANCE_VIOLATED)
    assert out.error_string.startswith("Aborted due to goal_time_tolerance exceeding by 0.000100 seconds: j1 position")
    m = GoalMonitor(tol, t_end=1.0, joint_names=("j1",))
    assert m.update(1.0 - 1e-13, *far) is None  # within 1e-12 of the end counts as the end (no path check)
    m2 = GoalMonitor(tol, t_end=1.0, joint_names=("j1",))
    out = m2.end("canceled", -7, "preempted")
    assert (out.status, out.error_code, out.error_string) == ("canceled", -7, "preempted")
    assert m2.end("aborted", -4, "later") is out  # the first end stands


def test_the_first_sample_is_checked_against_the_path_even_at_the_end_and_only_once():
    tol = goal_tolerances(Tolerances.defaults(1, path_position=0.1, goal_position=0.5), ["j1"])
    m = GoalMonitor(tol, t_end=0.0, joint_names=("j1",))   # a one-point goal: its first sample is at the end
    out = m.update(0.0, ([0.3], [0.0], [0.0]), ([0.0], [0.0], [0.0]))
    assert out.error_code == PATH_TOLERANCE_VIOLATED
    m = GoalMonitor(tol, t_end=1.0, joint_names=("j1",))
    assert m.update(0.2, ([0.05], [0.0], [0.0]), ([0.0], [0.0], [0.0])) is None
    assert m.first is False
    out = m.update(1.0, ([0.3], [0.0], [0.0]), ([0.0], [0.0], [0.0]))   # at the end the path is not checked
    assert out.status == "succeeded"
