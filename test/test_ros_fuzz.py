"""Fuzz suite: thousands of random malformed and edge-case messages, service calls and parameter sets (fixed seed).

Real rclpy over loopback DDS, against a real-time `sim`. Asserts that the process stays alive, joint states
keep coming, nothing non-finite is ever published, every malformed message is counted in /diagnostics,
services answer within a bound, and the process's memory stays bounded. About a minute.
"""
import math
import time

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from flexarm_ros.harness.processes import rss_mb
from rosutil import ROOT, Probe, SimProcess

pytestmark = pytest.mark.usefixtures("ros_context")
JOINTS = ["joint1", "joint2"]
SPECIAL = [math.nan, math.inf, -math.inf, 1e300, -1e300, 5e-324, 0.0, -0.0, 1e-310]


def value(rng):
    return float(rng.choice(SPECIAL)) if rng.random() < 0.3 else float(rng.normal(0, 0.5))


def effort(rng):
    """(message, malformed?): a wrong length or a non-finite value is malformed; huge finite values are not."""
    n = int(rng.choice([0, 1, 2, 2, 2, 3, 50]))
    data = [value(rng) for _ in range(n)]
    return Float64MultiArray(data=data), n != 2 or not all(math.isfinite(x) for x in data)


def joint_command(rng):
    names = list(rng.choice(JOINTS + ["wrist", "", "joint1"], size=int(rng.integers(0, 4))))
    if rng.random() < 0.05:
        names = ["y" * int(rng.integers(1000, 100000))]
    msg = JointState(name=names)
    k = len(names)
    bad = k == 0 or any(n not in JOINTS for n in names) or len(set(names)) != k
    fields = rng.choice(["position", "effort", "both", "none"])
    for f in ("position", "effort"):
        if fields in (f, "both"):
            m = k if rng.random() < 0.8 else int(rng.integers(0, 4))
            vals = [value(rng) for _ in range(m)]
            setattr(msg, f, vals)
            bad |= m != k or not all(math.isfinite(x) for x in vals)
    bad |= fields == "none"
    return msg, bad


def trajectory(rng):
    msg = JointTrajectory()
    names = JOINTS[::-1] if rng.random() < 0.5 else JOINTS
    if rng.random() < 0.1:
        names = ["joint1", "elbow"]
    msg.joint_names = names
    kind = rng.choice(["ok", "empty", "long", "equal", "decreasing", "nanosec", "nan", "future", "past", "zero"])
    n = {"empty": 0, "long": 3000}.get(kind, int(rng.integers(1, 5)))
    t = np.cumsum(rng.uniform(0.01, 0.5, n))
    if kind == "equal" and n > 1:
        t[1] = t[0]
    if kind == "decreasing" and n > 1:
        t[1] = max(t[0] - 0.1, 0.001) if t[0] > 0.002 else t[0]
    if kind == "zero":
        t[0] = 0.0
    for k in range(n):
        pt = JointTrajectoryPoint()
        sec = int(t[k])
        pt.time_from_start = Duration(sec=sec, nanosec=int((t[k] - sec) * 1e9))
        if kind == "nanosec" and k == 0:
            pt.time_from_start.nanosec = 1_500_000_000
        pt.positions = [float(rng.normal(0, 0.3)), float(rng.normal(0, 0.3))]
        if kind == "nan" and k == n - 1:
            pt.positions = [math.nan, 0.0]
        msg.points.append(pt)
    if kind == "future":
        msg.header.stamp.sec = 10_000
    if kind == "past":
        msg.header.stamp.sec = 1
    bad = (names != JOINTS and names != JOINTS[::-1]) or kind in ("empty", "nanosec", "nan", "zero") or (
        kind in ("equal", "decreasing") and n > 1)
    return msg, bad


def random_parameter(rng):
    name = str(rng.choice(["servo_kp", "servo_kd", "effort_limit", "command_timeout", "dt", "timeout_action",
                           "link1.length", "servo_feedforward"]))
    v = ParameterValue()
    kind = rng.choice(["array", "double", "string", "bool", "bad_type"])
    if kind == "array":
        v.type = ParameterType.PARAMETER_DOUBLE_ARRAY
        v.double_array_value = [value(rng) for _ in range(int(rng.integers(0, 4)))]
    elif kind == "double":
        v.type = ParameterType.PARAMETER_DOUBLE
        v.double_value = value(rng)
    elif kind == "string":
        v.type = ParameterType.PARAMETER_STRING
        v.string_value = str(rng.choice(["zero", "hold", "nonsense", ""]))
    elif kind == "bool":
        v.type = ParameterType.PARAMETER_BOOL
        v.bool_value = bool(rng.random() < 0.5)
    else:
        v.type = int(rng.choice([42, 99]))
    return Parameter(name=name, value=v)


def call(probe, srv, name, req):
    """The reply (a service that never answers fails at rosutil's event cap; how fast it answers is not a
    verdict: these machines differ 5x in speed)."""
    return probe.call(srv, name, req)


@pytest.mark.slow  # over 28 s on a fresh clone (docs/benchmarks.md)
def test_fuzz_the_command_topics_services_and_parameters():
    rng = np.random.default_rng(20261214)
    probe = Probe("flexarm_fuzz")
    non_finite = []
    probe.create_subscription(JointState, "/joint_states", lambda m: non_finite.append(m) if not all(
        math.isfinite(x) for x in list(m.position) + list(m.velocity) + list(m.effort)) else None, 10000)
    proc = SimProcess(params_file=ROOT / "config" / "thin_arm.yaml", params={"diagnostics_rate": 10.0})
    try:
        probe.wait_for_sim(proc)
        pubs = {"effort": probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands"),
                "joint": probe.publisher(JointState, "/flexarm_sim/joint_commands"),
                "traj": probe.publisher(JointTrajectory, "/flexarm_sim/joint_trajectory")}
        makers = {"effort": effort, "joint": joint_command, "traj": trajectory}
        rss0 = rss_mb(proc.proc.pid)
        bad_sent = 0
        sent = 0
        t0 = time.monotonic()
        for batch in range(30):
            for _ in range(100):
                topic = str(rng.choice(["effort", "effort", "joint", "joint", "traj"]))
                msg, bad = makers[topic](rng)
                pubs[topic].publish(msg)
                bad_sent += bad
                sent += 1
                probe.drain(max_callbacks=20, wait=0.001)  # the queued states, not a pause: the batch check paces
            # let the node take the batch (depth-100 queues), then check it counted every malformed message
            probe.spin_until(lambda: int(probe.last_diag().get("rejected_commands", -1)) >= bad_sent, 30,
                             f"{bad_sent} rejections after {sent} messages (batch {batch})")
            for _ in range(3):
                which = rng.choice(["pause", "resume", "step", "reset", "params"])
                if which == "pause":
                    call(probe, SetBool, "pause", SetBool.Request(data=True))
                elif which == "resume":
                    call(probe, SetBool, "pause", SetBool.Request(data=False))
                elif which == "step":
                    call(probe, Trigger, "step", Trigger.Request())
                elif which == "reset":
                    assert call(probe, Trigger, "reset", Trigger.Request()).success
                else:
                    call(probe, SetParameters, "set_parameters",
                         SetParameters.Request(parameters=[random_parameter(rng) for _ in range(3)]))
            assert proc.alive(), proc.output()[-3000:]
        call(probe, SetBool, "pause", SetBool.Request(data=False))
        elapsed = time.monotonic() - t0
        # still serving: states keep coming (running, or the 10 Hz republication in a fault)
        probe.states.clear()
        probe.spin_until(lambda: len(probe.states) >= 3, 10, "joint states after the fuzzing")
        assert call(probe, Trigger, "reset", Trigger.Request()).success
        probe.states.clear()
        probe.spin_until(lambda: len(probe.states) >= 100, 10, "joint states after the final reset")
        rss1 = rss_mb(proc.proc.pid)
    finally:
        out = proc.output()
        proc.stop()
        probe.destroy_node()
    assert bad_sent > 500 and sent == 3000
    assert not non_finite, non_finite[:3]
    assert "Traceback" not in out and "Logger severity" not in out
    assert rss1 < rss0 + 100.0, (rss0, rss1)
    print(f"fuzz: {sent} messages ({bad_sent} malformed) in {elapsed:.0f} s, RSS {rss0:.0f} → {rss1:.0f} MB")


def random_goal(rng):
    """A FollowJointTrajectory goal from a fuzzed trajectory, with fuzzed tolerances: (goal, malformed?)."""
    from control_msgs.action import FollowJointTrajectory
    from control_msgs.msg import JointTolerance

    traj, bad = trajectory(rng)
    if rng.random() < 0.4:  # a clean goal: a storm of valid goals preempting each other
        traj = JointTrajectory(joint_names=JOINTS, points=[JointTrajectoryPoint(
            positions=[float(rng.normal(1.5, 0.3)), float(rng.normal(0, 0.3))],
            time_from_start=Duration(sec=0, nanosec=int(rng.integers(50, 900)) * 1_000_000))])
        bad = False
    g = FollowJointTrajectory.Goal(trajectory=traj)
    # stamped at t = 1 s: in the past or not depending on the resets before it, so not counted either way
    past = traj.header.stamp.sec == 1
    for field in ("path_tolerance", "goal_tolerance"):
        for _ in range(int(rng.choice([0, 0, 1, 2]))):
            name = str(rng.choice(JOINTS + ["wrist"]))
            tol = JointTolerance(name=name, position=value(rng), velocity=float(rng.choice([0.0, -1.0, 0.1])))
            getattr(g, field).append(tol)
            p = tol.position
            bad |= name not in JOINTS or not (p > 0 or p == 0 or p == -1.0)
    if rng.random() < 0.05:
        g.multi_dof_trajectory.joint_names = ["base"]
        bad = True
    g.goal_time_tolerance = Duration(sec=int(rng.choice([0, 0, 1])), nanosec=0)
    return g, (None if past and not bad else bad)


def test_fuzz_the_trajectory_action_and_the_simulation_interfaces():
    """Malformed goals, goal storms, cancel storms (a known crash of joint_trajectory_controller), preemption
    during a fault, and random simulation_interfaces calls: every goal ends, the node keeps serving."""
    from action_msgs.msg import GoalStatus
    from action_msgs.srv import CancelGoal
    from control_msgs.action import FollowJointTrajectory
    from rclpy.action import ActionClient
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from simulation_interfaces.msg import SimulationState
    from simulation_interfaces.srv import (GetSimulationState, ResetSimulation, SetSimulationState,
                                           StepSimulation)

    rng = np.random.default_rng(20261217)
    probe = Probe("flexarm_fuzz_action")
    proc = SimProcess(params_file=ROOT / "config" / "thin_arm.yaml",
                      params={"diagnostics_rate": 10.0, "command_timeout": 0.0})
    handles, results = [], []
    try:
        probe.wait_for_sim(proc)
        # the client's response readers deep enough for its own storm (the default keeps the last 10)
        deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        ac = ActionClient(probe, FollowJointTrajectory, "/flexarm_sim/follow_joint_trajectory",
                          goal_service_qos_profile=deep, result_service_qos_profile=deep,
                          cancel_service_qos_profile=deep)
        assert ac.wait_for_server(timeout_sec=300)
        probe.spin_until(lambda: probe.states and probe.states[-1].header.stamp.sec >= 2, 300, "t > 2 s")
        effort = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        accepted_bad = 0
        for batch in range(8):
            futures = []
            for _ in range(25):  # a storm: goals faster than any trajectory ends
                g, bad = random_goal(rng)
                futures.append((ac.send_goal_async(g), bad))
                probe.drain(max_callbacks=20, wait=0.001)  # the queued states, not a pause: the batch check paces
            probe.spin_until(lambda: all(f.done() for f, _ in futures), 300, f"goal responses (batch {batch})")
            for f, bad in futures:
                h = f.result()
                accepted_bad += bool(bad) and h.accepted
                if h.accepted:
                    handles.append(h)
                    results.append(h.get_result_async())
            # a cancel storm: every handle of the batch several times, and the cancel-everything request
            for h in handles[-25:] * 3:
                h.cancel_goal_async()
            probe.call(CancelGoal, "follow_joint_trajectory/_action/cancel_goal", CancelGoal.Request())
            if batch % 3 == 1:  # preemption during a fault: an absurd torque blows the state up, goals follow
                probe.send(effort, Float64MultiArray(data=[1e300, -1e300]))
                for _ in range(5):
                    ac.send_goal_async(random_goal(rng)[0])
            for _ in range(4):
                which = rng.choice(["get", "set", "step", "reset"])
                if which == "get":
                    probe.call(GetSimulationState, "get_simulation_state", GetSimulationState.Request())
                elif which == "set":
                    probe.call(SetSimulationState, "set_simulation_state", SetSimulationState.Request(
                        state=SimulationState(state=int(rng.choice([0, 1, 2, 3, 4, 5, 200])))))
                elif which == "step":
                    probe.call(StepSimulation, "step_simulation",
                               StepSimulation.Request(steps=int(rng.choice([0, 1, 50, 10_001, 2 ** 63]))))
                else:
                    probe.call(ResetSimulation, "reset_simulation",
                               ResetSimulation.Request(scope=int(rng.choice([0, 1, 2, 3, 4, 255, 77]))))
            assert proc.alive(), proc.output()[-3000:]
        probe.call(ResetSimulation, "reset_simulation", ResetSimulation.Request(scope=255))
        probe.call(SetSimulationState, "set_simulation_state",
                   SetSimulationState.Request(state=SimulationState(state=SimulationState.STATE_PLAYING)))
        # every accepted goal ends (a result, never a goal left hanging)
        probe.spin_until(lambda: all(r.done() for r in results), 300, "a result for every accepted goal")
        terminal = {GoalStatus.STATUS_SUCCEEDED, GoalStatus.STATUS_ABORTED, GoalStatus.STATUS_CANCELED}
        assert all(r.result().status in terminal for r in results)
        # and a valid goal still succeeds
        from control_msgs.action import FollowJointTrajectory as F
        g = F.Goal()
        g.trajectory.joint_names = JOINTS
        g.trajectory.points = [JointTrajectoryPoint(positions=[1.0, 0.2], time_from_start=Duration(sec=1))]
        f = ac.send_goal_async(g)
        probe.spin_until(f.done, 300, "the final goal's response")
        r = f.result().get_result_async()
        probe.spin_until(r.done, 300, "the final goal's result")
        assert r.result().status == GoalStatus.STATUS_SUCCEEDED
    finally:
        out = proc.output()
        proc.stop()
        probe.destroy_node()
    assert accepted_bad == 0
    assert len(results) >= 40  # 52 with this seed (goals stamped in the past vary with the resets)
    assert "Traceback" not in out and "Logger severity" not in out and "(the node keeps serving)" not in out
    print(f"fuzz action: {len(results)} goals accepted, every one ended")
