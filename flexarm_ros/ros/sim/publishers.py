"""What the `sim` node publishes: messages built once and updated in place, one rate per topic group.

Groups (rates in Hz of simulation time, each a whole number of steps):

    joint_states, /clock            publish_rate   (what a controller closes its loop on)
    ~/<link>/tip_deflection,        sensor_rate    (the flexible-arm sensors)
    ~/<link>/root_wrench,
    ~/end_effector_pose, ~/tip_acceleration
    ~/ground_truth/...              the same rates  (exact values, while sensor models are on)
    ~/deflection_joint_states       sensor_rate    (actuated + passive deflection joints, for
                                                    robot_state_publisher / TF of the bent arm)
    ~/markers                       marker_rate

Publishing is a C conversion of the message: updating the fields of a message
built once costs a fraction of building a new one, and the per-step path stays
short (measured in bench/bench_node.py). A topic nobody subscribes to is not
published at all (the matched-subscription count, ~1 µs, is checked first): DDS
would drop the sample anyway, but rclpy would still convert and hand it over, a
cold 20–40 µs per message inside a 1 ms step; while no sensor topic has a
subscriber, the simulator's lazy outputs are not even assembled.
"""
from __future__ import annotations

import math

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, Point, PointStamped, PoseStamped, WrenchStamped
from rclpy.event_handler import PublisherEventCallbacks
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

#: writer history (samples, reliable, keep-last): the ROS default. Deliberately not deeper: a reliable
#: reader delivers in order, so a lost datagram that the writer can still resend holds back every
#: later sample until the repair arrives; with 1 000 a PD controller beside a recorder was fed
#: bursts of stale states and went unstable in 3 of 8 runs (0 of 8 with 10). Bursts of loss are
#: prevented instead by the loopback profile's socket buffers.
DEPTH = 10


#: the topics of the node, relative names (also what `record` takes by default)
def topic_names(link_names) -> list[str]:
    names = ["joint_states", "~/deflection_joint_states"]
    for n in link_names:
        names += [f"~/{n}/tip_deflection", f"~/{n}/root_wrench"]
    return names + ["~/end_effector_pose", "~/tip_acceleration", "~/markers", "/clock", "/diagnostics"]


def stamp_ns(t: float) -> int:
    """Simulation time t (s) as the integer ns of every stamp the node publishes."""
    return int(round(t * 1e9))


def set_stamp(msg_stamp, t: float) -> None:
    """Write simulation time t (s) into a builtin_interfaces/Time in place."""
    ns = stamp_ns(t)
    msg_stamp.sec = ns // 1_000_000_000
    msg_stamp.nanosec = ns % 1_000_000_000


class SensorTopics:
    """joint_states and the flexible-arm sensor topics under one prefix ("" or "~/ground_truth/").

    Messages are built once and their fields updated in place; a topic is published only while it
    has a subscriber (the caller decides with :meth:`wanted`).
    """

    def __init__(self, create, prefix: str, joint_names, link_names, frame_id: str):
        self.N = len(joint_names)
        self.pub_js = create(JointState, f"{prefix}joint_states")  # "joint_states" itself is not private
        own = prefix or "~/"
        self.pub_tip = [create(PointStamped, f"{own}{n}/tip_deflection") for n in link_names]
        self.pub_root = [create(WrenchStamped, f"{own}{n}/root_wrench") for n in link_names]
        self.pub_pose = create(PoseStamped, f"{own}end_effector_pose")
        self.pub_acc = create(AccelStamped, f"{own}tip_acceleration")
        self.sensor_pubs = self.pub_tip + self.pub_root + [self.pub_pose, self.pub_acc]
        self.js = JointState()
        self.js.name = list(joint_names)
        self.tip, self.root = [], []
        for n in link_names:
            p = PointStamped()
            p.header.frame_id = n
            self.tip.append(p)
            w = WrenchStamped()
            w.header.frame_id = n
            self.root.append(w)
        self.pose = PoseStamped()
        self.pose.header.frame_id = frame_id
        self.acc = AccelStamped()
        self.acc.header.frame_id = frame_id

    def wanted(self) -> set:
        return {pub for pub in self.sensor_pubs if pub.get_subscription_count()}

    def publish_joints(self, t: float, position, velocity, effort) -> None:
        if self.pub_js.get_subscription_count():
            js = self.js
            set_stamp(js.header.stamp, t)
            js.position = position.tolist()
            js.velocity = velocity.tolist()
            js.effort = effort.tolist()
            self.pub_js.publish(js)

    def publish_sensors(self, t: float, out, wanted) -> None:
        """out: anything with Outputs' sensor attributes (tip_u, tip_v, root_*, tip_position, tip_angle,
        tip_acceleration)."""
        for i in range(self.N):
            if self.pub_tip[i] in wanted:
                p = self.tip[i]
                set_stamp(p.header.stamp, t)
                p.point.x = float(out.tip_u[i])
                p.point.y = float(out.tip_v[i])
                self.pub_tip[i].publish(p)
            if self.pub_root[i] in wanted:
                w = self.root[i]
                set_stamp(w.header.stamp, t)
                w.wrench.force.x = float(out.root_axial[i])
                w.wrench.force.y = float(out.root_shear[i])
                w.wrench.torque.z = float(out.root_moment[i])
                self.pub_root[i].publish(w)
        if self.pub_pose in wanted:
            pose = self.pose
            set_stamp(pose.header.stamp, t)
            pose.pose.position.x = float(out.tip_position[0])
            pose.pose.position.y = float(out.tip_position[1])
            pose.pose.orientation.z = math.sin(out.tip_angle / 2)
            pose.pose.orientation.w = math.cos(out.tip_angle / 2)
            self.pub_pose.publish(pose)
        if self.pub_acc in wanted:
            acc = self.acc
            set_stamp(acc.header.stamp, t)
            a = out.tip_acceleration
            if math.isfinite(a[0]) and math.isfinite(a[1]):
                acc.accel.linear.x = float(a[0])
                acc.accel.linear.y = float(a[1])
            self.pub_acc.publish(acc)


class Measured:
    """The sensor attributes of Outputs, with the modelled sensors' readings in place of the exact values."""

    def __init__(self, out, r):
        self.tip_u, self.tip_v = (r.tip_deflection[:, 0], r.tip_deflection[:, 1]) if r.tip_deflection is not None \
            else (out.tip_u, out.tip_v)
        self.root_axial, self.root_shear, self.root_moment = (r.root_wrench.T if r.root_wrench is not None else
                                                              (out.root_axial, out.root_shear, out.root_moment))
        if r.end_effector_pose is not None:
            self.tip_position, self.tip_angle = r.end_effector_pose[:2], float(r.end_effector_pose[2])
        else:
            self.tip_position, self.tip_angle = out.tip_position, out.tip_angle
        self.tip_acceleration = r.tip_acceleration if r.tip_acceleration is not None else out.tip_acceleration


class SimPublishers:
    """Publishers and their message objects; :meth:`publish` is called after every step.

    With sensor models on (sim.readings is not None), joint_states and the sensor topics carry the
    readings, and ~/ground_truth/ the exact values (publish_ground_truth); joint_states' effort, the
    deflection joints and the markers stay exact.
    """

    def __init__(self, node, model, joint_names, link_names, frame_id: str, every: dict, publish_clock: bool,
                 description=None, ground_truth: bool = False):
        self.model = model
        self.N = len(joint_names)
        self.link_names = list(link_names)
        self.frame_id = frame_id
        self.every = every  #: steps between publications per group: joint_states, sensors, markers (0: off)
        def create(msg_type, topic):
            # no QoS event handlers: each would be a waitable that wakes the executor (measured: the
            # default ones cost the executor thread ~20 % of a core at 1 kHz); reliable
            return node.create_publisher(msg_type, topic, DEPTH,
                                         event_callbacks=PublisherEventCallbacks(use_default_callbacks=False))

        self.main = SensorTopics(create, "", joint_names, link_names, frame_id)
        self.truth = SensorTopics(create, "~/ground_truth/", joint_names, link_names, frame_id) \
            if ground_truth else None
        self.pub_markers = create(MarkerArray, "~/markers")
        self.pub_diag = create(DiagnosticArray, "/diagnostics")
        self.pub_clock = create(Clock, "/clock") if publish_clock else None
        self.description = description
        self.pub_defl = create(JointState, "~/deflection_joint_states") if description is not None else None
        self.clock = Clock()
        if description is not None:
            self.defl = JointState()
            self.defl.name = list(description.joint_names)

    # ------------------------------------------------------------------
    def publish(self, sim, force: bool = False) -> None:
        """Publish the groups due at the simulator's step count (all of them if force)."""
        every = self.every
        steps = sim.status.steps
        st = sim.state
        N = self.N
        r = sim.readings
        # order: the sensors, then joint_states, then /clock last, so that a controller woken by the
        # clock (use_sim_time timers) or by joint_states finds the state of that step already there
        if force or steps % every["sensors"] == 0:
            wanted = self.main.wanted()
            truth = self.truth.wanted() if self.truth is not None else ()
            defl = self.pub_defl is not None and self.pub_defl.get_subscription_count()
            if wanted or truth or defl:  # sim.outputs is assembled on first use: only when somebody listens
                out = sim.outputs
                if wanted:
                    self.main.publish_sensors(st.t, out if r is None else Measured(out, r), wanted)
                if truth:
                    self.truth.publish_sensors(st.t, out, truth)
                if defl:
                    d = self.defl
                    set_stamp(d.header.stamp, st.t)
                    d.position = self.description.joint_positions(st.Q).tolist()
                    self.pub_defl.publish(d)
        if every["markers"] and (force or steps % every["markers"] == 0) and self.pub_markers.get_subscription_count():
            self.publish_markers(st.t, st.Q)
        if force or steps % every["joint_states"] == 0:
            if r is None:
                self.main.publish_joints(st.t, st.Q[:N], st.Qd[:N], st.tau)
            else:
                self.main.publish_joints(st.t, st.Q[:N] if r.joint_position is None else r.joint_position,
                                         st.Qd[:N] if r.joint_velocity is None else r.joint_velocity, st.tau)
                if self.truth is not None:
                    self.truth.publish_joints(st.t, st.Q[:N], st.Qd[:N], st.tau)
            if self.pub_clock is not None and self.pub_clock.get_subscription_count():
                set_stamp(self.clock.clock, st.t)
                self.pub_clock.publish(self.clock)

    def publish_markers(self, t: float, Q: np.ndarray) -> None:
        pts = self.model.centerline(Q, 21)
        arm = Marker()
        set_stamp(arm.header.stamp, t)
        arm.header.frame_id = self.frame_id
        arm.ns, arm.id, arm.type, arm.action = "flexarm", 0, Marker.LINE_STRIP, Marker.ADD
        arm.pose.orientation.w = 1.0
        arm.scale.x = 0.02 * max(lk.params.length for lk in self.model.links) / 8.0 + 0.002
        arm.color = ColorRGBA(r=0.1, g=0.4, b=0.9, a=1.0)
        arm.points = [Point(x=float(x), y=float(y)) for x, y in pts]
        joints = Marker()
        joints.header = arm.header
        joints.ns, joints.id, joints.type, joints.action = "flexarm", 1, Marker.SPHERE_LIST, Marker.ADD
        joints.pose.orientation.w = 1.0
        joints.scale.x = joints.scale.y = joints.scale.z = 3 * arm.scale.x
        joints.color = ColorRGBA(r=0.9, g=0.3, b=0.1, a=1.0)
        per = len(pts) // self.N
        joints.points = [Point(x=float(pts[i * per][0]), y=float(pts[i * per][1])) for i in range(self.N)]
        joints.points.append(Point(x=float(pts[-1][0]), y=float(pts[-1][1])))
        self.pub_markers.publish(MarkerArray(markers=[arm, joints]))

    def publish_diagnostics(self, t: float, level: int, message: str, values: dict) -> None:
        status = DiagnosticStatus(level=level, name="flexarm_sim: simulator", message=message,
                                  hardware_id="flexarm_sim",
                                  values=[KeyValue(key=k, value=v) for k, v in values.items()])
        arr = DiagnosticArray(status=[status])
        set_stamp(arr.header.stamp, t)
        self.pub_diag.publish(arr)


LEVELS = {"ok": DiagnosticStatus.OK, "warn": DiagnosticStatus.WARN, "error": DiagnosticStatus.ERROR}
