"""`pd_controller`: an example joint-space PD controller in the loop with `sim` — a thin ROS host of
control.pd.TrackingPD (the law and its references; the same object runs in process).

Subscribes ``joint_states`` (and each link's ``tip_deflection`` only when tip feedback
is on, a non-zero ``k_tip``), publishes torques to the simulator's ``effort_commands`` at every
joint-state sample (so it runs at the simulator's rate, in sim time):

    τ = K_p (θ_d − θ) + K_d (θ̇_d − θ̇) − K_tip · v̇_tip / L

``mode: target`` holds ``target`` (rad; after a minimum-jerk move of ``move_time`` s when that is > 0), or,
with ``reference_topic`` set, tracks the trajectory_msgs/JointTrajectory received there (the state at
which it arrives is its first point, as joint_trajectory_controller; it answers no state before the
first one arrives, so a lockstep run waits for it); ``mode: paper`` tracks the paper's
manoeuvre (joint 1 deploys θ0 → 0, joint 2 spins up to ω_s over T_s) as a
reference trajectory, starting at the first joint state received. The tip
term (off by default) damps link vibration with the rate of the measured
tip deflection.
"""
from __future__ import annotations

import sys

import numpy as np

from ...control.pd import TrackingPD
from ...control.protocol import Measurement
from ...core.trajectories import PreparedTrajectory, TrajectoryError
from ..sim.commands import CommandError, parse_trajectory
from ..direct import DirectReader, NeverExecuted
from .base import CommandLink, Progress, declare_all, joint_sample, run_controller

from geometry_msgs.msg import PointStamped
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from trajectory_msgs.msg import JointTrajectory


#: (name, default, description) of every parameter (the defaults are for two joints)
PARAMETERS = (
    ("joint_names", ["joint1", "joint2"], "joints, in the simulator's order"),
    ("mode", "target", "target (hold `target`) or paper (track the paper's manoeuvre)"),
    ("target", [0.0, 0.0], "joint targets, rad"),
    ("move_time", 0.0, "mode target: s of a minimum-jerk move from the first state to the target (0: a step)"),
    ("kp", [2000.0, 200.0], "proportional gains, N m/rad"),
    ("kd", [400.0, 40.0], "derivative gains, N m s/rad"),
    ("k_tip", [0.0, 0.0], "tip-deflection-rate gains, N m s (0: off)"),
    ("link_names", ["link1", "link2"], "links (their tip_deflection topics)"),
    ("link_lengths", [8.0, 8.0], "link lengths, m (tip term)"),
    ("Ts", 15.0, "paper manoeuvre time, s"),
    ("omega_s", 1.0, "paper manoeuvre spin rate, rad/s"),
    ("sim_node", "/flexarm_sim", "the simulator node whose topics to use"),
    ("reference_topic", "", "mode target: a trajectory_msgs/JointTrajectory topic to track (reliable, transient "
                            "local: a reference published before the controller starts is received); empty: hold target"),
)


class PDController(Node):
    def __init__(self, **kwargs):
        super().__init__("pd_controller", **kwargs)

        p = declare_all(self, PARAMETERS)
        self.joint_names = list(p["joint_names"])
        N = len(self.joint_names)
        self.link_names = list(p["link_names"])
        if p["mode"] not in ("target", "paper"):
            raise ValueError(f"mode: must be target or paper, got {p['mode']!r}")
        if p["move_time"] < 0:
            raise ValueError(f"move_time: must be >= 0 s, got {p['move_time']}")
        for name in ("target", "kp", "kd", "k_tip", "link_names", "link_lengths"):
            if len(p[name]) != N:
                raise ValueError(f"{name}: need {N} values (one per joint)")
        #: the law (control.pd.TrackingPD): the same object runs in process; this node only samples and publishes
        self.law = TrackingPD(p["kp"], p["kd"], p["target"], p["move_time"], p["mode"], p["Ts"], p["omega_s"],
                              p["k_tip"], p["link_lengths"])
        sim = p["sim_node"]
        self.pub = self.create_publisher(Float64MultiArray, f"{sim}/effort_commands", 10)
        self.link = CommandLink(self, self.pub, sim)
        # the state topics are read by the main thread directly (direct.py: a fraction of an executor's
        # cost per message, which is most of a lockstep round trip); the executor serves the parameters
        group = NeverExecuted()
        subs = [(self.create_subscription(JointState, "joint_states", self._on_state, 10, callback_group=group),
                 self._on_state)]
        # tip feedback off: no tip subscriptions, so the sim does not assemble and publish the tip topics
        # at every step for nobody (two samples per step each way: a third of a lockstep round trip)
        for i, ln in enumerate(self.link_names if self.law.reads else ()):
            cb = (lambda m, i=i: self._on_tip(i, m))
            subs.append((self.create_subscription(PointStamped, f"{sim}/{ln}/tip_deflection", cb, 10,
                                                  callback_group=group), cb))
        self.reference_topic = p["reference_topic"]
        self._waiting = bool(self.reference_topic)  #: no reference yet: no answer (a lockstep sim waits)
        if self.reference_topic:
            if self.law.mode != "target":
                raise ValueError("reference_topic: only with mode target")
            latched = QoSProfile(depth=1, durability=DurabilityPolicy.TRANSIENT_LOCAL)
            subs.append((self.create_subscription(JointTrajectory, self.reference_topic, self._on_reference, latched,
                                                  callback_group=group), self._on_reference))
        # the newest joint_states only: late in real time, answering the queued older states first would send
        # torques for states that are gone (in lockstep one state is queued at a time: nothing is skipped)
        self.reader = DirectReader(self.context, subs, newest_only=(0,))
        self._warned_skip = False
        self._skip_base = None  #: (states skipped, answers) 1 s after the first answer
        self._answers = 0
        self._first_t = float("inf")  #: s, the first answered state's time
        self._answered = None  #: (stamp, θ, θ̇) of the last state answered
        law = self.law
        self.progress = Progress(self, law.target if law.mode == "target" and not self.reference_topic else None)
        fmt = lambda v: "[" + ", ".join(f"{x:g}" for x in v) + "]"  # noqa: E731
        what = (f"tracking the trajectory on {self.reference_topic} (none yet: no answers before it arrives)"
                if self.reference_topic else "tracking the paper's manoeuvre" if law.mode == "paper" else
                f"target {fmt(law.target)} rad" + (f" after a {law.move_time:g} s move" if law.move_time else ""))
        self.get_logger().info(f"{what} for [{', '.join(self.joint_names)}], kp {fmt(law.kp)}, kd {fmt(law.kd)}; "
                               f"answering the newest joint_states sample on {sim}/effort_commands")

    def on_idle(self) -> None:
        """Called by the loop between waits: say once that states are being skipped (the loop is late) — when
        over 10 % of the states since 1 s of simulation time after the first answer were (the start-up's
        backlog and a busy machine's odd late sample are no slowness of this controller's)."""
        if self._skip_base is None or self._warned_skip:
            return
        skipped, answered = self.reader.skipped - self._skip_base[0], self._answers - self._skip_base[1]
        if skipped >= max(10, 0.1 * answered):
            self._warned_skip = True
            self.get_logger().warning(f"answering the newest joint_states sample only: {skipped} of {skipped + answered} "
                                      "states skipped (this controller is slower than the sim's publish rate)")

    def _on_tip(self, i: int, msg) -> None:
        self.law.tip_sample(i, msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9, msg.point.y)

    def _on_reference(self, msg) -> None:
        try:
            stamp, times, P, V, A = parse_trajectory(msg, self.joint_names)
            prepared = PreparedTrajectory(times, P, V, A)
        except (CommandError, TrajectoryError) as exc:
            self.get_logger().error(f"{self.reference_topic}: trajectory refused: {exc}")
            return
        self.law.follow(prepared, stamp)
        self._waiting = False
        self.get_logger().info(f"{self.reference_topic}: tracking {len(times)} points over {times[-1]:g} s")

    def _on_state(self, msg) -> None:
        sample = joint_sample(self, msg, self.joint_names)
        if sample is None:
            return
        if self._waiting:
            return  # no reference yet: no answer (a lockstep sim waits; it republishes its state)
        th, thd = sample
        # one answer per state: a paused sim, or one waiting in lockstep for its first command,
        # republishes the same state every 0.1 s; answering each copy would put a second, late answer
        # to that state in the lockstep queue, where it could be taken for the answer to the next one
        key = (msg.header.stamp.sec, msg.header.stamp.nanosec, tuple(th), tuple(thd))
        if key == self._answered or not self.link.ready():
            return  # answered already, or the sim could not hear the answer yet (it republishes the state)
        self._answered = key
        t = msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9
        zero = np.zeros(len(th))
        tau = self.law(Measurement(t, th, thd, zero, self.law.tip, zero))
        self.pub.publish(Float64MultiArray(data=tau.tolist()))
        self._answers += 1
        if self._skip_base is None and t >= self._first_t + 1.0:
            self._skip_base = (self.reader.skipped, self._answers)
        self._first_t = min(self._first_t, t)
        self.progress.answered(t, th, thd)


def main(args=None) -> int:
    return run_controller(PDController, "pd_controller", args)


if __name__ == "__main__":
    sys.exit(main())
