"""The simulator's update step, apart from any ROS plumbing (turtlesim-style).

A :class:`Simulator` owns the constant model, the stepper and the mutable
state, and arbitrates the commands in force:

* ``torque``      – joint torques held until replaced (forward_command_controller);
* ``trajectory``  – a JointTrajectory followed either exactly, as prescribed
  motion (the paper's inverse dynamics; the torques it needs are reported; after
  the last point the joints stay prescribed at rest there), or through a joint
  servo τ = τ_ff + K_p(θ_d − θ) + K_d(θ̇_d − θ̇);
* ``position``    – position set-points through the same servo (a
  JointState command with positions).

Watchdog (simulation time): when no command has arrived for
``command_timeout`` s, a torque command falls back to zero torque or to
holding the current position, and the event is reported once.

All times here are simulation time (s). The ROS node calls
:meth:`update` once per integration step.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .chain import ChainModel, Outputs
from .integrators import GeneralizedAlpha, Servo, SimulationFault, StepState, clamp_torque
from .trajectories import JointTrajectory, from_waypoints


@dataclass
class SimSettings:
    dt: float = 0.001                 #: integration step, s
    rho_inf: float = 0.8              #: generalised-α high-frequency spectral radius
    max_iterations: int = 4           #: Newton iterations per step
    initial_positions: tuple = ()     #: rad, one per joint (empty: zeros)
    command_timeout: float = 0.5      #: s of simulation time; 0 disables the watchdog
    timeout_action: str = "zero"      #: 'zero' torque or 'hold' position
    trajectory_mode: str = "exact"    #: 'exact' (prescribed motion) or 'servo'
    kp: tuple = (2000.0, 200.0)       #: servo proportional gains, N m/rad
    kd: tuple = (400.0, 20.0)         #: servo derivative gains, N m s/rad
    feedforward: bool = True          #: add rigid-body inverse-dynamics torque to the servo
    effort_limit: float = 0.0         #: |τ| clamp, N m (0 = none)
    divergence_limit: float = 0.5     #: tip deflection / link length that counts as divergence


@dataclass
class Status:
    state: str = "running"            #: running | paused | fault
    fault: str = ""
    mode: str = "torque"              #: torque | trajectory | position
    watchdog_tripped: bool = False
    steps: int = 0
    events: list = field(default_factory=list)  #: messages to report once, drained by the node


class Simulator:
    def __init__(self, model: ChainModel, settings: SimSettings):
        self.model = model
        self.settings = settings
        N = model.layout.n_joints
        self.N = N
        for name in ("kp", "kd"):
            v = getattr(settings, name)
            if len(v) != N:
                raise ValueError(f"{name}: need {N} gains (one per joint), got {len(v)}")
        if settings.initial_positions and len(settings.initial_positions) != N:
            raise ValueError(f"initial_positions: need {N} values (one per joint), got "
                             f"{len(settings.initial_positions)}")
        if settings.timeout_action not in ("zero", "hold"):
            raise ValueError(f"timeout_action: must be 'zero' or 'hold', got {settings.timeout_action!r}")
        if settings.trajectory_mode not in ("exact", "servo"):
            raise ValueError(f"trajectory_mode: must be 'exact' or 'servo', got {settings.trajectory_mode!r}")
        self.stepper = GeneralizedAlpha(model, settings.dt, settings.rho_inf, settings.max_iterations,
                                        divergence_limit=settings.divergence_limit)
        self.kp = np.asarray(settings.kp, dtype=float)
        self.kd = np.asarray(settings.kd, dtype=float)
        self.reset()

    # ------------------------------------------------------------------
    def reset(self) -> None:
        m = self.model
        Q0 = np.zeros(m.n_dof)
        if self.settings.initial_positions:
            Q0[: self.N] = self.settings.initial_positions
        self.state: StepState = self.stepper.initial_state(Q0)
        self.status = Status()
        self.tau_cmd = np.zeros(self.N)
        self.last_command_time = 0.0
        self.trajectory: JointTrajectory | None = None
        self.pending = None
        self.setpoint: np.ndarray | None = None
        self.hold_position: np.ndarray | None = None
        self.outputs: Outputs = m.outputs(0.0, self.state.Q, self.state.Qd, self.state.Qdd)

    @property
    def t(self) -> float:
        return self.state.t

    # commands ---------------------------------------------------------
    def command_torque(self, tau: np.ndarray) -> None:
        """Joint torques (N,), N m, held until the next command (or the watchdog)."""
        self.tau_cmd = np.asarray(tau, dtype=float).copy()
        self.trajectory = self.pending = None
        self.setpoint = None
        self._commanded("torque")

    def command_position(self, theta: np.ndarray, tau_ff: np.ndarray | None = None) -> None:
        """Servo set-points θ (N,) rad, with optional feed-forward torques (N,) N m."""
        self.setpoint = np.asarray(theta, dtype=float).copy()
        self.tau_cmd = np.zeros(self.N) if tau_ff is None else np.asarray(tau_ff, dtype=float).copy()
        self.trajectory = self.pending = None
        self._commanded("position")

    def command_trajectory(self, t_start: float, times_rel, positions, velocities=None,
                           accelerations=None) -> None:
        """Follow waypoints from simulation time t_start (now if in the past), starting at the state then.

        Validated now (TrajectoryError names the fault); the trajectory in force
        is replaced when t_start arrives, as joint_trajectory_controller does.
        """
        th = self.state.Q[: self.N]
        from_waypoints(max(t_start, self.t), th, self.state.Qd[: self.N], times_rel, positions,
                       velocities, accelerations)  # validation only
        self.pending = (t_start, times_rel, positions, velocities, accelerations)
        self.last_command_time = self.t
        if t_start <= self.t:
            self._activate_pending()

    def _activate_pending(self) -> None:
        t_start, times_rel, positions, velocities, accelerations = self.pending
        self.pending = None
        st = self.state
        self.trajectory = from_waypoints(self.t, st.Q[: self.N], st.Qd[: self.N], times_rel, positions,
                                         velocities, accelerations)
        self.setpoint = None
        self._commanded("trajectory")

    def _commanded(self, mode: str) -> None:
        self.status.mode = mode
        self.last_command_time = self.t
        if self.status.watchdog_tripped:
            self.status.events.append("command received: watchdog cleared")
        self.status.watchdog_tripped = False
        self.hold_position = None

    # ------------------------------------------------------------------
    def _servo(self, theta_d, theta_d_dot, theta_d_ddot, tau_extra=None) -> Servo:
        """The servo toward (θ_d, θ̇_d), with rigid feed-forward for θ̈_d; solved implicitly by the stepper."""
        ff = np.zeros(self.N) if tau_extra is None else np.asarray(tau_extra, dtype=float)
        if self.settings.feedforward and theta_d_ddot is not None:
            ff = ff + self.rigid_feedforward(theta_d, theta_d_dot, theta_d_ddot)
        return Servo(np.asarray(theta_d, dtype=float), np.asarray(theta_d_dot, dtype=float), ff, self.kp, self.kd,
                     self.settings.effort_limit)

    def rigid_feedforward(self, th, thd, thdd) -> np.ndarray:
        """Joint torques of the undeformed chain for (θ, θ̇, θ̈): the M_θθ block at e = 0."""
        m = self.model
        Q = np.zeros(m.n_dof)
        Qd = np.zeros(m.n_dof)
        Q[: self.N], Qd[: self.N] = th, thd
        M, h = m.dynamics(Q, Qd)
        return M[: self.N, : self.N] @ thdd + h[: self.N]

    def update(self) -> Outputs | None:
        """Advance one step dt unless paused or faulted; returns the new outputs (None if not stepped)."""
        if self.status.state != "running":
            return None
        return self._advance()

    def single_step(self) -> Outputs | None:
        """One step while paused (lockstep); None if faulted."""
        if self.status.state == "fault":
            return None
        return self._advance()

    def _advance(self) -> Outputs | None:
        s = self.settings
        if self.pending is not None and self.pending[0] <= self.t + 1e-12:
            self._activate_pending()
        st = self.state
        t1 = st.t + s.dt
        motion = None
        tau = None
        servo = None
        traj = self.trajectory
        if traj is not None and s.trajectory_mode == "exact":
            motion = traj
        elif traj is not None:
            servo = self._servo(*traj(t1))
        elif self.setpoint is not None:
            servo = self._servo(self.setpoint, np.zeros(self.N), None, self.tau_cmd)
        else:
            timeout = s.command_timeout
            if (timeout > 0 and self.status.mode == "torque" and not self.status.watchdog_tripped
                    and t1 - self.last_command_time > timeout):
                self.status.watchdog_tripped = True
                self.status.events.append(
                    f"no command for {timeout:g} s: "
                    + ("zero torque" if s.timeout_action == "zero" else "holding position"))
                if s.timeout_action == "hold":
                    self.hold_position = st.Q[: self.N].copy()
            if self.status.watchdog_tripped and self.hold_position is not None:
                servo = self._servo(self.hold_position, np.zeros(self.N), None)
            elif self.status.watchdog_tripped:
                tau = np.zeros(self.N)
            else:
                tau = self.tau_cmd
        if tau is not None:
            tau = clamp_torque(tau, s.effort_limit)
        try:  # on a fault the stepper leaves st at the last valid state
            self.stepper.step(st, tau=tau, motion=motion, servo=servo)
        except SimulationFault as exc:
            self.status.state = "fault"
            self.status.fault = str(exc)
            self.status.events.append(f"fault: {exc}")
            return None
        self.status.steps += 1
        if self.stepper.last_outputs is not None:  # the compiled step computed them already
            self.outputs = self.model.outputs_from_buffer(st.t, st.Q, st.Qd, self.stepper.last_outputs)
        else:
            self.outputs = self.model.outputs(st.t, st.Q, st.Qd, st.Qdd)
        return self.outputs

    def pause(self, paused: bool) -> None:
        if self.status.state == "fault":
            return
        self.status.state = "paused" if paused else "running"
