"""Sensor and actuator models over DDS, in lockstep with real processes: the readings are the exact state
through the configured models (counts, latency), the same seed gives the same readings bit for bit, the
ground truth stays exact (equal to the offline core), and a voltage-driven run equals the core's."""
import math

import numpy as np
import pytest
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from flexarm_ros.core.actuators import ActuatorParams
from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.arm import load_yaml
from flexarm_ros.core.simulator import SimSettings, Simulator
from rosutil import SimProcess, stamp_s
from helpers import LOCK, THICK, by_stamp, offline_states, torque
from rosutil import EVENT_CAP

COUNTS = 4096.0
LATENCY = 5
SENSED = {"sensors.joint_position.type": "gaussian", "sensors.joint_position.stddev": [2e-3, 2e-3],
          "sensors.joint_position.counts_per_revolution": [COUNTS, COUNTS],
          "sensors.joint_velocity.latency_steps": LATENCY}
MOTOR = {"actuator.resistance": [2.6, 2.6], "actuator.torque_constant": [7.68e-3, 7.68e-3],
         "actuator.back_emf_constant": [8.1e-3, 8.1e-3], "actuator.gear_ratio": [70.0, 70.0],
         "actuator.motor_efficiency": [0.69, 0.69], "actuator.gear_efficiency": [0.9, 0.9],
         "actuator.voltage_limit": [5.0, 5.0]}


def lockstep_run(probe, params, topic="effort_commands", command=torque, t_end=0.3, params_file=THICK):
    """Answer every state of a lockstep run with command(step); ({stamp: reading}, {stamp: truth}, sim)."""
    truth = []
    probe.create_subscription(JointState, "/flexarm_sim/ground_truth/joint_states", truth.append, 10000)
    with SimProcess(params_file=params_file, params={**LOCK, "end_time": t_end, **params}) as proc:
        probe.wait_for_sim(proc)
        pub = probe.publisher(Float64MultiArray, f"/flexarm_sim/{topic}")
        answered = set()

        def on_state(m):
            k = round(stamp_s(m) * 1000)
            if k not in answered:
                answered.add(k)
                pub.publish(Float64MultiArray(data=command(k)))
        probe.create_subscription(JointState, "/joint_states", on_state, 10000)
        probe.spin_until(lambda: probe.states and stamp_s(probe.states[-1]) >= t_end - 1e-9, EVENT_CAP, f"t = {t_end}")
        if any(k.startswith("sensors.") for k in params):
            probe.spin_until(lambda: truth and stamp_s(truth[-1]) >= t_end - 1e-9, EVENT_CAP, "the ground truth")
    return by_stamp(probe.states), by_stamp(truth), proc


def fresh(probe):
    probe.states.clear()
    for sub in list(probe.subscriptions)[1:]:  # keep the probe's own /joint_states and /diagnostics
        if sub.topic_name != "/diagnostics":
            probe.destroy_subscription(sub)


def test_readings_are_the_state_through_the_models_and_a_seed_repeats_them_bit_for_bit(probe):
    runs = []
    for _ in range(2):
        fresh(probe)
        got, truth, _ = lockstep_run(probe, {**SENSED, "seed": 42})
        runs.append(got)
    ref = offline_states(300)
    step = 2 * math.pi / COUNTS
    for k in range(1, 301):
        m, t = got[k * 1_000_000], truth[k * 1_000_000]
        # the ground truth is the physics, untouched by the sensor models
        np.testing.assert_allclose(t.position, ref[k - 1][0], atol=1e-12, rtol=0, err_msg=f"step {k}")
        # encoder: whole counts, within the noise (2 mrad, 5σ) and half a count of the truth
        counts = np.asarray(m.position) / step
        np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
        assert np.all(np.abs(np.asarray(m.position) - t.position) < 5 * 2e-3 + step / 2)
        # velocity: exact, LATENCY steps old (the initial state before that)
        old = truth[(k - LATENCY) * 1_000_000].velocity if k >= LATENCY else [0.0, 0.0]
        np.testing.assert_array_equal(m.velocity, old, err_msg=f"step {k}")
        np.testing.assert_array_equal(m.effort, t.effort)
    for k in range(0, 301):
        assert runs[0][k * 1_000_000].position.tolist() == runs[1][k * 1_000_000].position.tolist(), f"step {k}"
    noise = np.array([np.asarray(got[k * 1_000_000].position) - truth[k * 1_000_000].position for k in range(301)])
    assert 1e-3 < noise.std() < 3e-3  # the configured 2 mrad (and the count's ±0.77 mrad), not exact readings


def test_a_filtered_derivative_velocity_is_the_filter_s_rate_of_the_published_positions(probe):
    """A rig's logged rate (Quanser: a derivative through a 40 Hz, ζ 0.9 filter) through the node."""
    from flexarm_ros.core.filters import filtered

    fresh(probe)
    got, truth, _ = lockstep_run(probe, {"sensors.joint_velocity.derivative_of_position": True,
                                         "sensors.joint_velocity.lowpass_hz": [40.0, 40.0],
                                         "sensors.joint_velocity.lowpass_zeta": [0.9, 0.9]})
    ks = range(0, 301)
    position = np.array([got[k * 1_000_000].position for k in ks])
    velocity = np.array([got[k * 1_000_000].velocity for k in ks])
    np.testing.assert_array_equal(position, [truth[k * 1_000_000].position for k in ks])  # no position model
    np.testing.assert_allclose(velocity, filtered(position, 40.0, 0.9, 0.001)[1], atol=1e-12, rtol=0)
    true_velocity = np.array([truth[k * 1_000_000].velocity for k in ks])
    assert np.max(np.abs(velocity - true_velocity)) > 1e-3 * np.max(np.abs(true_velocity))  # it is filtered


def voltage(k: int) -> list[float]:
    return [4.0 * math.sin(k / 25.0), -1.0 + 0.5 * math.cos(k / 40.0)]


def test_a_voltage_driven_run_equals_the_core(probe):
    got, truth, _ = lockstep_run(probe, MOTOR, topic="voltage_commands", command=voltage, t_end=0.2)
    chain = load_yaml(str(THICK))
    from dataclasses import replace

    chain = replace(chain, links=tuple(replace(lk, damping_ratio=0.01) for lk in chain.links))
    act = ActuatorParams.make(2, **{k.split(".")[1]: v for k, v in MOTOR.items()})
    sim = Simulator(ChainModel(chain), SimSettings(initial_positions=(math.pi / 2, 0.0), command_timeout=0.0,
                                                   actuators=act))
    for k in range(200):
        sim.command_voltage(np.array(voltage(k)))
        sim.update()
        m = got[(k + 1) * 1_000_000]
        np.testing.assert_allclose(m.position, sim.state.Q[:2], atol=1e-12, rtol=0, err_msg=f"step {k + 1}")
        np.testing.assert_allclose(m.effort, sim.state.tau, atol=1e-12, rtol=0)
    assert not truth  # no sensor model: no ground-truth topics, joint_states is exact


def test_voltage_commands_are_checked_and_need_a_motor(probe):
    from rosutil import start_sim

    with start_sim(probe, params={"diagnostics_rate": 20.0}) as proc:
        pub = probe.publisher(Float64MultiArray, "/flexarm_sim/voltage_commands")
        probe.send(pub, Float64MultiArray(data=[1.0]))
        probe.spin_until(lambda: "voltage_commands" in probe.last_diag().get("last_rejection", ""), EVENT_CAP,
                         "the rejection")
        assert "data: expected 2 values" in probe.last_diag()["last_rejection"]
        probe.send(pub, Float64MultiArray(data=[1.0, 2.0]))
        probe.spin_until(lambda: "DC motor" in probe.last_diag().get("last_rejection", ""), EVENT_CAP, "the refusal")
        assert proc.alive()


@pytest.mark.parametrize("param, value, message", [
    ("sensors.joint_position.stddev", [0.1], "sensors.joint_position.stddev: need 2 values"),
    ("sensors.tip_acceleration.type", "uniform", "sensors.tip_acceleration.type"),
    ("actuator.motor_efficiency", [0.5, 1.5], "actuator.motor_efficiency"),
    ("sensors.joint_velocity.derivative_of_position", True,
     "sensors.joint_velocity.lowpass_hz: derivative_of_position needs a cut-off"),
])
def test_a_bad_sensor_or_actuator_parameter_stops_the_start_with_its_name(param, value, message):
    proc = SimProcess(params={param: value})
    assert proc.proc.wait(EVENT_CAP) == 1
    assert message in proc.output()


def test_the_rotary_flexible_link_preset_runs_on_voltages_with_its_encoder(probe):
    """The Quanser preset as the node reads it: motor on, encoder counts; the truth equals the core's run."""
    from flexarm_ros.core.arm import build_configuration, arm_values

    preset = THICK.parent / "quanser_rotary_flexible_link.yaml"
    # 2 V: on the calibrated (compliant) clamp 6 V turns the strip past the divergence limit (0.5 L) at 0.235 s;
    # 2 V keeps it below 0.19 L
    volts = 2.0
    got, truth, _ = lockstep_run(probe, {"sensors.joint_position.latency_steps": 0}, topic="voltage_commands",
                                 command=lambda k: [volts * math.sin(k / 50.0)], t_end=0.25, params_file=preset)
    # the run's overrides (LOCK's link2.* name no link here: the node ignores them, as ROS does)
    overrides = {k: v for k, v in {**LOCK, "end_time": 0.25}.items() if not k.startswith("link2.")}
    chain, settings, _ = build_configuration(arm_values(str(preset), overrides))
    sim = Simulator(ChainModel(chain), settings)
    step = 2 * math.pi / 4096
    for k in range(250):
        sim.command_voltage(np.array([volts * math.sin(k / 50.0)]))
        sim.update()
        stamp = (k + 1) * 1_000_000
        np.testing.assert_allclose(truth[stamp].position, sim.state.Q[:1], atol=1e-12, rtol=0)
        assert got[stamp].position[0] == round(sim.state.Q[0] / step) * step
    assert abs(sim.state.Q[0]) > 10 * step  # it moved by more than the encoder's resolution
