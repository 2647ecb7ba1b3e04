"""`sim`: the flexible-arm simulator as a ROS 2 node.

Threads: an rclpy executor (main thread) runs subscriptions, services
and parameter callbacks; one simulation thread (loop.py) steps the core
against absolute wall-clock deadlines (or as fast as possible) and publishes
(publishers.py). A lock guards the Simulator between the two; the compiled
step releases the GIL, and commands are parsed and trajectories built before
the lock is taken, so a callback never waits long and stepping never stalls
on a callback. Only this layer imports rclpy.

Fault tolerance: a fault (divergence, non-finite state) stops stepping, keeps
publishing the last valid state at 10 Hz and reports ERROR on /diagnostics
until ~/reset; commands meanwhile are refused with the reason. An exception
from any callback (ours or rclpy's, e.g. a malformed parameter request) is
logged and the node keeps serving; if the stepping thread dies, the process
logs why and exits with code 1.

Topics (names relative to the node; remap as usual)::

    in   ~/effort_commands   std_msgs/Float64MultiArray    torques, configured joint order
    in   ~/joint_trajectory  trajectory_msgs/JointTrajectory
    in   ~/joint_commands    sensor_msgs/JointState        position and/or effort by name
    in   ~/voltage_commands  std_msgs/Float64MultiArray    armature voltages, V (actuator.torque_constant > 0)
    out  joint_states        sensor_msgs/JointState        θ, θ̇ (as the sensor models read them), τ at publish_rate
                                                           (+ /clock)
    out  ~/deflection_joint_states  sensor_msgs/JointState  actuated + passive segment joints (URDF), sensor_rate
    out  ~/<link>/tip_deflection  geometry_msgs/PointStamped  x = u(L) axial, y = v(L) transverse, m (sensor_rate)
    out  ~/<link>/root_wrench     geometry_msgs/WrenchStamped force.x axial, force.y shear (N), torque.z moment (N m)
    out  ~/end_effector_pose      geometry_msgs/PoseStamped   world frame, deflection included
    out  ~/tip_acceleration       geometry_msgs/AccelStamped  world frame, m/s²
    out  ~/markers                visualization_msgs/MarkerArray  deformed arm
    out  ~/ground_truth/...  the exact joint_states and sensor topics, while a sensor model is on
    out  /clock, /diagnostics
    srv  ~/reset (std_srvs/Trigger), ~/pause (std_srvs/SetBool), ~/step (std_srvs/Trigger)
"""
from __future__ import annotations

import os
import sys
import threading
import time

import numpy as np

from ...core import kernel
from ...core.config import ConfigError
from ...core.simulator import ERROR, WARN, CommandRefused, Simulator
from ...core.trajectories import PreparedTrajectory, TrajectoryError
from . import commands as cmd
from ..description import ArmDescription
from ..direct import NeverExecuted
from .lockstep import CommandInbox, LockstepGate
from .loop import PacedLoop
from ...core.arm import LINK_SPECS, SETTING_OF, SPEC, Arm, check_value, default_values
from .command_age import CommandAge
from .diagnostics import Snapshot, report
from .guards import MAX_TEXT, CallbackGuards, bounded
from .publishers import LEVELS, SimPublishers, stamp_ns

from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
import rclpy
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.node import Node
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import SetBool, Trigger
from trajectory_msgs.msg import JointTrajectory

#: queue depth of the command subscriptions (a burst of commands is taken, not dropped)
COMMAND_DEPTH = 100


def _descriptor(spec, name: str) -> ParameterDescriptor:
    d = ParameterDescriptor(name=name, description=spec.description, read_only=spec.read_only)
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    elif spec.per_joint and spec.low is not None:
        d.additional_constraints = f"one value per joint, each in [{spec.low:g}, {spec.high:g}]"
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
        arm = Arm.from_values(values)  # the one builder (core.arm), as every offline tool builds its arm
        chain, settings, cfg = arm.chain, arm.settings, arm.host
        self.cfg = cfg
        self.joint_names = cfg["joint_names"]
        self.link_names = list(values["links"])
        self.model = arm.model
        if self.model.compiled and not kernel.cache_is_warm(kernel.SIM_FUNCTIONS):
            # numba compiles on the first step otherwise: say so, or a first start looks hung
            self.get_logger().info("compiling the step kernel into numba's cache: first start after an install "
                                   "or upgrade only, ~20-90 s (scripts/setup.sh does it at set-up time) ...")
            from ...core.kernel_cache import warm_up

            self.get_logger().info(f"step kernel compiled in {warm_up(everything=False):.1f} s; later starts "
                                   "reuse it")
        self.sim = arm.simulator()  # the Arm's engine (its own copy of the settings: run-time sets change it)
        self.N = len(self.joint_names)
        self.lock = threading.Lock()
        self.rejected = 0
        self._warned: dict = {}
        self._velocity_noted = False
        self.last_rejection = ""
        self.callback_guards = CallbackGuards(self.get_logger())
        self.exit_code = 0
        # fault injection for the supervision test: the loop raises after this many steps (0: never)
        self._inject_fault_at = int(os.environ.get("FLEXARM_INJECT_LOOP_FAULT", "0") or 0)
        self.description = ArmDescription(self.model, self.link_names, self.joint_names,
                                          segments=values["description_segments"], root=cfg["frame_id"])
        self.pubs = SimPublishers(self, self.model, self.joint_names, self.link_names, cfg["frame_id"], cfg["every"],
                                  cfg["publish_clock"], self.description,
                                  ground_truth=self.sim.sensors is not None and cfg["publish_ground_truth"])

        self.command_age = CommandAge()  #: real time: each command's age as it is applied (/diagnostics)
        commands = ((Float64MultiArray, "~/effort_commands", self._parse_effort),
                    (JointTrajectory, "~/joint_trajectory", self._parse_trajectory),
                    (JointState, "~/joint_commands", self._parse_joint_command),
                    (Float64MultiArray, "~/voltage_commands", self._parse_voltage))
        if cfg["lockstep"]:  # the stepping thread reads them itself; the executor never sees them
            group = NeverExecuted()
            self.inbox = CommandInbox(self.context, [
                (self.create_subscription(typ, topic, lambda _msg: None, COMMAND_DEPTH, callback_group=group),
                 self.callback_guards.guarded(parse)) for typ, topic, parse in commands])
        else:
            self.inbox = None
            for typ, topic, parse in commands:
                self.create_subscription(typ, topic, self.callback_guards.guarded(self._applying(parse)), COMMAND_DEPTH)
        self.action = self._trajectory_action(cfg)
        self.sim_interfaces = self._simulation_interfaces()
        self.create_service(Trigger, "~/reset", self.callback_guards.service(self._srv_reset))
        self.create_service(SetBool, "~/pause", self.callback_guards.service(self._srv_pause))
        self.create_service(Trigger, "~/step", self.callback_guards.service(self._srv_step))
        self.add_on_set_parameters_callback(self._on_set_parameters)
        self.callback_guards.guard_parameter_services(self)

        if cfg["start_paused"]:
            self.sim.pause(True)
        #: lockstep: commands reach the simulator only through the gate, applied by the stepping loop
        self.gate = LockstepGate(self.inbox, cfg["command_delay_steps"]) if cfg["lockstep"] else None
        self._ended = False
        self.loop = PacedLoop(self, cfg["real_time_factor"], settings.dt, 1.0 / cfg["diagnostics_rate"],
                              self._loop_died, priority=cfg["thread_priority"], gate=self.gate,
                              lockstep_every=cfg["every"]["lockstep"], lockstep_timeout=cfg["lockstep_timeout"],
                              lockstep_timeout_action=cfg["lockstep_timeout_action"], end_time=cfg["end_time"])
        self.get_logger().info(
            f"{self.N}-link arm ({', '.join(lk.theory for lk in chain.links)}; "
            f"{'stiffened' if chain.stiffening else 'un-stiffened'}; "
            f"{', '.join(lk.basis for lk in chain.links)}), {self.model.n_dof} dof, dt = {settings.dt:g} s, "
            f"{'compiled' if self.model.compiled else 'numpy'} step, "
            + self._models_text()
            + (f"lockstep every {cfg['every']['lockstep']} step(s), command delay {cfg['command_delay_steps']} "
               f"step(s): waiting for the first command" if cfg["lockstep"] else
               f"real_time_factor = {cfg['real_time_factor']:g}"
               f"{' (as fast as possible)' if not cfg['real_time_factor'] else ''}"))

    def _trajectory_action(self, cfg):
        """The FollowJointTrajectory server, where control_msgs is importable (None, with a warning, else)."""
        try:
            from .trajectory_action import TrajectoryActionServer
        except ImportError as exc:
            self.get_logger().warning(f"no ~/follow_joint_trajectory: control_msgs is not importable ({exc}); "
                                      "scripts/setup.sh builds it, a ROS install has ros-jazzy-control-msgs")
            return None
        from ...core.goals import Tolerances

        defaults = Tolerances.defaults(self.N, np.asarray(cfg["constraints.trajectory"]),
                                       np.asarray(cfg["constraints.goal"]),
                                       cfg["constraints.stopped_velocity_tolerance"], cfg["constraints.goal_time"])
        return TrajectoryActionServer(self, cfg["action_monitor_rate"], defaults, cfg["allow_partial_joints_goal"],
                                      cfg["allow_nonzero_velocity_at_trajectory_end"])

    def _simulation_interfaces(self):
        """The simulation_interfaces services, where the package is importable (None, with a warning, else)."""
        try:
            from .sim_interfaces import SimulationInterfaces
        except ImportError as exc:
            self.get_logger().warning(f"no simulation_interfaces services: the package is not importable ({exc}); "
                                      "scripts/setup.sh builds it, a ROS install has ros-jazzy-simulation-interfaces")
            return None
        return SimulationInterfaces(self)

    def following_goal(self) -> bool:
        """Lockstep: is a FollowJointTrajectory goal in force (then the run steps without a controller)?"""
        return self.action is not None and self.action.active is not None

    def _models_text(self) -> str:
        """What the start-up line says of the sensor and actuator models ('' when both are off)."""
        parts = []
        if self.sim.sensors is not None:
            parts.append(f"sensor models on {', '.join(self.sim.sensors.sensors)} (seed "
                         f"{self.sim.settings.seed}{'; exact values on ~/ground_truth/' if self.pubs.truth else ''})")
        a = self.sim.actuators
        if a is not None:
            kinds = [("DC motor" if a.motor[k] else "") + (" lag" if a.lag[k] else "")
                     + (" Coulomb" if a.tau_c[k] > 0 else "") + (" breakaway" if a.tau_s[k] > a.tau_c[k] else "")
                     for k in range(self.N)]
            parts.append("actuators " + ", ".join(f"{n}: {k.strip() or 'ideal'}" for n, k in zip(self.joint_names, kinds)))
        return "".join(p + ", " for p in parts)

    # ------------------------------------------------------------------ parameters
    def _declare_parameters(self) -> dict:
        values: dict = {}

        def declare(name, default, spec):
            if isinstance(default, (list, tuple)) and not default:
                # an empty list carries no type: declared as a double array, unset (read back as None: empty)
                default = Parameter.Type.DOUBLE_ARRAY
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
        for name, default in default_values(links).items():  # the arm's defaults for these links (core.arm)
            if name != "links":
                declare(name, default, SPEC.get(name) or LINK_SPECS[name.split(".", 1)[1]])
        return values

    def _on_set_parameters(self, params) -> SetParametersResult:
        """Validate every change against its declaration (names the field; the old value stays), then apply."""
        try:
            for p in params:
                spec = SPEC.get(p.name)
                if spec is None or spec.read_only:
                    continue
                check_value(spec, p.value, self.N)
        except (ConfigError, TypeError) as exc:
            return SetParametersResult(successful=False, reason=bounded(str(exc)))
        with self.lock:
            for p in params:
                setting = SETTING_OF.get(p.name)
                if setting in Simulator.RUNTIME_SETTINGS:
                    self.sim.set_setting(setting, p.value)
        return SetParametersResult(successful=True)

    # ------------------------------------------------------------------ commands
    def reject(self, topic: str, exc: Exception) -> None:
        """Count, remember and log a rejection; the same fault (topic + field) at most once a second."""
        text = bounded(f"{topic}: {exc}")
        self.rejected += 1
        self.last_rejection = text
        key = (topic, str(exc).split(":", 1)[0][:MAX_TEXT])
        now = time.monotonic()
        if now - self._warned.get(key, -1e9) >= 1.0:
            if len(self._warned) > 1000:
                self._warned.clear()
            self._warned[key] = now
            self.get_logger().warning(f"rejected command on {text}")

    # Each parser validates a message into (stamp ns or None, apply(simulator), topic), or rejects it
    # (None). Outside lockstep the executor's callback applies it at once; in lockstep the stepping
    # thread reads the topics itself (lockstep.CommandInbox) and the gate decides when.
    def apply_command(self, apply, topic: str) -> None:
        """apply(simulator) under the lock; a refusal (fault) is a rejection like a malformed command."""
        try:
            with self.lock:
                apply(self.sim)
        except CommandRefused as exc:
            self.reject(topic, exc)

    def _parse_effort(self, msg):
        try:
            tau = cmd.parse_effort(msg, self.joint_names)
        except cmd.CommandError as exc:
            self.reject("effort_commands", exc)
            return None
        return None, lambda sim: sim.command_torque(tau), "effort_commands"

    def _parse_voltage(self, msg):
        try:
            volts = cmd.parse_effort(msg, self.joint_names)
        except cmd.CommandError as exc:
            self.reject("voltage_commands", exc)
            return None
        return None, lambda sim: sim.command_voltage(volts), "voltage_commands"

    def _parse_joint_command(self, msg):
        try:
            idx, pos, eff = cmd.parse_joint_state_command(msg, self.joint_names)
        except cmd.CommandError as exc:
            self.reject("joint_commands", exc)
            return None
        if len(msg.velocity) and not self._velocity_noted:  # a ros2_control velocity command interface: said once
            self._velocity_noted = True
            self.get_logger().warning("joint_commands: the velocity field is ignored (the sim takes position "
                                      "set-points and/or efforts: declare position or effort command interfaces)")
        return cmd.header_stamp_ns(msg.header.stamp), lambda sim: sim.command_joints(idx, pos, eff), "joint_commands"

    def _parse_trajectory(self, msg):
        try:
            start, times, P, V, A = cmd.parse_trajectory(msg, self.joint_names)
            prepared = PreparedTrajectory(times, P, V, A)  # the expensive part, outside the lock
        except (cmd.CommandError, TrajectoryError) as exc:
            self.reject("joint_trajectory", exc)
            return None
        return (cmd.header_stamp_ns(msg.header.stamp),
                lambda sim: sim.command_prepared(sim.t if start is None else start, prepared), "joint_trajectory")

    def _applying(self, parse):
        """An executor callback: parse, then apply at once (outside lockstep)."""
        def on_message(msg):
            parsed = parse(msg)
            if parsed is not None:
                self.apply_command(parsed[1], parsed[2])
                with self.lock:
                    self.command_age.arrived()
        on_message.__name__ = parse.__name__.replace("_parse", "_on")
        return on_message

    # ------------------------------------------------------------------ services
    def _srv_reset(self, request, response):
        self.reset_locked_and_publish()
        response.success = True
        response.message = "reset to the initial state"
        return response

    def reset_locked_and_publish(self, paused: bool | None = None) -> None:
        """Back to the initial state, every held command and a running goal ended; paused if `paused`
        (None: as start_paused says); the state published at once."""
        with self.lock:
            if self.action is not None:
                self.action.end_active_locked("reset to the initial state (~/reset)")
            self.sim.reset()
            self._ended = False
            if paused or (paused is None and self.cfg["start_paused"]):
                self.sim.pause(True)
            self.loop.reanchor = True
            if self.gate is not None:
                self.gate.reset()
                self._open_gate_locked(self.gate)
            self._publish_locked(force=True)
        self.get_logger().info("reset to the initial state")

    def _srv_pause(self, request, response):
        refused = self.set_paused(request.data)
        response.success = not refused
        response.message = refused or ("paused" if request.data else "running")
        return response

    def set_paused(self, paused: bool) -> str:
        """Pause or resume (~/pause, set_simulation_state); '' or why not (a fault)."""
        with self.lock:
            if self.sim.status.state == "fault":
                return bounded(f"in fault ({self.sim.status.fault}); call ~/reset")
            self.sim.pause(paused)
            self.loop.reanchor = True
        if self.sim_interfaces is not None:
            self.sim_interfaces.stopped = False
        if self.gate is not None:
            self.gate.poke()
        return ""

    def _srv_step(self, request, response):
        with self.lock:
            if self.sim.status.state != "paused":
                response.success = False
                response.message = bounded(f"not paused (state: {self.sim.status.state})")
                return response
            stepped = self.sim.single_step()
            if stepped:  # a lockstep controller answers this state when the run resumes
                self.stepped_locked(self.gate, force=True)
            response.success = stepped
            response.message = f"t = {self.sim.t:.6f} s" if stepped else bounded(self.sim.status.fault)
        self.drain_events()
        return response

    # ------------------------------------------------------------------ used by the loop
    def start(self) -> None:
        self.loop.start()

    def running_text(self) -> str:
        """The line logged once the stepping starts: mode, rates and the topics a controller uses."""
        cfg, dt = self.cfg, self.sim.settings.dt
        me = f"{self.get_namespace().rstrip('/')}/{self.get_name()}"
        rtf = cfg["real_time_factor"]
        if cfg["lockstep"]:
            mode = (f"lockstep (the run waits for an answer to every state on /joint_states, "
                    f"every {cfg['every']['lockstep'] * dt:g} s of simulation time)")
        elif rtf:
            mode = f"real time x{rtf:g}"
        else:
            mode = "as fast as possible (real_time_factor 0)"
        drive = (f"{me}/voltage_commands (V)" if self.sim.actuators is not None and any(self.sim.actuators.motor)
                 else f"{me}/effort_commands (N m)")
        return (f"running: {mode}, dt = {dt:g} s, /joint_states at {cfg['publish_rate']:g} Hz, sensors at "
                f"{cfg['sensor_rate']:g} Hz (simulation time); commands: {drive} in the order "
                f"[{', '.join(self.joint_names)}], or {me}/joint_trajectory, {me}/follow_joint_trajectory; "
                f"flex: {me}/<link>/tip_deflection for {', '.join(self.link_names)}; `sim --help` lists the parameters")

    def stop(self) -> None:
        self.loop.stop()

    def _loop_died(self, exc: BaseException) -> None:
        """The stepping thread ended: make the process exit non-zero (spin returns on shutdown)."""
        self.exit_code = 1
        rclpy.try_shutdown(context=self.context)
        # if the executor does not return promptly, do not linger as a silent zombie
        watchdog = threading.Timer(5.0, lambda: (sys.stderr.write("flexarm_sim: forced exit\n"), sys.stderr.flush(),
                                                 os._exit(1)))
        watchdog.daemon = True
        watchdog.start()

    def step_once(self, open_gate: LockstepGate | None = None) -> tuple[bool, float]:
        """One simulator update and the publications due; (stepped, simulation time).

        open_gate: the new state is a lockstep wait point; the gate opens before it is published."""
        if self._inject_fault_at and self.sim.status.steps >= self._inject_fault_at:
            raise RuntimeError(f"injected fault at step {self.sim.status.steps} (FLEXARM_INJECT_LOOP_FAULT)")
        with self.lock:
            self.command_age.applying()
            stepped = self.sim.update()
            if stepped:
                self.stepped_locked(open_gate)
            elif self.action is not None and self.action.active is not None and self.sim.status.state == "fault":
                self.action.end_active_locked(f"fault: {self.sim.status.fault}; call ~/reset")
            t = self.sim.t
        if self.sim.status.events:
            self.drain_events()
        return stepped, t

    def stepped_locked(self, open_gate: LockstepGate | None, force: bool = False) -> None:
        """After a step (the lock held): a lockstep wait point if asked, the running goal checked, the
        groups due published (every group if force)."""
        if open_gate is not None:
            self._open_gate_locked(open_gate)
        states_due = force or self.sim.status.steps % self.cfg["every"]["joint_states"] == 0
        if self.action is not None:
            self.action.after_step_locked(states_due)
        self.pubs.publish(self.sim, force=force)
        if states_due:
            self.command_age.published()

    def publish_now(self) -> None:
        with self.lock:
            self._publish_locked(force=True)

    def _open_gate_locked(self, gate: LockstepGate) -> None:
        """Lockstep: a wait point at the current state (the lock held; before that state is published)."""
        gate.open(stamp_ns(self.sim.t), self.sim.status.steps)

    def open_wait_point(self, gate: LockstepGate) -> None:
        """Lockstep: open the gate at the current state, then publish it."""
        with self.lock:
            self._open_gate_locked(gate)
            self._publish_locked(force=True)

    def pause(self) -> None:
        """Pause from the stepping thread (end_time, a lockstep timeout with action pause)."""
        with self.lock:
            self.sim.pause(True)

    def reached_end(self, t: float) -> None:
        """end_time reached: pause there (the state keeps being republished), said once per run."""
        self.pause()
        if not self._ended:
            self._ended = True
            self.get_logger().info(f"end_time reached at t = {t:.6f} s: paused (~/reset or ~/pause false)")

    def _publish_locked(self, force: bool) -> None:
        self.pubs.publish(self.sim, force=force)

    def drain_events(self) -> None:
        """Log what the simulator reported: one call site per severity (rclpy refuses a site that changes it)."""
        with self.lock:
            events = list(self.sim.status.events)
            self.sim.status.events.clear()
        log = self.get_logger()
        for level, text in events:
            text = bounded(text)
            if level == ERROR:
                log.error(text)
            elif level == WARN:
                log.warning(text)
            else:
                log.info(text)

    def diagnostics(self) -> tuple[str, str, dict, float]:
        """(level, message, key values, simulation time) of the simulator's health, as /diagnostics reports it."""
        with self.lock:
            st = self.sim.status
            snap = Snapshot(self.sim.t, st.state, st.fault, st.mode, st.watchdog_tripped, st.steps,
                            self.sim.stepper.unconverged_steps, self.rejected, self.last_rejection, self.callback_guards.errors)
            ages = self.command_age.percentiles_ms()
        level, msg, kv = report(snap, self.loop, self.gate, self.cfg["real_time_factor"], ages)
        return level, msg, kv, snap.t

    def publish_diagnostics(self) -> None:
        level, msg, kv, t = self.diagnostics()
        self.pubs.publish_diagnostics(t, LEVELS[level], msg, kv)
