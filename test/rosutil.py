"""Helpers for the ROS tests: start the real `sim` executable, talk to it from an rclpy node."""
from __future__ import annotations

import os
import threading
import time
from pathlib import Path

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from sensor_msgs.msg import JointState

from flexarm_ros.harness.processes import EVENT_CAP, NodeProcess  # noqa: F401  (EVENT_CAP: the tests' cap)

ROOT = Path(__file__).resolve().parents[1]


def with_root() -> str:
    """PYTHONPATH for a child process: this checkout first, then what set-up added (the interface packages)."""
    rest = os.environ.get("PYTHONPATH", "")
    return str(ROOT) + (os.pathsep + rest if rest else "")


def stamp_s(msg) -> float:
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


class SimProcess(NodeProcess):
    """`python -m flexarm_ros.sim` (or another node, `module`) as a harness process; list parameters are
    written as floats (the sim's arrays are float arrays: [0, 1] means [0.0, 1.0])."""

    def __init__(self, params_file=None, params: dict | None = None, module="flexarm_ros.sim",
                 executable: list[str] | None = None, env: dict | None = None, remaps: dict | None = None):
        params = {k: [float(x) if isinstance(x, int) and not isinstance(x, bool) else x for x in v]
                  if isinstance(v, (list, tuple)) else v for k, v in (params or {}).items()}
        super().__init__(module, params_file, params, env, executable=executable, remaps=remaps)


class Probe(Node):
    """Records joint states and diagnostics; calls services."""

    def __init__(self, name="flexarm_probe", sim="/flexarm_sim"):
        super().__init__(name)
        self.sim = sim
        self.states: list = []
        self.diags: list = []
        self.create_subscription(JointState, "/joint_states", self.states.append, 10000)
        self.create_subscription(DiagnosticArray, "/diagnostics", self.diags.append, 100)

    def spin_until(self, predicate, timeout: float = 20.0, what: str = "condition") -> None:
        """Spin until predicate() holds. timeout is a cap, never a verdict: it is raised to EVENT_CAP, so an
        event that comes late on a slow or loaded machine still passes (a test that fails takes longer)."""
        timeout = max(timeout, EVENT_CAP)
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            self.drain()
            if predicate():
                return
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")

    def drain(self, max_callbacks: int = 500, wait: float = 0.02) -> None:
        """Wait up to `wait` s for work, then take every callback already queued (1 kHz topics pile up)."""
        rclpy.spin_once(self, timeout_sec=wait)
        for _ in range(max_callbacks):
            rclpy.spin_once(self, timeout_sec=0.0)

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.drain()

    def publisher(self, msg_type, topic: str, timeout: float = 10.0):
        """A publisher on topic, returned once the simulator's subscription has matched it."""
        pub = self.create_publisher(msg_type, topic, 10)
        self.spin_until(lambda: pub.get_subscription_count() > 0, timeout, f"a subscriber on {topic}")
        return pub

    def send(self, pub, msg) -> None:
        """Publish and wait until the reader has acknowledged it (an event, not a sleep): the sample is in
        the sim's queue, so a service request sent next is served after it (rclpy's executor takes
        ready subscriptions before ready services)."""
        pub.publish(msg)
        if not pub.wait_for_all_acked(Duration(seconds=EVENT_CAP)):
            raise AssertionError(f"{pub.topic_name}: not acknowledged within {EVENT_CAP:g} s")

    def call(self, srv_type, name: str, request, timeout: float = 10.0):
        cli = self.create_client(srv_type, f"{self.sim}/{name}")
        if not cli.wait_for_service(timeout_sec=max(timeout, EVENT_CAP)):
            raise AssertionError(f"service {self.sim}/{name} not available")
        fut = cli.call_async(request)
        self.spin_until(fut.done, timeout, f"reply of {name}")
        self.destroy_client(cli)
        return fut.result()

    def paused_stamp(self, what: str = "the paused state") -> float:
        """The stamp (s) of the state a paused sim republishes (10 Hz): an event, not a sleep — two
        consecutive samples with one stamp are the republication, whatever was in flight before."""
        self.spin_until(lambda: len(self.states) >= 2 and stamp_s(self.states[-1]) == stamp_s(self.states[-2]),
                        EVENT_CAP, what)
        return stamp_s(self.states[-1])

    def last_diag(self) -> dict:
        if not self.diags:
            return {}
        st = self.diags[-1].status[0]
        level = st.level if isinstance(st.level, int) else ord(st.level)
        return {"level": level, "message": st.message, **{kv.key: kv.value for kv in st.values}}

    def wait_for_sim(self, proc: SimProcess, timeout: float = 30.0) -> None:
        timeout = max(timeout, EVENT_CAP)  # a cold numba cache compiles for ~10-60 s first
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            rclpy.spin_once(self, timeout_sec=0.05)
            if self.states:
                return
            if not proc.alive():
                raise AssertionError(f"sim exited with {proc.proc.returncode}:\n{proc.output()}")
        raise AssertionError(f"no joint_states from the sim within {timeout} s:\n{proc.output()}")


def run_against_sim(probe: "Probe", sim: "SimProcess", controller: dict, done, what: str = "the end of the run"):
    """Wait for `sim`, start the controller (SimProcess keywords), spin `probe` until done() holds, then stop
    both and the probe; a controller or sim that never gets there fails with both logs' tails."""
    ctl = None
    try:
        probe.wait_for_sim(sim)
        ctl = SimProcess(**controller)
        try:
            probe.spin_until(done, EVENT_CAP, what)
        except AssertionError as exc:
            raise AssertionError(f"{exc}\n--- controller:\n{ctl.tail()}\n--- sim:\n{sim.tail()}") from None
    finally:
        for p in (ctl, sim):
            if p is not None:
                p.stop()
        probe.destroy_node()


def wait_for_line(path: Path, text: str, timeout: float) -> None:
    """Until the log file at path contains text (a subprocess writing it), else AssertionError with its tail."""
    timeout = max(timeout, EVENT_CAP)
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if text in path.read_text():
            return
        time.sleep(0.1)
    raise AssertionError(f"no {text!r} within {timeout} s in {path}:\n{path.read_text()[-2000:]}")


def spin_in_thread(executor) -> threading.Thread:
    """executor.spin() in a daemon thread that ends quietly when the context is shut down."""
    def spin():
        try:
            executor.spin()
        except ExternalShutdownException:
            pass

    thread = threading.Thread(target=spin, daemon=True)
    thread.start()
    return thread


def start_sim(probe: Probe, params: dict | None = None, params_file=ROOT / "config" / "thin_arm.yaml",
              env: dict | None = None) -> SimProcess:
    """A sim the probe has heard from (stopped again if it never publishes)."""
    proc = SimProcess(params_file=params_file, params=params, env=env)
    try:
        probe.wait_for_sim(proc)
    except BaseException:
        proc.stop()
        raise
    return proc


# ---------------------------------------------------------------- FollowJointTrajectory clients
J = ["joint1", "joint2"]


def duration(s: float):
    """s as a builtin_interfaces/Duration."""
    from builtin_interfaces.msg import Duration as DurationMsg

    return DurationMsg(sec=int(s), nanosec=int(round((s - int(s)) * 1e9)))


def goal(points, names=J, **kw):
    """A FollowJointTrajectory goal through (t s, positions[, velocities]) points."""
    from control_msgs.action import FollowJointTrajectory
    from trajectory_msgs.msg import JointTrajectoryPoint

    g = FollowJointTrajectory.Goal(**kw)
    g.trajectory.joint_names = list(names)
    for t, pos, *vel in points:
        g.trajectory.points.append(JointTrajectoryPoint(positions=list(pos), velocities=list(vel[0]) if vel else [],
                                                        time_from_start=duration(t)))
    return g


class Client:
    """A FollowJointTrajectory action client of the sim, on a Probe."""

    def __init__(self, probe):
        from control_msgs.action import FollowJointTrajectory
        from rclpy.action import ActionClient

        self.probe = probe
        self.ac = ActionClient(probe, FollowJointTrajectory, "/flexarm_sim/follow_joint_trajectory")
        assert self.ac.wait_for_server(timeout_sec=EVENT_CAP)

    def send(self, g, feedback=None):
        fut = self.ac.send_goal_async(g, feedback_callback=feedback)
        self.probe.spin_until(fut.done, EVENT_CAP, "the goal response")
        return fut.result()

    def result(self, handle):
        fut = handle.get_result_async()
        self.probe.spin_until(fut.done, EVENT_CAP, "the result")
        r = fut.result()
        return r.status, r.result.error_code, r.result.error_string
