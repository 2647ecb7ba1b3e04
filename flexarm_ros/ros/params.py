"""Every ROS parameter of the `sim` node, declared once: type, default, range, description.

The table :data:`SIM_PARAMETERS` is the single source: the node declares from
it, `python -m flexarm_ros.ros.params` prints the README's parameter table
from it. Link parameters are declared per link name listed in ``links``
(``link1.length`` …), defaulting to the paper's thin arm.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from ..core.actuators import ActuatorParams
from ..core.config import LINK_FIELDS, ChainParams, ConfigError, LinkParams, chain_from_mapping
from ..core.sensors import NOISE_FIELDS, NOISE_TYPES, PER_JOINT, SENSORS, NoiseParams, check_noise
from ..core.simulator import SimSettings


@dataclass(frozen=True)
class Spec:
    name: str
    default: Any
    description: str
    low: float | None = None
    high: float | None = None
    read_only: bool = True
    choices: tuple[str, ...] = ()
    per_joint: bool = False  #: array with one value per joint; default repeated


#: The paper's thin arm (Zohoor & Kakavand 2013, after Liu & Hong 2003).
THIN_LINKS = (
    LinkParams(length=8.0, area=3.84e-4, inertia=1.5e-7),
    LinkParams(length=8.0, area=7.3e-5, inertia=8.218e-9),
)

LINK_SPECS = {
    "length": Spec("length", 8.0, "link length L, m", 1e-4, 1e3),
    "density": Spec("density", 2766.7, "material density ρ, kg/m³", 1.0, 1e5),
    "area": Spec("area", 3.84e-4, "cross-section area A, m²", 1e-12, 10.0),
    "inertia": Spec("inertia", 1.5e-7, "second moment of area I, m⁴", 1e-24, 10.0),
    "youngs_modulus": Spec("youngs_modulus", 68.952e9, "Young's modulus E, Pa", 1e3, 1e13),
    "poisson_ratio": Spec("poisson_ratio", 0.33, "Poisson's ratio ν (G = E/(2(1+ν)))", -0.999, 0.5),
    "shear_factor": Spec("shear_factor", 5.0 / 6.0, "Timoshenko shear factor μ", 1e-3, 1.0),
    "theory": Spec("theory", "euler_bernoulli", "beam theory", choices=("euler_bernoulli", "timoshenko")),
    "modes": Spec("modes", 2, "Galerkin shapes per field (s, v, ψ); the paper uses 3 with basis eigen", 1, 12),
    "basis": Spec("basis", "eigen+static", "bending basis: eigenfunctions + static tip-force/moment shapes "
                  "(converged at 2 modes), or the paper's eigenfunctions alone", choices=("eigen+static", "eigen")),
    "rotary_inertia": Spec("rotary_inertia", "complete", "Timoshenko rotary inertia ρI(ω+ψ̇)² or the paper's ρIψ̇²",
                           choices=("complete", "paper")),
    "damping_ratio": Spec("damping_ratio", 0.0, "modal damping ratio of every clamped-link mode", 0.0, 1.0),
    "hub_mass": Spec("hub_mass", 0.0, "motor mass at the link root, kg", 0.0, 1e4),
    "hub_inertia": Spec("hub_inertia", 0.0, "rotor inertia at the joint, kg m²", 0.0, 1e4),
    "tip_inertia": Spec("tip_inertia", 0.0, "rotary inertia at the link tip (the next motor's stator), kg m²",
                        0.0, 1e4),
    "joint_friction": Spec("joint_friction", 0.0, "viscous joint friction, N m s/rad", 0.0, 1e6),
}
assert set(LINK_SPECS) == set(LINK_FIELDS)

SIM_PARAMETERS = (
    Spec("links", ["link1", "link2"], "names of the links, base to tip; each has its own <name>.* parameters"),
    Spec("stiffening", True, "stretch/foreshortening (geometric stiffening) model; false: conventional u = s"),
    Spec("gravity", 0.0, "gravity along −Y of the world frame, m/s² (0: horizontal plane)", 0.0, 100.0),
    Spec("payload_mass", 0.0, "point mass at the tip of the last link, kg", 0.0, 1e4),
    Spec("payload_inertia", 0.0, "rotary inertia of the payload, kg m²", 0.0, 1e4),
    Spec("joint_names", ["joint1", "joint2"], "joint names, one per link, base to tip"),
    Spec("initial_positions", 0.0, "joint angles at start and after reset, rad", -1e3, 1e3, per_joint=True),
    Spec("dt", 0.001, "integration step, s", 1e-6, 0.1),
    Spec("rho_inf", 0.8, "generalised-α spectral radius at infinite frequency (1: no numerical damping)", 0.0, 1.0),
    Spec("max_iterations", 4, "Newton iterations per step (bounds the cost of a step)", 1, 50),
    Spec("publish_rate", 1000.0, "rate of /joint_states and /clock, Hz of simulation time", 1.0, 1e5),
    Spec("sensor_rate", 100.0, "rate of the tip-deflection, root-wrench, end-effector, acceleration and "
         "deflection-joint topics, Hz of simulation time", 1.0, 1e5),
    Spec("marker_rate", 30.0, "rate of the RViz markers, Hz of simulation time (0: off)", 0.0, 1000.0),
    Spec("diagnostics_rate", 1.0, "rate of /diagnostics, Hz of wall time", 0.1, 100.0),
    Spec("real_time_factor", 1.0, "simulated s per wall s; 0: as fast as possible", 0.0, 1000.0),
    Spec("thread_priority", 0, "SCHED_FIFO priority of the stepping thread in real time, as ros2_control's "
         "controller_manager (needs CAP_SYS_NICE or an rtprio limit; refused: a warning, normal scheduling); "
         "0: normal scheduling", 0, 99),
    Spec("lockstep", False, "wait for the controller instead of the wall clock: after each wait point's state "
         "the sim steps only when a command answers it (see docs/lockstep.md); real_time_factor is then unused"),
    Spec("lockstep_period", 0.0, "lockstep: s of simulation time between wait points, a whole multiple of "
         "1/publish_rate (0: every /joint_states sample); set it to a slower controller's period", 0.0, 10.0),
    Spec("lockstep_timeout", 1.0, "lockstep: s of wall time to wait for an answer before lockstep_timeout_action",
         1e-3, 3600.0),
    Spec("lockstep_timeout_action", "hold", "lockstep: on a timeout hold the last command, apply zero torque, or "
         "pause", choices=("hold", "zero", "pause")),
    Spec("command_delay_steps", 0, "lockstep: apply each answer this many steps after the state it answers "
         "(a deterministic loop delay of command_delay_steps·dt)", 0, 100000),
    Spec("end_time", 0.0, "pause when the simulation time reaches this, s (0: run on)", 0.0, 1e9),
    Spec("disturbance", [], "torque pulses at the joints for controller tests, groups of 2 + N values: t_start s, "
         "t_end s, then one torque per joint, N m, added while t_start ≤ t < t_end (unset: none)"),
    Spec("publish_clock", True, "publish /clock (rosgraph_msgs/Clock) with the simulation time"),
    Spec("start_paused", False, "start paused (step with ~/step, resume with ~/pause false)"),
    Spec("command_timeout", 0.5, "watchdog: s of simulation time without a torque command (0: off)", 0.0, 1e6,
         read_only=False),
    Spec("timeout_action", "zero", "watchdog action: zero torque or hold position", choices=("zero", "hold"),
         read_only=False),
    Spec("trajectory_mode", "exact", "follow trajectories exactly (prescribed motion) or through the servo",
         choices=("exact", "servo"), read_only=False),
    Spec("servo_kp", 2000.0, "servo proportional gains, N m/rad", 0.0, 1e7, read_only=False, per_joint=True),
    Spec("servo_kd", 400.0, "servo derivative gains, N m s/rad", 0.0, 1e6, read_only=False, per_joint=True),
    Spec("servo_feedforward", True, "add the rigid-body inverse-dynamics torque to the servo", read_only=False),
    Spec("effort_limit", 0.0, "|τ| limit per joint, N m (0: none); clamps torque commands and the servo", 0.0, 1e9,
         read_only=False, per_joint=True),
    Spec("frame_id", "world", "frame of the pose, acceleration and markers; root link of the robot description"),
    Spec("description_segments", 10, "rigid segments per flexible link in the robot description (URDF) and on "
         "~/deflection_joint_states", 1, 200),
    Spec("divergence_limit", 0.5, "a tip deflection above this fraction of the link length is a fault", 1e-3, 10.0),
)

#: sensors.<sensor>.<field>: SDF <noise> names (sensors.py has the formulas)
NOISE_DOC = {
    "type": "none (exact), gaussian (noise, bias, drift) or gaussian_quantized (and rounded to precision), as "
            "SDF's <noise type>; latency_steps and counts_per_revolution act whatever the type",
    "mean": "mean of the white noise, {unit}",
    "stddev": "standard deviation of the white noise, {unit}",
    "bias_mean": "mean of the constant bias drawn per run, {unit}",
    "bias_stddev": "standard deviation of the constant bias drawn per run, {unit}",
    "dynamic_bias_stddev": "intensity σ_b of the bias drift (Gauss–Markov; Var grows as σ_b² t, settles at "
                           "σ_b² τ/2), {unit}/√s",
    "dynamic_bias_correlation_time": "correlation time τ of the bias drift, s (0: no drift)",
    "precision": "quantisation step (type gaussian_quantized), {unit} (0: none)",
    "counts_per_revolution": "encoder resolution: readings in whole counts of 2π/counts rad (0: exact)",
    "latency_steps": "the reading describes the state this many integration steps before its stamp",
}


def sensor_specs() -> tuple:
    out = []
    for name, (channels, unit) in SENSORS.items():
        per = name in PER_JOINT
        for f in ("type",) + NOISE_FIELDS + ("latency_steps",):
            if f == "counts_per_revolution" and name != "joint_position":
                continue
            full = f"sensors.{name}.{f}"
            doc = f"{name} ({channels}): " + NOISE_DOC[f].format(unit=unit)
            if f == "type":
                out.append(Spec(full, "none", doc, choices=NOISE_TYPES))
            elif f == "latency_steps":
                out.append(Spec(full, 0, doc, 0, 100000))
            else:
                low = -1e9 if f in ("mean", "bias_mean") else 0.0
                out.append(Spec(full, 0.0, doc, low, 1e9, per_joint=per))
    return tuple(out)


ACTUATOR_DOC = {
    "torque_bandwidth": ("first-order lag of the delivered torque (and the armature's L/R), Hz (0: none)", 0.0, 1e6),
    "resistance": ("DC motor: armature resistance R_m, Ω", 1e-6, 1e6),
    "torque_constant": ("DC motor: torque constant k_t, N m/A (0: no motor, an ideal torque source)", 0.0, 1e3),
    "back_emf_constant": ("DC motor: back-EMF constant k_m, V s/rad", 0.0, 1e3),
    "gear_ratio": ("DC motor: gear ratio K_g, motor turns per joint turn", 1e-3, 1e5),
    "motor_efficiency": ("DC motor: efficiency η_m", 1e-3, 1.0),
    "gear_efficiency": ("DC motor: gearbox efficiency η_g", 1e-3, 1.0),
    "rotor_inertia": ("rotor inertia J_m on the motor side, kg m² (K_g² J_m at the joint, in the mass matrix)",
                      0.0, 1e3),
    "voltage_limit": ("DC motor: |V| limit of the amplifier, V (0: none); torque commands saturate on it", 0.0, 1e5),
    "coulomb_friction": ("Coulomb friction at the joint, N m (viscous: <link>.joint_friction)", 0.0, 1e6),
    "coulomb_velocity": ("width of the Coulomb law's linear zone, rad/s (raised, with a warning, to what the step "
                         "needs)", 1e-9, 1e3),
}
ACTUATOR_SPECS = tuple(Spec(f"actuator.{f}", ActuatorParams.__dataclass_fields__[f].default[0], doc, lo, hi,
                            per_joint=True) for f, (doc, lo, hi) in ACTUATOR_DOC.items())
assert {s.name[len("actuator."):] for s in ACTUATOR_SPECS} == set(ActuatorParams.__dataclass_fields__)

SIM_PARAMETERS = SIM_PARAMETERS + (
    Spec("action_monitor_rate", 20.0, "FollowJointTrajectory: feedback and goal-status rate, Hz of wall time "
         "(JTC's action_monitor_rate)", 0.1, 1000.0),
    Spec("allow_partial_joints_goal", False, "FollowJointTrajectory: accept goals naming some joints only (the "
         "others hold their position)"),
    Spec("allow_nonzero_velocity_at_trajectory_end", False, "FollowJointTrajectory: accept a last point that is "
         "not at rest"),
    Spec("constraints.trajectory", 0.0, "FollowJointTrajectory: default path position tolerance per joint, rad "
         "(0: not enforced; a goal's path_tolerance overrides it)", 0.0, 1e3, per_joint=True),
    Spec("constraints.goal", 0.0, "FollowJointTrajectory: default goal position tolerance per joint, rad (0: not "
         "enforced)", 0.0, 1e3, per_joint=True),
    Spec("constraints.stopped_velocity_tolerance", 0.01, "FollowJointTrajectory: joint speed below which the arm "
         "counts as stopped at the goal, rad/s (JTC's default 0.01; the tip may still vibrate)", 0.0, 1e3),
    Spec("constraints.goal_time", 0.0, "FollowJointTrajectory: default time past the end to meet the goal "
         "tolerances, s (0: wait for ever)", 0.0, 1e6),
    Spec("seed", 0, "seed of the sensor models' random streams (the same seed: the same readings; in lockstep "
         "bit for bit)", 0, 2 ** 31 - 1),
    Spec("publish_ground_truth", True, "while any sensor model is on, publish the exact values too, under "
         "~/ground_truth/ (joint_states, <link>/tip_deflection, <link>/root_wrench, end_effector_pose, "
         "tip_acceleration)"),
) + ACTUATOR_SPECS + sensor_specs()
SPEC = {s.name: s for s in SIM_PARAMETERS}


def check_value(spec: Spec, value: Any, n_joints: int) -> None:
    """ConfigError naming the parameter unless value fits its declaration (length, finiteness, range, choice).

    rclpy enforces the type and the range of scalars it declares, but neither a NaN nor the range of
    the elements of an array; this is the one check used at start-up and for every run-time set.
    """
    name = spec.name
    if spec.choices and value not in spec.choices:
        raise ConfigError(f"{name}: must be one of {', '.join(spec.choices)}, got {value!r}")
    if spec.per_joint:
        vals = list(value)
        if len(vals) != n_joints:
            raise ConfigError(f"{name}: need {n_joints} values (one per joint), got {len(vals)}")
    elif isinstance(spec.default, float) and not isinstance(value, bool):
        vals = [value]
    else:
        return
    for k, v in enumerate(vals):
        where = f"{name}[{k}]" if spec.per_joint else name
        if not math.isfinite(v):
            raise ConfigError(f"{where}: must be finite, got {v!r}")
        if spec.low is not None and not spec.low <= v <= spec.high:
            raise ConfigError(f"{where}: must be in [{spec.low:g}, {spec.high:g}], got {v!r}")


def default_link(index: int) -> LinkParams:
    return THIN_LINKS[min(index, len(THIN_LINKS) - 1)]


def build_configuration(values: dict[str, Any]) -> tuple[ChainParams, SimSettings, dict[str, Any]]:
    """(ChainParams, SimSettings, node-level settings) from flat parameter values; ConfigError names the field."""
    links = list(values["links"])
    data: dict[str, Any] = {"links": links}
    for k in ("stiffening", "gravity", "payload_mass", "payload_inertia", "actuator.rotor_inertia",
              "actuator.gear_ratio"):
        data[k] = values[k]
    for name in links:
        data[name] = {f: values[f"{name}.{f}"] for f in LINK_FIELDS}
    chain = chain_from_mapping(data)
    N = len(links)
    names = list(values["joint_names"])
    if len(names) != N:
        raise ConfigError(f"joint_names: need {N} names (one per link), got {len(names)}")
    if len(set(names)) != N or not all(names):
        raise ConfigError(f"joint_names: names must be unique and non-empty, got {names}")
    for s in SIM_PARAMETERS:
        check_value(s, values[s.name], N)
    dt = values["dt"]
    every = {"joint_states": steps_per(values, "publish_rate", dt), "sensors": steps_per(values, "sensor_rate", dt),
             "markers": max(1, round(1.0 / (values["marker_rate"] * dt))) if values["marker_rate"] > 0 else 0}
    settings = SimSettings(dt=dt, rho_inf=values["rho_inf"], max_iterations=values["max_iterations"],
                           initial_positions=tuple(values["initial_positions"]),
                           command_timeout=values["command_timeout"], timeout_action=values["timeout_action"],
                           trajectory_mode=values["trajectory_mode"], kp=tuple(values["servo_kp"]),
                           kd=tuple(values["servo_kd"]), feedforward=values["servo_feedforward"],
                           effort_limit=tuple(values["effort_limit"]), divergence_limit=values["divergence_limit"],
                           disturbance=disturbance_pulses(values.get("disturbance") or [], N),
                           actuators=ActuatorParams(**{f: tuple(float(x) for x in values[f"actuator.{f}"])
                                                       for f in ActuatorParams.__dataclass_fields__}).validated(N),
                           sensors=sensor_models(values, N), seed=values["seed"],
                           sensor_every={name: every["joint_states"] if name in ("joint_position", "joint_velocity")
                                         else every["sensors"] for name in SENSORS})
    every["lockstep"] = every["joint_states"]
    if values["lockstep_period"] > 0:
        period = values["lockstep_period"]
        every["lockstep"] = n = round(period / dt)
        if n < 1 or abs(n * dt - period) > 1e-6 * period:
            raise ConfigError(f"lockstep_period: {period:g} s must be a whole multiple of dt = {dt:g} s")
        if n % every["joint_states"]:
            raise ConfigError(f"lockstep_period: {values['lockstep_period']:g} s must be a whole multiple of "
                              f"1/publish_rate = {every['joint_states'] * dt:g} s (a wait point publishes the state)")
    node = {"joint_names": names, "every": every,
            **{k: values[k] for k in ("publish_rate", "sensor_rate", "marker_rate", "diagnostics_rate",
                                      "real_time_factor", "thread_priority", "publish_clock", "start_paused",
                                      "frame_id", "lockstep", "lockstep_timeout", "lockstep_timeout_action",
                                      "command_delay_steps", "end_time", "publish_ground_truth", "action_monitor_rate",
                                      "allow_partial_joints_goal", "allow_nonzero_velocity_at_trajectory_end",
                                      "constraints.trajectory", "constraints.goal",
                                      "constraints.stopped_velocity_tolerance", "constraints.goal_time")}}
    return chain, settings, node


def sensor_models(values: dict[str, Any], n_joints: int) -> dict:
    """{sensor: NoiseParams} of the active sensor models; ConfigError names `sensors.<sensor>.<field>`."""
    out = {}
    for name in SENSORS:
        def get(f):
            v = values.get(f"sensors.{name}.{f}", 0.0)
            return tuple(float(x) for x in v) if name in PER_JOINT else (float(v),)

        fields = {f: get(f) for f in NOISE_FIELDS if f != "counts_per_revolution" or name == "joint_position"}
        if name != "joint_position":
            fields["counts_per_revolution"] = (0.0,) * len(fields["mean"])
        p = check_noise(name, NoiseParams(type=values[f"sensors.{name}.type"],
                                          latency_steps=values[f"sensors.{name}.latency_steps"], **fields), n_joints)
        if p.active:
            out[name] = p
    return out


def disturbance_pulses(flat, n_joints: int) -> tuple:
    """((t_start, t_end, (τ…)), …) from the flat parameter [t_start, t_end, τ_1 … τ_N, …]; ConfigError names the pulse."""
    flat = [float(x) for x in flat]
    group = 2 + n_joints
    if len(flat) % group:
        raise ConfigError(f"disturbance: {len(flat)} values is not a whole number of pulses of {group} "
                          f"(t_start, t_end and {n_joints} torques)")
    out = []
    for k in range(0, len(flat), group):
        a, b, *tau = flat[k:k + group]
        if not all(math.isfinite(x) for x in flat[k:k + group]) or not 0 <= a < b:
            raise ConfigError(f"disturbance[{k // group}]: need finite values and 0 <= t_start < t_end, "
                              f"got {flat[k:k + group]}")
        out.append((a, b, tuple(tau)))
    return tuple(out)


def steps_per(values: dict, name: str, dt: float) -> int:
    """Steps between publications at rate values[name] (Hz); ConfigError unless 1/rate is a multiple of dt."""
    rate = values[name]
    n = round(1.0 / (rate * dt))
    if n < 1 or abs(n * dt * rate - 1.0) > 1e-6:
        raise ConfigError(f"{name}: 1/{name} = {1 / rate:g} s must be a whole multiple of dt = {dt:g} s")
    return n


def values_from_file(path: str | None, overrides: dict[str, Any] | None = None) -> dict[str, Any]:
    """Every parameter value the node would run with for a --params-file (and -p overrides): flat names.

    Used by `describe`, so that the robot description is built from exactly the configuration the
    node runs; ConfigError names an unknown key.
    """
    from ..core.config import parameters_from_yaml

    given: dict[str, Any] = {}
    if path:
        given.update(flat_parameters(parameters_from_yaml(path)))
    given.update(overrides or {})
    links = list(given.get("links", SPEC["links"].default))
    N = len(links)
    values: dict[str, Any] = {"links": links}
    for i, name in enumerate(links):
        base = default_link(i)
        for f in LINK_SPECS:
            values[f"{name}.{f}"] = given.pop(f"{name}.{f}", getattr(base, f))
    given.pop("links", None)
    for s in SIM_PARAMETERS:
        if s.name == "links":
            continue
        default = ([float(s.default)] * N if s.per_joint else
                   [f"joint{i + 1}" for i in range(N)] if s.name == "joint_names" else s.default)
        values[s.name] = given.pop(s.name, default)
    given.pop("use_sim_time", None)
    if given:
        raise ConfigError(f"{sorted(given)[0]}: unknown parameter")
    return values


def flat_parameters(tree: dict, prefix: str = "") -> dict[str, Any]:
    """Nested parameter blocks (link1: {length: …}, sensors: {joint_position: {stddev: …}}) as dotted names,
    as ROS reads a parameter file."""
    out: dict[str, Any] = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            out.update(flat_parameters(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def markdown_table() -> str:
    rows = ["| parameter | type | default | range / choices | read-only | description |",
            "|---|---|---|---|---|---|"]

    def row(name, s):
        rng = " / ".join(s.choices) if s.choices else (f"[{s.low:g}, {s.high:g}]" if s.low is not None else "")
        default = s.default if not s.per_joint else f"{s.default} per joint"
        rows.append(f"| `{name}` | {type(s.default).__name__}{'[]' if s.per_joint or isinstance(s.default, list) else ''} "
                    f"| `{default}` | {rng} | {'yes' if s.read_only else 'no'} | {s.description} |")

    for s in SIM_PARAMETERS:
        if not s.name.startswith("sensors."):
            row(s.name, s)
    for f, s in LINK_SPECS.items():
        row(f"<link>.{f}", s)
    rows += ["", "Sensor models (off by default), `sensors.<sensor>.<field>` for each sensor: "
             + "; ".join(f"`{n}` ({c}, {u})" for n, (c, u) in SENSORS.items())
             + f". The {', '.join(PER_JOINT)} fields take one value per joint, the others one value.", "",
             "| field | type | default | range / choices | description |", "|---|---|---|---|---|"]
    for f in ("type",) + NOISE_FIELDS + ("latency_steps",):
        s = SPEC[f"sensors.joint_position.{f}"]
        rng = " / ".join(s.choices) if s.choices else f"[{s.low:g}, {s.high:g}]"
        rows.append(f"| `{f}` | {type(s.default).__name__} | `{s.default}` | {rng} | "
                    f"{NOISE_DOC[f].format(unit='sensor unit')}{' (joint_position only)' if f == 'counts_per_revolution' else ''} |")
    return "\n".join(rows)


if __name__ == "__main__":
    print(markdown_table())
