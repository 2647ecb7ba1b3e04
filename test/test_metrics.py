"""evaluate's metrics (runs/metrics.py, pure numpy) on runs built here with known answers, and the sim
parameters a scenario sets (runs/scenario.py)."""
import math

import numpy as np
import pytest

from flexarm_ros.runs.metrics import check, run_metrics
from flexarm_ros.runs.run_data import columns
from flexarm_ros.runs.scenario import Scenario


def synthetic_run(t_settle=1.0, t_end=2.0, dt=1e-3):
    """Joint 1 ramps 0 → 0.5 rad until t_settle and stays; joint 2 stays at 0; link 2's tip rings at 2 Hz
    with 3 mm after t_settle (1 mm on link 1); root moments a known triangle peaking at 4 N m."""
    cols = columns(2)
    t = np.arange(0.0, t_end + dt / 2, dt)
    data = np.zeros((t.size, len(cols)))
    data[:, 0] = t
    data[:, cols.index("theta1")] = 0.5 * np.minimum(t / t_settle, 1.0)
    ring = np.where(t >= t_settle, np.sin(2 * np.pi * 2.0 * (t - t_settle)), 0.0)
    data[:, cols.index("tip_v1")] = 1e-3 * ring
    data[:, cols.index("tip_v2")] = 3e-3 * ring
    data[:, cols.index("root_moment1")] = 4.0 * np.maximum(0.0, 1 - np.abs(t - 0.5) / 0.25)
    data[:, cols.index("root_moment2")] = -1.0
    data[:, cols.index("tau1")] = np.where(t < t_settle, 0.7, 0.0)
    return cols, data, t


def test_residual_vibration_root_moment_and_torque_against_their_definitions():
    cols, data, t = synthetic_run()
    m = run_metrics(cols, data, target=[0.5, 0.0], theta0=[0.0, 0.0], tolerance=5e-3)
    # settling: the first sample from which |θ1 − 0.5| ≤ 5 mrad stays true: θ1 = 0.495 at t = 0.99 s
    assert m["settling_time"] == pytest.approx(0.99, abs=1.5e-3)
    # residual: from settling on, the worst link (link 2): RMS of 3 mm·sin over whole periods ≈ 3 mm/√2
    after = t >= m["settling_time"] - 1e-12
    expected_rms = math.sqrt(np.mean(data[after, cols.index("tip_v2")] ** 2))
    assert m["residual_tip_rms"] == pytest.approx(expected_rms, rel=1e-12)
    assert m["residual_tip_rms"] == pytest.approx(3e-3 / math.sqrt(2), rel=2e-2)
    assert m["residual_tip_peak"] == pytest.approx(3e-3, rel=1e-6)
    assert m["peak_root_moment"] == pytest.approx(4.0, rel=1e-9)  # link 1's triangle beats link 2's 1 N m
    assert m["peak_torque"] == pytest.approx(0.7)
    assert m["overshoot"] == 0.0 and m["steady_state_error"] == pytest.approx(0.0, abs=1e-12)
    # 10 % → 90 % of a linear ramp over 1 s: 0.8 s
    assert m["rise_time"] == pytest.approx(0.8, abs=2e-3)


def test_a_run_that_never_settles_reports_inf_and_its_last_quarter():
    cols, data, t = synthetic_run()
    m = run_metrics(cols, data, target=[0.7, 0.0], theta0=[0.0, 0.0], tolerance=5e-3)
    assert m["settling_time"] == math.inf
    last = t >= t[-1] - 0.25 * (t[-1] - t[0])
    assert m["residual_tip_rms"] == pytest.approx(math.sqrt(np.mean(data[last, cols.index("tip_v2")] ** 2)))
    assert check(m, {"settling_time": 3.0}, {}) == ["settling_time = inf > 3"]


def test_a_scenario_sets_its_payload_disturbances_and_initial_state_on_the_sim():
    sc = Scenario(target=[0.6, -0.8], duration=4.0, payload_mass=0.25, payload_inertia=1e-3,
                  initial_positions=[0.1, 0.2], disturbances=[{"start": 1.0, "end": 1.5, "torque": [0.5, 0.0]}])
    p = sc.parameters()
    assert p["payload_mass"] == 0.25 and p["payload_inertia"] == 1e-3
    assert p["initial_positions"] == [0.1, 0.2] and p["end_time"] == 4.0 and p["lockstep"] is True
    assert p["disturbance"] == [1.0, 1.5, 0.5, 0.0]
    with pytest.raises(ValueError, match=r"disturbances\[0\]"):
        Scenario(target=[0.0], disturbances=[{"start": 1.0}]).parameters()
