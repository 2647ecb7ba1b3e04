"""One arm, one grammar (core.arm): every documented parameter name, fed to every entry point that takes
`--set` / `set=` / a parameter file, is accepted there and means the same arm.

Entry points: the builder itself (what `sim` runs: the node hands its declared values to Arm.from_values),
a parameter file, the offline tools' --set (offline, linearize, frequencies, describe: cli.arms), the gym's
set=, identify's --set and --free (a job's set: mapping), a sweep axis (sweep.spec.case_arm) and evaluate's
--set (the -p values it hands the sim: core.arm.node_overrides).
"Means the same": the built chain, simulator settings and host values are equal to the builder's, and
differ from the preset's (the name reached the arm).
"""
import argparse
import math

import pytest
import yaml

from flexarm_ros.core.arm import (LINK_SPECS, SIM_PARAMETERS, Arm, arm_values, build_arm, get_value, node_overrides,
                                  set_values)
from flexarm_ros.core.config import ConfigError

from conftest import ROOT

pytestmark = pytest.mark.physics

PRESET = str(ROOT / "config" / "quanser_2dof_serial_flexible_link.yaml")

#: values for the names whose rules tie them to others (a rate to dt, a breakaway to its Coulomb level, …);
#: every other name gets a generic value inside its declared range (_changed)
SPECIFIC = {
    "links": None,  # decides the names: not an override (set_values refuses it)
    "joint_names": ["shoulder", "elbow"],
    "dt": 0.0005,
    "publish_rate": 500.0,
    "sensor_rate": 50.0,
    "marker_rate": 25.0,
    "lockstep_period": 0.004,
    "disturbance": [1.0, 1.5, 0.1, -0.05],
    "initial_positions": [0.1, -0.2],
    "actuator.static_friction": [1.2, 0.12],  # above the preset's Coulomb levels and the override's
    "actuator.coulomb_friction": [0.5, 0.05],
    "actuator.stribeck_velocity": [0.2, 0.2],
    "sensors.joint_velocity.derivative_of_position": None,  # needs a low-pass on every joint: below
    "damping_ratios": [0.01, 0.02],
    "root_damping": None,  # needs a compliant clamp: below
    "modes": 3,
    "theory": "timoshenko",
}
#: names set in pairs (the second needs the first)
PAIRS = {  # name: (what it needs, its value)
    "sensors.joint_velocity.derivative_of_position": ({"sensors.joint_velocity.lowpass_hz": [50.0, 50.0]}, True),
    "root_damping": ({"root_stiffness": 50.0}, 0.1),
}


def _changed(spec, default):
    """A valid value of `spec` other than `default` (the preset's value)."""
    if spec.choices:
        return next(c for c in spec.choices if c != default)
    if isinstance(default, bool):
        return not default
    if isinstance(default, str):
        return default + "_x"
    if isinstance(default, list) and spec.per_joint:
        return [_changed_number(spec, x) for x in default]
    return _changed_number(spec, default)


def _changed_number(spec, x):
    lo = spec.low if spec.low is not None else -1e9
    hi = spec.high if spec.high is not None else 1e9
    if isinstance(spec.default, int) and not isinstance(spec.default, bool):
        return int(x + 1 if x + 1 <= hi else x - 1)
    y = x * 1.25 if x else min(lo + 0.25 * min(hi - lo, 1.0), hi)
    if y > hi:
        y = x - 0.25 * (x - lo)
    elif y < lo:
        y = x + 0.25 * (hi - x)
    return float(y)


def _context(name: str, base: dict) -> dict:
    """What makes a sensor model's field matter: the model on (a type with noise), and for a correlation
    time its dynamic bias, for a damping ratio its low-pass (an inactive model is left out of the arm)."""
    if not name.startswith("sensors."):
        return {}
    sensor, field = name.split(".")[1:]
    out = {}
    if base[f"sensors.{sensor}.type"] == "none" and field != "type":
        out[f"sensors.{sensor}.type"] = "gaussian"
    out[f"sensors.{sensor}.stddev"] = 0.01
    if field == "dynamic_bias_correlation_time":
        out[f"sensors.{sensor}.dynamic_bias_stddev"] = 0.01
    if field == "lowpass_zeta":
        out[f"sensors.{sensor}.lowpass_hz"] = 50.0
    return {k: v for k, v in out.items() if k != name}


def _cases():
    """(name, what it needs, its value) for every parameter of the table, each link's fields under link1 and link2."""
    base = arm_values(PRESET)
    out = []
    names = [s.name for s in SIM_PARAMETERS] + [f"{lk}.{f}" for lk in ("link1", "link2") for f in LINK_SPECS]
    spec_of = {s.name: s for s in SIM_PARAMETERS} | {f"{lk}.{f}": LINK_SPECS[f] for lk in ("link1", "link2")
                                                      for f in LINK_SPECS}
    for name in names:
        key = name.split(".", 1)[1] if name.startswith(("link1.", "link2.")) else name
        prefix = name[: len(name) - len(key)]
        if key in PAIRS:
            needs, value = PAIRS[key]
            out.append((name, {prefix + k: v for k, v in needs.items()}, value))
        elif key in SPECIFIC:
            if SPECIFIC[key] is not None:
                out.append((name, {}, SPECIFIC[key]))
        else:
            out.append((name, _context(name, base), _changed(spec_of[name], base[name])))
    return out


CASES = _cases()


def _entry_points(overrides):
    """{entry point: the Arm it builds from PRESET with `overrides`}."""
    from flexarm_ros.cli.arms import arm_of
    from flexarm_ros.gym.env import arm_config
    from flexarm_ros.identify import base_configuration
    from flexarm_ros.runs.scenario import Scenario
    from flexarm_ros.sweep.spec import SweepSpec, case_arm

    out = {"build_arm": build_arm(PRESET, overrides)}
    out["--set (offline, linearize, frequencies, describe)"] = arm_of(argparse.Namespace(
        config=PRESET, set=[f"{k}={yaml.safe_dump(v, default_flow_style=True).strip()}"
                            .replace("\n...", "") for k, v in overrides.items()]))
    out["gym set="] = arm_config(PRESET, overrides)
    # what evaluate --set hands the sim as -p values (the node builds its arm from its declared values)
    out["evaluate --set (the node's -p)"] = build_arm(PRESET, node_overrides(PRESET, overrides))
    out["identify job set:"] = Arm.from_values(base_configuration({"config": PRESET,
                                                                   "set": list(overrides.items())}))
    spec = SweepSpec(PRESET, Scenario(target=[0.0, 0.0], duration=1.0), {"in_process": "pd"}, {})
    # a sweep case's arm with none of the scenario's own parameters: compared on the overrides alone
    spec.scenario.parameters = lambda: {}
    out["sweep axis"] = case_arm(spec, overrides)
    return out


@pytest.mark.parametrize("name, context, value", CASES, ids=[c[0] for c in CASES])
def test_every_documented_name_means_the_same_arm_at_every_entry_point(name, context, value, tmp_path):
    preset = build_arm(PRESET, context)  # what the name must change
    overrides = {**context, name: value}
    arms = _entry_points(overrides)
    ref = arms["build_arm"]
    for k, v in overrides.items():
        assert ref.values[k] == v or ref.values[k] == [v] * ref.n_joints, k  # a scalar: every joint's
    # a parameter file that sets every value (nested as a file writes it: link1: {…}, actuator: {…})
    doc: dict = {}
    for k, v in ref.values.items():
        *blocks, leaf = k.split(".")
        holder = doc
        for b in blocks:
            holder = holder.setdefault(b, {})
        holder[leaf] = v
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": doc}}))
    arms["a parameter file"] = build_arm(str(path))
    assert (ref.chain, ref.settings, ref.host) != (preset.chain, preset.settings, preset.host), \
        f"{name}: reached no part of the arm"
    for where, arm in arms.items():
        assert arm.values == ref.values, where
        assert arm.chain == ref.chain and arm.settings == ref.settings and arm.host == ref.host, where


def test_every_name_of_the_table_is_covered():
    covered = {n for n, _, _ in CASES}
    table = {s.name for s in SIM_PARAMETERS} | {f"link1.{f}" for f in LINK_SPECS}
    skipped = {n for n in table if n not in covered}
    assert skipped == {"links"}, skipped


@pytest.mark.parametrize("name, value, message", [
    ("kp", [1.0, 1.0], "kp: unknown parameter; the servo's gains and feed-forward are servo_kp"),
    ("actuator.coulomb_frictio", 0.1, "actuator.coulomb_frictio: unknown actuator parameter (known: "),
    ("link3.length", 1.0, "link3.length: unknown parameter ('link3' is not one of the links link1, link2)"),
    ("link1.lenght", 1.0, "link1.lenght: unknown link parameter (known: length, "),
    ("sensors.gyro.stddev", 1.0, "sensors.gyro.stddev: unknown sensor 'gyro' (known: "),
    ("actuator.coulomb_friction[2]", 0.1, "actuator.coulomb_friction[2]: actuator.coulomb_friction has 2 values, no [2]"),
    ("payload_mass[0]", 0.1, "payload_mass[0]: payload_mass is one value, not a list"),
    ("payload_mass", -1.0, "payload_mass: must be in [0, 10000] kg, got -1.0"),
    ("servo_kp", [1.0, math.nan], "servo_kp[1]: must be finite"),
])
def test_a_bad_name_or_value_gets_one_message_at_every_entry_point(name, value, message):
    from flexarm_ros.cli.arms import arm_of
    from flexarm_ros.gym.env import arm_config
    from flexarm_ros.identify import base_configuration

    for build in (lambda: build_arm(PRESET, {name: value}),
                  lambda: arm_config(PRESET, {name: value}),
                  lambda: Arm.from_values(base_configuration({"config": PRESET, "set": [(name, value)]})),
                  lambda: arm_of(argparse.Namespace(config=PRESET, set=[
                      f"{name}={yaml.safe_dump(value, default_flow_style=True).strip()}".replace("\n...", "")]))):
        with pytest.raises(ConfigError) as exc:
            build()
        assert str(exc.value).startswith(message), str(exc.value)


def test_indexed_names_set_and_read_one_entry():
    values = arm_values(PRESET)
    assert get_value(values, "actuator.coulomb_friction[1]") == values["actuator.coulomb_friction"][1]
    out = set_values(values, {"actuator.coulomb_friction[1]": 0.2, "link2.damping_ratios[1]": 0.05})
    assert out["actuator.coulomb_friction"] == [values["actuator.coulomb_friction"][0], 0.2]
    # modes before the one named take the link's damping_ratio, as an unset list does
    assert out["link2.damping_ratios"] == [values["link2.damping_ratio"], 0.05]
    assert get_value(values, "link2.damping_ratios[3]") == values["link2.damping_ratio"]
    assert values["actuator.coulomb_friction"] != out["actuator.coulomb_friction"]  # a copy: the base is kept
