"""The README's two controller recipes do what the README says of them: each tolerates the loop delay it
states and fails at the delay it names, and bench/controller_runs.py runs exactly the recipes shown.

The delay is the lockstep loop's (`command_delay_steps`, each answer applied d steps of dt = 1 ms after
the state it answers), run in process by runs.closed_loop, which is tested equal to the `pd_controller`
node in lockstep bit for bit (test_ros_lockstep.py): a verdict in simulation time, the same on every
machine. Success is the bench's: no fault, within 5e-3 rad of the target and at rest (|θ̇| < 1e-2 rad/s)
by t = 10 s, and never out of the band once there.
"""
import re
import sys

import numpy as np
import pytest

from conftest import ROOT
from test_readme import README, readme_commands

pytestmark = pytest.mark.physics

sys.path.insert(0, str(ROOT / "bench"))

END = 10.0  #: s of simulation time per run, as the bench's lockstep runs


def _p_values(words: list[str]) -> dict:
    """{name: value} of the `-p name:=value` arguments of one command line (YAML values)."""
    import yaml

    out = {}
    for k, w in enumerate(words[:-1]):
        if w == "-p":
            name, value = words[k + 1].split(":=", 1)
            out[name] = yaml.safe_load(value)
    return out


def readme_recipe(lockstep: bool) -> tuple[dict, dict]:
    """(sim -p values, pd_controller -p values) of the README's recipe on the thick arm: the sim line with
    `lockstep:=true` or the one without it, and the pd_controller line after it."""
    cmds = readme_commands()
    for k, words in enumerate(cmds):
        if words[:3] == ["python", "-m", "flexarm_ros.sim"] and "config/thick_arm.yaml" in words:
            sim = _p_values(words)
            if bool(sim.pop("lockstep", False)) != lockstep:
                continue
            pd = next(c for c in cmds[k + 1:] if c[:3] == ["python", "-m", "flexarm_ros.pd_controller"])
            return sim, _p_values(pd)
    raise AssertionError(f"the README shows no {'lockstep' if lockstep else 'real-time'} recipe on the thick arm")


def stated_margin(lockstep: bool) -> tuple[int, int]:
    """(tolerated, failing) loop delay in ms the README states for the recipe."""
    which = "lockstep" if lockstep else "real-time"
    m = re.search(rf"the {which} recipe tolerates (\d+) ms of loop delay \(`command_delay_steps` (\d+) fails\)",
                  " ".join(README.split()))
    assert m, f"the README states no delay margin for its {which} recipe"
    return int(m.group(1)), int(m.group(2))


def settles_and_holds(sim_values: dict, pd_values: dict, delay_steps: int) -> tuple[bool, str]:
    from flexarm_ros.control.pd import JointPD
    from flexarm_ros.core.chain import ChainModel
    from flexarm_ros.core.simulator import Simulator
    from flexarm_ros.core.arm import build_configuration, arm_values
    from flexarm_ros.runs import closed_loop

    chain, settings, _ = build_configuration(arm_values(ROOT / "config" / "thick_arm.yaml", sim_values))
    assert settings.dt == 1e-3  # the delay in ms is the delay in steps
    sim = Simulator(ChainModel(chain), settings)
    target = np.array(pd_values["target"], dtype=float)
    cols, data, fault = closed_loop.run(sim, JointPD(pd_values["kp"], pd_values["kd"]), END, setpoint=target,
                                        delay_steps=delay_steps)
    if fault:
        return False, f"fault: {fault}"
    th, thd = data[:, [cols.index("theta1"), cols.index("theta2")]], data[:, [cols.index("theta_dot1"),
                                                                              cols.index("theta_dot2")]]
    err = np.abs(th - target).max(axis=1)
    inside = (err < 5e-3) & (np.abs(thd).max(axis=1) < 1e-2)
    if not inside.any():
        return False, f"never settled (final error {err[-1]:.3g} rad)"
    first = int(np.argmax(inside))
    if not (err[first:] < 5e-3).all() or not inside[-1]:
        return False, f"settled at {data[first, 0]:.3f} s, then left the target or was not at rest at the end"
    return True, f"settled at {data[first, 0]:.3f} s and held"


@pytest.mark.parametrize("lockstep", [True, False], ids=["lockstep recipe", "real-time recipe"])
def test_a_recipe_tolerates_the_delay_the_readme_states_and_fails_at_the_one_it_names(lockstep):
    sim_values, pd_values = readme_recipe(lockstep)
    ok_delay, fail_delay = stated_margin(lockstep)
    assert fail_delay > ok_delay
    ok, why = settles_and_holds(sim_values, pd_values, ok_delay)
    assert ok, f"{ok_delay} ms: {why}"
    ok, why = settles_and_holds(sim_values, pd_values, fail_delay)
    assert not ok, f"{fail_delay} ms: {why} (the README says it fails)"


def test_the_real_time_recipe_holds_where_the_lockstep_one_fails():
    """The reason the real-time recipe exists: it holds at the loop delay the lockstep recipe fails at (the
    README's figure; that the lockstep recipe fails there is the test above)."""
    fail_delay = stated_margin(True)[1]
    ok, why = settles_and_holds(*readme_recipe(False), fail_delay)
    assert ok, f"the real-time recipe at {fail_delay} ms: {why}"


@pytest.mark.parametrize("lockstep", [True, False], ids=["lockstep recipe", "real-time recipe"])
def test_the_bench_runs_the_readme_recipes(lockstep):
    """bench/controller_runs.py (real time: geared, lockstep: direct) runs the very values the README shows."""
    from recipes import RECIPES  # bench/recipes.py

    sim_values, pd_values = readme_recipe(lockstep)
    bench_sim, bench_pd, _ = RECIPES["direct" if lockstep else "geared"]
    assert bench_sim == sim_values
    assert bench_pd == pd_values


@pytest.mark.parametrize("lockstep, name", [(True, "recipe_lockstep.yaml"), (False, "recipe_realtime.yaml")])
def test_the_recipe_files_are_the_readme_s_sim_settings(lockstep, name):
    """config/recipe_*.yaml (the launch file's `overrides:=`) set exactly what the README's sim line sets on top
    of thick_arm.yaml (but lockstep itself, a launch argument)."""
    from flexarm_ros.core.config import parameters_from_yaml

    sim_values, _ = readme_recipe(lockstep)
    got = parameters_from_yaml(str(ROOT / "config" / name))
    flat = {f"{k}.{f}": v for k, fields in got.items() if isinstance(fields, dict) for f, v in fields.items()}
    flat.update({k: v for k, v in got.items() if not isinstance(v, dict)})
    assert flat == sim_values
