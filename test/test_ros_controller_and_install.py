"""A controller in the loop, and the ament_python layout that `colcon build` / `ros2 run` use."""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from geometry_msgs.msg import PointStamped

from rosutil import ROOT, Probe, SimProcess, stamp_s

THICK = ROOT / "config" / "thick_arm.yaml"


pytestmark = pytest.mark.usefixtures("ros_context")


def test_pd_controller_brings_the_arm_to_its_target_and_tip_vibration_decays():
    probe = Probe()
    tips = []
    probe.create_subscription(PointStamped, "/flexarm_sim/link2/tip_deflection", tips.append, 10000)
    # In lockstep (to end_time 3 s): the verdict is the same on every machine, however loaded (in real
    # time a controller in another process acts on samples a machine-dependent few ms old)
    sim = SimProcess(params_file=THICK, params={"link1.damping_ratio": 0.01, "link2.damping_ratio": 0.01,
                                                 "command_timeout": 0.0, "publish_rate": 250.0,
                                                 "lockstep": True, "end_time": 3.0})
    ctl = SimProcess(module="flexarm_ros.pd_controller",
                     params={"target": [0.6, -0.8], "kp": [5.0, 0.5], "kd": [0.2, 0.02]})
    try:
        probe.wait_for_sim(sim)  # in lockstep it waits for the controller's first answer: no clock runs before
        try:
            probe.spin_until(lambda: probe.states and stamp_s(probe.states[-1]) >= 3.0 - 1e-9, 60, "3 s of simulation")
        except AssertionError as exc:
            raise AssertionError(f"{exc}\nsim:\n{sim.output()}\ncontroller:\n{ctl.output()}") from None
        assert ctl.alive(), ctl.output()
    finally:
        ctl.stop()
        sim.stop()
        probe.destroy_node()
    # what a newcomer reads in the two terminals (#23): the mode and topics, the target, the arrival
    assert "running: lockstep" in sim.output() and "end_time reached at t = 3.000000 s" in sim.output()
    out = ctl.output()
    assert "target [0.6, -0.8] rad" in out and "first answer" in out and "at the target" in out, out
    last = probe.states[-1]
    np.testing.assert_allclose(last.position, [0.6, -0.8], atol=5e-3)
    assert np.abs(last.velocity).max() < 1e-2
    assert tips, "no tip deflection samples"
    t = np.array([stamp_s(m) for m in tips])
    v = np.array([m.point.y for m in tips])
    early = np.abs(v[(t > 0.3) & (t < 1.0)]).max()
    late = np.abs(v[t > t.max() - 0.5]).max()
    assert early > 1e-7            # the move bent the outer link
    assert late < 0.2 * early      # and the vibration has died down


@pytest.mark.slow  # over 28 s on a fresh clone (docs/benchmarks.md)
def test_colcon_build_installs_ros2_run_layout_and_the_installed_sim_starts(tmp_path):
    ws = tmp_path / "ws"
    src = ws / "src" / "flexarm_ros"
    shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns(".venv", ".git", "build", "install", "log", "out",
                                                             "__pycache__", ".pytest_cache", "docs"))
    colcon = shutil.which("colcon") or str(Path(sys.executable).parent / "colcon")
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}"}
    res = subprocess.run([colcon, "build", "--base-paths", "src"], cwd=ws, capture_output=True, text=True,
                         timeout=600, env=env)
    assert res.returncode == 0, res.stdout + res.stderr
    prefix = ws / "install" / "flexarm_ros"
    for rel in ("lib/flexarm_ros/sim", "lib/flexarm_ros/pd_controller", "lib/flexarm_ros/offline",
                "share/flexarm_ros/package.xml", "share/flexarm_ros/config/thin_arm.yaml",
                "share/flexarm_ros/config/fastdds_loopback.xml",
                "share/ament_index/resource_index/packages/flexarm_ros"):
        assert (prefix / rel).exists(), rel
    site = next(prefix.glob("lib/python3*/site-packages"))
    # what `ros2 run flexarm_ros sim` executes: <prefix>/lib/flexarm_ros/sim, with the workspace sourced
    run_env = {**os.environ, "PYTHONPATH": str(site), "AMENT_PREFIX_PATH": str(prefix)}
    for k in ("FASTRTPS_DEFAULT_PROFILES_FILE", "FASTDDS_DEFAULT_PROFILES_FILE"):
        run_env.pop(k)  # the installed package must find its own loopback profile
    proc = subprocess.Popen([sys.executable, str(prefix / "lib/flexarm_ros/sim"), "--ros-args", "-p",
                             "real_time_factor:=0.0"], cwd=tmp_path, env=run_env, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    probe = Probe()
    try:
        # an event, not seconds: a fresh install compiles the step kernel on its first start (numba's cache
        # is per source path), ~10 s on one machine and ~50 s on a slower one; the cap is not the verdict
        probe.spin_until(lambda: len(probe.states) > 10 or proc.poll() is not None, 900, "installed sim")
        assert proc.poll() is None
        assert list(probe.states[-1].name) == ["joint1", "joint2"]
    finally:
        probe.destroy_node()
        proc.send_signal(2)
        out, _ = proc.communicate(timeout=20)
    assert proc.returncode == 0, out
    assert "2-link arm" in out
    assert "compiling the step kernel" in out  # a cold first start says what it is doing
