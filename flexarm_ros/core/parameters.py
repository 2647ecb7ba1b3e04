"""The one definition of a configuration value: default, unit, range and description, as dataclass metadata.

Every parameter record of the core (:class:`~flexarm_ros.core.config.LinkParams`,
:class:`~flexarm_ros.core.actuators.ActuatorParams`, the chain's and the simulator's settings) declares
its fields with :func:`param`; the records validate against those ranges, and the ROS layer derives its
parameter declarations (type, default, range, description), ``sim --help`` and the README's table from
the same metadata, so a default or a range is written once::

    length: float = param(8.0, "link length L", "m", low=1e-4, high=1e3)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, fields
from typing import Any


class ConfigError(ValueError):
    """A configuration value is missing, of the wrong type or out of range; the message starts with its name."""


@dataclass(frozen=True)
class Meta:
    """What a field means: description, SI unit ('' for a ratio or a name), closed range [low, high] or choices."""

    description: str
    unit: str = ""
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] = ()
    per_joint: Any = None  #: for a field of one value per joint whose default is (): each joint's default

    def text(self) -> str:
        """The description with its unit, as the parameter tables print it."""
        return f"{self.description}, {self.unit}" if self.unit else self.description


def param(default: Any, description: str, unit: str = "", low: float | None = None, high: float | None = None,
          choices: tuple[str, ...] = (), per_joint: Any = None):
    """A dataclass field with its Meta (see the module docstring)."""
    return field(default=default, metadata={"meta": Meta(description, unit, low, high, choices, per_joint)})


def meta(cls, name: str) -> Meta:
    """The Meta of field `name` of the dataclass `cls`."""
    return next(f.metadata["meta"] for f in fields(cls) if f.name == name)


def metas(cls) -> dict[str, Meta]:
    """{field: Meta} of every field of `cls` declared with :func:`param`, in declaration order."""
    return {f.name: f.metadata["meta"] for f in fields(cls) if "meta" in f.metadata}


def declared(cls) -> dict[str, tuple[Meta, Any]]:
    """{field: (Meta, default)} of every field of `cls` declared with :func:`param`, in declaration order."""
    return {f.name: (f.metadata["meta"], f.default) for f in fields(cls) if "meta" in f.metadata}


def check(name: str, x: Any, m: Meta) -> Any:
    """x, or a ConfigError naming `name` unless x is a finite number in m's range (or one of its choices)."""
    if m.choices:
        if x not in m.choices:
            raise ConfigError(f"{name}: must be one of {', '.join(m.choices)}, got {x!r}")
        return x
    if m.low is None and m.high is None:  # a flag or a name: its type is the record's concern
        return x
    if isinstance(x, (tuple, list)):  # a list of values, each in the range
        for k, xk in enumerate(x):
            check(f"{name}[{k}]", xk, m)
        return x
    if isinstance(x, bool) or not isinstance(x, (int, float)):
        raise ConfigError(f"{name}: must be a number, got {x!r}")
    if not math.isfinite(x):
        raise ConfigError(f"{name}: must be finite, got {x!r}")
    if (m.low is not None and x < m.low) or (m.high is not None and x > m.high):
        unit = f" {m.unit}" if m.unit else ""
        raise ConfigError(f"{name}: must be in [{m.low:g}, {m.high:g}]{unit}, got {x!r}")
    return x


def check_record(record, prefix: str) -> None:
    """check() every field of a dataclass instance declared with :func:`param`, naming `<prefix>.<field>`
    (`<field>` alone for an empty prefix)."""
    for name, m in metas(type(record)).items():
        check(f"{prefix}.{name}" if prefix else name, getattr(record, name), m)
