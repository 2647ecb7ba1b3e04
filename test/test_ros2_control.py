"""ros2_control's topic-based hardware interface against the real `sim` over DDS, emulated as its source behaves.

joint_state_topic_hardware_interface/JointStateTopicSystem (ros-controls/topic_based_hardware_interfaces, the
plugin launch/ros2_control.launch.xml loads) is C++ and controller_manager is not a wheel, so neither runs
here. What the sim meets from it is a message-level contract, emulated by :class:`TopicSystem`:
- it reads the robot's state from `joint_states_topic` with SensorDataQoS (best effort, keep last 5);
- at every update it writes the declared command interfaces' values as one sensor_msgs/JointState (the
  joints of its <ros2_control> block, their position / velocity / effort fields) to `joint_commands_topic`,
  reliable, keep last 1;
- it publishes nothing while Σ|θ − position command| ≤ trigger_joint_command_threshold (1e-5 by default;
  an effort-only robot's position commands stay 0).
It stamps each command with its clock's now(): with use_sim_time, the sim's last /clock — in lockstep the stamp
of the state being answered (the sim's lockstep takes a stamped command as the answer to the state it names).
The sim must hold the last command through that silence, in real time and in lockstep.
"""
from __future__ import annotations

import numpy as np
import pytest
import rclpy
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy, qos_profile_sensor_data
from sensor_msgs.msg import JointState

from rosutil import ROOT, Probe, SimProcess

pytestmark = [pytest.mark.ros, pytest.mark.usefixtures("ros_context")]

TOPICS = {"commands": "/flexarm_sim/joint_commands", "states": "/flexarm_sim/joint_states"}
#: the README's recipes' arm: the thick arm with 1 % modal damping on both links, so the servo settles to 1e-5
ARM = {"link1.damping_ratio": 0.01, "link2.damping_ratio": 0.01}


class TopicSystem(Node):
    """JointStateTopicSystem's read() and write() over rclpy, as its source does them; `command` (per joint, by
    interface) is what the active controller wrote into the command interfaces."""

    count = 0  #: nodes made (each its own name)

    def __init__(self, joints, interfaces, threshold: float = 1e-5, use_sim_time: bool = False):
        from rclpy.parameter import Parameter

        TopicSystem.count += 1
        super().__init__(f"topic_based_system_{TopicSystem.count}",
                         parameter_overrides=[Parameter("use_sim_time", value=use_sim_time)])
        self.joints, self.interfaces, self.threshold = list(joints), tuple(interfaces), threshold
        n = len(self.joints)
        self.state = {k: np.zeros(n) for k in ("position", "velocity", "effort")}
        self.command = {k: np.zeros(n) for k in ("position", "velocity", "effort")}  # the plugin's initial 0
        self.latest = None
        self.published = 0
        self.silent_for = 0  #: consecutive updates without a publication
        self.create_subscription(JointState, TOPICS["states"], self._on_state, qos_profile_sensor_data)
        self.pub = self.create_publisher(JointState, TOPICS["commands"],
                                         QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE))

    def _on_state(self, msg):
        self.latest = msg

    def read(self) -> None:
        msg = self.latest
        if msg is None:
            return
        for i, name in enumerate(msg.name):
            if name in self.joints:
                j = self.joints.index(name)
                self.state["position"][j] = msg.position[i]
                if len(msg.velocity):
                    self.state["velocity"][j] = msg.velocity[i]
                if len(msg.effort):
                    self.state["effort"][j] = msg.effort[i]

    def write(self) -> bool:
        """Publish the commands unless the position commands are met within the threshold; True if published."""
        if np.abs(self.state["position"] - self.command["position"]).sum() <= self.threshold:
            self.silent_for += 1
            return False
        self.silent_for = 0
        msg = JointState(name=self.joints)
        msg.header.stamp = self.get_clock().now().to_msg()
        for field in ("position", "velocity", "effort"):
            if field in self.interfaces:
                setattr(msg, field, self.command[field].tolist())
        self.pub.publish(msg)
        self.published += 1
        return True


def _spin(nodes, seconds: float = 0.005) -> None:
    for n in nodes:
        rclpy.spin_once(n, timeout_sec=seconds / len(nodes))


def run_updates(system: TopicSystem, probe: Probe, until, controller=None, cap: float = 120.0) -> None:
    """The controller_manager's loop, ~200 Hz of wall time: read, the controller (controller(system) sets
    system.command), write; until `until()` holds (cap s of wall time: a cap, not a verdict)."""
    import time

    end = time.monotonic() + cap
    while time.monotonic() < end:
        _spin((system, probe))
        system.read()
        if controller is not None:
            controller(system)
        system.write()
        if until():
            return
    raise AssertionError(f"not reached within {cap} s of updates; published {system.published}")


def _start(probe, params, config="thick_arm.yaml"):
    sim = SimProcess(params_file=ROOT / "config" / config, params={**ARM, **params},
                     remaps={"joint_states": TOPICS["states"]})
    probe.spin_until(lambda: probe.count_publishers(TOPICS["states"]) > 0, 60.0, "the sim's joint_states")
    return sim


def _theta(system):
    return system.state["position"].copy()


def _stamp(system) -> float:
    return system.latest.header.stamp.sec + system.latest.header.stamp.nanosec * 1e-9


def test_a_position_command_is_reached_held_through_the_silence_and_a_partial_command_moves_its_joint(probe):
    """Position command interfaces (the sim's servo tracks them), the plugin's QoS: the arm reaches the command,
    the plugin falls silent (Σ|θ − command| ≤ 1e-5), and the arm stays there for 5 s of simulation while nothing
    is published — the last command held (the watchdog, 0.2 s here, guards torque commands only). Then a robot
    that declares joint1 alone, with position and velocity interfaces: the partial command moves joint1,
    joint2 keeps its last set-point, and the sim says once that it ignores the velocity field."""
    sim = _start(probe, {"real_time_factor": 0.0, "command_timeout": 0.2})
    system = TopicSystem(["joint1", "joint2"], ("position",))
    target = np.array([0.3, -0.2])

    def jtc_holding_target(s):
        s.command["position"][:] = target

    try:
        run_updates(system, probe, lambda: system.latest is not None)  # a best-effort reader of the sim matched
        run_updates(system, probe, lambda: system.published > 0 and system.silent_for >= 20, jtc_holding_target)
        published, t_silent = system.published, _stamp(system)
        assert np.abs(_theta(system) - target).sum() <= 1e-5
        run_updates(system, probe, lambda: _stamp(system) > t_silent + 5.0, jtc_holding_target)
        assert system.published == published, "the plugin spoke again: the arm left the command"
        assert np.abs(_theta(system) - target).sum() <= 1e-5
    finally:
        system.destroy_node()
    partial = TopicSystem(["joint1"], ("position", "velocity"))
    watch = TopicSystem(["joint1", "joint2"], (), threshold=float("inf"))  # reads both joints, never writes

    def move_joint1(s):
        s.command["position"][:] = [0.1]

    try:
        run_updates(partial, probe, lambda: partial.published > 0 and partial.silent_for >= 20, move_joint1)
        run_updates(watch, probe, lambda: watch.latest is not None and _stamp(watch) > _stamp(partial) + 1.0)
        assert abs(watch.state["position"][0] - 0.1) <= 1e-5 and abs(watch.state["position"][1] - target[1]) <= 1e-5
        out = sim.output()
        assert out.count("the velocity field is ignored") == 1, out[-2000:]
        assert "rejected command" not in out, out[-2000:]
    finally:
        partial.destroy_node()
        watch.destroy_node()
        sim.stop()


def test_effort_commands_at_every_update_drive_the_arm_to_its_target_and_on(probe):
    """Effort command interfaces with threshold −1 (as `describe --ros2-control effort` writes them): a torque at
    every update, also at rest (the default threshold would fall silent near θ = 0, where an effort-only robot's
    position commands sit, and the watchdog would zero the torque); a PD in the controller's place, the
    real-time recipe's gains and geared hubs, takes the arm to its target in real time."""
    from flexarm_ros.runs.scenario import at_target

    sim = _start(probe, {"link1.hub_inertia": 0.05, "link2.hub_inertia": 0.005})
    system = TopicSystem(["joint1", "joint2"], ("effort",), threshold=-1.0)
    kp, kd, target = np.array([1.0, 0.1]), np.array([0.3, 0.03]), np.array([0.6, -0.8])

    def pd(s):
        s.command["effort"][:] = kp * (target - s.state["position"]) - kd * s.state["velocity"]

    try:
        run_updates(system, probe, lambda: at_target(system.state["position"], system.state["velocity"], target), pd)
        before = system.published
        run_updates(system, probe, lambda: system.published > before + 50, pd)
        assert system.silent_for == 0 and at_target(system.state["position"], system.state["velocity"], target)
        assert "no command for" not in sim.output()  # the watchdog never tripped
    finally:
        system.destroy_node()
        sim.stop()


def test_lockstep_holds_the_last_command_through_the_plugin_s_silence(probe):
    """In lockstep the sim waits for an answer at each wait point; once the plugin's position command is met it
    answers nothing, and lockstep_timeout_action hold keeps the last command: the arm stays at the command while
    the sim counts its timeouts and goes on, one wait point per lockstep_timeout."""
    sim = _start(probe, {"lockstep": True, "lockstep_period": 0.01, "lockstep_timeout": 0.2,
                         "lockstep_timeout_action": "hold"})
    system = TopicSystem(["joint1", "joint2"], ("position",), use_sim_time=True)
    target = np.array([0.2, 0.1])

    def jtc(s):
        s.command["position"][:] = target

    try:
        run_updates(system, probe, lambda: system.published > 0 and system.silent_for >= 20, jtc)
        # the arm rings down through the timeouts (the plugin speaks again while it is past 1e-5): until three
        # /diagnostics periods in a row count new timeouts and no publication
        seen = {"timeouts": None, "published": None, "quiet": 0, "stamp": None}

        def quiet_timeouts():
            n = int(probe.last_diag().get("lockstep_timeouts", 0) or 0)
            if n != seen["timeouts"]:
                quiet = seen["published"] == system.published and seen["timeouts"] is not None
                seen["quiet"] = seen["quiet"] + 1 if quiet else 0
                if seen["quiet"] == 1:
                    seen["stamp"] = _stamp(system)
                seen["timeouts"], seen["published"] = n, system.published
            return seen["quiet"] >= 3

        run_updates(system, probe, quiet_timeouts, jtc)
        assert _stamp(system) > seen["stamp"]  # the sim went on past its timeouts, under the last command
        assert np.abs(_theta(system) - target).sum() <= 1e-5
    finally:
        system.destroy_node()
        sim.stop()
