"""lqr_controller in the loop over DDS (lockstep, evaluate): it designs from the sim's parameter file,
synchronises the tip samples on stamps, settles the beam's move and leaves a fraction of the PD's vibration
(the full comparison: bench/controller_design.py, docs/linear.md)."""
import subprocess
import sys

import yaml

from flexarm_ros.evaluate import Scenario, evaluate

from conftest import ROOT


def beam_config(tmp_path, sensor_rate=None):
    doc = yaml.safe_load((ROOT / "config" / "spinup_beam.yaml").read_text())
    p = doc["/**"]["ros__parameters"]
    p["link1"]["damping_ratio"] = 0.01
    p["sensor_rate"] = sensor_rate or p["publish_rate"]
    path = tmp_path / "arm.yaml"
    path.write_text(yaml.safe_dump(doc))
    return str(path)


def test_lqr_controller_settles_the_beam_move_in_lockstep(tmp_path):
    arm = beam_config(tmp_path)
    ctl = f"{sys.executable} -m flexarm_ros.lqr_controller --ros-args -p config:={arm} -p target:='{{target}}' -p move_time:=2.0"
    res = evaluate(Scenario(target=[0.5], duration=4.0), ctl, config=arm, out=tmp_path / "run",
                   maxima={"settling_time": 2.5, "residual_tip_rms": 3e-3, "overshoot": 0.02, "faults": 0,
                           "lockstep_timeouts": 0})
    assert res.failed == [], (res.failed, res.metrics)
    assert res.metrics["steady_state_error"] < 2e-3  # 2 s after the move: still converging (2e-5 at 12 s)
    log = (tmp_path / "run" / "controller.log").read_text()
    assert "bending modes kept" in log and "no tip_deflection samples" not in log


def test_lqr_controller_with_slower_tip_sensors_uses_the_joints_between_samples(tmp_path):
    # sensor_rate 100 Hz (the shipped default): tips at every 10th state, the estimator's joint-only gain between
    arm = beam_config(tmp_path, sensor_rate=100.0)
    ctl = f"{sys.executable} -m flexarm_ros.lqr_controller --ros-args -p config:={arm} -p target:='{{target}}' -p move_time:=2.0"
    res = evaluate(Scenario(target=[0.5], duration=3.0), ctl, config=arm, out=tmp_path / "run",
                   maxima={"settling_time": 2.8, "faults": 0, "lockstep_timeouts": 0})
    assert res.failed == [], (res.failed, res.metrics)
    assert "no tip_deflection samples" not in (tmp_path / "run" / "controller.log").read_text()


def test_lqr_controller_configuration_errors_name_the_field():
    def run(*params):
        return subprocess.run([sys.executable, "-m", "flexarm_ros.lqr_controller", "--ros-args", *params],
                              capture_output=True, text=True, timeout=120, cwd=ROOT)

    r = run()
    assert r.returncode == 1 and "config:" in r.stderr
    r = run("-p", f"config:={ROOT / 'config' / 'spinup_beam.yaml'}", "-p", "target:=[0.5, 0.1]")
    assert r.returncode == 1 and "target: need 1" in r.stderr
    r = run("-p", "config:=/nonexistent.yaml", "-p", "target:=[0.5]")
    assert r.returncode == 1 and "no such file" in r.stderr


def test_the_lqg_in_process_equals_the_node_in_lockstep_to_1e_12(tmp_path, ros_context):
    """One law, two hosts: lqr_controller over DDS in lockstep against control.lqg.LQG called in process on
    core.simulator by runs.closed_loop (the sim's own configuration from the same file), a 2 s planned move of the beam with
    its tips fed back at every sample: every state of 2 500 steps to 1e-12."""
    import numpy as np

    from flexarm_ros.control.lqg import LQG
    from flexarm_ros.core import lqg
    from flexarm_ros.core.chain import ChainModel
    from flexarm_ros.core.simulator import Simulator
    from flexarm_ros.runs import closed_loop
    from flexarm_ros.core.arm import build_configuration, arm_values

    from helpers import by_stamp
    from rosutil import Probe, SimProcess, run_against_sim, stamp_s

    arm, steps = beam_config(tmp_path), 2500
    probe = Probe("flexarm_lqg_equality_probe")
    sim = SimProcess(params_file=arm, params={"lockstep": True, "command_timeout": 0.0, "end_time": steps * 1e-3})
    run_against_sim(probe, sim, {"module": "flexarm_ros.lqr_controller",
                                 "params": {"config": arm, "target": [0.5], "move_time": 2.0}},
                    lambda: probe.states and stamp_s(probe.states[-1]) >= steps * 1e-3 - 1e-9)
    node_run = by_stamp(probe.states)
    assert sorted(node_run) == [k * 1_000_000 for k in range(steps + 1)]

    chain, settings, _ = build_configuration(arm_values(arm))
    model = ChainModel(chain)
    law = LQG(lqg.design(model, [0.5], settings.dt), settings.effort_limit, move_time=2.0)
    cols, data, fault = closed_loop.run(Simulator(model, settings), law, steps * settings.dt, setpoint=[0.5])
    assert fault == "" and len(data) == steps + 1
    node = np.array([(node_run[k * 1_000_000].position[0], node_run[k * 1_000_000].velocity[0])
                     for k in range(steps + 1)])
    np.testing.assert_allclose(data[:, cols.index("theta1")], node[:, 0], rtol=0, atol=1e-12)
    np.testing.assert_allclose(data[:, cols.index("theta_dot1")], node[:, 1], rtol=0, atol=1e-12)
    assert np.abs(node[:, 0]).max() > 0.45  # it made the move
