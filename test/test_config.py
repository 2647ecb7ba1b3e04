"""Configuration failures: each raises ConfigError naming the field."""
import pytest

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, ConfigError, LinkParams, chain_from_mapping, load_yaml


@pytest.mark.parametrize("field,value,needle", [
    ("length", -1.0, "links[0].length"),
    ("length", float("nan"), "links[0].length"),
    ("modes", 0, "links[0].modes"),
    ("modes", 2.5, "links[0].modes"),
    ("theory", "bernoulli", "links[0].theory"),
    ("basis", "fourier", "links[0].basis"),
    ("poisson_ratio", 0.7, "links[0].poisson_ratio"),
    ("damping_ratio", -0.1, "links[0].damping_ratio"),
    ("density", "heavy", "links[0].density"),
])
def test_bad_link_value_names_the_field(field, value, needle):
    with pytest.raises(ConfigError, match=needle.replace("[", r"\[").replace("]", r"\]")):
        ChainModel(ChainParams(links=(LinkParams(**{field: value}),)))


def test_bad_chain_values_name_the_field():
    with pytest.raises(ConfigError, match="gravity"):
        ChainParams(gravity=-9.81).validated()
    with pytest.raises(ConfigError, match="payload_mass"):
        ChainParams(payload_mass=float("inf")).validated()
    with pytest.raises(ConfigError, match="stiffening"):
        ChainParams(stiffening="yes").validated()
    with pytest.raises(ConfigError, match="links"):
        ChainParams(links=()).validated()


def test_mapping_errors_name_the_link_and_key():
    with pytest.raises(ConfigError, match=r"link2\.lenght: unknown link parameter"):
        chain_from_mapping({"links": ["link1", "link2"], "link2": {"lenght": 1.0}})
    with pytest.raises(ConfigError, match=r"elbow\.length"):
        chain_from_mapping({"links": ["elbow"], "elbow": {"length": 0.0}})
    with pytest.raises(ConfigError, match="links: must be a non-empty list"):
        chain_from_mapping({"links": []})


def test_yaml_files_load_and_bad_files_are_named(tmp_path, root):
    for name in ("thin_arm", "thick_arm", "spinup_beam"):
        chain = load_yaml(str(root / "config" / f"{name}.yaml"))
        assert chain.links[0].density == 2766.7
    assert load_yaml(str(root / "config" / "thick_arm.yaml")).links[1].length == 0.25
    with pytest.raises(ConfigError, match="no such file"):
        load_yaml(str(tmp_path / "missing.yaml"))
    bad = tmp_path / "bad.yaml"
    bad.write_text("a: [1, 2\n")
    with pytest.raises(ConfigError, match="not valid YAML"):
        load_yaml(str(bad))
    bad.write_text("/**:\n  ros__parameters:\n    links: [l1]\n    l1: {modes: 0}\n")
    with pytest.raises(ConfigError, match=r"l1\.modes"):
        load_yaml(str(bad))


def test_sim_help_prints_usage_and_the_parameter_table_and_exits_0(root):
    import subprocess
    import sys

    res = subprocess.run([sys.executable, "-m", "flexarm_ros.sim", "--help"], capture_output=True, text=True,
                         cwd=root, timeout=60)
    assert res.returncode == 0
    assert "usage: sim" in res.stdout and "| `servo_kp` |" in res.stdout and "| `<link>.basis` |" in res.stdout


def test_one_definition_per_value_the_ros_declarations_derive_from_the_core():
    """A default or a range is written once, beside the core field (core.parameters); the node's
    declarations, the per-link defaults and the simulator's servo defaults all come from it."""
    import dataclasses

    from flexarm_ros.core.chain import ChainModel
    from flexarm_ros.core.config import THIN_LINKS, LinkParams, default_link
    from flexarm_ros.core.parameters import metas
    from flexarm_ros.core.simulator import SimSettings, Simulator
    from flexarm_ros.ros.sim.params import LINK_SPECS, SPEC, values_from_file

    for f, m in metas(LinkParams).items():
        assert (LINK_SPECS[f].low, LINK_SPECS[f].high, LINK_SPECS[f].choices) == (m.low, m.high, m.choices), f
        if m.high is not None:  # the core refuses what the node's declaration refuses, naming the field
            default = getattr(LinkParams(), f)
            value = (m.high * 10 + 1,) if isinstance(default, tuple) else type(default)(m.high * 10 + 1)
            bad = dataclasses.replace(LinkParams(), **{f: value})
            with pytest.raises(ConfigError, match=rf"^l1\.{f}(\[0\])?: must be in"):
                bad.validated("l1")
    values = values_from_file(None, {"links": ["a", "b", "c"]})
    for i, name in enumerate(("a", "b", "c")):
        assert values[f"{name}.area"] == default_link(i).area == THIN_LINKS[min(i, 1)].area
    assert values["b.inertia"] == 8.218e-9 != values["a.inertia"]  # link 2 is the thin arm's second link
    sim = Simulator(ChainModel(ChainParams(links=THIN_LINKS)), SimSettings())
    assert list(sim.kp) == [SPEC["servo_kp"].default] * 2 and list(sim.kd) == [SPEC["servo_kd"].default] * 2
    assert SPEC["servo_kp"].read_only is False and SPEC["dt"].read_only is True  # Simulator.RUNTIME_SETTINGS
