"""`sim`: the flexible-arm simulator as a ROS 2 node.

Threads: the executor (main thread) runs subscriptions, services and
parameter callbacks; one simulation thread steps the core against absolute
wall-clock deadlines (or as fast as possible) and publishes. A lock guards
the Simulator between the two. Only this layer imports rclpy.

Topics (names relative to the node; remap as usual)::

    in   ~/effort_commands   std_msgs/Float64MultiArray    torques, configured joint order
    in   ~/joint_trajectory  trajectory_msgs/JointTrajectory
    in   ~/joint_commands    sensor_msgs/JointState        position and/or effort by name
    out  joint_states        sensor_msgs/JointState        θ, θ̇, τ at publish_rate
    out  ~/<link>/tip_deflection  geometry_msgs/PointStamped  x = u(L) axial, y = v(L) transverse, m
    out  ~/<link>/root_wrench     geometry_msgs/WrenchStamped force.x axial, force.y shear (N), torque.z moment (N m)
    out  ~/end_effector_pose      geometry_msgs/PoseStamped   world frame, deflection included
    out  ~/tip_acceleration       geometry_msgs/AccelStamped  world frame, m/s²
    out  ~/markers                visualization_msgs/MarkerArray  deformed arm
    out  /clock, /diagnostics
    srv  ~/reset (std_srvs/Trigger), ~/pause (std_srvs/SetBool), ~/step (std_srvs/Trigger)
"""
from __future__ import annotations

import math
import sys
import threading
import time

import numpy as np

from ..core.chain import ChainModel
from ..core.config import ConfigError
from ..core.simulator import Simulator
from ..core.trajectories import TrajectoryError
from . import commands as cmd
from .dds import ensure_loopback
from .params import LINK_SPECS, SIM_PARAMETERS, SPEC, build_configuration, default_link

import rclpy  # noqa: E402  (after ensure_loopback is importable)
from builtin_interfaces.msg import Time as TimeMsg
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import AccelStamped, Point, PointStamped, PoseStamped, WrenchStamped
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Float64MultiArray
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory
from visualization_msgs.msg import Marker, MarkerArray


def stamp(t: float) -> TimeMsg:
    ns = int(round(t * 1e9))
    return TimeMsg(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def _descriptor(spec, name: str) -> ParameterDescriptor:
    d = ParameterDescriptor(name=name, description=spec.description, read_only=spec.read_only)
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    if spec.low is not None and not spec.per_joint:
        if isinstance(spec.default, bool):
            pass
        elif isinstance(spec.default, int):
            d.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high), step=1)]
        elif isinstance(spec.default, float):
            d.floating_point_range = [FloatingPointRange(from_value=float(spec.low), to_value=float(spec.high),
                                                         step=0.0)]
    return d


class SimNode(Node):
    def __init__(self, **kwargs):
        super().__init__("flexarm_sim", **kwargs)
        values = self._declare_parameters()
        chain, settings, cfg = build_configuration(values)
        for s in SIM_PARAMETERS:
            if s.choices and values[s.name] not in s.choices:
                raise ConfigError(f"{s.name}: must be one of {', '.join(s.choices)}, got {values[s.name]!r}")
        self.cfg = cfg
        self.joint_names = cfg["joint_names"]
        self.link_names = list(values["links"])
        self.model = ChainModel(chain)
        self.sim = Simulator(self.model, settings)
        self.N = len(self.joint_names)
        self.lock = threading.Lock()
        self.rejected = 0
        self._warned: dict = {}
        self.last_rejection = ""
        self.overruns = 0
        self.slips = 0
        self.achieved_rtf = 0.0
        self._last_cmd_pos = np.array(settings.initial_positions or [0.0] * self.N, dtype=float)
        self._last_cmd_eff = np.zeros(self.N)
        dt = settings.dt
        self.marker_every = (max(1, round(1.0 / (cfg["marker_rate"] * dt))) if cfg["marker_rate"] > 0 else 0)

        self.pub_js = self.create_publisher(JointState, "joint_states", 10)
        self.pub_tip = [self.create_publisher(PointStamped, f"~/{n}/tip_deflection", 10) for n in self.link_names]
        self.pub_root = [self.create_publisher(WrenchStamped, f"~/{n}/root_wrench", 10) for n in self.link_names]
        self.pub_pose = self.create_publisher(PoseStamped, "~/end_effector_pose", 10)
        self.pub_acc = self.create_publisher(AccelStamped, "~/tip_acceleration", 10)
        self.pub_markers = self.create_publisher(MarkerArray, "~/markers", 10)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.pub_clock = self.create_publisher(Clock, "/clock", 10) if cfg["publish_clock"] else None

        self.create_subscription(Float64MultiArray, "~/effort_commands", self._on_effort, 10)
        self.create_subscription(JointTrajectory, "~/joint_trajectory", self._on_trajectory, 10)
        self.create_subscription(JointState, "~/joint_commands", self._on_joint_command, 10)
        self.create_service(Trigger, "~/reset", self._srv_reset)
        self.create_service(SetBool, "~/pause", self._srv_pause)
        self.create_service(Trigger, "~/step", self._srv_step)
        self.add_on_set_parameters_callback(self._on_set_parameters)

        if cfg["start_paused"]:
            self.sim.pause(True)
        self._stop = threading.Event()
        self._reanchor = True
        self._thread = threading.Thread(target=self._loop, name="flexarm_sim_loop", daemon=True)
        self.get_logger().info(
            f"{self.N}-link arm ({', '.join(lk.theory for lk in chain.links)}; "
            f"{'stiffened' if chain.stiffening else 'un-stiffened'}), {self.model.n_dof} dof, dt = {dt:g} s, "
            f"real_time_factor = {cfg['real_time_factor']:g}{' (as fast as possible)' if not cfg['real_time_factor'] else ''}")

    # ------------------------------------------------------------------ parameters
    def _declare_parameters(self) -> dict:
        values: dict = {}

        def declare(name, default, spec):
            try:
                values[name] = self.declare_parameter(name, default, _descriptor(spec, name)).value
            except InvalidParameterTypeException as exc:
                raise ConfigError(f"{name}: wrong type ({exc}); expected {type(default).__name__}"
                                  f"{' (write 1.0, not 1)' if isinstance(default, float) else ''}") from None
            except InvalidParameterValueException as exc:
                raise ConfigError(f"{name}: {exc}") from None

        declare("links", SPEC["links"].default, SPEC["links"])
        links = values["links"]
        if not links or len(set(links)) != len(links):
            raise ConfigError(f"links: need unique link names, got {links}")
        N = len(links)
        for i, lname in enumerate(links):
            base = default_link(i)
            for f, spec in LINK_SPECS.items():
                declare(f"{lname}.{f}", getattr(base, f), spec)
        for s in SIM_PARAMETERS:
            if s.name == "links":
                continue
            if s.per_joint:
                default = [float(s.default)] * N
            elif s.name == "joint_names":
                default = [f"joint{i + 1}" for i in range(N)]
            else:
                default = s.default
            declare(s.name, default, s)
        return values

    def _on_set_parameters(self, params) -> SetParametersResult:
        changes = {p.name: p.value for p in params}
        s = self.sim.settings
        try:
            for name, v in changes.items():
                spec = SPEC.get(name)
                if spec is None or spec.read_only:
                    continue
                if spec.choices and v not in spec.choices:
                    raise ConfigError(f"{name}: must be one of {', '.join(spec.choices)}")
                if spec.per_joint and len(v) != self.N:
                    raise ConfigError(f"{name}: need {self.N} values")
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        with self.lock:
            for name, v in changes.items():
                if name == "command_timeout":
                    s.command_timeout = v
                elif name == "timeout_action":
                    s.timeout_action = v
                elif name == "trajectory_mode":
                    s.trajectory_mode = v
                elif name == "servo_kp":
                    self.sim.kp = np.asarray(v, dtype=float)
                elif name == "servo_kd":
                    self.sim.kd = np.asarray(v, dtype=float)
                elif name == "servo_feedforward":
                    s.feedforward = v
                elif name == "effort_limit":
                    s.effort_limit = v
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ commands
    def _reject(self, topic: str, exc: Exception) -> None:
        """Count, remember and log a rejection; the same fault (topic + field) at most once a second."""
        self.rejected += 1
        self.last_rejection = f"{topic}: {exc}"
        key = (topic, str(exc).split(":", 1)[0])
        now = time.monotonic()
        if now - self._warned.get(key, -1e9) >= 1.0:
            self._warned[key] = now
            self.get_logger().warning(f"rejected command on {topic}: {exc}")

    def _on_effort(self, msg) -> None:
        try:
            tau = cmd.parse_effort(msg, self.joint_names)
        except cmd.CommandError as exc:
            return self._reject("effort_commands", exc)
        with self.lock:
            self.sim.command_torque(tau)
            self._last_cmd_eff = tau

    def _on_joint_command(self, msg) -> None:
        try:
            pos, eff = cmd.parse_joint_state_command(msg, self.joint_names, self._last_cmd_pos, self._last_cmd_eff)
        except cmd.CommandError as exc:
            return self._reject("joint_commands", exc)
        with self.lock:
            if pos is not None:
                self._last_cmd_pos = pos
                self.sim.command_position(pos, eff)
            else:
                self.sim.command_torque(eff)
            if eff is not None:
                self._last_cmd_eff = eff

    def _on_trajectory(self, msg) -> None:
        try:
            start, times, P, V, A = cmd.parse_trajectory(msg, self.joint_names)
            with self.lock:
                self.sim.command_trajectory(self.sim.t if start is None else start, times, P, V, A)
        except (cmd.CommandError, TrajectoryError) as exc:
            return self._reject("joint_trajectory", exc)

    # ------------------------------------------------------------------ services
    def _srv_reset(self, request, response):
        with self.lock:
            self.sim.reset()
            if self.cfg["start_paused"]:
                self.sim.pause(True)
            self._reanchor = True
            self._publish(self.sim.outputs, force=True)
        response.success = True
        response.message = "reset to the initial state"
        return response

    def _srv_pause(self, request, response):
        with self.lock:
            if self.sim.status.state == "fault":
                response.success = False
                response.message = f"in fault ({self.sim.status.fault}); call ~/reset"
                return response
            self.sim.pause(request.data)
            self._reanchor = True
        response.success = True
        response.message = "paused" if request.data else "running"
        return response

    def _srv_step(self, request, response):
        with self.lock:
            if self.sim.status.state != "paused":
                response.success = False
                response.message = f"not paused (state: {self.sim.status.state})"
                return response
            out = self.sim.single_step()
            self._drain_events()
            if out is not None:
                self._publish(out, force=True)
            response.success = out is not None
            response.message = f"t = {self.sim.t:.6f} s" if out is not None else self.sim.status.fault
        return response

    # ------------------------------------------------------------------ loop
    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)

    def _drain_events(self) -> None:
        ev = self.sim.status.events
        while ev:
            msg = ev.pop(0)
            (self.get_logger().error if msg.startswith("fault") else self.get_logger().warning)(msg)

    def _loop(self) -> None:
        try:
            self._run_loop()
        except Exception as exc:  # noqa: BLE001
            if self.context.ok() and not self._stop.is_set():
                self.get_logger().fatal(f"simulation loop died: {exc!r}")
                raise
            # shutting down (SIGINT/SIGTERM invalidated the context): end quietly

    def _run_loop(self) -> None:
        rtf = self.cfg["real_time_factor"]
        dt = self.sim.settings.dt
        perf = time.perf_counter
        diag_period = 1.0 / self.cfg["diagnostics_rate"]
        next_diag = perf()
        next_idle_pub = perf()
        win_wall, win_sim = perf(), self.sim.t
        anchor_wall, anchor_sim = perf(), self.sim.t
        with self.lock:
            self._publish(self.sim.outputs, force=True)
        while not self._stop.is_set():
            with self.lock:
                out = self.sim.update()
                self._drain_events()
                if out is not None:
                    self._publish(out)
                t_sim = self.sim.t
                if self._reanchor:
                    self._reanchor = False
                    anchor_wall, anchor_sim = perf(), t_sim
                    win_wall, win_sim = perf(), t_sim
            now = perf()
            if now >= next_diag:
                span = now - win_wall
                self.achieved_rtf = (t_sim - win_sim) / span if span > 0 else 0.0
                win_wall, win_sim = now, t_sim
                next_diag = now + diag_period
                self._publish_diagnostics()
            if out is None:  # paused or fault: keep the last state visible to late joiners
                if now >= next_idle_pub and self.sim.status.state == "paused":
                    with self.lock:
                        self._publish(self.sim.outputs, force=True)
                    next_idle_pub = now + 0.1
                self._stop.wait(0.002)
                anchor_wall, anchor_sim = perf(), self.sim.t
                continue
            if rtf > 0:
                deadline = anchor_wall + (t_sim - anchor_sim) / rtf
                late = perf() - deadline
                if late < 0:
                    time.sleep(-late)
                elif late > dt / rtf:
                    self.overruns += 1
                    if late > 0.1:  # far behind: give up catching up rather than burst
                        self.slips += 1
                        anchor_wall, anchor_sim = perf(), t_sim

    # ------------------------------------------------------------------ output
    def _publish(self, out, force: bool = False) -> None:
        steps = self.sim.status.steps
        st = stamp(out.t)
        if self.pub_clock is not None:
            self.pub_clock.publish(Clock(clock=st))
        if not force and steps % self.cfg["steps_per_publish"]:
            return
        frame = self.cfg["frame_id"]
        js = JointState()
        js.header.stamp = st
        js.name = self.joint_names
        js.position = out.theta.tolist()
        js.velocity = out.theta_dot.tolist()
        js.effort = self.sim.state.tau.tolist()
        self.pub_js.publish(js)
        for i, name in enumerate(self.link_names):
            p = PointStamped()
            p.header.stamp = st
            p.header.frame_id = name
            p.point.x, p.point.y = float(out.tip_u[i]), float(out.tip_v[i])
            self.pub_tip[i].publish(p)
            w = WrenchStamped()
            w.header.stamp = st
            w.header.frame_id = name
            w.wrench.force.x = float(out.root_axial[i])
            w.wrench.force.y = float(out.root_shear[i])
            w.wrench.torque.z = float(out.root_moment[i])
            self.pub_root[i].publish(w)
        pose = PoseStamped()
        pose.header.stamp = st
        pose.header.frame_id = frame
        pose.pose.position.x, pose.pose.position.y = (float(v) for v in out.tip_position)
        pose.pose.orientation.z = math.sin(out.tip_angle / 2)
        pose.pose.orientation.w = math.cos(out.tip_angle / 2)
        self.pub_pose.publish(pose)
        acc = AccelStamped()
        acc.header.stamp = st
        acc.header.frame_id = frame
        if np.all(np.isfinite(out.tip_acceleration)):
            acc.accel.linear.x, acc.accel.linear.y = (float(v) for v in out.tip_acceleration)
        self.pub_acc.publish(acc)
        if self.marker_every and (force or steps % self.marker_every == 0):
            self._publish_markers(st, frame)

    def _publish_markers(self, st, frame) -> None:
        pts = self.model.centerline(self.sim.state.Q, 21)
        arm = Marker()
        arm.header.stamp = st
        arm.header.frame_id = frame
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

    def _publish_diagnostics(self) -> None:
        with self.lock:
            s = self.sim.status
            t = self.sim.t
            unconverged = self.sim.stepper.unconverged_steps
        level = {"running": DiagnosticStatus.OK, "paused": DiagnosticStatus.OK,
                 "fault": DiagnosticStatus.ERROR}[s.state]
        if s.state == "running" and s.watchdog_tripped:
            level = DiagnosticStatus.WARN
        msg = s.state if s.state != "fault" else f"fault: {s.fault}"
        if s.watchdog_tripped and s.state == "running":
            msg += " (command watchdog tripped)"
        kv = {"state": s.state, "mode": s.mode, "sim_time": f"{t:.6f}", "achieved_real_time_factor":
              f"{self.achieved_rtf:.3f}", "target_real_time_factor": f"{self.cfg['real_time_factor']:g}",
              "step_overruns": str(self.overruns), "deadline_slips": str(self.slips),
              "rejected_commands": str(self.rejected), "last_rejection": self.last_rejection,
              "watchdog_tripped": str(s.watchdog_tripped), "unconverged_steps": str(unconverged),
              "fault": s.fault}
        status = DiagnosticStatus(level=level, name="flexarm_sim: simulator", message=msg, hardware_id="flexarm_sim",
                                  values=[KeyValue(key=k, value=v) for k, v in kv.items()])
        arr = DiagnosticArray(status=[status])
        arr.header.stamp = stamp(t)
        self.pub_diag.publish(arr)


def main(args=None) -> int:
    ensure_loopback()
    rclpy.init(args=args)
    try:
        node = SimNode()
    except (ConfigError, ValueError) as exc:
        print(f"flexarm_sim: configuration error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    node.start()
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.stop()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
