"""The simulator's update step (no ROS): command arbitration, watchdog, faults, reset."""
import math

import numpy as np
import pytest

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, LinkParams
from flexarm_ros.core.simulator import SimSettings, Simulator

from conftest import ROOT, thick_links


def make(**kw):
    settings = SimSettings(**{"kp": (20.0, 2.0), "kd": (0.4, 0.04), **kw})
    return Simulator(ChainModel(ChainParams(links=thick_links())), settings)


def test_watchdog_zero_torque_after_timeout_reported_once():
    sim = make(command_timeout=0.05)
    sim.command_torque(np.array([0.05, 0.0]))
    for _ in range(40):
        sim.update()
    assert not sim.status.watchdog_tripped and sim.state.tau[0] == 0.05
    for _ in range(20):
        sim.update()
    assert sim.status.watchdog_tripped and sim.state.tau[0] == 0.0
    assert sum("no command" in text for _, text in sim.status.events) == 1
    sim.command_torque(np.array([0.01, 0.0]))
    sim.update()
    assert not sim.status.watchdog_tripped and sim.state.tau[0] == 0.01


def test_watchdog_hold_keeps_the_position_at_the_timeout():
    sim = make(command_timeout=0.05, timeout_action="hold")
    sim.command_torque(np.array([0.05, 0.01]))
    for _ in range(51):
        sim.update()
    held = sim.state.Q[:2].copy()
    for _ in range(1500):
        sim.update()
    np.testing.assert_allclose(sim.state.Q[:2], held, atol=2e-3)  # the servo pulls it back and holds
    assert np.abs(sim.state.Qd[:2]).max() < 1e-2


def test_exact_trajectory_is_followed_exactly_and_servo_closely():
    for mode, tol in (("exact", 1e-12), ("servo", 0.02)):
        sim = make(trajectory_mode=mode)
        sim.command_trajectory(0.0, [0.5], [[0.3, -0.2]], [[0.0, 0.0]])
        for _ in range(800):
            sim.update()
        np.testing.assert_allclose(sim.state.Q[:2], [0.3, -0.2], atol=tol)


def test_future_trajectory_replaces_the_running_one_at_its_start_time():
    sim = make()
    sim.command_trajectory(0.0, [1.0], [[1.0, 0.0]])
    sim.command_trajectory(0.2, [0.3], [[-0.5, 0.5]])   # starts at t = 0.2 s
    for _ in range(100):
        sim.update()
    assert sim.state.Q[0] == pytest.approx(0.1, abs=1e-9)  # the first one, linear, at t = 0.1
    for _ in range(500):
        sim.update()
    np.testing.assert_allclose(sim.state.Q[:2], [-0.5, 0.5], atol=1e-12)


def test_divergence_is_a_fault_state_kept_finite_and_reset_recovers():
    beam = LinkParams(length=8.0, area=7.3e-5, inertia=8.218e-9)
    sim = Simulator(ChainModel(ChainParams(links=(beam,), stiffening=False)),
                    SimSettings(dt=0.01, kp=(200.0,), kd=(40.0,), command_timeout=0.0))
    sim.command_trajectory(0.0, [10.0, 30.0], [[60.0], [300.0]], [[12.0], [12.0]])
    for _ in range(3000):
        if not sim.update():
            break
    assert sim.status.state == "fault" and "divergence" in sim.status.fault
    assert np.all(np.isfinite(sim.state.Q)) and not sim.update() and not sim.single_step()
    sim.reset()
    assert sim.status.state == "running" and sim.t == 0.0 and np.all(sim.state.Q == 0.0)


def test_pause_and_single_step():
    sim = make(initial_positions=(math.pi / 2, 0.0))
    sim.pause(True)
    assert not sim.update() and sim.t == 0.0
    assert sim.single_step() and sim.t == pytest.approx(0.001)
    sim.pause(False)
    sim.update()
    assert sim.t == pytest.approx(0.002)


def test_bad_settings_name_the_field():
    with pytest.raises(ValueError, match="kp"):
        make(kp=(1.0,))
    with pytest.raises(ValueError, match="initial_positions"):
        make(initial_positions=(0.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="timeout_action"):
        make(timeout_action="brake")


def test_a_saturated_servo_behaves_like_the_same_torque_sent_as_effort():
    """effort_limit 5 N m with the thin arm's stiff servo: while clamped, the servo is a constant torque and the
    implicit step must converge as it does for effort commands (it diverged when the gains stayed in S)."""
    from conftest import thin_links

    def thin(**kw):
        return Simulator(ChainModel(ChainParams(links=thin_links())),
                         SimSettings(kp=(2000.0, 200.0), kd=(400.0, 40.0), effort_limit=(5.0, 5.0),
                                     command_timeout=0.0, **kw))

    servo, torque = thin(), thin()
    servo.command_position(np.array([1.0, 1.0]))
    torque.command_torque(np.array([5.0, 5.0]))
    for _ in range(300):  # 0.3 s: both joints still far from 1 rad, so the servo is clamped at +5 N m
        assert servo.update() and torque.update()
        np.testing.assert_allclose(servo.state.tau, [5.0, 5.0])
    np.testing.assert_allclose(servo.state.Q, torque.state.Q, rtol=0, atol=1e-9)
    for _ in range(1700):
        assert servo.update(), servo.status.fault
    assert servo.stepper.unconverged_steps <= 20
    assert servo.status.state == "running"


def test_reset_clears_held_set_points_and_partial_commands_start_from_the_initial_state():
    sim = make(command_timeout=0.0, initial_positions=(0.2, -0.1))
    sim.command_joints([0, 1], positions=np.array([0.5, 0.5]), efforts=np.array([0.3, 0.0]))
    sim.reset()
    sim.command_joints([1], efforts=np.array([0.01]))
    np.testing.assert_array_equal(sim.tau_cmd, [0.0, 0.01])
    sim.command_joints([0], positions=np.array([0.4]))
    np.testing.assert_array_equal(sim.setpoint, [0.4, -0.1])


def test_events_carry_their_level_and_the_watchdog_waits_for_the_first_command():
    from flexarm_ros.core.simulator import ERROR, INFO, WARN

    sim = make(command_timeout=0.01)
    for _ in range(50):
        sim.update()
    assert not sim.status.watchdog_tripped and not sim.status.events  # idle is not a warning
    sim.command_torque(np.array([0.01, 0.0]))
    for _ in range(20):
        sim.update()
    sim.command_torque(np.array([0.0, 0.0]))
    sim.command_torque(np.array([1e300, 0.0]))
    sim.update()
    assert [lvl for lvl, _ in sim.status.events] == [WARN, INFO, ERROR]


def test_the_servos_rigid_body_feedforward_makes_a_nearly_rigid_arm_track_with_weak_gains():
    """servo_feedforward adds the rigid-body inverse-dynamics torque of the reference: on links 10⁴ times
    stiffer than the thick arm's, with gains far too weak to track alone, the servo follows the exact run
    of the same trajectory to < 2 mrad during the move (measured 0.97 mrad); without it, off by > 0.1 rad
    (measured 0.18 rad)."""
    from dataclasses import replace

    links = tuple(replace(lk, youngs_modulus=lk.youngs_modulus * 1e4) for lk in thick_links())

    def run(mode, feedforward):
        sim = Simulator(ChainModel(ChainParams(links=links)),
                        SimSettings(kp=(0.05, 0.005), kd=(0.01, 0.001), trajectory_mode=mode,
                                    feedforward=feedforward, command_timeout=0.0))
        sim.command_trajectory(0.0, [0.5], [[0.3, -0.2]], [[0.0, 0.0]])
        out = []
        for _ in range(500):
            assert sim.update(), sim.status.fault
            out.append(sim.state.Q[:2].copy())
        return np.array(out)

    exact = run("exact", True)
    assert np.abs(run("servo", True) - exact).max() < 2e-3
    assert np.abs(run("servo", False) - exact).max() > 0.1


def test_a_divergence_at_high_spin_is_the_step_and_the_fault_says_so():
    """The thick arm under the PD recipe with 40 ms of loop delay (beyond its 20 ms margin): the saturated,
    delayed loop spins the joints past 1 000 rad/s at any step size (physics of that loop), and at dt = 1 ms
    the step then diverges (joint 2 turning > 2 rad per step) where dt = 0.25 ms does not: the fault puts it
    down to the step and says a smaller dt resolves it."""
    from dataclasses import replace

    from flexarm_ros.control.pd import JointPD
    from flexarm_ros.core.arm import load_yaml
    from flexarm_ros.core.config import parameters_from_yaml
    from flexarm_ros.runs import closed_loop

    thick = str(ROOT / "config" / "thick_arm.yaml")
    chain = load_yaml(thick)
    chain = replace(chain, links=tuple(replace(lk, damping_ratio=0.01) for lk in chain.links))
    limit = tuple(parameters_from_yaml(thick)["effort_limit"])
    runs = {}
    for dt in (1e-3, 2.5e-4):
        sim = Simulator(ChainModel(chain), SimSettings(dt=dt, initial_positions=(math.pi / 2, 0.0),
                                                       command_timeout=0.0, effort_limit=limit))
        cols, data, fault = closed_loop.run(sim, JointPD([5.0, 0.5], [0.2, 0.02], period=1e-3), 2.5,
                                            setpoint=[0.6, -0.8], delay_steps=round(0.04 / dt),
                                            every=round(1e-3 / dt))
        runs[dt] = (np.abs(data[:, cols.index("theta_dot2")]).max(), fault)
    (spin_coarse, fault_coarse), (spin_fine, fault_fine) = runs[1e-3], runs[2.5e-4]
    assert spin_coarse > 1000 and spin_fine > 1000
    assert fault_fine == ""
    assert "divergence" in fault_coarse and "joint 2 turned" in fault_coarse and "a smaller dt does" in fault_coarse


@pytest.mark.parametrize("case", ["friction", "breakaway", "motor", "watchdog", "encoders", "disturbance", "clamp"])
def test_hold_is_n_updates_bit_for_bit_on_its_fast_path_and_off_it(case):
    """Simulator.hold(n) (the engine's compiled run loop where nothing changes between steps) against n
    update() calls: the same state to the last bit, the same step count, the same events; the cases off the
    fast path (a watchdog that trips inside, encoder readings, a disturbance pulse) take the per-step path
    and agree too. "motor": joint 1 through a current-mode drive on its supply's ceiling from the start
    (0.1 V against the 0.2 V its command needs at rest), so each step's torque follows the joint's rate."""
    from flexarm_ros.core.actuators import ActuatorParams
    from flexarm_ros.core.sensors import NoiseParams

    kw = {"command_timeout": 0.0}
    if case in ("friction", "breakaway", "watchdog"):
        kw["actuators"] = ActuatorParams.make(2, coulomb_friction=(0.02, 0.01),
                                              static_friction=(0.05, 0.0) if case == "breakaway" else (0.0, 0.0),
                                              stribeck_velocity=(0.1, 0.1))
    if case == "motor":
        kw["actuators"] = ActuatorParams.make(2, torque_constant=(0.05, 0.0), back_emf_constant=(0.05, 0.0),
                                              gear_ratio=(10.0, 1.0), resistance=(2.0, 1.0), voltage_limit=(0.1, 0.0),
                                              coulomb_friction=(0.02, 0.01))
    if case == "watchdog":
        kw["command_timeout"] = 0.03
    if case == "encoders":
        kw["sensors"] = {"joint_position": NoiseParams.make(2, counts_per_revolution=(4096.0, 4096.0))}
    if case == "disturbance":
        kw["disturbance"] = ((0.02, 0.035, (0.01, -0.01)),)
    if case == "clamp":
        kw["effort_limit"] = (0.03, 0.0)
    a, b = make(**kw), make(**kw)
    for sim in (a, b):
        sim.command_torque(np.array([0.05, -0.02]))
    assert a.hold(50)
    for _ in range(50):
        assert b.update()
    assert a.status.steps == b.status.steps == 50 and a.t == b.t
    for x, y in ((a.state.Q, b.state.Q), (a.state.Qd, b.state.Qd), (a.state.Qdd, b.state.Qdd), (a.state.tau, b.state.tau)):
        np.testing.assert_array_equal(x, y)
    np.testing.assert_array_equal(a.outputs.tip_v, b.outputs.tip_v)
    assert a.status.events == b.status.events and a.status.watchdog_tripped == b.status.watchdog_tripped
    assert (case == "watchdog") == a.status.watchdog_tripped
    if case == "motor":  # on the ceiling: 0.25 N m/V × (0.1 V − 0.5 V s/rad × θ̇), not the 0.05 N m commanded
        drive = a.actuators.drive_torque(a.state.Qd[:2], np.array([0.05, -0.02]))
        assert drive[0] == pytest.approx(0.25 * (0.1 - 0.5 * a.state.Qd[0]), rel=1e-12) and drive[0] < 0.03
