"""How to test your own controller: copy this file, put your node's command line in CONTROLLER.

`evaluate` runs the scenario in lockstep (the sim waits for your controller's answer to every state),
so the metrics are the same on every machine and a threshold is a real verdict, not a race. The run
leaves a bag, a plot and metrics.json in the output directory for when a threshold fails.
"""
import json
import math
import sys

import pytest

from flexarm_ros.evaluate import Scenario, evaluate
from flexarm_ros.runs.metrics import run_metrics

from conftest import ROOT

pytestmark = pytest.mark.ros  # starts the sim and controllers as processes over DDS

#: your controller; {target} is replaced by the scenario's target
CONTROLLER = (f"{sys.executable} -m flexarm_ros.pd_controller --ros-args -p target:='{{target}}' "
              "-p kp:='[5.0, 0.5]' -p kd:='[0.2, 0.02]'")
#: the same controller tracking the scenario's reference trajectory ({reference_topic} replaced)
TRACKING = CONTROLLER + " -p reference_topic:={reference_topic}"
#: a move in 2 s through a via point, cubic (velocities given), from the configuration's initial state
TRAJECTORY = [{"time_from_start": 1.0, "positions": [0.3, -0.4], "velocities": [0.45, -0.6]},
              {"time_from_start": 2.0, "positions": [0.6, -0.8], "velocities": [0.0, 0.0]}]


def test_the_pd_example_settles_on_the_thick_arm(tmp_path):
    scenario = Scenario(target=[0.6, -0.8], duration=4.0,
                        sim_params={"link1.damping_ratio": 0.01, "link2.damping_ratio": 0.01})
    result = evaluate(scenario, CONTROLLER, config=str(ROOT / "config" / "thick_arm.yaml"), out=tmp_path,
                      maxima={"settling_time": 3.0, "overshoot": 1.0, "faults": 0, "lockstep_timeouts": 0})
    assert result.failed == [], (result.failed, result.metrics)
    m = result.metrics
    assert m["steady_state_error"] < 5e-3 and m["peak_torque"] > 0.5  # it moved, and arrived
    assert (tmp_path / "run.png").stat().st_size > 10_000
    doc = json.loads((tmp_path / "metrics.json").read_text(), parse_constant=lambda c: pytest.fail(f"bare {c}"))
    assert doc["metrics"]["tracking_rms"] is None and doc["nonfinite"]["tracking_rms"] == "nan"  # no trajectory
    assert doc["metrics"]["settling_time"] == pytest.approx(m["settling_time"])


def test_a_torque_pulse_shows_in_the_metrics_and_a_threshold_can_fail(tmp_path):
    """A 0.3 s, 1 N m pulse on joint 1 after the arm has settled: it must leave the band and come back."""
    scenario = Scenario(target=[0.6, -0.8], duration=5.0, tolerance=5e-3,
                        disturbances=[{"start": 3.5, "end": 3.8, "torque": [1.0, 0.0]}],
                        sim_params={"link1.damping_ratio": 0.01, "link2.damping_ratio": 0.01})
    result = evaluate(scenario, CONTROLLER, config=str(ROOT / "config" / "thick_arm.yaml"), out=tmp_path,
                      maxima={"settling_time": 3.0})
    assert result.metrics["settling_time"] > 3.5  # knocked out of the band by the pulse
    assert result.failed and result.failed[0].startswith("settling_time = ")
    assert result.metrics["peak_torque"] >= 1.0


def test_the_metrics_against_a_closed_form_response():
    """A second-order step response θ(t) = 1 − e^(−ζωt)(cos ω_d t + ζ/√(1−ζ²) sin ω_d t): overshoot
    e^(−πζ/√(1−ζ²)) and the 10–90 % rise time, computed from the samples."""
    import numpy as np

    from flexarm_ros.runs.run_data import columns

    zeta, wn = 0.3, 10.0
    wd = wn * math.sqrt(1 - zeta ** 2)
    t = np.arange(0, 5, 1e-4)
    th = 1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / math.sqrt(1 - zeta ** 2) * np.sin(wd * t))
    cols = columns(1)
    data = np.zeros((t.size, len(cols)))
    data[:, 0], data[:, cols.index("theta1")] = t, th
    m = run_metrics(cols, data, [1.0], [0.0], 0.02)
    assert m["overshoot"] == pytest.approx(math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2)), rel=1e-4)
    k10, k90 = np.flatnonzero(th >= 0.1)[0], np.flatnonzero(th >= 0.9)[0]
    assert m["rise_time"] == pytest.approx(t[k90] - t[k10], abs=1e-12)
    # 2 % settling: the last time the envelope-bounded response leaves the band
    assert abs(th[t >= m["settling_time"]] - 1).max() <= 0.02 < abs(th[t < m["settling_time"]][-1] - 1)


def test_a_run_that_faults_ends_there_and_counts_the_fault(tmp_path):
    """An unstable controller (negative stiffness): the sim faults on divergence and holds; evaluate ends the
    run at the fault instead of waiting for an end_time the sim will never reach."""
    unstable = (f"{sys.executable} -m flexarm_ros.pd_controller --ros-args -p target:='{{target}}' "
                "-p kp:='[-50.0, -5.0]' -p kd:='[0.0, 0.0]'")
    result = evaluate(Scenario(target=[0.6, -0.8], duration=20.0), unstable,
                      config=str(ROOT / "config" / "thick_arm.yaml"), out=tmp_path)
    assert result.metrics["faults"] >= 1
    assert result.failed and result.failed[0].startswith("faults = ")  # a default threshold: no --max needed
    from flexarm_ros.runs.run_data import read_run

    cols, data = read_run(str(tmp_path / "bag"))  # run.png is marked and ends at result.fault_time
    assert result.fault_time is not None and data[0, 0] < result.fault_time <= data[-1, 0] + 1e-3 < 20.0
    allowed = evaluate(Scenario(target=[0.6, -0.8], duration=20.0), unstable,
                       config=str(ROOT / "config" / "thick_arm.yaml"), out=tmp_path / "allowed",
                       maxima={"faults": 1e9})
    assert allowed.metrics["faults"] >= 1 and allowed.failed == []


def test_a_trajectory_scenario_is_tracked_and_the_tracking_metrics_tell_tracking_from_a_step(tmp_path):
    """The reference goes to the controller on {reference_topic} (latched, before it starts); tracking it
    keeps θ near θ_ref, a step to the same final point does not: the metrics must tell them apart."""
    def run(controller, out):
        sc = Scenario(trajectory=TRAJECTORY, duration=4.0,
                      sim_params={"link1.damping_ratio": 0.01, "link2.damping_ratio": 0.01})
        assert sc.target == [0.6, -0.8]  # the last point
        return evaluate(sc, controller, config=str(ROOT / "config" / "thick_arm.yaml"), out=out,
                        maxima={"tracking_peak": 0.1, "faults": 0, "lockstep_timeouts": 0}).metrics

    tracked = run(TRACKING, tmp_path / "tracked")
    stepped = run(CONTROLLER, tmp_path / "stepped")
    assert tracked["tracking_rms"] < 0.05 and tracked["tracking_peak"] < 0.1, tracked
    assert stepped["tracking_peak"] > 5 * tracked["tracking_peak"], (tracked, stepped)
    assert tracked["steady_state_error"] < 5e-3


def test_tracking_metrics_against_a_known_deviation():
    """θ = θ_ref + 0.01 sin(2π t) on [0, 2] s (whole periods): RMS 0.01/√2, peak 0.01; nan without a reference."""
    import numpy as np

    from flexarm_ros.runs.run_data import columns

    sc = Scenario(trajectory=TRAJECTORY, duration=3.0)
    ref = sc.reference(np.zeros(2), np.zeros(2))
    t = np.arange(0.0, 3.0, 1e-4)
    cols = columns(2)
    data = np.zeros((t.size, len(cols)))
    data[:, 0] = t
    for k, tk in enumerate(t):
        data[k, 1:3] = ref(tk)[0] + 0.01 * np.sin(2 * np.pi * tk) * (tk <= 2.0) * np.array([1.0, 0.5])
    m = run_metrics(cols, data, sc.target, [0.0, 0.0], 5e-3, ref)
    assert m["tracking_rms"] == pytest.approx(0.01 / math.sqrt(2), rel=1e-3)
    assert m["tracking_peak"] == pytest.approx(0.01, rel=1e-6)
    assert math.isnan(run_metrics(cols, data, sc.target, [0.0, 0.0], 5e-3)["tracking_rms"])


@pytest.mark.parametrize("trajectory, field", [
    ([{"positions": [0.1, 0.2]}], "trajectory[0]"),
    ([{"time_from_start": 1.0, "positions": [0.1, 0.2], "speed": 1}], "trajectory[0]: unknown key 'speed'"),
    ([{"time_from_start": 1.0, "positions": [0.1, 0.2]}, {"time_from_start": 0.5, "positions": [0.1, 0.2]}],
     "trajectory: points.time_from_start"),
    ([{"time_from_start": 1.0, "positions": [0.1, 0.2], "velocities": [0.0, 0.0]},
      {"time_from_start": 2.0, "positions": [0.1, 0.2]}], "trajectory: velocities on every point"),
])
def test_a_bad_trajectory_is_refused_naming_the_field(trajectory, field):
    with pytest.raises(ValueError, match=field.replace("[", r"\[").replace("]", r"\]")):
        Scenario(trajectory=trajectory)
    with pytest.raises(ValueError, match="target: required"):
        Scenario()


def test_a_sample_that_does_not_decode_as_its_type_is_named(tmp_path):
    """A broken recording (bytes of another type on a connection) is a ValueError naming the bag, the topic,
    the type and the sample, not a bare deserialiser error."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    from flexarm_ros.ros.evaluation import diagnostics_of

    ts = get_typestore(Stores.ROS2_JAZZY)
    bag = tmp_path / "bag"
    w = Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP)
    w.open()
    conn = w.add_connection("/diagnostics", "diagnostic_msgs/msg/DiagnosticArray", typestore=ts)
    point = ts.types["geometry_msgs/msg/Point"](x=1.0, y=2.0, z=3.0)
    w.write(conn, 1, ts.serialize_cdr(point, "geometry_msgs/msg/Point"))
    w.close()
    with pytest.raises(ValueError, match=r"sample 0 on /diagnostics \(28 bytes\) does not decode as "
                                         r"diagnostic_msgs/msg/DiagnosticArray"):
        diagnostics_of(bag)
