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
