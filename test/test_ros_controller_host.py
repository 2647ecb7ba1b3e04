"""The `controller` node (ros/controllers/host.py): the registry's in-process law hosted over DDS.

One law, two hosts: the rig's own LQR (quanser_lqr) on the calibrated Quanser preset, `sim` in lockstep
with a wait point every controller period, the node reading θ from /joint_states (the preset's encoder
counts) and the gauges from root_wrench (their scale factor), against runs.closed_loop on the Arm's
Simulator (test_one_arm_paths' reference): the exact hub angles (~/ground_truth/joint_states) at every
wait point to 1e-12.
"""
import numpy as np

from conftest import ROOT

PRESET = str(ROOT / "config" / "quanser_2dof_serial_flexible_link.yaml")
SETPOINT = [0.25, 0.1]
T = 2.0


def test_the_rig_s_lqr_as_a_node_in_lockstep_is_the_in_process_run(ros_context):
    from sensor_msgs.msg import JointState

    from flexarm_ros.control.registry import factory
    from flexarm_ros.core.arm import build_arm
    from flexarm_ros.runs import closed_loop

    from helpers import by_stamp
    from rosutil import Probe, SimProcess, run_against_sim, stamp_s

    probe = Probe("flexarm_host_probe")
    truth: list = []
    probe.create_subscription(JointState, "/flexarm_sim/ground_truth/joint_states", truth.append, 100000)
    sim = SimProcess(params_file=PRESET, params={"lockstep": True, "lockstep_period": 0.002, "end_time": T,
                                                 "command_timeout": 0.0})
    run_against_sim(probe, sim, {"module": "flexarm_ros.controller",
                                 "params": {"controller": "quanser_lqr", "config": PRESET, "setpoint": SETPOINT}},
                    lambda: truth and stamp_s(truth[-1]) >= T - 1e-9)
    run = by_stamp(truth)
    K = int(round(T / 0.002))
    assert all(k * 2_000_000 in run for k in range(K + 1))
    node = np.array([run[k * 2_000_000].position[:2] for k in range(K + 1)])

    arm = build_arm(PRESET)
    cols, data, fault = closed_loop.run(arm.simulator(), factory("quanser_lqr")(), T, setpoint=SETPOINT, every=2)
    assert fault == "" and len(data) == K + 1
    ref = data[:, [cols.index("theta1"), cols.index("theta2")]]
    np.testing.assert_allclose(node, ref, rtol=0, atol=1e-12)
    assert np.abs(node[-1] - SETPOINT).max() < 0.05 and np.abs(node[:, 0]).max() > 0.2  # it made the move


def test_pd_controller_hosts_its_law_a_minimum_jerk_move_equals_the_in_process_run(ros_context):
    """pd_controller is a thin host of control.pd.TrackingPD: a 0.5 s minimum-jerk move of the thick arm in
    lockstep over DDS against the same object in process (runs.closed_loop on the Arm's Simulator): every
    state of 800 steps to 1e-12 (the reference starts at the first state in both hosts)."""
    from flexarm_ros.control.pd import TrackingPD
    from flexarm_ros.core.arm import build_arm
    from flexarm_ros.runs import closed_loop

    from helpers import by_stamp
    from rosutil import Probe, SimProcess, run_against_sim, stamp_s

    thick, steps = str(ROOT / "config" / "thick_arm.yaml"), 800
    params = {"lockstep": True, "command_timeout": 0.0, "end_time": steps * 1e-3}
    gains = {"target": [0.6, -0.8], "move_time": 0.5, "kp": [5.0, 0.5], "kd": [0.2, 0.02]}
    probe = Probe("flexarm_pd_host_probe")
    run_against_sim(probe, SimProcess(params_file=thick, params=params),
                    {"module": "flexarm_ros.pd_controller", "params": gains},
                    lambda: probe.states and stamp_s(probe.states[-1]) >= steps * 1e-3 - 1e-9)
    run = by_stamp(probe.states)
    node = np.array([run[k * 1_000_000].position[:2] for k in range(steps + 1)])
    arm = build_arm(thick, params)
    law = TrackingPD(gains["kp"], gains["kd"], gains["target"], gains["move_time"], period=arm.settings.dt)
    cols, data, fault = closed_loop.run(arm.simulator(), law, steps * arm.settings.dt, setpoint=gains["target"])
    assert fault == ""
    ref = data[:, [cols.index("theta1"), cols.index("theta2")]]
    np.testing.assert_allclose(node, ref, rtol=0, atol=1e-12)
    assert abs(node[400, 0] - node[0, 0]) > 0.1  # it moved along the planned path
