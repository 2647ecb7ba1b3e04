"""Configuration of a flexible chain: validated, immutable parameter records.

One exception type, :class:`ConfigError`, whose message always starts with the
dotted name of the offending field (``links[1].length: must be > 0 m, got -1``).
The same records are filled from a parameter file or the ROS parameter server through core.arm (the one
builder), or from keyword arguments (tests, scripts).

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

from .parameters import ConfigError, check_record, param

THEORIES = ("euler_bernoulli", "timoshenko")
BASES = ("eigen", "eigen+static")
ROTARY_FORMS = ("complete", "paper")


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


@dataclass(frozen=True)
class LinkParams:
    """One flexible link, its joint at the root and the hub (motor) there.

    Units SI: m, kg/m³, m², m⁴, Pa. The joint at the root of link i rotates
    link i relative to the tip cross-section of link i−1 (or the base).
    """

    length: float = param(8.0, "link length L", "m", 1e-4, 1e3)
    density: float = param(2766.7, "material density ρ", "kg/m³", 1.0, 1e5)
    area: float = param(3.84e-4, "cross-section area A", "m²", 1e-12, 10.0)
    inertia: float = param(1.5e-7, "second moment of area I", "m⁴", 1e-24, 10.0)
    youngs_modulus: float = param(68.952e9, "Young's modulus E (a very large E emulates a rigid link)", "Pa", 1e3, 1e18)
    poisson_ratio: float = param(0.33, "Poisson's ratio ν (G = E/(2(1+ν)))", "", -0.999, 0.5)
    shear_factor: float = param(5.0 / 6.0, "Timoshenko shear factor μ", "", 1e-3, 1.0)
    theory: str = param("euler_bernoulli", "beam theory", choices=THEORIES)
    #: Galerkin shapes per field (s, v, ψ); 2 + static shapes is converged
    modes: int = param(2, "Galerkin shapes per field (s, v, ψ); the paper uses 3 with basis eigen", "", 1, 12)
    basis: str = param("eigen+static", "bending basis: eigenfunctions + static tip-force/moment shapes "
                       "(converged at 2 modes), or the paper's eigenfunctions alone", choices=BASES)
    rotary_inertia: str = param("complete", "Timoshenko rotary inertia ρI(ω+ψ̇)² or the paper's ρIψ̇²",
                                choices=ROTARY_FORMS)
    damping_ratio: float = param(0.0, "modal damping ratio of every clamped-link mode (hub held; the modes of the "
                                      "beam alone, without its tip bodies)", "", 0.0, 1.0)
    damping_ratios: tuple = param((), "modal damping ratios of the clamped-link modes in ascending frequency, one "
                                      "per mode (empty: damping_ratio for every mode; modes beyond the list take "
                                      "damping_ratio)", "", 0.0, 1.0)
    root_stiffness: float = param(0.0, "torsional stiffness of a compliant clamp between the hub and the beam's "
                                       "root (0: a rigid clamp; small values approach a pinned root)", "N m/rad",
                                  0.0, 1e12)
    root_damping: float = param(0.0, "viscous damping of the compliant clamp (with root_stiffness > 0)",
                                "N m s/rad", 0.0, 1e9)
    hub_mass: float = param(0.0, "motor mass at the link root (a point mass)", "kg", 0.0, 1e4)
    hub_inertia: float = param(0.0, "rotor inertia at the joint, turning with the link frame", "kg m²", 0.0, 1e4)
    #: the last link's payload_inertia adds to it
    tip_inertia: float = param(0.0, "rotary inertia of the body at the link tip about its own centre at the tip "
                                    "point (not about the joint: a lumped model's link inertia about the hub "
                                    "includes m·L² of the tip mass), turning with the tip section (the next "
                                    "motor's stator)", "kg m²", 0.0, 1e4)
    joint_friction: float = param(0.0, "viscous joint friction", "N m s/rad", 0.0, 1e6)

    def validated(self, name: str = "link") -> "LinkParams":
        """self, or a ConfigError naming `<name>.<field>` (the ranges of the fields' declarations)."""
        if isinstance(self.modes, bool) or not isinstance(self.modes, int):
            raise ConfigError(f"{name}.modes: must be an integer from 1 to 12, got {self.modes!r}")
        check_record(self, name)
        if self.root_damping and not self.root_stiffness:
            raise ConfigError(f"{name}.root_damping: needs a compliant clamp ({name}.root_stiffness > 0), got "
                              f"root_damping {self.root_damping!r} with a rigid clamp")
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
    stiffening: bool = param(True, "stretch/foreshortening (geometric stiffening) model; false: conventional u = s")
    gravity: float = param(0.0, "gravity along −Y of the world frame (0: horizontal plane)", "m/s²", 0.0, 100.0)
    payload_mass: float = param(0.0, "point mass at the tip of the last link", "kg", 0.0, 1e4)
    payload_inertia: float = param(0.0, "rotary inertia of the payload about the tip point, turning with the last "
                                        "link's tip section", "kg m²", 0.0, 1e4)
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
        check_record(self, "")
        for i, link in enumerate(self.links):  # the hub turns on its own side of the clamp: it needs inertia
            rotor = self.rotors[i][0] if i < len(self.rotors) else 0.0
            if link.root_stiffness > 0 and link.hub_inertia <= 0 and rotor <= 0:
                raise ConfigError(f"links[{i}].root_stiffness: a compliant clamp needs inertia on the hub's side "
                                  f"(links[{i}].hub_inertia > 0 or a motor rotor_inertia); without it the hub "
                                  f"and the beam's turn cannot be told apart")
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

#: The paper's thin arm (Zohoor & Kakavand 2013, after Liu & Hong 2003), base to tip: the default of a
#: link not configured (a third and later link defaults to the last of these)
THIN_LINKS = (
    LinkParams(length=8.0, area=3.84e-4, inertia=1.5e-7),
    LinkParams(length=8.0, area=7.3e-5, inertia=8.218e-9),
)


def default_link(index: int) -> LinkParams:
    """The default of link `index` (0: at the base) of an arm: THIN_LINKS, the last one repeated."""
    return THIN_LINKS[min(index, len(THIN_LINKS) - 1)]
CHAIN_FIELDS = ("stiffening", "gravity", "payload_mass", "payload_inertia")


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
