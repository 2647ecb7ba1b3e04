"""Actuator models: what stands between a commanded torque (or voltage) and the torque at the joint.

Per joint, in the order a drive applies them::

    τ_cmd ──(effort_limit)──► current-mode drive ─┐
                                                  ├─► DC motor + gearbox ──► lag ──► + friction ──► τ at the joint
    V_cmd ──(voltage_limit)───────────────────────┘

DC motor with gearbox (on when ``torque_constant`` > 0), Quanser's SRV02 model:

    τ_m = η_g η_m K_g k_t (V − k_m K_g θ̇) / R_m          (N m at the output)

    R_m  armature resistance, Ω        k_t  torque constant, N m/A     k_m  back-EMF constant, V s/rad
    K_g  gear ratio (motor turns per joint turn)   η_m, η_g  motor and gear efficiencies
    θ̇    joint rate, rad/s             V    armature voltage, clamped to ±voltage_limit (0: no limit)

so the stall torque is η_g η_m K_g k_t V/R_m, the no-load speed V/(k_m K_g) and the back-EMF
k_m K_g θ̇. A voltage command drives it directly. A torque command goes through a current-mode
drive: the voltage that would give τ_cmd at the present rate, V = R_m τ_cmd/(η_g η_m K_g k_t) +
k_m K_g θ̇, clamped to ±voltage_limit, so torque commands work as before until the voltage
saturates (the motor's torque–speed line). The rotor inertia J_m reflected through the gear
(K_g² J_m on the joint, with the stator's rotation: ChainParams.rotors) is part of the model's
mass matrix, not of this module.

First-order lag (``torque_bandwidth`` f_c > 0, Hz): the delivered torque follows the drive's
torque with time constant 1/(2π f_c), discretised exactly over a step (it also stands for the
armature's L/R).

Coulomb friction at the output (``coulomb_friction`` τ_c, N m), with a breakaway peak at rest
(``static_friction`` τ_s ≥ τ_c, N m; 0: none) that falls to τ_c as the joint speeds up (the Stribeck
law, ``stribeck_velocity`` v_s, rad/s):

    τ_f = −sat(θ̇/ω_s) · (τ_c + (τ_s − τ_c) exp(−(θ̇/v_s)²))

linear within ±ω_s = ``coulomb_velocity``: a joint held by less than τ_s creeps at no more than ω_s·τ/τ_s
(a stuck hub, to within the zone); with τ_s unset the law is the Coulomb one alone. The stepper solves the
law at the end of each step, inside its implicit solve (integrators.JointFriction: the zone is a damper of
τ/ω_s there, stable however narrow), with its level τ_c + (τ_s − τ_c) exp(−(θ̇/v_s)²) from the step's start.
Viscous friction at the output is the link's ``joint_friction`` (in the model, implicit too).

The drive's torque is evaluated at the start of a step and held over it (a digital drive's zero-order
hold); the state is the lag's torque (N,).
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from .config import ConfigError
from .integrators import JointFriction, friction_level
from .parameters import check, param


@dataclass(frozen=True)
class ActuatorParams:
    """Every joint's drive; each field holds one value per joint. The defaults are an ideal torque source."""

    torque_bandwidth: tuple = param((0.0,), "first-order lag of the delivered torque (and the armature's L/R) "
                                            "(0: none)", "Hz", 0.0, 1e6)
    resistance: tuple = param((1.0,), "DC motor: armature resistance R_m", "Ω", 1e-6, 1e6)
    torque_constant: tuple = param((0.0,), "DC motor: torque constant k_t (0: no motor, an ideal torque source)",
                                   "N m/A", 0.0, 1e3)
    back_emf_constant: tuple = param((0.0,), "DC motor: back-EMF constant k_m", "V s/rad", 0.0, 1e3)
    gear_ratio: tuple = param((1.0,), "DC motor: gear ratio K_g, motor turns per joint turn", "", 1e-3, 1e5)
    motor_efficiency: tuple = param((1.0,), "DC motor: efficiency η_m", "", 1e-3, 1.0)
    gear_efficiency: tuple = param((1.0,), "DC motor: gearbox efficiency η_g", "", 1e-3, 1.0)
    rotor_inertia: tuple = param((0.0,), "rotor inertia J_m on the motor side (K_g² J_m at the joint, in the mass "
                                         "matrix)", "kg m²", 0.0, 1e3)
    voltage_limit: tuple = param((0.0,), "DC motor: |V| limit of the amplifier (0: none); torque commands saturate "
                                         "on it", "V", 0.0, 1e5)
    coulomb_friction: tuple = param((0.0,), "Coulomb friction at the joint (viscous: <link>.joint_friction)", "N m",
                                    0.0, 1e6)
    coulomb_velocity: tuple = param((0.01,), "half-width of the Coulomb law's linear zone: below the breakaway "
                                             "torque a joint creeps at most this fast", "rad/s", 1e-9, 1e3)
    static_friction: tuple = param((0.0,), "breakaway friction at rest, the Stribeck law's peak (≥ coulomb_friction; "
                                           "0: none, the Coulomb law alone)", "N m", 0.0, 1e6)
    stribeck_velocity: tuple = param((0.1,), "Stribeck velocity: the breakaway excess falls as exp(−(θ̇/v_s)²)",
                                     "rad/s", 1e-9, 1e3)

    @staticmethod
    def make(n_joints: int, **values) -> "ActuatorParams":
        """Drives of n_joints joints: a scalar value is repeated per joint, fields not given are the defaults."""
        out = {}
        for f in fields(ActuatorParams):
            v = values.pop(f.name, f.default[0])
            out[f.name] = tuple(float(x) for x in np.broadcast_to(np.asarray(v, dtype=float), (n_joints,)))
        if values:
            raise ConfigError(f"actuator.{sorted(values)[0]}: unknown actuator parameter")
        return ActuatorParams(**out)

    def motors(self) -> np.ndarray:
        return np.asarray(self.torque_constant) > 0

    @property
    def active(self) -> bool:
        return bool(any(self.torque_bandwidth) or any(self.torque_constant) or any(self.coulomb_friction)
                    or any(self.static_friction))

    @property
    def lag_free(self) -> bool:
        """No torque lag: torque sources or current-mode motors (torque commands) and friction, which the
        compiled loops step (kernel.advance: a lag's state is not in them)."""
        return not any(self.torque_bandwidth)

    def validated(self, n_joints: int, prefix: str = "actuator") -> "ActuatorParams":
        """ConfigError naming `<prefix>.<field>[k]` unless every field has n_joints valid values."""
        for f in fields(self):
            v = getattr(self, f.name)
            if len(v) != n_joints:
                raise ConfigError(f"{prefix}.{f.name}: need {n_joints} values (one per joint), got {len(v)}")
            for k, x in enumerate(v):
                check(f"{prefix}.{f.name}[{k}]", x, f.metadata["meta"])
        for k, (ts, tc) in enumerate(zip(self.static_friction, self.coulomb_friction)):
            if 0 < ts < tc:
                raise ConfigError(f"{prefix}.static_friction[{k}]: {ts:g} N m is below {prefix}.coulomb_friction[{k}] "
                                  f"= {tc:g} N m: the breakaway peak is at least the sliding level (or 0: none)")
        # the declared ranges keep R_m, K_g, the efficiencies (≤ 1) and ω_s > 0: a motor and the Coulomb
        # law are well defined wherever they are on
        return self


class Actuators:
    """The drives of every joint stepped every dt s: constant coefficients, and the lag's state (reset with
    the run)."""

    def __init__(self, params: ActuatorParams, dt: float):
        N = len(params.torque_constant)
        self.params = params.validated(N)
        self.N, self.dt = N, dt
        p = {f.name: np.asarray(getattr(params, f.name), dtype=float) for f in fields(params)}
        self.motor = params.motors()
        #: torque per volt at the output, N m/V (η_g η_m K_g k_t / R_m; 0 without a motor, as the compiled
        #: loops read it), and back-EMF damping, N m s/rad
        self.gain = np.where(self.motor, p["gear_efficiency"] * p["motor_efficiency"] * p["gear_ratio"]
                             * p["torque_constant"] / p["resistance"], 0.0)
        self.emf = p["back_emf_constant"] * p["gear_ratio"]  #: V per rad/s of the joint
        self.v_limit = np.where(p["voltage_limit"] > 0, p["voltage_limit"], np.inf)
        fc = p["torque_bandwidth"]
        self.lag = fc > 0
        self.lag_alpha = np.where(self.lag, -np.expm1(-2 * math.pi * fc * dt), 1.0)  # exact ZOH of the lag
        self.tau_c = p["coulomb_friction"]
        #: N m, the law's peak at rest (τ_c where no breakaway is set); rad/s, its Stribeck velocity
        self.tau_s = np.where(p["static_friction"] > 0, p["static_friction"], self.tau_c)
        self.v_s = p["stribeck_velocity"]
        self.omega_s = p["coulomb_velocity"]  #: rad/s, the law's linear zone
        self.active = params.active
        # per-step constants: which parts act, and the current-mode drive's torque per volt (1 without a motor)
        self.any_motor, self.any_lag, self.any_friction = bool(self.motor.any()), bool(self.lag.any()), \
            bool(self.tau_s.any())
        self.any_breakaway = bool(np.any(self.tau_s != self.tau_c))
        self.drive_gain = np.where(self.motor, self.gain, 1.0)
        self.reset()

    def reset(self) -> None:
        self.tau_lag = np.zeros(self.N)  #: N m, the lag's output (the torque delivered last step)

    def stall_torque(self, voltage) -> np.ndarray:
        """Output torque at rest for a voltage (N,), N m (motor joints; 0 elsewhere)."""
        return self.gain * np.clip(voltage, -self.v_limit, self.v_limit)

    def no_load_speed(self, voltage) -> np.ndarray:
        """Joint rate at which the motor gives no torque, rad/s: V/(k_m K_g)."""
        return np.clip(voltage, -self.v_limit, self.v_limit) / np.where(self.emf > 0, self.emf, np.nan)

    def drive_torque(self, theta_dot, tau_cmd=None, voltage=None) -> np.ndarray:
        """The drive's torque before lag and friction (N,), N m, for a torque or a voltage command."""
        if voltage is None:
            if not self.any_motor:
                return np.asarray(tau_cmd, dtype=float)
            voltage = tau_cmd / self.drive_gain + self.emf * theta_dot  # the current-mode drive's voltage
            tau_motor = self.gain * (np.clip(voltage, -self.v_limit, self.v_limit) - self.emf * theta_dot)
            return np.where(self.motor, tau_motor, tau_cmd)
        v = np.clip(voltage, -self.v_limit, self.v_limit)
        return np.where(self.motor, self.gain * (v - self.emf * theta_dot), 0.0)

    def friction(self, theta_dot) -> np.ndarray:
        """Friction torque at the output (N,), N m, at the joint rates theta_dot (zero where there is none): the
        module's law, with its level at those rates too."""
        return self.friction_over_step(theta_dot).torque(theta_dot) if self.any_friction else np.zeros(self.N)

    def friction_over_step(self, theta_dot) -> JointFriction | None:
        """The friction law for the coming step from the joint rates at its start (N,) rad/s: its level there
        (the Stribeck term's), its sat(θ̇/ω_s) left to the stepper's end of step. None where no joint has any."""
        if not self.any_friction:
            return None
        level = self.tau_c if not self.any_breakaway else friction_level(theta_dot, self.tau_c, self.tau_s, self.v_s)
        return JointFriction(level, self.omega_s)

    def torque(self, theta_dot, tau_cmd=None, voltage=None) -> np.ndarray:
        """The drive's torque at the joint (N,), N m, held over the coming step, before friction
        (:meth:`friction_over_step`, the stepper's); advances the lag."""
        tau = self.drive_torque(theta_dot, tau_cmd, voltage)
        if self.any_lag:
            self.tau_lag = self.tau_lag + self.lag_alpha * (tau - self.tau_lag)
            tau = np.where(self.lag, self.tau_lag, tau)
        return tau
