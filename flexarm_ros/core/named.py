"""Parameters by the names a parameter file gives them: read and set them in a parameter mapping.

    payload_mass, effort_limit, dt          the arm's and the simulator's top-level values
    link1.root_stiffness                    a link's field (links as the mapping's `links` names them)
    link2.damping_ratios[0]                 one entry of a per-mode list (missing entries: damping_ratio)
    actuator.coulomb_friction[1]            one joint's drive value (flat `actuator.<field>` keys)
    sensors.root_wrench.scale_factor[0]     one joint's value of a sensor model (the nested `sensors:` block)

The mapping is what core.config.parameters_from_yaml returns; ConfigError names an unknown parameter.
"""
from __future__ import annotations

import copy
import re
from typing import Any

from .config import CHAIN_FIELDS, LINK_FIELDS, ConfigError

INDEXED = re.compile(r"^(?P<base>[a-z_]+)\[(?P<k>\d+)\]$")


def get_value(data: dict, name: str) -> Any:
    """The value of parameter `name` in a parameter mapping (see :func:`set_value`), ConfigError if unknown."""
    holder, key, k = _locate(data, name)
    value = holder[key] if key in holder else _default(name, key)
    if k is None:
        return value
    value = list(value or ())
    if k >= len(value):
        raise ConfigError(f"{name}: {key} has {len(value)} entries, no [{k}]")
    return value[k]


def set_value(data: dict, name: str, value: Any) -> None:
    """Set `name` (``payload_mass``, ``link1.root_stiffness``, ``link1.damping_ratios[0]``) in a mapping."""
    holder, key, k = _locate(data, name)
    if k is None:
        holder[key] = value
        return
    current = list(holder.get(key) or ())
    if k >= len(current) and key.startswith("actuator."):
        raise ConfigError(f"{name}: the arm has {len(current)} joints, no [{k}]")
    if k >= len(current):
        fill = get_value(data, name.split(".")[0] + ".damping_ratio") if key == "damping_ratios" else 0.0
        current += [fill] * (k + 1 - len(current))
    current[k] = value
    holder[key] = current


def _default(name: str, key: str):
    """The declared default of a parameter the configuration leaves unset."""
    from .config import ChainParams, LinkParams
    from .simulator import SimSettings

    if key in LINK_FIELDS:
        return getattr(LinkParams(), key)
    return getattr(ChainParams() if key in CHAIN_FIELDS else SimSettings(), key)


def _locate(data: dict, name: str):
    links = list(data.get("links", ["link1", "link2"]))
    head, dot, tail = name.partition(".")
    if head == "actuator" and dot:  # actuator.<field>[k]: the drives' per-joint values, flat keys
        from .actuators import ActuatorParams
        from .config import actuator_values

        m = INDEXED.match(tail)
        key, k = (m["base"], int(m["k"])) if m else (tail, None)
        if key not in ActuatorParams.__dataclass_fields__:
            raise ConfigError(f"{name}: unknown actuator parameter (known: "
                              f"{', '.join(ActuatorParams.__dataclass_fields__)})")
        values = actuator_values(data)
        n = len(links)
        current = values.get(key, getattr(ActuatorParams.make(n), key))
        data.pop("actuator", None)
        for f, v in values.items():
            data[f"actuator.{f}"] = list(v) if isinstance(v, (list, tuple)) else [v] * n
        data[f"actuator.{key}"] = list(current) if isinstance(current, (list, tuple)) else [current] * n
        if k is None:
            raise ConfigError(f"{name}: an actuator value is per joint: name one, e.g. {name}[0]")
        return data, f"actuator.{key}", k
    if head == "sensors" and dot:  # sensors.<sensor>.<field>[k]: the nested sensors block
        return _locate_sensor(data, name, tail, len(links))
    if not dot:
        m = INDEXED.match(name)
        key, k = (m["base"], int(m["k"])) if m else (name, None)
        if key not in CHAIN_FIELDS and key not in _settings():
            raise ConfigError(f"{name}: unknown parameter (arm: {', '.join(CHAIN_FIELDS)}; simulator: "
                              f"{', '.join(_settings())}; a link's as <link>.<field>, links {', '.join(links)})")
        return data, key, k
    if head not in links:
        raise ConfigError(f"{name}: unknown parameter ({head!r} is not one of the links {', '.join(links)})")
    m = INDEXED.match(tail)
    key, k = (m["base"], int(m["k"])) if m else (tail, None)
    if key not in LINK_FIELDS:
        raise ConfigError(f"{name}: unknown link parameter (known: {', '.join(LINK_FIELDS)})")
    data[head] = dict(data.get(head) or {})
    return data[head], key, k


def _locate_sensor(data: dict, name: str, tail: str, n_joints: int):
    from .sensors import NOISE_FIELDS, PER_JOINT, SENSORS, NoiseParams

    sensor, _, rest = tail.partition(".")
    if sensor not in SENSORS:
        raise ConfigError(f"{name}: unknown sensor {sensor!r} (known: {', '.join(SENSORS)})")
    m = INDEXED.match(rest)
    key, k = (m["base"], int(m["k"])) if m else (rest, None)
    if key not in NoiseParams.__dataclass_fields__:
        raise ConfigError(f"{name}: unknown sensor field (known: {', '.join(NoiseParams.__dataclass_fields__)})")
    block = data["sensors"] = dict(data.get("sensors") or {})
    holder = block[sensor] = dict(block.get(sensor) or {})
    if key in NOISE_FIELDS:  # one value per joint (per-joint sensors) or one: stored as a full list
        n = n_joints if sensor in PER_JOINT else 1
        current = holder.get(key, NoiseParams.__dataclass_fields__[key].default[0])
        holder[key] = list(current) if isinstance(current, (list, tuple)) else [current] * n
        if k is None:
            raise ConfigError(f"{name}: a sensor value is per channel group: name one, e.g. {name}[0]")
        if k >= n:
            raise ConfigError(f"{name}: sensors.{sensor} has {n} value{'s' if n > 1 else ''}, no [{k}]")
    elif k is not None:
        raise ConfigError(f"{name}: {key} is one value, not a list")
    elif key not in holder:
        holder[key] = NoiseParams.__dataclass_fields__[key].default
    return holder, key, k


def configured(base: dict, values: dict) -> dict:
    """A copy of the parameter mapping `base` with `values` ({name: value}) set."""
    data = copy.deepcopy(base)
    for name, v in values.items():
        set_value(data, name, v)
    return data




def _settings() -> tuple:
    """The simulator's values a parameter file holds at the top level (SimSettings' declared fields)."""
    from .simulator import SimSettings

    return tuple(f for f in SimSettings.__dataclass_fields__ if f not in ("actuators", "sensors", "sensor_every",
                                                                           "disturbance"))
