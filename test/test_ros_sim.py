"""The `sim` executable over real DDS (loopback): topics, commands, services, faults, bad input."""
import math
import subprocess
import sys

import numpy as np
import pytest
from builtin_interfaces.msg import Duration
from geometry_msgs.msg import AccelStamped, PointStamped, PoseStamped, WrenchStamped
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint
from visualization_msgs.msg import MarkerArray

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.arm import load_yaml
from flexarm_ros.core.simulator import SimSettings, Simulator

from rosutil import ROOT, stamp_s, start_sim

THIN = ROOT / "config" / "thin_arm.yaml"
THICK = ROOT / "config" / "thick_arm.yaml"


pytestmark = pytest.mark.usefixtures("ros_context")


def start(probe, params=None, params_file=THIN):
    return start_sim(probe, params, params_file)


def test_joint_states_and_sensor_topics_arrive_stamped_in_sim_time(probe):
    got = {}
    for typ, topic in ((PointStamped, "/flexarm_sim/link1/tip_deflection"), (WrenchStamped, "/flexarm_sim/link2/root_wrench"),
                       (PoseStamped, "/flexarm_sim/end_effector_pose"), (AccelStamped, "/flexarm_sim/tip_acceleration"),
                       (MarkerArray, "/flexarm_sim/markers"), (Clock, "/clock")):
        probe.create_subscription(typ, topic, lambda m, t=topic: got.setdefault(t, []).append(m), 100)
    proc = start(probe)
    try:
        probe.spin_until(lambda: len(probe.states) > 500 and len(got) == 6, 30, "joint states and all topics")
        st = probe.states
        assert list(st[-1].name) == ["joint1", "joint2"]
        assert len(st[-1].position) == len(st[-1].velocity) == len(st[-1].effort) == 2
        stamps = np.array([stamp_s(m) for m in st])
        gaps = np.diff(stamps)
        # publish_rate 1 kHz of simulation time: consecutive samples 1 ms apart (a lost sample shows as 2 ms)
        assert np.median(gaps) == pytest.approx(1e-3, abs=1e-9)
        assert np.all(np.abs(gaps / 1e-3 - np.round(gaps / 1e-3)) < 1e-6)
        assert np.all(gaps > 0)  # in order (how many a keep-last reader drops depends on the machine: not asserted)
        pose = got["/flexarm_sim/end_effector_pose"][-1]
        assert pose.header.frame_id == "world"
        assert math.hypot(pose.pose.position.x, pose.pose.position.y) == pytest.approx(16.0, abs=0.1)
        assert got["/flexarm_sim/link1/tip_deflection"][-1].header.frame_id == "link1"
        assert len(got["/flexarm_sim/markers"][-1].markers) == 2
        assert all(math.isfinite(v) for v in st[-1].position)
    finally:
        assert proc.stop() == 0


def test_a_topic_is_published_only_while_somebody_subscribes(probe):
    """The sensors of 2 s of running (200 samples at 100 Hz) are not published to nobody: a late
    subscriber's first sample is among the first its publisher ever sent (DDS publication
    sequence number), and from then on it gets every one at sensor_rate."""
    proc = start(probe)
    got = []
    try:
        probe.spin_until(lambda: probe.states and stamp_s(probe.states[-1]) >= 2.0, 30, "2 s of sim time")
        probe.create_subscription(PointStamped, "/flexarm_sim/link1/tip_deflection",
                                  lambda m, info: got.append((stamp_s(m), info["publication_sequence_number"])), 100)
        probe.spin_until(lambda: len(got) >= 30, 30, "30 tip deflection samples")
    finally:
        assert proc.stop() == 0
    t0, seq0 = got[0]
    assert t0 >= 2.0
    assert seq0 <= 20, f"sample {seq0} of the publisher at t = {t0:.2f} s: published before anybody listened"
    seqs = [q for _, q in got]
    assert seqs == list(range(seq0, seq0 + len(got)))
    assert np.allclose(np.diff([t for t, _ in got]), 0.01, atol=1e-9)


def collect_until(probe, t_end, timeout=60):
    probe.spin_until(lambda: probe.states and stamp_s(probe.states[-1]) >= t_end, timeout, f"sim time {t_end}")


@pytest.mark.slow  # over 28 s on a fresh clone (docs/benchmarks.md)
def test_torque_command_reproduces_the_offline_core_run(probe):
    proc = start(probe, {"start_paused": True, "real_time_factor": 0.0, "command_timeout": 0.0})
    try:
        pub = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        for _ in range(10):
            probe.send(pub, Float64MultiArray(data=[60.0, -4.0]))
        probe.states.clear()
        assert probe.call(SetBool, "pause", SetBool.Request(data=False)).success
        collect_until(probe, 1.0)
        probe.call(SetBool, "pause", SetBool.Request(data=True))
    finally:
        proc.stop()
    # the same core, stepped offline with the same settings
    sim = Simulator(ChainModel(load_yaml(str(THIN))), SimSettings(initial_positions=(math.pi / 2, 0.0), command_timeout=0))
    sim.command_torque(np.array([60.0, -4.0]))
    offline = {}
    for _ in range(1000):
        sim.update()
        offline[round(sim.t * 1e6)] = sim.outputs.theta.copy()
    compared = 0
    for m in probe.states:
        key = round(stamp_s(m) * 1e6)
        if key in offline:
            np.testing.assert_allclose(m.position, offline[key], rtol=0, atol=1e-12)
            compared += 1
    assert compared > 100
    assert abs(probe.states[-1].position[0] - math.pi / 2) > 1e-3  # it moved


def trajectory(names, times, positions, velocities=None, stamp_sec=0):
    msg = JointTrajectory()
    msg.header.stamp.sec = stamp_sec
    msg.joint_names = names
    for k, t in enumerate(times):
        pt = JointTrajectoryPoint()
        pt.time_from_start = Duration(sec=int(t), nanosec=int(round((t - int(t)) * 1e9)))
        pt.positions = positions[k]
        if velocities is not None:
            pt.velocities = velocities[k]
        msg.points.append(pt)
    return msg


@pytest.mark.parametrize("mode", ["exact", "servo"])
def test_trajectory_is_tracked(probe, mode):
    proc = start(probe, {"start_paused": True, "real_time_factor": 0.0, "trajectory_mode": mode}, THICK)
    try:
        pub = probe.publisher(JointTrajectory, "/flexarm_sim/joint_trajectory")
        # joints named in the reverse order: the node must map them by name
        probe.send(pub, trajectory(["joint2", "joint1"], [0.5, 1.0], [[0.2, 1.2], [0.4, 1.0]], [[0.4, -0.4], [0.0, 0.0]]))
        assert probe.call(SetBool, "pause", SetBool.Request(data=False)).success
        collect_until(probe, 2.0)
    finally:
        proc.stop()
    by_t = {round(stamp_s(m) * 1000): np.array(m.position) for m in probe.states}
    final = by_t[max(by_t)]
    if mode == "exact":
        np.testing.assert_allclose(by_t[500], [1.2, 0.2], atol=1e-9)   # waypoint hit exactly
        np.testing.assert_allclose(by_t[1000], [1.0, 0.4], atol=1e-9)
        np.testing.assert_allclose(final, [1.0, 0.4], atol=1e-9)       # held there, still prescribed
        assert max(abs(m.effort[0]) for m in probe.states) > 0.01     # the torques the motion needs
    else:
        np.testing.assert_allclose(final, [1.0, 0.4], atol=0.02)       # a servo settles near the goal


def test_reset_pause_and_single_step(probe):
    proc = start(probe, {"start_paused": True, "real_time_factor": 1.0, "command_timeout": 0.0}, THICK)
    try:
        for k in range(1, 4):
            r = probe.call(Trigger, "step", Trigger.Request())
            assert r.success, r.message
        probe.spin_until(lambda: stamp_s(probe.states[-1]) >= 0.003 - 1e-9, 5, "three steps")
        assert stamp_s(probe.states[-1]) == pytest.approx(0.003, abs=1e-9)
        pub = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        probe.send(pub, Float64MultiArray(data=[0.05, 0.0]))
        assert probe.call(SetBool, "pause", SetBool.Request(data=False)).success
        probe.spin_until(lambda: stamp_s(probe.states[-1]) > 0.3, 10, "running")
        assert probe.call(SetBool, "pause", SetBool.Request(data=True)).success
        t_paused = probe.paused_stamp()
        n = len(probe.states)
        probe.spin_until(lambda: len(probe.states) >= n + 3, 5, "three more republications")
        assert {stamp_s(m) for m in probe.states[n:]} == {t_paused}  # nothing advances while paused
        assert abs(probe.states[-1].position[0] - math.pi / 2) > 1e-3
        assert probe.call(Trigger, "step", Trigger.Request()).success     # lockstep again
        probe.spin_until(lambda: stamp_s(probe.states[-1]) > t_paused, 5, "one more step")
        assert stamp_s(probe.states[-1]) == pytest.approx(t_paused + 0.001, abs=1e-9)
        assert probe.call(Trigger, "reset", Trigger.Request()).success
        probe.spin_until(lambda: stamp_s(probe.states[-1]) == 0.0, 5, "reset state")
        np.testing.assert_allclose(probe.states[-1].position, [math.pi / 2, 0.0], atol=1e-12)
        np.testing.assert_allclose(probe.states[-1].velocity, [0.0, 0.0], atol=1e-12)
    finally:
        proc.stop()


def test_bad_commands_are_rejected_and_the_last_valid_one_stays(probe):
    proc = start(probe, {"real_time_factor": 1.0, "command_timeout": 0.0, "diagnostics_rate": 5.0}, THICK)
    try:
        eff = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        traj = probe.publisher(JointTrajectory, "/flexarm_sim/joint_trajectory")
        js = probe.publisher(JointState, "/flexarm_sim/joint_commands")
        probe.send(eff, Float64MultiArray(data=[0.02, 0.0]))
        bad = [
            (eff, Float64MultiArray(data=[1.0, 2.0, 3.0])),                                  # wrong length
            (eff, Float64MultiArray(data=[float("nan"), 0.0])),                              # NaN
            (js, JointState(name=["joint1", "wrist"], effort=[1.0, 1.0])),                   # unknown joint
            (traj, trajectory(["joint1", "joint2"], [1.0, 0.5], [[0, 0], [1, 1]])),          # times decrease
            (traj, trajectory(["joint1", "joint2"], [], [])),                               # empty
            (traj, trajectory(["joint1", "elbow"], [1.0], [[0.0, 0.0]])),                    # unknown joint
        ]
        for k, (pub, msg) in enumerate(bad):  # one at a time: the last rejection is the last one sent
            probe.send(pub, msg)
            probe.spin_until(lambda: probe.last_diag().get("rejected_commands") == str(k + 1), 10, f"rejection {k + 1}")
        probe.diags.clear()
        probe.spin_until(lambda: probe.last_diag().get("rejected_commands") == str(len(bad)), 10,
                         "six rejections in /diagnostics")
        d = probe.last_diag()
        assert d["state"] == "running" and d["mode"] == "torque"
        assert "joint_names[1]: unknown joint 'elbow'" in d["last_rejection"]
        n = len(probe.states)
        probe.spin_until(lambda: len(probe.states) > n + 100, 30, "100 more states")            # lives on
        assert proc.alive()
        out = proc.output()
        for needle in ("data: expected 2 values", "data[0]: not finite", "name[1]: unknown joint 'wrist'",
                       "points[1].time_from_start", "points: empty trajectory"):
            assert needle in out, needle
        # still driven by the last valid torque: joint 1 accelerates positively
        assert probe.states[-1].velocity[0] > 0 and probe.states[-1].effort[0] == pytest.approx(0.02)
    finally:
        proc.stop()


def test_watchdog_zeroes_torque_and_says_so_once(probe):
    proc = start(probe, {"real_time_factor": 0.0, "command_timeout": 0.2, "diagnostics_rate": 5.0}, THICK)
    try:
        eff = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        # idle and never commanded: the watchdog is not armed, /diagnostics OK, nothing logged
        probe.spin_until(lambda: float(probe.last_diag().get("sim_time", 0)) > 1.0, 20, "1 s of idle")
        assert probe.last_diag()["watchdog_tripped"] == "False" and probe.last_diag()["level"] == 0
        eff.publish(Float64MultiArray(data=[0.01, 0.0]))
        probe.spin_until(lambda: probe.last_diag().get("watchdog_tripped") == "True", 10, "watchdog")
        probe.spin_until(lambda: probe.states[-1].effort[0] == 0.0, 10, "zero torque in joint_states")
        assert proc.output().count("no command for 0.2 s") == 1
        assert probe.last_diag()["level"] == 1  # WARN
    finally:
        proc.stop()


def test_divergence_is_a_fault_nothing_non_finite_is_published_and_reset_recovers(probe, tmp_path):
    # the un-stiffened spin-up beam driven far above its first bending frequency (2.9 rad/s)
    proc = start(probe, {"stiffening": False, "real_time_factor": 0.0, "command_timeout": 0.0,
                         "trajectory_mode": "exact", "diagnostics_rate": 5.0}, ROOT / "config" / "spinup_beam.yaml")
    try:
        pub = probe.publisher(JointTrajectory, "/flexarm_sim/joint_trajectory")
        # spin to 60 rad in 10 s with a final rate of 12 rad/s
        pub.publish(trajectory(["joint1"], [10.0, 20.0], [[60.0], [180.0]], [[12.0], [12.0]]))
        probe.spin_until(lambda: probe.last_diag().get("state") == "fault", 60, "fault")
        d = probe.last_diag()
        assert d["level"] == 2 and "divergence" in d["fault"]
        for m in probe.states:
            assert all(math.isfinite(v) for v in (*m.position, *m.velocity, *m.effort))
        assert probe.call(Trigger, "reset", Trigger.Request()).success
        probe.spin_until(lambda: probe.last_diag().get("state") == "running", 10, "running after reset")
    finally:
        proc.stop()


@pytest.mark.parametrize("override,needle", [
    ("link1:\n      length: -1.0", "link1.length"),
    ("link1:\n      theory: bernoulli", "link1.theory"),
    ("link2:\n      modes: 0", "link2.modes"),
    ("link1:\n      length: 8", "link1.length"),          # an integer where a double is declared
    ("publish_rate: 300.0", "publish_rate"),              # 1/300 s is not a multiple of dt
    ("joint_names: [a, b, c]", "joint_names"),
])
def test_bad_parameter_file_exits_1_naming_the_field(tmp_path, override, needle):
    bad = tmp_path / "bad.yaml"
    bad.write_text(f"/**:\n  ros__parameters:\n    {override}\n")
    res = subprocess.run([sys.executable, "-m", "flexarm_ros.sim", "--ros-args", "--params-file", str(THIN),
                          "--params-file", str(bad)], capture_output=True, text=True, timeout=60, cwd=str(ROOT))
    assert res.returncode == 1, res.stdout + res.stderr
    assert needle in res.stderr, res.stderr
    assert "configuration error" in res.stderr


def test_joint_state_commands_drive_the_servo_like_joint_state_topic_hardware_interface(probe):
    proc = start(probe, {"start_paused": True, "real_time_factor": 0.0, "command_timeout": 0.0}, THICK)
    try:
        pub = probe.publisher(JointState, "/flexarm_sim/joint_commands")
        probe.send(pub, JointState(name=["joint2", "joint1"], position=[0.2, 1.2]))
        assert probe.call(SetBool, "pause", SetBool.Request(data=False)).success
        collect_until(probe, 2.0)
    finally:
        proc.stop()
    np.testing.assert_allclose(probe.states[-1].position, [1.2, 0.2], atol=0.01)


def test_real_time_diagnostics_give_the_age_of_the_commands_as_they_are_applied(probe):
    """In real time /diagnostics reports how old each command is when a step applies it (from the newest
    /joint_states sample before it: ros/sim/command_age.py): a controller answering every sample gives
    finite, ordered ages; before any command they are NaN. What real time guarantees is asserted (order,
    presence), not how small they are on this machine."""
    proc = start(probe, {"command_timeout": 0.0, "diagnostics_rate": 10.0}, THICK)
    try:
        probe.spin_until(lambda: "command_age_ms_p50" in probe.last_diag(), 20, "diagnostics")
        assert probe.last_diag()["command_age_ms_p50"] == "nan"
        eff = probe.publisher(Float64MultiArray, "/flexarm_sim/effort_commands")
        probe.create_subscription(JointState, "/joint_states",
                                  lambda m: eff.publish(Float64MultiArray(data=[0.0, 0.0])), 10)
        probe.spin_until(lambda: probe.last_diag().get("command_age_ms_p50", "nan") != "nan", 30, "a command's age")
        d = probe.last_diag()
        p50, p99, top = (float(d[f"command_age_ms_{k}"]) for k in ("p50", "p99", "max"))
        assert 0.0 < p50 <= p99 <= top, d
    finally:
        proc.stop()
