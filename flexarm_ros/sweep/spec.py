"""A sweep file: one scenario, one controller, the axes to vary, the pass/fail thresholds (YAML; every key
in config/sweep_example.yaml, documented there) → the list of cases, each a dict of parameter values.

    config: thick_arm.yaml            the arm: a parameter file (a path, or a shipped config/ name)
    scenario: {target: [...], duration: 3.0, initial_positions: [...], disturbances: [...]}   evaluate's
    controller: {in_process: pd, kp: [...], kd: [...]} | {in_process: lqg, move_time: 2.0, ...}
              | {command: "python -m my_pkg.my_node --ros-args -p target:='{target}'"}
    axes: {NAME: {grid: [a, b, …]} | {values: [...]} | {uniform: [lo, hi]} | {log_uniform: [lo, hi]}}
    samples: 16          draws of the range axes (uniform, log_uniform), crossed with the grid axes
    sampling: lhs        lhs (Latin hypercube) or random
    seed: 0              seeds the draws and each case's `seed` (its sensor noise) unless `seed` is an axis
    maxima: {settling_time: 3.0, faults: 0}      minima: {}      as evaluate's --max / --min
    timeout: 600         s of wall time per case before it is an error (retried once)
    cases_per_task: 8    in-process cases per Ray task (a task costs milliseconds, a case may cost less)

Axis names are the sim's parameter names (`payload_mass`, `link1.damping_ratio`, `link2.youngs_modulus`,
`sensors.joint_position.stddev`, `command_delay_steps`, `seed`: what `-p NAME:=VALUE` sets), and
`disturbance_scale` (multiplies every scenario disturbance's torque). Every name is checked against the
sim's parameters when the file is read: a typo is an error naming the axis, not a sweep of nothing.
"""
from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..control.registry import NAMES as IN_PROCESS  # the in-process controllers' names
from ..core.config import ConfigError
from ..runs.metrics import METRICS
from ..runs.scenario import Scenario

KINDS = ("grid", "values", "uniform", "log_uniform")
SAMPLING = ("lhs", "random")
#: axes that are not sim parameters
SCENARIO_AXES = ("disturbance_scale",)
KEYS = ("config", "scenario", "controller", "axes", "samples", "sampling", "seed", "maxima", "minima", "timeout",
        "cases_per_task", "search")


@dataclass
class SearchSpec:
    """A gain search (sweep --search): controller values by name (`kp[0]`, `move_time`) each drawn log-uniform
    in [low, high]; the worst value of `objective` over the sweep's cases is minimised in `trials` trials."""

    parameters: dict       #: {name: (low, high)}
    objective: str         #: a metric of evaluate (lower is better)
    trials: int = 30


@dataclass
class SweepSpec:
    config: str | None
    scenario: Scenario
    controller: dict
    axes: dict                              #: {name: (kind, values)}
    samples: int = 1
    sampling: str = "lhs"
    seed: int = 0
    maxima: dict = field(default_factory=dict)
    minima: dict = field(default_factory=dict)
    timeout: float = 600.0
    cases_per_task: int = 8
    source: str = ""                        #: the sweep file's path (for the replay commands)
    search: SearchSpec | None = None        #: the gain search, when the file has one

    @property
    def in_process(self) -> bool:
        return "in_process" in self.controller

    def cases(self) -> list[dict]:
        """Every case: {"case": index, "seed": …, axis: value, …}, in a fixed order (the same file, the same
        list). Grid axes are crossed; the range axes are drawn `samples` times (jointly, seeded) and crossed
        with the grid."""
        grid = {k: v for k, (kind, v) in self.axes.items() if kind in ("grid", "values")}
        ranges = {k: (kind, v) for k, (kind, v) in self.axes.items() if kind in ("uniform", "log_uniform")}
        rng = np.random.default_rng(self.seed)
        draws = [{}]
        if ranges:
            n, d = self.samples, len(ranges)
            if self.sampling == "lhs":  # one draw in each of n equal strata per axis, strata shuffled per axis
                u = (np.stack([rng.permutation(n) for _ in range(d)], axis=1) + rng.random((n, d))) / n
            else:
                u = rng.random((n, d))
            draws = []
            for row in u:
                case = {}
                for (name, (kind, (lo, hi))), x in zip(ranges.items(), row):
                    case[name] = float(lo + x * (hi - lo) if kind == "uniform"
                                  else math.exp(math.log(lo) + x * (math.log(hi) - math.log(lo))))
                draws.append(case)
        out = []
        for combo in itertools.product(*grid.values()):
            for draw in draws:
                case = {"case": len(out), **dict(zip(grid, combo)), **draw}
                case.setdefault("seed", self.seed * 1_000_003 + len(out))
                out.append(case)
        return out


def _number_list(where: str, v, n: int | None = None) -> list:
    if not isinstance(v, (list, tuple)) or not v or (n is not None and len(v) != n):
        raise ConfigError(f"{where}: need a list{f' of {n}' if n else ''} values, got {v!r}")
    return list(v)


def load_spec(path: str) -> SweepSpec:
    """A SweepSpec from a sweep YAML; ConfigError naming the key at fault."""
    import yaml

    try:
        doc = yaml.safe_load(Path(path).read_text())
    except OSError as exc:
        raise ConfigError(f"sweep file: {exc.strerror}: {path}") from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"sweep file: not valid YAML ({exc})") from None
    return spec_from_mapping(doc, source=str(path))


def spec_from_mapping(doc: Any, source: str = "") -> SweepSpec:
    if not isinstance(doc, dict):
        raise ConfigError("sweep file: must be a mapping of keys (see config/sweep_example.yaml)")
    unknown = sorted(set(doc) - set(KEYS))
    if unknown:
        raise ConfigError(f"{unknown[0]}: unknown key (known: {', '.join(KEYS)})")
    config = doc.get("config")
    if config is not None and not isinstance(config, str):
        raise ConfigError(f"config: a parameter file's path or a shipped config/ name, got {config!r}")
    if config is not None:
        config = resolve_config(config, source)
    sc = doc.get("scenario") or {}
    if not isinstance(sc, dict):
        raise ConfigError("scenario: must be a mapping of evaluate's scenario keys")
    try:
        scenario = Scenario(**sc)
    except TypeError as exc:
        raise ConfigError(f"scenario: {exc}") from None
    except ValueError as exc:
        raise ConfigError(f"scenario: {exc}") from None
    ctl = doc.get("controller")
    if not isinstance(ctl, dict) or ("in_process" in ctl) == ("command" in ctl):
        raise ConfigError("controller: give either in_process: pd | quanser_lqr | lqg (and its keys) or command: a command line")
    if "in_process" in ctl and ctl["in_process"] not in IN_PROCESS:
        raise ConfigError(f"controller.in_process: must be one of {', '.join(IN_PROCESS)}, got {ctl['in_process']!r}")
    axes = {}
    for name, a in (doc.get("axes") or {}).items():
        if not isinstance(a, dict) or len(a) != 1 or next(iter(a)) not in KINDS:
            raise ConfigError(f"axes.{name}: one of {', '.join(k + ': […]' for k in KINDS)}, got {a!r}")
        kind, v = next(iter(a.items()))
        if kind in ("uniform", "log_uniform"):
            lo, hi = _number_list(f"axes.{name}.{kind}", v, 2)
            if not (isinstance(lo, (int, float)) and isinstance(hi, (int, float)) and lo < hi):
                raise ConfigError(f"axes.{name}.{kind}: need [low, high] with low < high, got {v!r}")
            if kind == "log_uniform" and lo <= 0:
                raise ConfigError(f"axes.{name}.log_uniform: the range must be > 0, got {v!r}")
            v = (float(lo), float(hi))
        else:
            v = _number_list(f"axes.{name}.{kind}", v)
        axes[name] = (kind, v)
    spec = SweepSpec(config=config, scenario=scenario, controller=dict(ctl), axes=axes,
                     samples=int(doc.get("samples", 1)), sampling=str(doc.get("sampling", "lhs")),
                     seed=int(doc.get("seed", 0)), maxima=dict(doc.get("maxima") or {}),
                     minima=dict(doc.get("minima") or {}), timeout=float(doc.get("timeout", 600.0)),
                     cases_per_task=int(doc.get("cases_per_task", 8)), source=source)
    if spec.samples < 1:
        raise ConfigError(f"samples: must be >= 1, got {spec.samples}")
    if spec.sampling not in SAMPLING:
        raise ConfigError(f"sampling: must be one of {', '.join(SAMPLING)}, got {spec.sampling!r}")
    if not spec.timeout > 0 or spec.cases_per_task < 1:
        raise ConfigError("timeout: must be > 0 s and cases_per_task >= 1")
    for key in ("maxima", "minima"):
        for m, v in getattr(spec, key).items():
            if m not in METRICS:
                raise ConfigError(f"{key}.{m}: unknown metric (known: {', '.join(METRICS)})")
            if not isinstance(v, (int, float)):
                raise ConfigError(f"{key}.{m}: must be a number, got {v!r}")
    check_axes(spec)
    if doc.get("search") is not None:
        spec.search = search_from_mapping(doc["search"], spec)
    return spec


def search_from_mapping(doc: Any, spec: SweepSpec) -> SearchSpec:
    """The search block; ConfigError naming search.<key>."""
    if not isinstance(doc, dict) or set(doc) - {"parameters", "objective", "trials"}:
        raise ConfigError("search: a mapping of parameters, objective, trials")
    if not spec.in_process:
        raise ConfigError("search: needs an in_process controller (its gains are what is searched)")
    params = {}
    for name, rng in (doc.get("parameters") or {}).items():
        key, _, index = str(name).partition("[")
        if key not in spec.controller or key == "in_process":
            raise ConfigError(f"search.parameters.{name}: not a key of the controller ({', '.join(spec.controller)})")
        current = spec.controller[key]
        if index:
            k = index.rstrip("]")
            if not k.isdigit() or not isinstance(current, list) or int(k) >= len(current):
                raise ConfigError(f"search.parameters.{name}: controller.{key} has no element {k}")
        lo, hi = _number_list(f"search.parameters.{name}", rng, 2)
        if not (isinstance(lo, (int, float)) and isinstance(hi, (int, float)) and 0 < lo < hi):
            raise ConfigError(f"search.parameters.{name}: need [low, high] with 0 < low < high (log-uniform)")
        params[str(name)] = (float(lo), float(hi))
    if not params:
        raise ConfigError("search.parameters: name at least one controller value to search")
    objective = doc.get("objective", "settling_time")
    if objective not in METRICS:
        raise ConfigError(f"search.objective: unknown metric {objective!r} (known: {', '.join(METRICS)})")
    trials = doc.get("trials", 30)
    if not isinstance(trials, int) or trials < 1:
        raise ConfigError(f"search.trials: must be an integer >= 1, got {trials!r}")
    return SearchSpec(params, objective, trials)

def resolve_config(name: str, source: str = "") -> str:
    """A parameter file by its path (relative to the working directory or to the sweep file) or a shipped
    config/ file's name."""
    from ..core.arm import shipped_config

    for p in (Path(name), Path(source).parent / name if source else None):
        if p is not None and p.is_file():
            return str(p.resolve())
    try:
        return shipped_config(name)
    except ConfigError:
        raise ConfigError(f"config: no such file: {name}") from None


def check_axes(spec: SweepSpec) -> None:
    """ConfigError naming the first axis that is not a sim parameter (or a scenario axis) or whose values the
    sim refuses (each grid value and both ends of a range are checked)."""
    for name, (kind, v) in spec.axes.items():
        if name in SCENARIO_AXES:
            continue
        for x in v:
            try:
                case_arm(spec, {name: x})
            except ConfigError as exc:
                raise ConfigError(f"axes.{name}: {exc}") from None


def case_arm(spec: SweepSpec, overrides: dict, scenario=None):
    """The Arm (core.arm) of the spec's file with the scenario's parameters and `overrides` (sim parameter
    names) set: exactly what `sim` runs with for them; ConfigError naming an unknown or invalid one."""
    from ..core.arm import build_arm

    sc = spec.scenario if scenario is None else scenario
    return build_arm(spec.config, {**sc.parameters(), **overrides})
