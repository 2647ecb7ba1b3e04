"""Configuration failures: each raises ConfigError naming the field."""
import pytest

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.arm import build_arm, load_yaml
from flexarm_ros.core.config import ChainParams, ConfigError, LinkParams


def chain_from_mapping(data):
    """The chain a parameter mapping (as a file holds it) builds: the one builder's (core.arm)."""
    return build_arm(data).chain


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
    from flexarm_ros.core.arm import LINK_SPECS, SPEC, arm_values

    for f, m in metas(LinkParams).items():
        assert (LINK_SPECS[f].low, LINK_SPECS[f].high, LINK_SPECS[f].choices) == (m.low, m.high, m.choices), f
        if m.high is not None:  # the core refuses what the node's declaration refuses, naming the field
            default = getattr(LinkParams(), f)
            value = (m.high * 10 + 1,) if isinstance(default, tuple) else type(default)(m.high * 10 + 1)
            bad = dataclasses.replace(LinkParams(), **{f: value})
            with pytest.raises(ConfigError, match=rf"^l1\.{f}(\[0\])?: must be in"):
                bad.validated("l1")
    values = arm_values(None, {"links": ["a", "b", "c"]})
    for i, name in enumerate(("a", "b", "c")):
        assert values[f"{name}.area"] == default_link(i).area == THIN_LINKS[min(i, 1)].area
    assert values["b.inertia"] == 8.218e-9 != values["a.inertia"]  # link 2 is the thin arm's second link
    sim = Simulator(ChainModel(ChainParams(links=THIN_LINKS)), SimSettings())
    assert list(sim.kp) == [SPEC["servo_kp"].default] * 2 and list(sim.kd) == [SPEC["servo_kd"].default] * 2
    assert SPEC["servo_kp"].read_only is False and SPEC["dt"].read_only is True  # Simulator.RUNTIME_SETTINGS


# --- what mutation testing found unbacked (bench/bench_mutation.py --modules config): each message in full,
# both sides of every bound and switch, every mapping form a parameter file can take

def _message(fn, *args, **kw) -> str:
    with pytest.raises(ConfigError) as exc:
        fn(*args, **kw)
    return str(exc.value)


def test_a_number_is_checked_on_both_sides_of_each_bound():
    from flexarm_ros.core.config import _check_number as number

    assert number("x", 2) == 2.0 and type(number("x", 2)) is float
    assert number("x", -5.0) == -5.0  # no bound given: any finite number
    assert number("x", 0.0, low=0.0) == 0.0  # low is inclusive unless strict
    assert number("x", 5.0, low=0.0, strict_low=True) == 5.0
    assert number("x", 1.0, high=1.0) == 1.0  # high is inclusive
    assert _message(number, "x", 0.0, low=0.0, strict_low=True) == "x: must be > 0.0, got 0.0"
    assert _message(number, "x", -1e-9, low=0.0) == "x: must be >= 0.0, got -1e-09"
    assert _message(number, "x", 1.5, high=1.0) == "x: must be <= 1.0, got 1.5"
    assert _message(number, "x", True) == "x: must be a number, got True"  # a YAML true is not 1
    assert _message(number, "x", "1") == "x: must be a number, got '1'"
    assert _message(number, "x", float("nan")) == "x: must be finite, got nan"


def test_a_choice_names_its_choices():
    assert LinkParams(basis="eigen").validated("b").basis == "eigen"
    assert _message(LinkParams(basis="fourier").validated, "b") == "b.basis: must be one of eigen, eigen+static, got 'fourier'"
    assert _message(build_arm, None, {"link2.basis": "fourier"}) == (
        "link2.basis: must be one of eigen, eigen+static, got 'fourier'")


def test_a_link_names_itself_link_unless_told_and_root_damping_needs_a_compliant_clamp():
    assert LinkParams().validated() == LinkParams()
    assert _message(LinkParams(modes=0).validated) == "link.modes: must be in [1, 12], got 0"
    assert _message(LinkParams(modes=2.5).validated) == "link.modes: must be an integer from 1 to 12, got 2.5"
    assert _message(LinkParams(root_damping=0.1).validated) == (
        "link.root_damping: needs a compliant clamp (link.root_stiffness > 0), got root_damping 0.1 with a rigid clamp")
    assert LinkParams(root_damping=0.1, root_stiffness=5.0, hub_inertia=1e-3).validated().root_damping == 0.1


def test_a_chains_messages_name_the_field_alone():
    assert _message(ChainParams(links=()).validated) == "links: need at least one link"
    assert _message(ChainParams(links=("link1",)).validated) == "links[0]: must be a LinkParams, got str"
    assert _message(ChainParams(gravity=-1.0).validated).startswith("gravity: ")  # no prefix on a chain field


def test_a_compliant_clamp_needs_inertia_on_the_hubs_side_a_hub_or_a_rotor():
    clamp = LinkParams(root_stiffness=0.5)  # below 1 N m/rad too: any compliant clamp
    need = "links[0].root_stiffness: a compliant clamp needs inertia on the hub's side"
    assert _message(ChainParams(links=(clamp,)).validated).startswith(need)
    # the rotor's J_m (the pair's first value), not its gear ratio, is the inertia
    assert _message(ChainParams(links=(clamp,), rotors=((0.0, 50.0),)).validated).startswith(need)
    assert ChainParams(links=(clamp,), rotors=((1e-4, 50.0),)).validated().rotors == ((1e-4, 50.0),)
    assert ChainParams(links=(replace_link(clamp, hub_inertia=1e-3),)).validated().links[0].hub_inertia == 1e-3


def replace_link(link, **changes):
    import dataclasses

    return dataclasses.replace(link, **changes)


def test_rotors_are_one_pair_per_joint_of_non_negative_numbers():
    two = (LinkParams(), LinkParams())
    assert ChainParams(links=two, rotors=((1e-4, 10.0), (2e-4, 20.0))).validated().rotors[1] == (2e-4, 20.0)
    assert _message(ChainParams(links=two, rotors=((1e-4, 10.0),)).validated) == (
        "rotors: need 2 (J_m, K_g) pairs (one per joint), got 1")
    one = (LinkParams(),)
    assert _message(ChainParams(links=one, rotors=((1e-4,),)).validated) == "rotors[0]: need (J_m, K_g), got (0.0001,)"
    assert _message(ChainParams(links=one, rotors=((-1.0, 10.0),)).validated) == "rotors[0].J_m: must be >= 0.0, got -1.0"
    assert _message(ChainParams(links=one, rotors=((1e-4, -2.0),)).validated) == "rotors[0].K_g: must be >= 0.0, got -2.0"
    assert ChainParams(links=one, rotors=((0.0, 0.0),)).validated().rotors == ((0.0, 0.0),)  # zero is allowed


def test_with_links_changes_every_link_and_validates():
    chain = ChainParams(links=(LinkParams(length=1.0), LinkParams(length=2.0)), payload_mass=0.5)
    both = chain.with_links(theory="timoshenko")
    assert [lk.theory for lk in both.links] == ["timoshenko", "timoshenko"]
    assert [lk.length for lk in both.links] == [1.0, 2.0] and both.payload_mass == 0.5
    assert _message(chain.with_links, length=-1.0).startswith("links[0].length")


def test_a_mapping_builds_the_chain_it_says():
    from flexarm_ros.core.config import LINK_FIELDS

    # without `links`, the links are link1 and link2
    chain = chain_from_mapping({"link1": {"length": 2.0}, "link2": {"length": 3.0}})
    assert [lk.length for lk in chain.links] == [2.0, 3.0]
    assert _message(chain_from_mapping, {"links": ["a"], "a": 5}) == "a: must be a mapping of link parameters, got 5"
    assert f"(known: {', '.join(LINK_FIELDS)})" in _message(chain_from_mapping, {"links": ["a"], "a": {"x": 1}})
    ratios = chain_from_mapping({"links": ["a"], "a": {"damping_ratios": [0.01, 0.02]}}).links[0].damping_ratios
    assert ratios == (0.01, 0.02)
    assert chain_from_mapping({"links": ["a"], "a": {"damping_ratios": None}}).links[0].damping_ratios == ()
    assert _message(chain_from_mapping, {"links": ["a"], "a": {"damping_ratios": "x"}}) == (
        "a.damping_ratios: must be a list of ratios, got 'x'")
    chain = chain_from_mapping({"links": ["a", "b"], "gravity": 9.81, "payload_mass": 0.2,
                                "actuator": {"rotor_inertia": [1e-4, 2e-4], "gear_ratio": [50.0, 100.0]}})
    assert (chain.gravity, chain.payload_mass) == (9.81, 0.2)
    assert chain.rotors == ((1e-4, 50.0), (2e-4, 100.0))


def test_rotors_from_the_actuator_values():
    """The motors' rotors from actuator.rotor_inertia and gear_ratio: a flat key over the block, a scalar
    override every joint's, gear ratio 1 unless said, none without a rotor inertia."""
    assert chain_from_mapping({}).rotors == ()
    assert build_arm(None, {"actuator.rotor_inertia": 1e-4}).chain.rotors == ((1e-4, 1.0), (1e-4, 1.0))
    assert build_arm({"actuator": {"rotor_inertia": [1e-4, 0.0]}}, {"actuator.gear_ratio": 50.0}).chain.rotors == (
        (1e-4, 50.0), (0.0, 50.0))
    assert build_arm({"actuator": {"rotor_inertia": [1e-4, 0.0]}, "actuator.rotor_inertia": [2e-4, 0.0]}
                     ).chain.rotors == ((2e-4, 1.0), (0.0, 1.0))
    need = "actuator.rotor_inertia: need 2 values (one per joint), got 1"
    assert _message(chain_from_mapping, {"actuator": {"rotor_inertia": [1e-4]}}) == need


def test_a_parameter_file_unwraps_its_node_or_its_wildcard(tmp_path):
    from flexarm_ros.core.config import parameters_from_yaml

    def read(text):
        p = tmp_path / "p.yaml"
        p.write_text(text, encoding="utf-8")
        return parameters_from_yaml(str(p))

    assert read("flexarm_sim:\n  ros__parameters:\n    gravity: 1.0  # m/s², a non-ASCII comment\n") == {"gravity": 1.0}
    assert read("gravity: 1.0\n") == {"gravity": 1.0}  # a plain mapping of one value stays as it is
    assert read("a: {b: 1}\n") == {"a": {"b": 1}}
    assert read("/**:\n  ros__parameters:\n    gravity: 2.0\nother: 1\n") == {"gravity": 2.0}
    p = tmp_path / "list.yaml"
    p.write_text("- 1\n- 2\n")
    assert _message(parameters_from_yaml, str(p)) == f"config: {p} must hold a mapping, got list"


def test_assignments_read_name_value_as_yaml():
    from flexarm_ros.core.config import assignments

    assert assignments(["a=1", "b=[1, 2]", "c=x=y"]) == {"a": 1, "b": [1, 2], "c": "x=y"}
    assert assignments(None) == {} and assignments([]) == {}
    assert _message(assignments, ["a"]) == "--set 'a': write NAME=VALUE"
    assert _message(assignments, ["=1"], option="-p") == "-p '=1': write NAME=VALUE"
