"""The shipped lab-arm presets load as the node reads them, and their first modes are what docs/lab_arms.md's
table says (to its printed digits)."""
import math
import re

import numpy as np
import pytest

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.arm import load_yaml
from flexarm_ros.core.linear import frequencies
from flexarm_ros.core.simulator import Simulator
from flexarm_ros.core.arm import build_configuration, arm_values
from conftest import ROOT

PRESETS = ("quanser_rotary_flexible_link", "quanser_2dof_serial_flexible_link",
           "quanser_2dof_serial_flexible_link_datasheet", "deluca_siciliano_two_link")


def node_configuration(name):
    return build_configuration(arm_values(str(ROOT / "config" / f"{name}.yaml")))


@pytest.mark.parametrize("name", PRESETS)
def test_each_preset_loads_as_the_node_reads_it_and_has_the_modes_docs_lab_arms_states(name):
    chain, settings, node = node_configuration(name)
    assert chain == load_yaml(str(ROOT / "config" / f"{name}.yaml"))  # the offline tools read the same arm
    text = (ROOT / "config" / f"{name}.yaml").read_text()
    assert f"ros2 run flexarm_ros sim --ros-args --params-file config/{name}.yaml" in text
    model = ChainModel(chain)
    sim = Simulator(model, settings)
    for _ in range(50):
        assert sim.update()
    theta = [0.0] * len(chain.links)
    held = frequencies(model, theta, hold_joints=True).frequencies_hz
    free = frequencies(model, theta).frequencies_hz
    assert 0.1 < held[0] < free[0] < 100.0
    row = re.search(rf"^\| `{name}.yaml` \|[^|]*\| ([^|]*) Hz \| ([^|]*) Hz \|$",
                    (ROOT / "docs" / "lab_arms.md").read_text(), re.M)
    assert row, name
    for stated, got in zip(row.groups(), (held, free)):
        for text, f in zip(stated.split(", "), got[:3]):
            digit = 10.0 ** -(len(text.split(".")[1]) if "." in text else 0)  # the last printed digit
            assert abs(float(text) - f) <= 0.6 * digit, (name, stated, got[:3])


def test_the_rotary_link_clamp_is_calibrated_to_the_measured_mode():
    """Rigid clamp: the strip's first mode, hub held, is the clamped-free closed form β₁²/(2π)√(EI/(ρAL⁴)),
    19 % above the measured 2.94 Hz; the preset's compliant clamp (root_stiffness, fitted by identify
    --frequencies) brings it to 2.94 Hz, and its ζ is the measured 0.034."""
    from dataclasses import replace

    chain, settings, _ = node_configuration("quanser_rotary_flexible_link")
    lk = chain.links[0]
    rigid = replace(chain, links=(replace(lk, root_stiffness=0.0),))
    f_rigid = frequencies(ChainModel(rigid), [0.0], hold_joints=True).frequencies_hz[0]
    beta = 1.875104068711961  # cos β cosh β = −1
    closed = beta ** 2 / (2 * math.pi) * math.sqrt(lk.youngs_modulus * lk.inertia /
                                                     (lk.density * lk.area * lk.length ** 4))
    assert f_rigid == pytest.approx(closed, rel=1e-4)
    assert lk.mass == pytest.approx(0.065, rel=1e-3)  # the quoted link mass
    assert 1.15 < f_rigid / 2.94 < 1.25  # the documented gap of a perfectly rigid clamp
    sp = frequencies(ChainModel(chain), [0.0], hold_joints=True)
    print(f"\nrotary flexible link, hub held: rigid clamp {f_rigid:.3f} Hz, calibrated {sp.frequencies_hz[0]:.3f} Hz "
          "(measured 2.94 Hz)")
    assert sp.frequencies_hz[0] == pytest.approx(2.94, rel=1e-3) and sp.damping_ratio[0] == pytest.approx(0.034)
    # the SRV02 at the preset's 10 V: stall torque η_g η_m K_g k_t V / R_m
    a = Simulator(ChainModel(chain), settings).actuators
    assert a.stall_torque(np.array([10.0]))[0] == pytest.approx(0.9 * 0.69 * 70 * 7.68e-3 * 10 / 2.6, rel=1e-12)


def test_the_2dof_arm_counts_its_encoders_through_the_gears_and_reads_its_gauges_as_calibrated():
    """The node reads the preset's encoder counts and the gauges' fitted sensitivity (the identify job's values)."""
    import yaml

    _, settings, _ = node_configuration("quanser_2dof_serial_flexible_link")
    counts = settings.sensors["joint_position"].counts_per_revolution
    np.testing.assert_allclose(2 * math.pi / np.array(counts), [1.534e-5, 3.07e-5], rtol=2e-3)
    job = yaml.safe_load((ROOT / "config" / "identify_quanser_2dsfl.yaml").read_text())
    scale = settings.sensors["root_wrench"].scale_factor
    assert "sensors.root_wrench.scale_factor[0]" in job["free"] and min(scale) > 1.1  # fitted, and not 1
