"""~/follow_joint_trajectory over DDS with a real rclpy ActionClient: joint_trajectory_controller's semantics
(goal-time rejection, tolerances, preemption, cancel, feedback, ~/controller_state, and goals ended by a
reset, a fault or another command). Every wait is for an event; the caps are generous, never the verdict."""
import numpy as np
import pytest
from action_msgs.msg import GoalStatus
from control_msgs.action import FollowJointTrajectory
from control_msgs.msg import JointTolerance, JointTrajectoryControllerState
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

from helpers import THICK
from rosutil import EVENT_CAP, J, Client, duration, goal, start_sim, stamp_s


def set_param(probe, name, value):
    v = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=value) if isinstance(value, str) else \
        ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=list(value))
    res = probe.call(SetParameters, "set_parameters", SetParameters.Request(parameters=[Parameter(name=name, value=v)]))
    assert res.results[0].successful, res.results[0].reason


@pytest.fixture(scope="module")
def arm(ros_context):
    from rosutil import Probe

    probe = Probe("flexarm_action_probe")
    proc = start_sim(probe, {"link1.damping_ratio": 0.02, "link2.damping_ratio": 0.02, "command_timeout": 0.0,
                             "diagnostics_rate": 20.0}, params_file=THICK)
    client = Client(probe)
    yield probe, client, proc
    proc.stop()
    probe.destroy_node()


def now(probe) -> float:
    probe.drain()
    return stamp_s(probe.states[-1])


def test_a_moveit_like_goal_without_tolerances_succeeds_in_exact_and_servo_mode(arm):
    probe, client, _ = arm
    for mode, target in (("exact", [1.0, 0.4]), ("servo", [1.3, -0.2])):
        set_param(probe, "trajectory_mode", mode)
        feedback = []
        h = client.send(goal([(0.6, target)]), feedback=feedback.append)
        assert h.accepted
        status, code, text = client.result(h)
        assert (status, code, text) == (GoalStatus.STATUS_SUCCEEDED, 0, "Goal successfully reached!"), mode
        assert feedback, "no feedback"
        # desired: on the straight line to the target (positions only: linear, JTC's rule), advancing along
        # it — checked independently of the server's own error arithmetic, at every feedback
        d0 = np.asarray(feedback[0].feedback.desired.positions)
        line = np.asarray(target) - d0
        # feedback published before the goal ended can still be queued behind its result (a busy probe takes
        # the 1 kHz joint_states too, and the two travel apart): wait for it, an event, not for a time
        def frac(f) -> float:  # how far along the line a feedback's desired position is
            return float((np.asarray(f.feedback.desired.positions) - d0) @ line / (line @ line))
        probe.spin_until(lambda: frac(feedback[-1]) > 0.5, EVENT_CAP, "feedback from the second half of the move")
        fb = feedback[-1].feedback
        np.testing.assert_allclose(np.subtract(fb.desired.positions, fb.actual.positions), fb.error.positions,
                                   atol=1e-12)
        assert fb.joint_names == J
        fracs = []
        for f in feedback:
            d = np.asarray(f.feedback.desired.positions) - d0
            fracs.append(frac(f))
            assert -1e-9 <= fracs[-1] <= 1 + 1e-9 and np.abs(d - fracs[-1] * line).max() < 1e-9, (mode, d, line)
            if mode == "exact":  # the motion is imposed: actual = desired
                np.testing.assert_allclose(f.feedback.error.positions, 0.0, atol=1e-9)
        assert all(b >= a for a, b in zip(fracs, fracs[1:])) and fracs[-1] > 0.5, fracs
        stamps = [stamp_s(f.feedback) for f in feedback]
        assert all(b >= a for a, b in zip(stamps, stamps[1:]))  # in order, of the running goal
    set_param(probe, "trajectory_mode", "exact")


@pytest.mark.parametrize("make, field", [
    (lambda t: goal([(0.5, [1.0, 0.2])], names=["joint1", "elbow"]), "unknown joint 'elbow'"),
    (lambda t: goal([(0.5, [1.0])], names=["joint1"]), "trajectory.joint_names: missing joint2"),
    (lambda t: goal([]), "trajectory.points: empty"),
    (lambda t: goal([(0.5, [1.0, 0.2]), (0.5, [1.1, 0.2])]), "trajectory.points[1].time_from_start"),
    (lambda t: goal([(0.5, [1.0, 0.2], [0.1, 0.0])]), "trajectory.points[0].velocities: the last point must be at rest"),
    (lambda t: _stamped(goal([(0.1, [1.0, 0.2])]), max(t - 0.5, 0.001)), "trajectory.header.stamp: the trajectory ends"),
    (lambda t: goal([(0.5, [1.0, 0.2])], path_tolerance=[JointTolerance(name="joint1", position=-2.0)]),
     "path_tolerance[0].position: -2.0 is not a tolerance"),
    (lambda t: _multi(goal([(0.5, [1.0, 0.2])])), "multi_dof_trajectory"),
])
def test_invalid_goals_are_rejected_at_goal_time_naming_the_field(arm, make, field):
    probe, client, proc = arm
    probe.spin_until(lambda: now(probe) > 0.6, EVENT_CAP, "t > 0.6 s")
    before = int(probe.last_diag().get("rejected_commands", 0))
    h = client.send(make(now(probe)))
    assert not h.accepted
    probe.spin_until(lambda: int(probe.last_diag().get("rejected_commands", 0)) > before, EVENT_CAP, "the rejection")
    assert field in probe.last_diag()["last_rejection"]
    assert proc.alive()


def _stamped(g, t):
    g.trajectory.header.stamp.sec = int(t)
    g.trajectory.header.stamp.nanosec = int(round((t - int(t)) * 1e9))
    return g


def _multi(g):
    g.multi_dof_trajectory.joint_names = ["base"]
    return g


def test_path_and_goal_tolerances_abort_with_their_codes_and_hold(arm):
    probe, client, _ = arm
    set_param(probe, "trajectory_mode", "servo")
    try:
        tight = [JointTolerance(name="joint1", position=1e-4)]
        h = client.send(goal([(0.5, [0.6, 0.1])], path_tolerance=tight))
        status, code, text = client.result(h)
        assert (status, code) == (GoalStatus.STATUS_ABORTED, FollowJointTrajectory.Result.PATH_TOLERANCE_VIOLATED)
        assert "joint1 position error" in text
        h = client.send(goal([(0.3, [0.9, 0.0])], goal_tolerance=[JointTolerance(name="joint2", position=1e-12)],
                             goal_time_tolerance=duration(0.05)))
        status, code, text = client.result(h)
        assert (status, code) == (GoalStatus.STATUS_ABORTED, FollowJointTrajectory.Result.GOAL_TOLERANCE_VIOLATED)
        assert "goal_time_tolerance exceeding" in text
        # and the arm holds where it was (a position set-point: the servo)
        probe.spin_until(lambda: probe.last_diag().get("mode") == "position", EVENT_CAP, "holding")
    finally:
        set_param(probe, "trajectory_mode", "exact")


def test_a_new_goal_preempts_and_a_cancel_holds(arm):
    probe, client, _ = arm
    first = client.send(goal([(5.0, [0.2, 0.3])]))
    second = client.send(goal([(0.5, [0.9, -0.3])]))
    assert first.accepted and second.accepted
    status, code, text = client.result(first)
    assert (status, code, text) == (GoalStatus.STATUS_ABORTED, FollowJointTrajectory.Result.INVALID_GOAL,
                                    "Current goal preempted by new incoming action.")
    assert client.result(second)[0] == GoalStatus.STATUS_SUCCEEDED
    long = client.send(goal([(5.0, [1.5, 0.5])]))
    t0 = now(probe)
    probe.spin_until(lambda: now(probe) > t0 + 0.3, EVENT_CAP, "the goal under way")
    cancel = long.cancel_goal_async()
    probe.spin_until(cancel.done, EVENT_CAP, "the cancel response")
    assert client.result(long)[0] == GoalStatus.STATUS_CANCELED
    probe.spin_until(lambda: probe.last_diag().get("mode") == "position", EVENT_CAP, "holding")
    t1 = float(probe.last_diag()["sim_time"])  # holding from here on
    probe.spin_until(lambda: now(probe) > t1 + 0.5, EVENT_CAP, "0.5 s held")
    # the first samples at or after t1 and t1 + 0.5 s (the diagnostics' time need not be a sample's stamp)
    held, later = (next(np.array(m.position) for m in probe.states if stamp_s(m) >= t - 1e-9)
                   for t in (t1, t1 + 0.5))
    assert np.max(np.abs(later - held)) < 0.05  # holding near where it was
    assert not np.allclose(held, [1.5, 0.5], atol=0.05)  # not the cancelled goal's end


def test_controller_state_while_a_goal_runs(arm):
    probe, client, _ = arm
    states = []
    probe.create_subscription(JointTrajectoryControllerState, "/flexarm_sim/controller_state", states.append, 100)
    h = client.send(goal([(0.8, [0.5, 0.5])]))
    assert client.result(h)[0] == GoalStatus.STATUS_SUCCEEDED
    probe.spin_until(lambda: len(states) > 5, EVENT_CAP, "controller states")
    m = states[-1]
    assert m.joint_names == J and len(m.output.effort) == 2
    np.testing.assert_allclose(np.subtract(m.reference.positions, m.feedback.positions), m.error.positions, atol=1e-12)


def test_reset_a_fault_and_another_command_end_a_running_goal_with_the_reason(arm):
    probe, client, _ = arm
    h = client.send(goal([(5.0, [0.3, 0.3])]))
    assert h.accepted
    probe.spin_until(lambda: probe.last_diag().get("mode") == "trajectory", EVENT_CAP, "the goal running")
    assert probe.call(Trigger, "reset", Trigger.Request()).success
    status, code, text = client.result(h)
    assert (status, code) == (GoalStatus.STATUS_ABORTED, FollowJointTrajectory.Result.INVALID_GOAL)
    assert "reset" in text
    h = client.send(goal([(5.0, [0.3, 0.3])]))
    probe.spin_until(lambda: probe.last_diag().get("mode") == "trajectory", EVENT_CAP, "the goal running")
    pub = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
    probe.send(pub, Float64MultiArray(data=[0.0, 0.0]))
    status, code, text = client.result(h)
    assert status == GoalStatus.STATUS_ABORTED and "replaced by a torque command" in text
    # a fault: a prescribed motion no beam survives (1e6 rad in 10 ms) diverges
    assert probe.call(Trigger, "reset", Trigger.Request()).success
    h = client.send(goal([(0.01, [1e6, -1e6])]))
    status, code, text = client.result(h)
    assert status == GoalStatus.STATUS_ABORTED and text.startswith("fault:"), text
    assert probe.call(Trigger, "reset", Trigger.Request()).success
    h = client.send(goal([(0.3, [1.2, 0.0])]))  # after the reset the server takes goals again
    assert client.result(h)[0] == GoalStatus.STATUS_SUCCEEDED

