"""The arm: every parameter a parameter file can set, one grammar of their names, one builder.

    arm = build_arm("config/quanser_2dof_serial_flexible_link.yaml", {"actuator.coulomb_friction[0]": 0.5})
    arm.chain, arm.settings, arm.model, arm.host["every"], arm.simulator()

Every tool builds its arm here and nowhere else: the sim node (from its declared parameters, through
:meth:`Arm.from_values`), offline, linearize, frequencies, describe, the sweeps, the gym, identify and its
replays, the LQG design. So a name means one thing everywhere: the names are the node's parameters,

    payload_mass  dt  servo_kp  publish_rate          top level (the arm's, the simulator's, the node's)
    link1.root_stiffness                            a link's field, per name in ``links``
    actuator.coulomb_friction                       a drive value, one per joint
    sensors.root_wrench.scale_factor                a sensor model's field (one per joint, or one)

and NAME[k] sets entry k of a list (``actuator.coulomb_friction[1]``, ``link2.damping_ratios[0]``); a
scalar given for a per-joint name is every joint's value. One message for a bad name or value: a
ConfigError that starts with the name.

The table :data:`SIM_PARAMETERS` is what the node declares, `sim --help` and `python -m flexarm_ros.core.arm`
print (and scripts/readme_tables.py puts in docs/parameters.md). The arm's, the simulator's and the drives' entries
are derived from the core records' declarations (core.parameters: default, unit, range, description written
once, beside the field); the node's own (rates, lockstep, the action) are written here. Link parameters are
declared per link name listed in ``links``, defaulting per link to the paper's thin arm
(core.config.default_link).
"""
from __future__ import annotations

import math
import re
from dataclasses import dataclass, replace
from functools import cached_property
from pathlib import Path
from typing import Any

from .actuators import ActuatorParams
from .config import LINK_FIELDS, ChainParams, ConfigError, LinkParams, default_link
from .parameters import Meta, declared, metas
from .sensors import NOISE_FIELDS, PER_JOINT, SENSORS, NoiseParams, check_noise
from .simulator import SimSettings, Simulator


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


def from_meta(name: str, m: Meta, default: Any, read_only: bool = True) -> Spec:
    """The ROS declaration of a core record's field (core.parameters): the one definition, derived."""
    if default == () and m.per_joint is None:  # a list of any length (link.damping_ratios), empty by default
        return Spec(name, [], m.text(), m.low, m.high, read_only, m.choices, False)
    per_joint = isinstance(default, tuple)
    if per_joint:
        default = m.per_joint if m.per_joint is not None else default[0]
    return Spec(name, default, m.text(), m.low, m.high, read_only, m.choices, per_joint)


#: <link>.<field>: LinkParams' declarations (the default shown is the first link's; default_link(i) per link)
LINK_SPECS = {f: from_meta(f, m, getattr(default_link(0), f)) for f, m in metas(LinkParams).items()}
assert set(LINK_SPECS) == set(LINK_FIELDS)

#: sim parameter name → SimSettings field: the one map for start-up (build_configuration) and for run-time
#: changes (SimNode, through Simulator.set_setting); a setting in Simulator.RUNTIME_SETTINGS can change at run time
SETTING_OF = {"initial_positions": "initial_positions", "dt": "dt", "rho_inf": "rho_inf",
              "max_iterations": "max_iterations", "command_timeout": "command_timeout",
              "timeout_action": "timeout_action", "trajectory_mode": "trajectory_mode", "servo_kp": "kp",
              "servo_kd": "kd", "servo_feedforward": "feedforward", "effort_limit": "effort_limit",
              "divergence_limit": "divergence_limit", "seed": "seed"}
_SETTINGS = declared(SimSettings)
SETTING_SPECS = {n: from_meta(n, *_SETTINGS[f], read_only=f not in Simulator.RUNTIME_SETTINGS)
                 for n, f in SETTING_OF.items()}
CHAIN_SPECS = {f: from_meta(f, m, default) for f, (m, default) in declared(ChainParams).items()}
ACTUATOR_SPECS = tuple(from_meta(f"actuator.{f}", m, default) for f, (m, default) in declared(ActuatorParams).items())
assert {s.name[len("actuator."):] for s in ACTUATOR_SPECS} == set(ActuatorParams.__dataclass_fields__)

#: sensors.<sensor>.<field>: NoiseParams' declarations (SDF <noise> names; core/sensors.py has the formulas),
#: "{unit}" in a description is the sensor's unit
NOISE_DOC = {f: m.description for f, m in metas(NoiseParams).items()}


#: fields of one sensor only
ONLY = {"counts_per_revolution": "joint_position", "derivative_of_position": "joint_velocity"}


def sensor_specs() -> tuple:
    out = []
    noise = declared(NoiseParams)
    for name, (channels, unit) in SENSORS.items():
        per = name in PER_JOINT
        for f in ("type",) + NOISE_FIELDS + ("latency_steps", "derivative_of_position"):
            if ONLY.get(f, name) != name:
                continue
            m, default = noise[f]
            out.append(Spec(f"sensors.{name}.{f}", default[0] if isinstance(default, tuple) else default,
                            f"{name} ({channels}): " + m.description.format(unit=unit), m.low, m.high,
                            choices=m.choices, per_joint=per and isinstance(default, tuple)))
    return tuple(out)


#: every parameter of the node: the arm's (ChainParams), the simulator's (SimSettings), the drives'
#: (ActuatorParams) and the sensors' (NoiseParams) derived from the core's declarations, the node's own here
SIM_PARAMETERS = (
    Spec("links", ["link1", "link2"], "names of the links, base to tip; each has its own <name>.* parameters"),
    *CHAIN_SPECS.values(),
    Spec("joint_names", ["joint1", "joint2"], "joint names, one per link, base to tip"),
    *SETTING_SPECS.values(),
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
    Spec("frame_id", "world", "frame of the pose, acceleration and markers; root link of the robot description"),
    Spec("description_segments", 10, "rigid segments per flexible link in the robot description (URDF) and on "
         "~/deflection_joint_states", 1, 200),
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
    Spec("publish_ground_truth", True, "while any sensor model is on, publish the exact values too, under "
         "~/ground_truth/ (joint_states, <link>/tip_deflection, <link>/root_wrench, end_effector_pose, "
         "tip_acceleration)"),
) + ACTUATOR_SPECS + sensor_specs()
SPEC = {s.name: s for s in SIM_PARAMETERS}
#: the node's own values (rates, lockstep, frames, the action's defaults): neither the arm's nor the simulator's
HOST_PARAMETERS = tuple(s.name for s in SIM_PARAMETERS if s.name not in CHAIN_SPECS and s.name not in SETTING_OF
                        and s.name not in ("links", "joint_names", "disturbance")
                        and not s.name.startswith(("actuator.", "sensors.")))


def check_value(spec: Spec, value: Any, n_joints: int) -> None:
    """ConfigError naming the parameter unless value fits its declaration (length, finiteness, range, choice).

    rclpy enforces the type and the range of scalars it declares, but neither a NaN nor the range of
    the elements of an array; this is the one check used at start-up and for every run-time set.
    """
    name = spec.name
    if spec.choices and value not in spec.choices:
        raise ConfigError(f"{name}: must be one of {', '.join(spec.choices)}, got {value!r}")
    if spec.per_joint:
        if isinstance(value, str) or not hasattr(value, "__len__"):  # a scalar (rclpy gives arrays as array('d'))
            raise ConfigError(f"{name}: need {n_joints} values (one per joint), got {value!r}")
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


def build_configuration(values: dict[str, Any]) -> tuple[ChainParams, SimSettings, dict[str, Any]]:
    """(ChainParams, SimSettings, node-level settings) from flat parameter values; ConfigError names the field."""
    links = list(values["links"])
    chain = ChainParams(links=tuple(_link(values, name) for name in links), rotors=_rotors(values, len(links)),
                        **{k: values[k] for k in CHAIN_SPECS}).validated()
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
    settings = SimSettings(**{f: tuple(values[n]) if SETTING_SPECS[n].per_joint else values[n]
                              for n, f in SETTING_OF.items()},
                           disturbance=disturbance_pulses(values.get("disturbance") or [], N),
                           actuators=ActuatorParams(**{f: tuple(float(x) for x in values[f"actuator.{f}"])
                                                       for f in ActuatorParams.__dataclass_fields__}).validated(N),
                           sensors=sensor_models(values, N),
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
    node = {"joint_names": names, "every": every, **{n: values[n] for n in HOST_PARAMETERS}}
    return chain, settings, node


def _link(values: dict, name: str) -> LinkParams:
    """Link `name`'s LinkParams from its `<name>.<field>` values, validated (ConfigError names `<name>.<field>`)."""
    raw = {f: values[f"{name}.{f}"] for f in LINK_FIELDS}
    ratios = raw["damping_ratios"]  # a YAML or ROS list (None: a ROS array left unset)
    if ratios is not None and not isinstance(ratios, (list, tuple)):
        raise ConfigError(f"{name}.damping_ratios: must be a list of ratios, got {ratios!r}")
    raw["damping_ratios"] = tuple(ratios or ())
    return LinkParams(**raw).validated(name)


def _rotors(values: dict, n_joints: int) -> tuple:
    """((J_m, K_g), …) of the motors' geared rotors (actuator.rotor_inertia, actuator.gear_ratio); () when none
    has a rotor inertia (ChainParams.rotors)."""
    for name in ("actuator.rotor_inertia", "actuator.gear_ratio"):
        check_value(SPEC[name], values[name], n_joints)
    Jm, Kg = values["actuator.rotor_inertia"], values["actuator.gear_ratio"]
    return tuple((float(j), float(k)) for j, k in zip(Jm, Kg)) if any(Jm) else ()


def load_yaml(path: str) -> ChainParams:
    """The chain (ChainParams) of a parameter file: build_arm(path).chain."""
    return build_arm(path).chain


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
                                          latency_steps=values[f"sensors.{name}.latency_steps"],
                                          derivative_of_position=values.get(f"sensors.{name}.derivative_of_position",
                                                                            False), **fields), n_joints)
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


# ----------------------------------------------------------------------------------------------------------
# One grammar of names, one builder: every tool's arm
# ----------------------------------------------------------------------------------------------------------

#: NAME[k]: entry k of a list-valued parameter (a joint's value, a link's per-mode damping ratio)
INDEXED = re.compile(r"^(?P<base>[^\[\]]+)\[(?P<k>\d+)\]$")
#: names some tools once took for a parameter of the table: refused with the name to write instead
RENAMED = {"kp": "servo_kp", "kd": "servo_kd", "feedforward": "servo_feedforward"}


def default_values(links) -> dict[str, Any]:
    """Every parameter's default for an arm of the links `links` (names, base to tip): the node's declarations."""
    links = list(links)
    N = len(links)
    values: dict[str, Any] = {"links": links}
    for i, name in enumerate(links):
        base = default_link(i)
        for f in LINK_SPECS:
            v = getattr(base, f)
            values[f"{name}.{f}"] = list(v) if isinstance(v, tuple) else v
    for s in SIM_PARAMETERS[1:]:
        values[s.name] = ([float(s.default)] * N if s.per_joint else
                          [f"joint{i + 1}" for i in range(N)] if s.name == "joint_names" else
                          list(s.default) if isinstance(s.default, list) else s.default)
    return values


def _unknown(name: str, values: dict) -> ConfigError:
    """The one message for a name the table does not have, with what is known where it points."""
    if name in RENAMED:
        return ConfigError(f"{name}: unknown parameter; the servo's gains and feed-forward are {RENAMED[name]}")
    head, _, tail = INDEXED.sub(r"\g<base>", name).partition(".")
    if head in values["links"]:
        return ConfigError(f"{name}: unknown link parameter (known: {', '.join(LINK_FIELDS)})")
    if head == "actuator":
        return ConfigError(f"{name}: unknown actuator parameter (known: {', '.join(ActuatorParams.__dataclass_fields__)})")
    if head == "sensors":
        sensor, _, field = tail.partition(".")
        if sensor not in SENSORS:
            return ConfigError(f"{name}: unknown sensor {sensor!r} (known: {', '.join(SENSORS)})")
        known = [s.name.rsplit(".", 1)[1] for s in SIM_PARAMETERS if s.name.startswith(f"sensors.{sensor}.")]
        return ConfigError(f"{name}: unknown sensor field (known: {', '.join(known)})")
    if tail and head not in ("constraints",):
        return ConfigError(f"{name}: unknown parameter ({head!r} is not one of the links "
                           f"{', '.join(values['links'])})")
    return ConfigError(f"{name}: unknown parameter (see `sim --help` for the table)")


def _entry(values: dict, name: str) -> tuple[str, int | None]:
    """(NAME, k) of `name` — NAME or NAME[k] — in a full set of values; ConfigError if the table has no NAME."""
    m = INDEXED.match(name)
    key = m["base"] if m else name
    if key not in values:
        raise _unknown(name, values)
    return key, None if m is None else int(m["k"])


def _no_entry(name: str, key: str, n: int, k: int) -> ConfigError:
    return ConfigError(f"{name}: {key} has {n} value{'s' if n != 1 else ''}, no [{k}]")


def get_value(values: dict, name: str) -> Any:
    """The value of `name` (``payload_mass``, ``link1.root_stiffness``, ``actuator.coulomb_friction[1]``,
    ``link2.damping_ratios[0]``) in a full set of values; ConfigError if unknown."""
    key, k = _entry(values, name)
    current = values[key]
    if k is None:
        return current
    if key.endswith(".damping_ratios") and k >= len(current):  # modes beyond the list take damping_ratio
        return values[key[: -len("s")]]
    if not isinstance(current, (list, tuple)) or k >= len(current):
        raise _no_entry(name, key, len(current) if isinstance(current, (list, tuple)) else 1, k)
    return current[k]


def set_values(values: dict, overrides: dict) -> dict:
    """A copy of the full set `values` with `overrides` ({name: value}) set: a name of the table, or NAME[k]
    for one entry of a list (a joint's, a mode's); a scalar for a per-joint parameter is every joint's value.
    ConfigError naming an unknown name or index. ``links`` cannot change here (it decides the names)."""
    out = {k: list(v) if isinstance(v, list) else v for k, v in values.items()}
    N = len(out["links"])
    for name, v in overrides.items():
        if name == "use_sim_time":  # launch files pass it to every node
            continue
        if name == "links" and list(v) == out["links"]:
            continue
        key, k = _entry(out, name)
        if key == "links":
            raise _unknown(name, out)
        if k is None:
            spec = SPEC.get(key)
            out[key] = [v] * N if spec is not None and spec.per_joint and not isinstance(v, (list, tuple)) else v
            continue
        current = out[key]
        if not isinstance(current, list):
            raise ConfigError(f"{name}: {key} is one value, not a list")
        if key.endswith(".damping_ratios"):
            current += [out[key[: -len("s")]]] * (k + 1 - len(current))
        elif k >= len(current):
            raise _no_entry(name, key, len(current), k)
        current[k] = v
    return out


def node_overrides(source, overrides: dict) -> dict:
    """`overrides` in this grammar as the node's ``-p`` values for the arm of `source`: NAME[k] and a scalar
    for a per-joint name resolved to the whole list, every value checked (ConfigError names the first bad one)
    before any process starts — what `evaluate --set` hands the sim."""
    arm = build_arm(source, overrides)
    keys = {INDEXED.sub(r"\g<base>", name) for name in overrides} - {"use_sim_time"}
    return {k: arm.values[k] for k in sorted(keys)}


def arm_values(source=None, overrides: dict | None = None) -> dict[str, Any]:
    """Every parameter value of the arm `source` describes, with `overrides` set (see :func:`set_values`).

    source: a parameter file's path (``/**: ros__parameters:`` or a plain mapping, nested blocks as ROS
    flattens them: ``link1: {length: …}`` is ``link1.length``), a mapping read from one, or None (every
    default: the paper's thin arm). A file sets names exactly as ``--params-file`` does; ConfigError names an
    unknown key."""
    from .config import parameters_from_yaml

    doc = {} if source is None else source if isinstance(source, dict) else parameters_from_yaml(str(source))
    given = flat_parameters(doc)
    overrides = dict(overrides or {})
    links = overrides.get("links", given.get("links", SPEC["links"].default))
    if not isinstance(links, (list, tuple)) or not links or not all(isinstance(n, str) and n for n in links):
        raise ConfigError(f"links: must be a non-empty list of link names, got {links!r}")
    values = default_values(links)
    for name in links:
        if name in doc and not isinstance(doc[name], dict):
            raise ConfigError(f"{name}: must be a mapping of link parameters, got {doc[name]!r}")
    given.pop("links", None)
    given.pop("use_sim_time", None)
    for name, v in given.items():
        if name not in values:
            raise _unknown(name, values)
        values[name] = v
    return set_values(values, overrides)


@dataclass(frozen=True, eq=False)
class Arm:
    """Everything a parameter file describes, validated once: the chain (model), the simulator's settings
    (integrator, servo, watchdog, drives, sensors, initial state) and the host's own values (rates as steps,
    lockstep, frames). Build it with :func:`build_arm`; every tool takes one.

    values: every parameter by its name (the node's table); ``host["every"]``: steps between publications
    (joint_states, sensors, markers) and between lockstep wait points."""

    values: dict
    chain: ChainParams
    settings: SimSettings
    host: dict

    @classmethod
    def from_values(cls, values: dict) -> "Arm":
        """The Arm of a full set of values (the node's parameters); ConfigError names the bad field."""
        chain, settings, host = build_configuration(values)
        return cls(values, chain, settings, host)

    @cached_property
    def model(self):
        """The constant model (core.chain.ChainModel, compiled where numba is), built on first use."""
        from .chain import ChainModel

        return ChainModel(self.chain)

    @property
    def joint_names(self) -> list:
        return list(self.host["joint_names"])

    @property
    def link_names(self) -> list:
        return list(self.values["links"])

    @property
    def n_joints(self) -> int:
        return len(self.chain.links)

    def simulator(self, **changes) -> Simulator:
        """A fresh Simulator of this arm (its own copy of the settings, with `changes` to SimSettings fields)."""
        return Simulator(self.model, replace(self.settings, **changes))

    def with_values(self, overrides: dict) -> "Arm":
        """This arm with `overrides` set (see :func:`set_values`), validated as a new one."""
        return Arm.from_values(set_values(self.values, overrides))


def build_arm(source=None, overrides: dict | None = None) -> Arm:
    """The Arm of `source` (a parameter file, a mapping read from one, or None: the defaults) with
    `overrides` ({name: value}: the grammar of :func:`set_values`); ConfigError naming the field."""
    return Arm.from_values(arm_values(source, overrides))


def shipped_config(name: str) -> str:
    """A shipped config/ file: the source tree's config/, else an install prefix's share/flexarm_ros/config."""
    here = Path(__file__).resolve().parents[1]
    # source tree, then an install prefix (<prefix>/lib/pythonX.Y/site-packages/flexarm_ros)
    candidates = [here.parent / "config" / name]
    candidates += [p / "share" / "flexarm_ros" / "config" / name for p in here.parents[2:4]]
    for c in candidates:
        if c.is_file():
            return str(c)
    try:
        from ament_index_python.packages import get_package_share_directory

        return str(Path(get_package_share_directory("flexarm_ros")) / "config" / name)
    except Exception:  # noqa: BLE001
        raise ConfigError(f"config: no shipped {name} found; pass the path of a parameter file") from None


def default_config() -> str:
    """The shipped thin_arm.yaml, the default of every tool that takes --config."""
    return shipped_config("thin_arm.yaml")



def markdown_table() -> str:
    """The parameter tables of `sim --help` and docs/parameters.md (a | inside a cell escaped)."""
    rows = ["| parameter | type | default | range / choices | read-only | description |",
            "|---|---|---|---|---|---|"]

    def cell(text) -> str:
        return str(text).replace("|", "\\|")

    def row(name, s, default=None):
        rng = " / ".join(s.choices) if s.choices else (f"[{s.low:g}, {s.high:g}]" if s.low is not None else "")
        if default is None:
            default = f"`{s.default}`" if not s.per_joint else f"`{s.default}` per joint"
        rows.append(f"| `{name}` | {type(s.default).__name__}{'[]' if s.per_joint or isinstance(s.default, list) else ''} "
                    f"| {default} | {rng} | {'yes' if s.read_only else 'no'} | {cell(s.description)} |")

    for s in SIM_PARAMETERS:
        if not s.name.startswith("sensors."):
            row(s.name, s)
    for f, s in LINK_SPECS.items():
        first, second = getattr(default_link(0), f), getattr(default_link(1), f)
        row(f"<link>.{f}", s, None if first == second else f"`{first}` (first link), `{second}` (second and later)")
    rows += ["", "Link defaults are the paper's thin arm, per link (core.config.THIN_LINKS); a parameter file sets "
             "every link's own.", "",
             "Sensor models (off by default), `sensors.<sensor>.<field>` for each sensor: "
             + "; ".join(f"`{n}` ({c}, {u})" for n, (c, u) in SENSORS.items())
             + f". The {', '.join(PER_JOINT)} fields take one value per joint, the others one value.", "",
             "| field | type | default | range / choices | description |", "|---|---|---|---|---|"]
    for f in ("type",) + NOISE_FIELDS + ("latency_steps", "derivative_of_position"):
        s = SPEC[f"sensors.{ONLY.get(f, 'joint_position')}.{f}"]
        rng = " / ".join(s.choices) if s.choices else "true / false" if isinstance(s.default, bool) \
            else f"[{s.low:g}, {s.high:g}]"
        rows.append(f"| `{f}` | {type(s.default).__name__} | `{s.default}` | {rng} | "
                    f"{cell(NOISE_DOC[f].format(unit='sensor unit'))}"
                    f"{f' ({ONLY[f]} only)' if f in ONLY else ''} |")
    return "\n".join(rows)


if __name__ == "__main__":
    print(markdown_table())
