"""Configuration of a flexible chain: validated, immutable parameter records.

One exception type, :class:`ConfigError`, whose message always starts with the
dotted name of the offending field (``links[1].length: must be > 0 m, got -1``).
The same records are filled from a YAML file (:func:`load_yaml`), from the ROS
parameter server (the node) or from keyword arguments (tests, scripts).

YAML layout (see config/*.yaml, every value documented there)::

    flexarm_sim:
      ros__parameters:
        stiffening: true
        links: [link1, link2]
        link1: {length: 8.0, density: 2766.7, ...}
        ...

A plain mapping without the ``<node>: ros__parameters:`` wrapper also loads.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from typing import Any, Mapping

THEORIES = ("euler_bernoulli", "timoshenko")
BASES = ("eigen", "eigen+static")
ROTARY_FORMS = ("complete", "paper")


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type or out of range."""


def _check_number(name: str, value: Any, *, low: float | None = None, high: float | None = None,
                  strict_low: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{name}: must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{name}: must be finite, got {value!r}")
    if low is not None and (value <= low if strict_low else value < low):
        raise ConfigError(f"{name}: must be {'>' if strict_low else '>='} {low}, got {value!r}")
    if high is not None and value > high:
        raise ConfigError(f"{name}: must be <= {high}, got {value!r}")
    return value


def _check_choice(name: str, value: Any, choices: tuple[str, ...]) -> str:
    if value not in choices:
        raise ConfigError(f"{name}: must be one of {', '.join(choices)}, got {value!r}")
    return value


@dataclass(frozen=True)
class LinkParams:
    """One flexible link, its joint at the root and the hub (motor) there.

    Units SI: m, kg/m³, m², m⁴, Pa. The joint at the root of link i rotates
    link i relative to the tip cross-section of link i−1 (or the base).
    """

    length: float = 8.0              #: L, m
    density: float = 2766.7          #: ρ, kg/m³
    area: float = 3.84e-4            #: A, m²
    inertia: float = 1.5e-7          #: I (second moment of area), m⁴
    youngs_modulus: float = 68.952e9  #: E, Pa
    poisson_ratio: float = 0.33      #: ν; shear modulus G = E / (2(1 + ν))
    shear_factor: float = 5.0 / 6.0  #: μ (Timoshenko shear coefficient)
    theory: str = "euler_bernoulli"  #: 'euler_bernoulli' or 'timoshenko'
    modes: int = 2                   #: n, Galerkin shapes per field (s, v, ψ); 2 + static shapes is converged
    basis: str = "eigen+static"      #: 'eigen+static' (adds tip-force/moment shapes) or the paper's 'eigen'
    rotary_inertia: str = "complete"  #: Timoshenko: 'complete' ρI(ω+ψ̇)² or the paper's 'paper' ρIψ̇²
    damping_ratio: float = 0.0       #: modal damping ratio of every clamped-link mode
    hub_mass: float = 0.0            #: kg, point mass at the link root (the motor)
    hub_inertia: float = 0.0         #: kg m², rotor inertia, turns with the link frame
    tip_inertia: float = 0.0         #: kg m², rotary inertia at the tip, turns with the tip section (the next
                                     #: joint's motor stator, a fixture); the last link's payload_inertia adds to it
    joint_friction: float = 0.0      #: viscous joint friction, N m s/rad

    def validated(self, name: str = "link") -> "LinkParams":
        _check_number(f"{name}.length", self.length, low=0.0, strict_low=True)
        _check_number(f"{name}.density", self.density, low=0.0, strict_low=True)
        _check_number(f"{name}.area", self.area, low=0.0, strict_low=True)
        _check_number(f"{name}.inertia", self.inertia, low=0.0, strict_low=True)
        _check_number(f"{name}.youngs_modulus", self.youngs_modulus, low=0.0, strict_low=True)
        _check_number(f"{name}.poisson_ratio", self.poisson_ratio, low=-1.0, high=0.5, strict_low=True)
        _check_number(f"{name}.shear_factor", self.shear_factor, low=0.0, high=1.0, strict_low=True)
        _check_choice(f"{name}.theory", self.theory, THEORIES)
        _check_choice(f"{name}.basis", self.basis, BASES)
        _check_choice(f"{name}.rotary_inertia", self.rotary_inertia, ROTARY_FORMS)
        if isinstance(self.modes, bool) or not isinstance(self.modes, int) or not 1 <= self.modes <= 12:
            raise ConfigError(f"{name}.modes: must be an integer from 1 to 12, got {self.modes!r}")
        _check_number(f"{name}.damping_ratio", self.damping_ratio, low=0.0, high=1.0)
        for f in ("hub_mass", "hub_inertia", "tip_inertia", "joint_friction"):
            _check_number(f"{name}.{f}", getattr(self, f), low=0.0)
        return self

    @property
    def shear_modulus(self) -> float:
        return self.youngs_modulus / (2.0 * (1.0 + self.poisson_ratio))

    @property
    def mass(self) -> float:
        return self.density * self.area * self.length


@dataclass(frozen=True)
class ChainParams:
    """A planar serial chain of flexible links (the arm)."""

    links: tuple[LinkParams, ...] = field(default_factory=lambda: (LinkParams(),))
    stiffening: bool = True          #: stretch/foreshortening model (u = s − h) or conventional (u = s)
    gravity: float = 0.0             #: m/s², acts along −Y of the world frame (0: horizontal plane)
    payload_mass: float = 0.0        #: kg, point mass at the tip of the last link
    payload_inertia: float = 0.0     #: kg m², turns with the tip cross-section of the last link
    #: motor rotors behind gears, one (J_m kg m², K_g) per joint or none: the rotor of joint i sits on the
    #: stator (the tip section of link i−1, or the base) and turns at ω_stator + K_g θ̇_i, so it adds
    #: ½ J_m (ω_stator + K_g θ̇_i)² (K_g² J_m on the joint, and its gyroscopic coupling); the sim fills
    #: it from the motor parameters (actuators.py)
    rotors: tuple = ()

    def validated(self) -> "ChainParams":
        if not isinstance(self.links, tuple) or len(self.links) < 1:
            raise ConfigError("links: need at least one link")
        for i, link in enumerate(self.links):
            if not isinstance(link, LinkParams):
                raise ConfigError(f"links[{i}]: must be a LinkParams, got {type(link).__name__}")
            link.validated(f"links[{i}]")
        if not isinstance(self.stiffening, bool):
            raise ConfigError(f"stiffening: must be true or false, got {self.stiffening!r}")
        _check_number("gravity", self.gravity, low=0.0)
        _check_number("payload_mass", self.payload_mass, low=0.0)
        _check_number("payload_inertia", self.payload_inertia, low=0.0)
        if self.rotors and len(self.rotors) != len(self.links):
            raise ConfigError(f"rotors: need {len(self.links)} (J_m, K_g) pairs (one per joint), got {len(self.rotors)}")
        for k, pair in enumerate(self.rotors):
            if len(pair) != 2:
                raise ConfigError(f"rotors[{k}]: need (J_m, K_g), got {pair!r}")
            _check_number(f"rotors[{k}].J_m", pair[0], low=0.0)
            _check_number(f"rotors[{k}].K_g", pair[1], low=0.0)
        return self

    def with_links(self, **changes: Any) -> "ChainParams":
        """Same chain with `changes` applied to every link (e.g. theory='timoshenko')."""
        return replace(self, links=tuple(replace(lk, **changes) for lk in self.links)).validated()


LINK_FIELDS = tuple(f.name for f in fields(LinkParams))
CHAIN_FIELDS = ("stiffening", "gravity", "payload_mass", "payload_inertia")


def chain_from_mapping(data: Mapping[str, Any]) -> ChainParams:
    """Build a validated ChainParams from a ros__parameters-style mapping.

    ``links`` lists link names; each name maps to a mapping of LinkParams
    fields. Unknown link fields are errors (a misspelt key must not silently
    fall back to a default).
    """
    if not isinstance(data, Mapping):
        raise ConfigError(f"parameters: must be a mapping, got {type(data).__name__}")
    names = data.get("links", ["link1", "link2"])
    if not isinstance(names, (list, tuple)) or not names or not all(isinstance(n, str) for n in names):
        raise ConfigError(f"links: must be a non-empty list of link names, got {names!r}")
    links = []
    for i, name in enumerate(names):
        raw = data.get(name, {})
        if not isinstance(raw, Mapping):
            raise ConfigError(f"{name}: must be a mapping of link parameters, got {raw!r}")
        unknown = sorted(set(raw) - set(LINK_FIELDS))
        if unknown:
            raise ConfigError(f"{name}.{unknown[0]}: unknown link parameter (known: {', '.join(LINK_FIELDS)})")
        link = LinkParams(**raw)
        link.validated(name)
        links.append(link)
    chain_kw = {k: data[k] for k in CHAIN_FIELDS if k in data}
    return ChainParams(links=tuple(links), rotors=rotors_from(data, len(links)), **chain_kw).validated()


def actuator_values(data: Mapping[str, Any]) -> dict[str, Any]:
    """The actuator parameters of a parameter mapping by field name: an ``actuator:`` block, with flat
    ``actuator.<field>`` keys taking precedence (values as written: scalars or per-joint lists)."""
    block = data.get("actuator") if isinstance(data.get("actuator"), Mapping) else {}
    return {**block, **{k[len("actuator."):]: v for k, v in data.items() if k.startswith("actuator.")}}


def rotors_from(data: Mapping[str, Any], n_joints: int) -> tuple:
    """((J_m, K_g), …) of the motors' geared rotors from the actuator parameters (flat `actuator.rotor_inertia`
    or an `actuator:` block); () when none has a rotor inertia."""
    values = actuator_values(data)

    def get(name, default):
        v = values.get(name, default)
        return [float(x) for x in v] if isinstance(v, (list, tuple)) else [float(v)] * n_joints

    Jm, Kg = get("rotor_inertia", 0.0), get("gear_ratio", 1.0)
    if not any(Jm):
        return ()
    if len(Jm) != n_joints or len(Kg) != n_joints:
        raise ConfigError(f"actuator.rotor_inertia, actuator.gear_ratio: need {n_joints} values (one per joint)")
    return tuple(zip(Jm, Kg))


def parameters_from_yaml(path: str) -> dict[str, Any]:
    """Read a YAML parameter file; unwrap ``<node>: ros__parameters:`` if present."""
    import yaml

    try:
        with open(path, encoding="utf-8") as fh:
            doc = yaml.safe_load(fh)
    except FileNotFoundError:
        raise ConfigError(f"config: no such file {path!r}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"config: {path} is not valid YAML: {exc}") from None
    if not isinstance(doc, Mapping):
        raise ConfigError(f"config: {path} must hold a mapping, got {type(doc).__name__}")
    if len(doc) == 1:
        (only,) = doc.values()
        if isinstance(only, Mapping) and "ros__parameters" in only:
            doc = only["ros__parameters"]
    if isinstance(doc, Mapping) and "/**" in doc:
        doc = doc["/**"]["ros__parameters"]
    return dict(doc)


def assignments(items, option: str = "--set") -> dict[str, Any]:
    """NAME=VALUE strings (a command line's repeated option) → {NAME: value}, each value read as YAML."""
    import yaml

    out = {}
    for item in items or []:
        name, eq, value = item.partition("=")
        if not eq or not name:
            raise ConfigError(f"{option} {item!r}: write NAME=VALUE")
        out[name] = yaml.safe_load(value)
    return out


def load_yaml(path: str) -> ChainParams:
    """ChainParams of a YAML parameter file (see module docstring)."""
    return chain_from_mapping(parameters_from_yaml(path))
