"""Actuator models (core/actuators.py) against closed forms: DC motor, current-mode drive, lag, friction, rotors.

The arm is the Quanser rotary flexible link's servo (SRV02: R_m 2.6 Ω, k_t 7.68e-3 N m/A, K_g 70,
η_m 0.69, η_g 0.9; k_m 8.1e-3 V s/rad instead of its 7.68e-3 so that k_t ≠ k_m), driving one steel strip; for the rigid-body closed forms the strip is made
1e4 times stiffer, so that its first mode (> 300 Hz) is far above every time constant checked.
"""
import math

import numpy as np
import pytest

from flexarm_ros.core.actuators import ActuatorParams, Actuators
from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, ConfigError, LinkParams
from flexarm_ros.core.simulator import CommandRefused, SimSettings, Simulator

from conftest import thick_links

#: k_m differs from k_t here on purpose (the SRV02's data sheet gives 7.68e-3 for both): a swap of the two
#: constants in the code must fail these tests
SRV02 = dict(resistance=2.6, torque_constant=7.68e-3, back_emf_constant=8.1e-3, gear_ratio=70.0,
             motor_efficiency=0.69, gear_efficiency=0.9)
GAIN = 0.9 * 0.69 * 70 * 7.68e-3 / 2.6   # N m per V at the output
EMF = 8.1e-3 * 70                         # V per rad/s of the joint: K_g k_m


def strip(stiff=1.0, **kw):
    return LinkParams(length=0.419, density=7850.0, area=20.83e-3 * 0.8128e-3, inertia=9.32e-13,
                      youngs_modulus=200e9 * stiff, hub_inertia=0.00228, **kw)


def sim_of(link, act=None, **kw):
    model = ChainModel(ChainParams(links=(link,)))
    return Simulator(model, SimSettings(kp=(1.0,), kd=(0.1,), command_timeout=0.0,
                                        actuators=act, **kw))


def rigid_inertia(link):
    return link.hub_inertia + link.density * link.area * link.length ** 3 / 3


def test_stall_torque_no_load_speed_and_back_emf_are_the_closed_forms():
    a = Actuators(ActuatorParams.make(1, **SRV02, voltage_limit=10.0), 0.001)
    assert a.stall_torque([5.0])[0] == pytest.approx(GAIN * 5.0, rel=1e-14)
    assert a.stall_torque([50.0])[0] == pytest.approx(GAIN * 10.0, rel=1e-14)  # clamped to the limit
    w0 = a.no_load_speed([5.0])[0]
    assert w0 == pytest.approx(5.0 / EMF, rel=1e-14)
    assert a.torque([w0], voltage=[5.0])[0] == pytest.approx(0.0, abs=1e-15)  # back-EMF equals V
    # the torque–speed line: linear from stall torque to zero at the no-load speed
    for frac in (0.25, 0.5, 0.9):
        assert a.torque([frac * w0], voltage=[5.0])[0] == pytest.approx((1 - frac) * GAIN * 5.0, rel=1e-12)


def test_a_voltage_step_spins_the_arm_up_to_the_closed_form_speed_with_the_motor_time_constant():
    link = strip(stiff=1e4, joint_friction=0.015)
    sim = sim_of(link, ActuatorParams.make(1, **SRV02))
    b = 0.015 + GAIN * EMF                      # viscous + back-EMF damping, N m s/rad
    J = rigid_inertia(link)
    T, w_inf = J / b, GAIN * 5.0 / b
    sim.command_voltage(np.array([5.0]))
    n_T = round(T / sim.settings.dt)
    speeds = []
    for k in range(1, 10 * n_T + 1):
        sim.update()
        if k in (n_T, 10 * n_T):
            speeds.append(sim.state.Qd[0])
    # first-order response ω(t) = ω∞(1 − e^{−t/T}): the step's ZOH and the strip's residual
    # flexibility are well under 1 % at T ≈ 50 ms
    assert speeds[0] == pytest.approx(w_inf * (1 - math.exp(-n_T * sim.settings.dt / T)), rel=1e-2)
    assert speeds[1] == pytest.approx(w_inf, rel=1e-3)
    assert sim.state.tau[0] == pytest.approx(0.015 * w_inf, rel=2e-3)  # delivered torque = friction at speed


def test_an_ideal_motor_driven_by_voltage_is_the_same_run_as_its_torques():
    link = strip(damping_ratio=0.02)
    ideal = ActuatorParams.make(1, resistance=1.3, torque_constant=0.05, back_emf_constant=0.06, gear_ratio=10.0)
    vsim = sim_of(link, ideal)
    volts = 3.0 * np.sin(np.linspace(0, 6, 800))
    taus = []
    for v in volts:
        vsim.command_voltage(np.array([v]))
        vsim.update()
        taus.append(vsim.state.tau.copy())
    tsim = sim_of(link)  # no actuator model: the recorded torques, applied directly
    for tau in taus:
        tsim.command_torque(tau)
        tsim.update()
    np.testing.assert_allclose(tsim.state.Q, vsim.state.Q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(tsim.state.Qd, vsim.state.Qd, rtol=0, atol=1e-12)


def test_the_current_mode_drive_delivers_torque_commands_until_the_voltage_saturates():
    link = strip(damping_ratio=0.02)
    free = sim_of(link, ActuatorParams.make(1, **SRV02))  # motor, no voltage limit: torques land exactly
    plain = sim_of(link)
    for k in range(500):
        tau = np.array([0.05 * math.sin(0.02 * k)])
        free.command_torque(tau)
        plain.command_torque(tau)
        free.update()
        plain.update()
    np.testing.assert_allclose(free.state.Q, plain.state.Q, rtol=0, atol=1e-12)
    a = Actuators(ActuatorParams.make(1, **SRV02, voltage_limit=6.0), 0.001)
    for w in (0.0, 2.0, 8.0):  # at speed w the most torque is GAIN (V_max − EMF w)
        assert a.torque([w], tau_cmd=[10.0])[0] == pytest.approx(GAIN * (6.0 - EMF * w), rel=1e-12)
        assert a.torque([w], tau_cmd=[1e-3])[0] == pytest.approx(1e-3, rel=1e-12)


def test_a_current_mode_drive_s_speed_ceiling_is_where_its_supply_runs_out():
    """A torque (current) command beyond what the supply can push at speed: the arm spins up to where
    R·i + k_m K_g ω reaches V_max, ω∞ = GAIN·V_max / (b + GAIN·EMF) with b the viscous friction, and is held
    there (the rig's plateau at 1.44–1.48 rad/s, docs/lab_arms.md); a command whose speed τ/b is below that
    ceiling is delivered in full (ω∞ = τ/b, the back-EMF unseen)."""
    link = strip(stiff=1e4, joint_friction=0.015)
    b, v_max = 0.015, 6.0
    ceiling = GAIN * v_max / (b + GAIN * EMF)
    for tau, w_inf in ((10.0, ceiling), (0.5 * b * ceiling, 0.5 * ceiling)):
        sim = sim_of(link, ActuatorParams.make(1, **SRV02, voltage_limit=v_max))
        sim.command_torque(np.array([tau]))
        for _ in range(3000):  # 3 s: 47 time constants J / (b + GAIN·EMF) at the ceiling, 8 of J / b below (e⁻⁸)
            sim.update()
        assert sim.state.Qd[0] == pytest.approx(w_inf, rel=1e-3), tau
        expected_tau = min(tau, GAIN * (v_max - EMF * w_inf))
        assert sim.state.tau[0] == pytest.approx(expected_tau, rel=2e-3), tau


def test_the_torque_lag_is_the_exact_first_order_step_response():
    fc, dt = 20.0, 0.001
    a = Actuators(ActuatorParams.make(1, torque_bandwidth=fc), dt)
    out = [a.torque([0.0], tau_cmd=[2.0])[0] for _ in range(100)]
    n = np.arange(1, 101)
    np.testing.assert_allclose(out, 2.0 * -np.expm1(-2 * math.pi * fc * dt * n), rtol=1e-12)


@pytest.mark.parametrize("ws", [0.02, 1e-5])
def test_coulomb_friction_stops_a_spinning_arm_in_the_closed_form_time(ws):
    """The Coulomb law τ_f = −τ_c sat(θ̇/ω_s) on the stiff strip's rigid arm: a constant deceleration τ_c/J,
    the zone reached at J (w0 − ω_s)/τ_c to a step, and rest thereafter without chatter — for a zone wide
    enough for an explicit law (2 τ_c dt / J = 0.0175 rad/s) and for one 1 750 times narrower, which only
    the implicit solve of the law holds."""
    link = strip(stiff=1e4)
    tau_c = 0.02
    sim = sim_of(link, ActuatorParams.make(1, coulomb_friction=tau_c, coulomb_velocity=ws))
    J = rigid_inertia(link)
    w0 = 3.0
    sim.state.Qd[0] = w0  # spinning at w0 (the stiff strip's modes start at rest)
    t_stop = J * (w0 - ws) / tau_c  # until the linear zone
    w = []
    sim.command_torque(np.zeros(1))
    while sim.state.Qd[0] > ws and len(w) < 10 * t_stop / sim.settings.dt:
        sim.update()
        w.append(sim.state.Qd[0])
    # constant deceleration τ_c/J (measured between 0.2 s and 0.6 s, away from the ends)
    assert (w[199] - w[599]) / 0.4 == pytest.approx(tau_c / J, rel=1e-4)
    # in the linear zone at J (w0 − ω_s)/τ_c, to a step
    assert abs(len(w) * sim.settings.dt - t_stop) <= 1.5 * sim.settings.dt
    for _ in range(200):  # and stays there, decaying (no chatter)
        sim.update()
        assert abs(sim.state.Qd[0]) < ws
    assert abs(sim.state.Qd[0]) < min(ws, 1e-4)  # the undamped strip's residual vibration
    assert sim.actuators.omega_s[0] == ws and sim.stepper.unconverged_steps == 0


@pytest.mark.parametrize("ws", [0.05, 1e-5])
def test_breakaway_friction_holds_a_torque_below_it_to_a_creep_and_slides_at_the_coulomb_level_above(ws):
    """The Stribeck law τ_f = −sat(θ̇/ω_s)(τ_c + (τ_s − τ_c) exp(−(θ̇/v_s)²)) on the stiff strip's rigid arm:
    a torque τ between τ_c and τ_s held from rest leaves the arm creeping at the law's root θ̇* of
    τ = (θ̇/ω_s)·level(θ̇) (inside the zone: ≈ ω_s τ/τ_s, a stuck hub to within it), where the Coulomb law
    alone would accelerate it; a torque above τ_s breaks it away and, far above v_s, accelerates it at
    (τ − τ_c)/J (closed form, to 1e-4). With a zone of 1e-5 rad/s the hub sticks: it creeps at 8 µrad/s."""
    from scipy.optimize import brentq

    link = strip(stiff=1e4)
    tau_c, tau_s, v_s = 0.02, 0.05, 0.5
    drives = ActuatorParams.make(1, coulomb_friction=tau_c, static_friction=tau_s, stribeck_velocity=v_s,
                                 coulomb_velocity=ws)
    J = rigid_inertia(link)

    def run(tau, seconds, drives=drives):
        sim = sim_of(link, drives)
        sim.command_torque(np.array([tau]))
        w = []
        for _ in range(int(round(seconds / sim.settings.dt))):
            sim.update()
            w.append(sim.state.Qd[0])
        return np.array(w), sim.settings.dt

    tau = 0.04
    w, _ = run(tau, 1.0)
    creep = brentq(lambda x: x / ws * (tau_c + (tau_s - tau_c) * math.exp(-(x / v_s) ** 2)) - tau, 0.0, ws)
    assert creep < ws and creep == pytest.approx(ws * tau / tau_s, rel=0.01)
    assert w[-1] == pytest.approx(creep, rel=1e-3)
    coulomb, _ = run(tau, 1.0, ActuatorParams.make(1, coulomb_friction=tau_c, coulomb_velocity=ws))
    assert coulomb[-1] > 10 * creep  # without the breakaway peak the same torque spins it up
    tau = 0.08
    w, dt = run(tau, 1.0)
    fast = w > 5 * v_s  # exp(−25): the excess is gone
    assert fast.sum() > 200
    k = np.flatnonzero(fast)
    accel = (w[k[-1]] - w[k[0]]) / ((k[-1] - k[0]) * dt)
    assert accel == pytest.approx((tau - tau_c) / J, rel=1e-4)
    with pytest.raises(ConfigError, match=r"actuator\.static_friction\[0\]: 0\.01 N m is below "
                                          r"actuator\.coulomb_friction\[0\] = 0\.02 N m"):
        ActuatorParams.make(1, coulomb_friction=0.02, static_friction=0.01).validated(1)


def test_geared_rotors_add_their_reflected_inertia_with_the_stator_rotation():
    Jm, Kg = 3e-6, 50.0
    base = ChainModel(ChainParams(links=thick_links()))
    geared = ChainModel(ChainParams(links=thick_links(), rotors=((Jm, Kg), (Jm, Kg))))
    Q = np.zeros(base.n_dof)
    Q[0] = 0.3
    dM = geared.mass_matrix(Q) - base.mass_matrix(Q)
    # joint 1's rotor: J_m (K_g θ̇1)²; joint 2's: J_m (θ̇1 + ζ̇1 + K_g θ̇2)²
    assert dM[0, 0] == pytest.approx(Jm * Kg ** 2 + Jm, rel=1e-12)
    assert dM[1, 1] == pytest.approx(Jm * Kg ** 2, rel=1e-12)
    assert dM[0, 1] == pytest.approx(Jm * Kg, rel=1e-12)
    # and energy is still conserved in free motion (the rotors' terms are part of T)
    sim = Simulator(geared, SimSettings(kp=(1.0, 1.0), kd=(0.1, 0.1), command_timeout=0.0, rho_inf=1.0,
                                        max_iterations=20, dt=2e-4))
    sim.state.Qd[:2] = (1.0, -2.0)
    E0 = geared.energy(sim.state.Q, sim.state.Qd)
    for _ in range(2000):
        sim.update()
    assert geared.energy(sim.state.Q, sim.state.Qd) == pytest.approx(E0, rel=1e-4)


def test_actuator_errors_name_the_field_and_voltage_needs_a_motor():
    with pytest.raises(ConfigError, match=r"actuator.resistance\[0\]: must be in \[1e-06, 1e\+06\] Ω, got 0.0"):
        ActuatorParams.make(1, torque_constant=0.1, resistance=0.0).validated(1)
    with pytest.raises(ConfigError, match=r"actuator.gear_efficiency\[1\]: must be in \[0.001, 1\], got 1.5"):
        ActuatorParams.make(2, torque_constant=0.1, gear_efficiency=(1.0, 1.5)).validated(2)
    with pytest.raises(ConfigError, match="actuator.torque_bandwidth: need 2 values"):
        ActuatorParams.make(1).validated(2)
    with pytest.raises(ConfigError, match="actuator.inductance: unknown"):
        ActuatorParams.make(1, inductance=1.0)
    sim = sim_of(strip())
    with pytest.raises(CommandRefused, match="voltage commands need a DC motor"):
        sim.command_voltage(np.array([1.0]))


def test_the_watchdog_zeroes_the_voltage_and_the_motor_brakes_on_its_back_emf():
    link = strip(stiff=1e4, joint_friction=0.015)
    sim = Simulator(ChainModel(ChainParams(links=(link,))),
                    SimSettings(kp=(1.0,), kd=(0.1,), command_timeout=0.05, actuators=ActuatorParams.make(1, **SRV02)))
    sim.command_voltage(np.array([5.0]))
    for _ in range(45):
        sim.update()
    assert sim.status.mode == "voltage" and not sim.status.watchdog_tripped
    while not sim.status.watchdog_tripped:
        w = sim.state.Qd[0]
        sim.update()
    assert sim.state.tau[0] == pytest.approx(-GAIN * EMF * w, rel=1e-12)  # zero volts: the back-EMF brakes
    assert any("no command for 0.05 s: zero volts" in text for _, text in sim.status.events)


# ---------------------------------------------------------------- what mutation testing found unbacked
def mixed_drives(**extra):
    """Joint 1 the SRV02 (a ±5 V amplifier, a 50 Hz lag), joint 2 an ideal torque source: every per-joint
    switch (motor or not, lag or not, friction or not) sees both of its sides."""
    p = {k: (v, 0.0 if k == "torque_constant" else (1.0 if k in ("resistance", "gear_ratio", "motor_efficiency",
                                                                       "gear_efficiency") else 0.0))
         for k, v in SRV02.items()}
    p.update({"voltage_limit": (5.0, 0.0), "torque_bandwidth": (50.0, 0.0), **extra})
    return Actuators(ActuatorParams.make(2, **p), 1e-3)


def test_per_joint_switches_leave_the_other_joints_alone():
    a = mixed_drives(coulomb_friction=(0.0, 0.2), coulomb_velocity=(0.01, 0.01))
    alpha = -math.expm1(-2 * math.pi * 50.0 * 1e-3)
    np.testing.assert_allclose(a.drive_gain, [GAIN, 1.0])
    np.testing.assert_allclose(a.lag_alpha, [alpha, 1.0])
    tau = a.torque(np.zeros(2), tau_cmd=np.array([0.1, 0.3]))
    np.testing.assert_allclose(tau, [alpha * 0.1, 0.3])   # joint 1 lags, joint 2 is delivered at once
    tau = a.torque(np.array([0.0, -1.0]), tau_cmd=np.array([0.1, 0.3]))
    np.testing.assert_allclose(tau[1], 0.3)                # the drive's torque: friction is the stepper's
    np.testing.assert_allclose(a.friction(np.array([0.0, -1.0])), [0.0, 0.2])  # opposes a negative rate, at τ_c
    np.testing.assert_allclose(a.friction(np.array([0.0, 0.005])), [0.0, -0.1])  # linear within ±ω_s
    law = a.friction_over_step(np.array([0.0, -1.0]))
    np.testing.assert_allclose(law.level, [0.0, 0.2])
    np.testing.assert_allclose(law.omega_s, [0.01, 0.01])
    v = a.drive_torque(np.zeros(2), voltage=np.array([2.0, 2.0]))
    np.testing.assert_allclose(v, [GAIN * 2.0, 0.0])       # a voltage moves only a motor


def test_the_voltage_limit_clamps_both_signs_and_a_limit_below_one_volt():
    a = mixed_drives(voltage_limit=(0.5, 0.0))
    np.testing.assert_allclose(a.stall_torque(np.array([-3.0, 0.0])), [-GAIN * 0.5, 0.0])
    np.testing.assert_allclose(a.stall_torque(np.array([3.0, 0.0])), [GAIN * 0.5, 0.0])
    np.testing.assert_allclose(a.no_load_speed(np.array([-3.0, 1.0]))[0], -0.5 / EMF)
    np.testing.assert_allclose(a.no_load_speed(np.array([3.0, 1.0]))[0], 0.5 / EMF)
    assert math.isnan(a.no_load_speed(np.array([1.0, 1.0]))[1])           # no motor, no no-load speed
    np.testing.assert_allclose(a.drive_torque(np.zeros(2), voltage=np.array([-3.0, 0.0]))[0], -GAIN * 0.5)
    np.testing.assert_allclose(a.drive_torque(np.zeros(2), tau_cmd=np.array([-1.0, -1.0])), [-GAIN * 0.5, -1.0])


def test_drives_from_the_arm_grammar_repeat_a_scalar_override_and_name_a_wrong_length():
    """core.arm's one grammar: a scalar --set for a per-joint drive value is every joint's; a file's list of the
    wrong length and a bad entry are named; no actuator block gives the inactive defaults."""
    from flexarm_ros.core.arm import build_arm

    d = build_arm(None, {"actuator.coulomb_friction": 0.3, "actuator.torque_bandwidth": [10.0, 0.0]}).settings.actuators
    assert d.coulomb_friction == (0.3, 0.3) and d.torque_bandwidth == (10.0, 0.0) and d.resistance == (1.0, 1.0)
    with pytest.raises(ConfigError) as exc:
        build_arm({"actuator": {"coulomb_friction": [0.3, 0.1, 0.2]}})
    assert str(exc.value) == "actuator.coulomb_friction: need 2 values (one per joint), got 3"
    with pytest.raises(ConfigError, match=r"actuator.resistance\[1\]"):
        build_arm({"actuator": {"resistance": [1.0, -1.0]}})
    three = build_arm({"links": ["a", "b", "c"]}).settings.actuators
    assert three == ActuatorParams.make(3) and not three.active
