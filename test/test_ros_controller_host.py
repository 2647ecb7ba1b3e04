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
