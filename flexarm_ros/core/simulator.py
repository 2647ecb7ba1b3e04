"""The simulator's update step, apart from any ROS plumbing (turtlesim-style).

A :class:`Simulator` owns the constant model, the stepper and the mutable
state, and arbitrates the commands in force:

* ``torque``      – joint torques held until replaced (forward_command_controller);
* ``trajectory``  – a JointTrajectory followed either exactly, as prescribed
  motion (the paper's inverse dynamics; the torques it needs are reported; after
  the last point the joints stay prescribed at rest there), or through a joint
  servo τ = τ_ff + K_p(θ_d − θ) + K_d(θ̇_d − θ̇);
* ``position``    – position set-points through the same servo (a
  JointState command with positions);
* ``voltage``     – armature voltages held until replaced (every joint has a DC motor).

Actuators (actuators.py; off by default): torque and voltage commands go through
the joint's drive (lag, DC motor and gearbox) and its Coulomb/breakaway friction,
which the stepper solves at the end of each step; the built-in servo and
prescribed motion are ideal drives (the friction acts under the servo too).
Sensors (sensors.py; off by default): after every step the modelled sensors
sample what is due; :attr:`readings` holds what they report, the state stays exact.

Watchdog (simulation time): it arms at the first command (an idle arm that
nobody has commanded is idle, not in warning); when no command has arrived
for ``command_timeout`` s after that, a torque command falls back to zero
torque or to holding the current position, and the event is reported once.

Events to report are (level, text) pairs, level one of INFO, WARN, ERROR;
the node logs each level from its own call site.

In the fault state the simulator refuses commands (:class:`CommandRefused`)
until :meth:`reset`, which clears every held command.

All times here are simulation time (s). The ROS node calls
:meth:`update` once per integration step.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .actuators import ActuatorParams, Actuators
from .chain import ChainModel, Outputs
from .integrators import GeneralizedAlpha, Servo, SimulationFault, StepState
from .parameters import meta, param
from .sensors import SensorSuite
from .trajectories import JointTrajectory, PreparedTrajectory

INFO, WARN, ERROR = "info", "warn", "error"


class CommandRefused(ValueError):
    """A command arrived while the simulator cannot take it (fault state); the message says why."""


@dataclass
class SimSettings:
    dt: float = param(0.001, "integration step", "s", 1e-6, 0.1)
    rho_inf: float = param(0.8, "generalised-α spectral radius at infinite frequency (1: no numerical damping)", "",
                           0.0, 1.0)
    max_iterations: int = param(4, "Newton iterations per step (bounds the cost of a step)", "", 1, 50)
    initial_positions: tuple = param((), "joint angles at start and after reset", "rad", -1e3, 1e3, per_joint=0.0)
    command_timeout: float = param(0.5, "watchdog: simulation time without a torque command (0: off)", "s",
                                   0.0, 1e6)
    timeout_action: str = param("zero", "watchdog action: zero torque or hold position", choices=("zero", "hold"))
    trajectory_mode: str = param("exact", "follow trajectories exactly (prescribed motion) or through the servo",
                                 choices=("exact", "servo"))
    kp: tuple = param((), "servo proportional gains", "N m/rad", 0.0, 1e7, per_joint=2000.0)
    kd: tuple = param((), "servo derivative gains", "N m s/rad", 0.0, 1e6, per_joint=400.0)
    feedforward: bool = param(True, "add the rigid-body inverse-dynamics torque to the servo")
    effort_limit: tuple = param((), "|τ| limit per joint (0: none); clamps torque commands and the servo", "N m",
                                0.0, 1e9, per_joint=0.0)
    divergence_limit: float = param(0.5, "a tip deflection above this fraction of the link length is a fault", "",
                                    1e-3, 10.0)
    #: torque pulses at the joints, ((t_start, t_end, (τ_1 … τ_N)), …): s of simulation time and N m, added
    #: to the commanded torque while t_start ≤ t < t_end (in servo modes to the drive's feed-forward, inside
    #: its clamp); an external disturbance for controller tests; /joint_states effort includes it
    disturbance: tuple = ()
    actuators: ActuatorParams | None = None  #: the joints' drives (None: ideal torque sources)
    sensors: dict = field(default_factory=dict)  #: {sensor name: NoiseParams} (empty: exact readings)
    sensor_every: dict = field(default_factory=dict)  #: {sensor name: steps between samples}
    seed: int = param(0, "seed of the sensor models' random streams (the same seed: the same readings; in lockstep "
                         "bit for bit)", "", 0, 2 ** 31 - 1)

    def stepper(self, model: ChainModel, dt: float | None = None) -> GeneralizedAlpha:
        """The generalised-α stepper of these settings for `model` (at step dt s; None: theirs): the one
        place the integrator settings become a stepper (the simulator, a replay, an offline run, ArmBatch)."""
        return GeneralizedAlpha(model, self.dt if dt is None else dt, self.rho_inf, self.max_iterations,
                                divergence_limit=self.divergence_limit)


@dataclass
class Status:
    state: str = "running"            #: running | paused | fault
    fault: str = ""
    mode: str = "torque"              #: torque | trajectory | position | voltage
    watchdog_armed: bool = False      #: a command has arrived since start / reset
    watchdog_tripped: bool = False
    steps: int = 0
    events: list = field(default_factory=list)  #: (level, text) to report once, drained by the node


class Simulator:
    def __init__(self, model: ChainModel, settings: SimSettings):
        self.model = model
        self.settings = settings
        N = model.layout.n_joints
        self.N = N
        for name in ("kp", "kd"):
            v = getattr(settings, name)
            if v and len(v) != N:
                raise ValueError(f"{name}: need {N} gains (one per joint), got {len(v)}")
        if settings.effort_limit and len(settings.effort_limit) != N:
            raise ValueError(f"effort_limit: need {N} values (one per joint), got {len(settings.effort_limit)}")
        if settings.initial_positions and len(settings.initial_positions) != N:
            raise ValueError(f"initial_positions: need {N} values (one per joint), got "
                             f"{len(settings.initial_positions)}")
        if settings.timeout_action not in ("zero", "hold"):
            raise ValueError(f"timeout_action: must be 'zero' or 'hold', got {settings.timeout_action!r}")
        if settings.trajectory_mode not in ("exact", "servo"):
            raise ValueError(f"trajectory_mode: must be 'exact' or 'servo', got {settings.trajectory_mode!r}")
        self.stepper = settings.stepper(model)
        # () : every joint at the declared default
        self.kp = np.asarray(settings.kp or (meta(SimSettings, "kp").per_joint,) * N, dtype=float)
        self.kd = np.asarray(settings.kd or (meta(SimSettings, "kd").per_joint,) * N, dtype=float)
        self.set_effort_limit(settings.effort_limit)
        act = settings.actuators
        self.actuators: Actuators | None = Actuators(act, settings.dt) if act is not None and act.active else None
        self.sensors = (SensorSuite(settings.sensors, N, settings.dt, settings.sensor_every, settings.seed)
                        if any(p.active for p in settings.sensors.values()) else None)
        self.disturbance = [(float(a), float(b), np.asarray(tau, dtype=float)) for a, b, tau in settings.disturbance]
        for k, (a, b, tau) in enumerate(self.disturbance):
            if tau.shape != (N,) or not b > a:
                raise ValueError(f"disturbance[{k}]: need t_start < t_end and {N} torques, got {a}, {b}, {tau}")
        self.reset()

    #: the settings a running simulator takes (the node's run-time parameters); the others need a new Simulator
    RUNTIME_SETTINGS = ("command_timeout", "timeout_action", "trajectory_mode", "kp", "kd", "feedforward",
                        "effort_limit")

    def set_setting(self, name: str, value) -> None:
        """Change one of RUNTIME_SETTINGS while running (validated by the caller against its declaration)."""
        if name == "kp":
            self.kp = np.asarray(value, dtype=float)
        elif name == "kd":
            self.kd = np.asarray(value, dtype=float)
        elif name == "effort_limit":
            self.set_effort_limit(value)
        elif name in self.RUNTIME_SETTINGS:
            setattr(self.settings, name, value)
        else:
            raise KeyError(f"{name}: not a setting that can change while the simulator runs")

    def set_effort_limit(self, limit) -> None:
        """|τ| limit per joint (N,), N m; 0 (or empty) means none."""
        lim = np.zeros(self.N) if not len(limit) else np.asarray(limit, dtype=float)
        self.effort_limit = lim
        self._clip = np.where(lim > 0, lim, np.inf)  # the clamp of every step, precomputed

    # ------------------------------------------------------------------
    def reset(self, theta=None) -> None:
        """Back to rest at the initial positions (or at joint angles `theta` (N,) rad), every command cleared."""
        m = self.model
        Q0 = np.zeros(m.n_dof)
        if theta is not None:
            Q0[: self.N] = theta
        elif self.settings.initial_positions:
            Q0[: self.N] = self.settings.initial_positions
        self.state: StepState = self.stepper.initial_state(Q0)
        self.status = Status()
        # every held command goes: torques, set-points, trajectories (running and pending)
        self.tau_cmd = np.zeros(self.N)
        self.last_command_time = 0.0
        self.trajectory: JointTrajectory | None = None
        self.trajectory_source: PreparedTrajectory | None = None  #: what the trajectory in force was built from
        self.pending: tuple[float, PreparedTrajectory] | None = None
        self.setpoint: np.ndarray | None = None
        self.last_setpoint = Q0[: self.N].copy()  #: base of partial position commands
        self.hold_position: np.ndarray | None = None
        self.voltage_cmd = np.zeros(self.N)
        self.stepper.last_outputs = None
        self._outputs: Outputs | None = None
        if self.actuators is not None:
            self.actuators.reset()
        if self.sensors is not None:
            self.sensors.reset()
            self.sensors.after_step(0, self.state.Q, self.state.Qd, lambda: self.outputs)

    @property
    def readings(self):
        """What the modelled sensors report (sensors.Readings), or None when every reading is exact."""
        return None if self.sensors is None else self.sensors.readings

    @property
    def t(self) -> float:
        return self.state.t

    # commands ---------------------------------------------------------
    def _accepting(self) -> None:
        if self.status.state == "fault":
            raise CommandRefused(f"in fault ({self.status.fault}); call ~/reset")

    def command_torque(self, tau: np.ndarray) -> None:
        """Joint torques (N,), N m, held until the next command (or the watchdog)."""
        self._accepting()
        self.tau_cmd = np.asarray(tau, dtype=float).copy()
        self.trajectory = self.pending = None
        self.setpoint = None
        self._commanded("torque")

    def command_voltage(self, voltage: np.ndarray) -> None:
        """Armature voltages (N,), V, held until the next command (or the watchdog: zero volts or hold)."""
        self._accepting()
        if self.actuators is None or not self.actuators.motor.all():
            raise CommandRefused("voltage commands need a DC motor at every joint (motor.torque_constant > 0)")
        self.voltage_cmd = np.asarray(voltage, dtype=float).copy()
        self.trajectory = self.pending = None
        self.setpoint = None
        self._commanded("voltage")

    def command_position(self, theta: np.ndarray, tau_ff: np.ndarray | None = None) -> None:
        """Servo set-points θ (N,) rad, with optional feed-forward torques (N,) N m."""
        self._accepting()
        self.setpoint = np.asarray(theta, dtype=float).copy()
        self.last_setpoint = self.setpoint.copy()
        self.tau_cmd = np.zeros(self.N) if tau_ff is None else np.asarray(tau_ff, dtype=float).copy()
        self.trajectory = self.pending = None
        self._commanded("position")

    def command_joints(self, index, positions=None, efforts=None) -> None:
        """A JointState-style command for the joints in `index`: the others keep their last command.

        positions → servo set-points (with the efforts as feed-forward); efforts alone → torques.
        The base for the joints not named is the last commanded value (after reset: the initial
        positions and zero torque).
        """
        self._accepting()
        eff = None
        if efforts is not None:
            eff = self.tau_cmd.copy()
            eff[index] = efforts
        if positions is not None:
            pos = self.last_setpoint.copy()
            pos[index] = positions
            self.command_position(pos, eff)
        else:
            self.command_torque(eff)

    def command_trajectory(self, t_start: float, times_rel, positions, velocities=None,
                           accelerations=None) -> None:
        """Follow waypoints from simulation time t_start (now if in the past), starting at the state then."""
        self.command_prepared(t_start, PreparedTrajectory(times_rel, positions, velocities, accelerations))

    def command_prepared(self, t_start: float, prepared: PreparedTrajectory) -> None:
        """Install a trajectory validated and built beforehand (outside any lock; TrajectoryError there).

        The trajectory in force is replaced when t_start arrives, as joint_trajectory_controller does.
        """
        self._accepting()
        self.pending = (t_start, prepared)
        self.last_command_time = self.t
        if t_start <= self.t:
            self._activate_pending()

    def _activate_pending(self) -> None:
        _, prepared = self.pending
        self.pending = None
        st = self.state
        self.trajectory = prepared.start(self.t, st.Q[: self.N], st.Qd[: self.N])
        self.trajectory_source = prepared
        self.setpoint = None
        self._commanded("trajectory")

    def _commanded(self, mode: str) -> None:
        self.status.mode = mode
        self.last_command_time = self.t
        self.status.watchdog_armed = True
        if self.status.watchdog_tripped:
            self.status.events.append((INFO, "command received: watchdog cleared"))
        self.status.watchdog_tripped = False
        self.hold_position = None

    # ------------------------------------------------------------------
    def _servo(self, theta_d, theta_d_dot, theta_d_ddot, tau_extra=None) -> Servo:
        """The servo toward (θ_d, θ̇_d), with rigid feed-forward for θ̈_d; solved implicitly by the stepper."""
        ff = np.zeros(self.N) if tau_extra is None else np.asarray(tau_extra, dtype=float)
        if self.settings.feedforward and theta_d_ddot is not None:
            ff = ff + self.rigid_feedforward(theta_d, theta_d_dot, theta_d_ddot)
        return Servo(np.asarray(theta_d, dtype=float), np.asarray(theta_d_dot, dtype=float), ff, self.kp, self.kd,
                     self.effort_limit)

    def rigid_feedforward(self, th, thd, thdd) -> np.ndarray:
        """Joint torques of the undeformed chain for (θ, θ̇, θ̈): the M_θθ block at e = 0."""
        m = self.model
        Q = np.zeros(m.n_dof)
        Qd = np.zeros(m.n_dof)
        Q[: self.N], Qd[: self.N] = th, thd
        M, h = m.dynamics(Q, Qd)
        return M[: self.N, : self.N] @ thdd + h[: self.N]

    def update(self) -> bool:
        """Advance one step dt unless paused or faulted; True if it stepped (then :attr:`outputs` are new)."""
        if self.status.state != "running":
            return False
        return self._advance()

    def single_step(self) -> bool:
        """One step while paused (lockstep); False if faulted."""
        if self.status.state == "fault":
            return False
        return self._advance()

    def hold(self, n: int) -> bool:
        """n steps under the command in force, as n calls of :meth:`update` (bit for bit, tested); True if all
        n were taken. Where nothing in them changes from step to step but the state — a torque command
        through drives without a lag (torque sources or current-mode motors, friction), no sensor model, no
        disturbance, a watchdog that cannot trip — they run in one compiled call (GeneralizedAlpha.hold:
        kernel.advance); else one update() each."""
        s, st = self.settings, self.state
        act = self.actuators
        timeout = s.command_timeout
        fast = (self.status.state == "running" and self.status.mode == "torque" and self.pending is None
                and self.trajectory is None and self.setpoint is None and self.hold_position is None
                and not self.status.watchdog_tripped and self.sensors is None and not self.disturbance
                and (act is None or not act.any_lag)
                and not (timeout > 0 and self.status.watchdog_armed
                         and st.t + (n + 1) * s.dt - self.last_command_time > timeout))
        if not fast:
            for _ in range(n):
                if not self.update():
                    return False
            return True
        tau = np.minimum(np.maximum(self.tau_cmd, -self._clip), self._clip)
        t0 = st.t
        try:  # on a fault the stepper leaves st at the last valid state
            self.stepper.hold(st, tau, n, act)
        except SimulationFault as exc:
            self.status.steps += int(round((st.t - t0) / s.dt))
            self._outputs = None
            self.status.state = "fault"
            self.status.fault = str(exc)
            self.status.events.append((ERROR, f"fault: {exc}"))
            return False
        self.status.steps += n
        self._outputs = None
        return True

    def _advance(self) -> bool:
        s = self.settings
        if self.pending is not None and self.pending[0] <= self.t + 1e-12:
            self._activate_pending()
        st = self.state
        t1 = st.t + s.dt
        motion = None
        tau = None
        servo = None
        traj = self.trajectory
        pulse = None
        for a, b, d in self.disturbance:
            if a <= st.t < b:
                pulse = d if pulse is None else pulse + d
        if traj is not None and s.trajectory_mode == "exact":
            motion = traj
        elif traj is not None:
            servo = self._servo(*traj(t1), tau_extra=pulse)
        elif self.setpoint is not None:
            servo = self._servo(self.setpoint, np.zeros(self.N), None,
                                self.tau_cmd if pulse is None else self.tau_cmd + pulse)
        else:
            timeout = s.command_timeout
            if (timeout > 0 and self.status.mode in ("torque", "voltage") and self.status.watchdog_armed
                    and not self.status.watchdog_tripped and t1 - self.last_command_time > timeout):
                self.status.watchdog_tripped = True
                zero = "zero volts" if self.status.mode == "voltage" else "zero torque"
                self.status.events.append((WARN, f"no command for {timeout:g} s: "
                                           + (zero if s.timeout_action == "zero" else "holding position")))
                if s.timeout_action == "hold":
                    self.hold_position = st.Q[: self.N].copy()
            if self.status.watchdog_tripped and self.hold_position is not None:
                servo = self._servo(self.hold_position, np.zeros(self.N), None, pulse)
            elif self.status.watchdog_tripped:
                tau = np.zeros(self.N)
            else:
                tau = self.tau_cmd
        if tau is not None:
            act = self.actuators
            if act is None:
                tau = np.minimum(np.maximum(tau, -self._clip), self._clip)
            elif self.status.mode == "voltage":
                tau = act.torque(st.Qd[: self.N], voltage=tau if self.status.watchdog_tripped else self.voltage_cmd)
            else:
                tau = act.torque(st.Qd[: self.N], tau_cmd=np.minimum(np.maximum(tau, -self._clip), self._clip))
            if pulse is not None:  # external: not the motor's, so not within its limit
                tau = tau + pulse
        # the servo is an ideal drive; the joints' friction acts under it too (the stepper solves it)
        friction = None if self.actuators is None or motion is not None else \
            self.actuators.friction_over_step(st.Qd[: self.N])
        try:  # on a fault the stepper leaves st at the last valid state
            self.stepper.step(st, tau=tau, motion=motion, servo=servo, friction=friction)
        except SimulationFault as exc:
            self.status.state = "fault"
            self.status.fault = str(exc)
            self.status.events.append((ERROR, f"fault: {exc}"))
            return False
        self.status.steps += 1
        self._outputs = None  # built on first use (the node reads them at sensor_rate only)
        if self.sensors is not None:
            self.sensors.after_step(self.status.steps, st.Q, st.Qd, lambda: self.outputs)
        return True

    @property
    def outputs(self) -> Outputs:
        """Sensor values at the current state (the compiled step computed them already; numpy: on demand)."""
        if self._outputs is None:
            st = self.state
            buf = self.stepper.last_outputs
            self._outputs = (self.model.outputs_from_buffer(st.t, st.Q, st.Qd, buf) if buf is not None
                             else self.model.outputs(st.t, st.Q, st.Qd, st.Qdd))
        return self._outputs

    def pause(self, paused: bool) -> None:
        if self.status.state == "fault":
            return
        self.status.state = "paused" if paused else "running"
