"""The linearised model (core/linear.py) against closed forms, published values and the nonlinear model."""
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.arm import load_yaml
from flexarm_ros.core.config import ChainParams, LinkParams
from flexarm_ros.core.linear import frequencies, linearize

from conftest import thin_links


def tip_body_roots(mu: float, j: float, count: int) -> np.ndarray:
    """β_k of a clamped Euler–Bernoulli beam carrying a tip body (mass ratio μ = M/ρAL, inertia ratio
    j = J/ρAL³): 1 + cos β cosh β + μβ(cos β sinh β − sin β cosh β) − jβ³(cosh β sin β + sinh β cos β)
    + μjβ⁴(1 − cos β cosh β) = 0 (e.g. Blevins, Formulas for natural frequency, table 8-1), ω = β²√(EI/ρAL⁴)."""
    def f(b):
        c, s, ch, sh = np.cos(b), np.sin(b), np.cosh(b), np.sinh(b)
        return (1 + c * ch + mu * b * (c * sh - s * ch) - j * b**3 * (ch * s + sh * c) + mu * j * b**4 * (1 - c * ch)) / ch

    grid = np.linspace(0.2, 15.0, 3000)
    vals = f(grid)
    roots = [brentq(f, a, b, xtol=1e-14) for a, b, fa, fb in zip(grid, grid[1:], vals, vals[1:]) if fa * fb < 0]
    return np.array(roots[:count])


@pytest.mark.parametrize("mu, j", [(0.0, 0.0), (0.7, 0.05), (2.0, 0.2)])
def test_clamped_link_with_a_tip_body_matches_the_closed_form_frequency_equation(mu, j):
    lp = LinkParams(length=1.0, area=1e-4, inertia=1e-10)  # default modes: 2 eigenfunctions + 2 static shapes
    rhoA = lp.density * lp.area
    m = ChainModel(ChainParams(links=(lp,), payload_mass=mu * rhoA, payload_inertia=j * rhoA))
    sp = frequencies(m, [0.0], hold_joints=True)
    bending = np.array([f for f, k in zip(sp.frequencies_hz, sp.kind) if k == "bending"])
    scale = np.sqrt(lp.youngs_modulus * lp.inertia / rhoA)
    exact = tip_body_roots(mu, j, 2) ** 2 * scale / (2 * np.pi)
    np.testing.assert_allclose(bending[:2], exact, rtol=1e-4)
    assert np.all(sp.damping_ratio == pytest.approx(0.0, abs=1e-9))


@pytest.mark.parametrize("slenderness, ref", [(10, [3.227128, 14.468928]), (20, [3.435275, 19.103623]),
                                              (50, [3.502641, 21.469824])])
def test_clamped_timoshenko_link_matches_the_published_table_at_the_default_mode_count(slenderness, ref):
    A, L = 1e-4, 1.0
    r = L / slenderness
    lp = LinkParams(length=L, area=A, inertia=A * r * r, poisson_ratio=0.3, theory="timoshenko")
    sp = frequencies(ChainModel(ChainParams(links=(lp,))), [0.0], hold_joints=True)
    b = 2 * np.pi * np.array([f for f, k in zip(sp.frequencies_hz, sp.kind) if k == "bending"])
    b *= L**2 * np.sqrt(lp.density * A / (lp.youngs_modulus * lp.inertia))
    np.testing.assert_allclose(b[:2], ref, rtol=1e-4)


def test_free_joints_give_rigid_modes_at_zero_frequency_and_friction_a_real_pole():
    m = ChainModel(ChainParams(links=thin_links()))
    lin = linearize(m, [0.3, 1.1])
    lam = np.linalg.eigvals(lin.A)
    assert lin.spectrum().rigid == 4  # a double zero per free joint
    assert np.sort(np.abs(lam))[:4] == pytest.approx(0.0, abs=1e-6 * np.abs(lam).max())
    # a rigid rotation of joint 1 (θ₁ alone) is an equilibrium: no restoring acceleration
    assert np.abs(lin.A[:, 0]).max() == 0.0
    mf = ChainModel(ChainParams(links=thin_links(joint_friction=5.0)))
    sf = linearize(mf, [0.3, 1.1]).spectrum()
    assert sf.rigid == 2  # one zero each; the other pole of each joint is real, −friction/inertia
    np.testing.assert_allclose(sf.frequencies_hz[:2], lin.spectrum().frequencies_hz[:2], rtol=0.05)


def test_finite_difference_jacobians_equal_the_analytic_ones_at_rest():
    for links in (thin_links(), thin_links(theory="timoshenko", damping_ratio=0.02)):
        m = ChainModel(ChainParams(links=links))
        a = linearize(m, [0.4, -0.9])
        f = linearize(m, [0.4, -0.9], method="finite differences")
        assert a.method == "analytic" and f.method == "finite differences"
        np.testing.assert_allclose(f.A, a.A, rtol=0, atol=1e-7 * np.abs(a.A).max())
        np.testing.assert_allclose(f.B, a.B, rtol=1e-12)


def test_the_hub_held_spectrum_lies_below_the_free_one_and_moves_with_the_elbow():
    m = ChainModel(load_yaml("config/deluca_siciliano_two_link.yaml"))
    f0 = frequencies(m, [0.0, 0.0], hold_joints=True).frequencies_hz
    f3 = frequencies(m, [0.0, 3.0], hold_joints=True).frequencies_hz
    free = frequencies(m, [0.0, 0.0]).frequencies_hz
    assert free[0] > f0[0]          # a pinned hub lets the link swing: a higher first flexible mode
    assert abs(f3[0] / f0[0] - 1) > 0.1  # folding the elbow changes the load on link 1


def simulate_pulse(m, lin, amplitude, t_end=0.6, width=0.05):
    """Tip deflections and end effector, nonlinear vs linear, for a torque pulse at joint 1."""
    n = m.n_dof
    y0 = np.concatenate([lin.point.Q, lin.point.Qd])
    tau = lambda t: lin.point.tau + (np.array([amplitude, 0.0]) if t < width else 0.0)

    def f(t, y):
        return np.concatenate([y[n:], m.forward(y[:n], y[n:], tau(t))])

    def fl(t, x):
        return lin.A @ x + lin.B @ (tau(t) - lin.point.tau)

    t_eval = np.linspace(0, t_end, 301)
    opts = dict(method="Radau", rtol=1e-10, atol=1e-13)
    nl, li = [], []
    for (a, b) in ((0.0, width), (width, t_end)):
        te = t_eval[(t_eval >= a) & (t_eval <= b)]
        s = solve_ivp(f, (a, b), y0, t_eval=te, **opts)
        sl = solve_ivp(fl, (a, b), np.zeros(2 * n) if a == 0 else xl, t_eval=te, **opts)
        y0, xl = s.y[:, -1], sl.y[:, -1]
        nl.append(s.y)
        li.append(sl.y)
    nl, li = np.hstack(nl), np.hstack(li)
    rows = [i for i, name in enumerate(lin.output_names) if "tip_deflection" in name or "end_effector" in name]
    z_nl = []
    for y in nl.T:
        o = m.outputs(0.0, y[:n], y[n:])
        z_nl.append(np.concatenate([o.tip_v, o.tip_position]))
    z_lin = (lin.C @ li)[rows].T + lin.z0[rows]
    return np.array(z_nl) - lin.z0[rows], z_lin - lin.z0[rows]


@pytest.mark.slow  # over 28 s on a fresh clone (docs/benchmarks.md)
def test_linear_model_follows_the_nonlinear_one_for_a_small_pulse_with_a_quadratic_error():
    m = ChainModel(load_yaml("config/deluca_siciliano_two_link.yaml").with_links(damping_ratio=0.01))
    lin = linearize(m, [0.0, 0.5])
    errors = []
    for a in (2e-3, 1e-3):
        z_nl, z_lin = simulate_pulse(m, lin, a)
        peak = np.abs(z_lin).max(axis=0)
        errors.append(np.abs(z_nl - z_lin).max(axis=0))
        assert np.all(errors[-1] <= 1e-3 * peak), (a, errors[-1] / peak)
    ratio = errors[0] / errors[1]
    assert np.all((ratio > 3.5) & (ratio < 4.5)), ratio  # error ∝ amplitude²


def test_linear_model_of_a_steady_spin_uses_finite_differences_and_has_the_stiffened_rise():
    lp = LinkParams(length=8.0, area=7.3e-5, inertia=8.218e-9, modes=5)
    m = ChainModel(ChainParams(links=(lp,)))
    scale = np.sqrt(lp.youngs_modulus * lp.inertia / (lp.density * lp.area * lp.length**4))
    lin = linearize(m, [0.0], spin=5.0 * scale, hold_joints=True)
    assert lin.method == "finite differences" and lin.B.shape[1] == 0
    lam = 2 * np.pi * lin.spectrum().frequencies_hz / scale
    np.testing.assert_allclose(lam[:2], [4.0739, 24.950], rtol=5e-3)  # test/data/REFERENCES.md R2, γ = 5 (Wright et al. 1982, in-plane)


def test_names_statespace_and_files(tmp_path):
    from scipy.io import loadmat

    m = ChainModel(ChainParams(links=thin_links()))
    lin = linearize(m, [0.1, 0.2])
    assert lin.state_names[:2] == ["theta1", "theta2"] and "link2.q_v1_dot" in lin.state_names
    assert len(lin.state_names) == lin.A.shape[0] and lin.input_names == ["tau1", "tau2"]
    assert lin.output_names[-2:] == ["end_effector.x", "end_effector.y"]
    ss = lin.statespace()
    np.testing.assert_array_equal(ss.A, lin.A)
    lin.save(str(tmp_path / "m.npz"))
    lin.save(str(tmp_path / "m.mat"))
    z = np.load(tmp_path / "m.npz", allow_pickle=True)
    np.testing.assert_array_equal(z["B"], lin.B)
    # every field under its documented key (what a script reading the file relies on)
    assert set(z.files) == {"A", "B", "C", "D", "state_names", "input_names", "output_names", "Q0", "Qd0", "tau0",
                            "spin", "z0", "method", "hold_joints"}
    assert list(z["input_names"]) == ["tau1", "tau2"] and str(z["method"]) == "analytic"
    np.testing.assert_array_equal(z["Q0"], lin.point.Q)
    np.testing.assert_array_equal(z["z0"], lin.z0)
    mat = loadmat(tmp_path / "m.mat")
    np.testing.assert_array_equal(mat["C"], lin.C)
    assert [str(s).strip() for s in np.ravel(mat["state_names"])][:2] == ["theta1", "theta2"]
    # the end-effector rows: a small joint-1 rotation moves the tip tangentially, |r| = reach
    tip = lin.z0[-2:]
    dx = lin.C[-2:, 0]
    assert dx @ tip == pytest.approx(0.0, abs=1e-6) and np.hypot(*dx) == pytest.approx(np.hypot(*tip), rel=1e-6)
    with pytest.raises(ValueError, match="theta"):
        linearize(m, [0.1])
    with pytest.raises(ValueError, match=r"^method: must be auto, analytic or finite differences, got 'exact'$"):
        linearize(m, [0.1, 0.2], method="exact")


def test_frequencies_json_for_scripts_and_linearize_file(tmp_path, capsys):
    import json

    from flexarm_ros import frequencies as freq_cmd
    from flexarm_ros import linearize as lin_cmd

    assert freq_cmd.main(["--config", "config/thin_arm.yaml", "--at", "theta=[0, 1.2]", "--hold-joints", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    m = ChainModel(load_yaml("config/thin_arm.yaml"))
    ref = frequencies(m, [0.0, 1.2], hold_joints=True)
    np.testing.assert_allclose(out["frequencies_hz"], ref.frequencies_hz, rtol=1e-12)
    assert out["frequencies_hz"] == sorted(out["frequencies_hz"]) and len(out["damping_ratio"]) == len(ref.kind)
    assert lin_cmd.main(["--config", "config/thin_arm.yaml", "--set", "payload_mass=0.5", "--out",
                         str(tmp_path / "m.mat")]) == 0
    assert (tmp_path / "m.mat").stat().st_size > 0
    assert lin_cmd.main(["--at", "[1]"]) == 2
    assert "--at: need 2 joint angles" in capsys.readouterr().err
    assert freq_cmd.main(["--set", "link9.length=1", "--json"]) == 2
    assert freq_cmd.main(["--set", "link1.lenght=1", "--json"]) == 2
    assert "link1.lenght" in capsys.readouterr().err


def test_a_free_joint_link_has_the_pinned_free_beam_frequencies():
    # a link on a frictionless joint without hub inertia is a pinned-free beam: tan β = tanh β. The clamped
    # shapes represent a pinned mode only in the limit (docs/linear.md): 4.5e-4 / 4 % for the first two at
    # the default 2 modes, converged at 8
    beta = np.array([brentq(lambda b: np.tan(b) - np.tanh(b), (k + 1) * np.pi, (k + 1.4) * np.pi) for k in range(2)])
    for modes, rtol in ((8, 1e-5), (2, (1e-3, 0.1))):
        lp = LinkParams(length=8.0, area=7.3e-5, inertia=8.218e-9, modes=modes)
        sp = frequencies(ChainModel(ChainParams(links=(lp,))), [0.0])
        scale = np.sqrt(lp.youngs_modulus * lp.inertia / (lp.density * lp.area * lp.length**4))
        bending = np.array([f for f, k in zip(sp.frequencies_hz, sp.kind) if k == "bending"][:2])
        err = np.abs(bending / (beta**2 * scale / (2 * np.pi)) - 1)
        assert np.all(err < rtol), (modes, err)
        assert sp.rigid == 2


def test_a_tip_inertia_is_the_same_body_as_the_payload_inertia_on_the_last_link():
    lp = LinkParams(length=1.0, area=1e-4, inertia=1e-10)
    a = frequencies(ChainModel(ChainParams(links=(lp,), payload_inertia=0.01)), [0.0], hold_joints=True)
    b = frequencies(ChainModel(ChainParams(links=(LinkParams(**{**lp.__dict__, "tip_inertia": 0.01}),))), [0.0],
                    hold_joints=True)
    np.testing.assert_allclose(b.frequencies_hz, a.frequencies_hz, rtol=1e-12)


def _rotary_preset():
    from flexarm_ros.core.arm import build_arm

    arm = build_arm("config/quanser_rotary_flexible_link.yaml")
    return arm.model, arm.chain, arm.settings.actuators


def test_the_voltage_model_spins_at_the_motors_steady_speed():
    """Quanser rotary link on volts (with_drives): a constant V ends in a steady spin at which the motor's
    torque g (V − e ω) balances the joint's viscous friction b ω: ω = g V / (g e + b), the no-load speed
    V/e lowered by friction; the elastic states come to rest."""
    from scipy.linalg import expm

    from flexarm_ros.core.actuators import Actuators
    from flexarm_ros.core.linear import with_drives

    m, chain, drives = _rotary_preset()
    lin = with_drives(linearize(m, [0.0]), drives, "voltage")
    assert lin.input_names == ["volts1"] and lin.A.shape == (2 * m.n_dof,) * 2
    act = Actuators(drives, 1e-3)
    g, e, b = act.gain[0], act.emf[0], chain.links[0].joint_friction
    assert g * e == pytest.approx(0.069, rel=1e-3)  # the SRV02 manual's back-EMF damping (the preset's comment)
    # x(T) = ∫0^T e^{A s} ds B V via the augmented exponential, T ≫ the slowest time constant
    slow = min(-lam.real for lam in np.linalg.eigvals(lin.A) if lam.real < -1e-9)
    T = 40.0 / slow
    n2 = lin.A.shape[0]
    aug = np.zeros((n2 + 1, n2 + 1))
    aug[:n2, :n2], aug[:n2, n2:] = lin.A * T, lin.B * T
    x = expm(aug)[:n2, n2] * 1.0  # V = 1 V
    omega = x[n2 // 2]
    assert omega == pytest.approx(g / (g * e + b), rel=1e-9)
    assert np.abs(x[n2 // 2 + 1:]).max() < 1e-9 * abs(omega)  # elastic rates at rest
    # the torque model with the same drives (current mode, no lag) is the plain one
    plain = linearize(m, [0.0])
    assert with_drives(plain, drives, "torque") is plain


@pytest.mark.slow  # over 28 s on a fresh clone (docs/benchmarks.md)
def test_the_drive_models_follow_the_nonlinear_arm_with_its_actuators():
    """A small voltage pulse on the rotary link (motor + a 20 Hz torque lag), linear (with_drives) against the
    nonlinear arm driven through core.actuators' own drive law and the lag's ODE: within 1e-3 of the peak."""
    from dataclasses import replace

    from flexarm_ros.core.actuators import Actuators
    from flexarm_ros.core.linear import with_drives

    m, chain, drives = _rotary_preset()
    drives = replace(drives, torque_bandwidth=(20.0,))
    lin = with_drives(linearize(m, [0.0]), drives, "voltage")
    assert lin.state_names[-1] == "tau1_lag"
    act = Actuators(drives, 1e-3)
    wc = 2 * np.pi * 20.0
    n = m.n_dof
    V = lambda t: np.array([0.05 if t < 0.05 else 0.0])

    def f(t, y):  # y = [Q, Q̇, τ_L]
        d = act.drive_torque(y[n:n + 1], voltage=V(t))
        return np.concatenate([y[n:2 * n], m.forward(y[:n], y[n:2 * n], y[2 * n:]), wc * (d - y[2 * n:])])

    def fl(t, x):
        return lin.A @ x + lin.B @ V(t)

    t_eval = np.linspace(0, 0.6, 301)
    y0 = np.zeros(2 * n + 1)
    y0[:n] = lin.point.Q
    nl, li, yl = [], [], np.zeros(2 * n + 1)
    for a, b in ((0.0, 0.05), (0.05, 0.6)):
        te = t_eval[(t_eval >= a) & (t_eval <= b)]
        s = solve_ivp(f, (a, b), y0, t_eval=te, method="Radau", rtol=1e-10, atol=1e-13)
        sl = solve_ivp(fl, (a, b), yl, t_eval=te, method="Radau", rtol=1e-10, atol=1e-13)
        y0, yl = s.y[:, -1], sl.y[:, -1]
        nl.append(s.y)
        li.append(sl.y)
    nl, li = np.hstack(nl), np.hstack(li)
    tip_nl = np.array([m.outputs(0.0, y[:n], y[n:2 * n]).tip_v[0] for y in nl.T]) - lin.z0[
        lin.output_names.index("link1.tip_deflection")]
    tip_li = lin.C[lin.output_names.index("link1.tip_deflection")] @ li
    theta_nl, theta_li = nl[0] - lin.point.Q[0], li[0]
    for a_nl, a_li in ((tip_nl, tip_li), (theta_nl, theta_li)):
        assert np.abs(a_nl - a_li).max() <= 1e-3 * np.abs(a_li).max()
    # the lag state follows the Q̇ part: the spectrum reads the Q part of each mode, the same modes as the
    # frequencies API finds with the drives
    sp = lin.spectrum()
    assert sp.kind[0] == "bending" and sp.frequencies_hz.size == len(sp.kind) > 0
    from flexarm_ros.core.linear import frequencies
    assert np.allclose(frequencies(m, [0.0], drives=drives, inputs="voltage").frequencies_hz, sp.frequencies_hz)


def test_linearized_with_gravity_a_stiff_link_is_the_compound_pendulum():
    """A uniform rod on a free joint under gravity (−Y), E large enough to be rigid: hanging (θ = −π/2) it
    oscillates at ω = √(3g/(2L)) (the compound pendulum, m g L/2 over m L²/3); inverted (θ = π/2) the
    same rate is an unstable real eigenvalue. Gravity makes linearize use finite differences."""
    from flexarm_ros.core.linear import linearize

    L, g = 1.0, 9.81
    m = ChainModel(ChainParams(links=(LinkParams(length=L, youngs_modulus=1e16),), gravity=g))
    w = math.sqrt(3 * g / (2 * L))
    hanging = linearize(m, [-math.pi / 2])
    assert hanging.method == "finite differences"
    ev = np.linalg.eigvals(hanging.A)
    slow = ev[np.argsort(np.abs(ev))[:2]]
    np.testing.assert_allclose(np.abs(slow.imag), [w, w], rtol=1e-6)
    assert np.abs(slow.real).max() < 1e-6 * w
    ev = np.linalg.eigvals(linearize(m, [math.pi / 2]).A)
    assert np.sort(ev.real)[-1] == pytest.approx(w, rel=1e-6)


def test_a_torque_lag_is_its_first_order_ode_on_the_torque_input():
    """with_drives(torque) with lags of 20 and 50 Hz and no motor: ẋ = A x + B τ_L, τ̇_L = ω_c (τ_cmd − τ_L)
    exactly (the closed form of the lag, nothing else added: torque commands carry no back-EMF); the
    model keeps its method; an unknown input kind is refused naming the argument."""
    from flexarm_ros.core.actuators import ActuatorParams
    from flexarm_ros.core.linear import with_drives

    m = ChainModel(ChainParams(links=thin_links()))
    lin = linearize(m, [0.3, -0.5])
    drives = ActuatorParams.make(2, torque_bandwidth=(20.0, 50.0))
    lag = with_drives(lin, drives, "torque")
    n2, wc = lin.A.shape[0], 2 * np.pi * np.array([20.0, 50.0])
    np.testing.assert_array_equal(lag.A[:n2, :n2], lin.A)
    np.testing.assert_array_equal(lag.A[:n2, n2:], lin.B)
    np.testing.assert_array_equal(lag.A[n2:, :n2], 0.0)
    np.testing.assert_allclose(lag.A[n2:, n2:], -np.diag(wc), rtol=1e-15)
    np.testing.assert_array_equal(lag.B[:n2], 0.0)
    np.testing.assert_allclose(lag.B[n2:], np.diag(wc), rtol=1e-15)
    assert lag.state_names[-2:] == ["tau1_lag", "tau2_lag"] and lag.input_names == ["tau1", "tau2"]
    assert lag.method == lin.method == "analytic" and lag.point is lin.point and lag.z0 is lin.z0
    with pytest.raises(ValueError, match=r"^inputs: torque or voltage, got 'current'$"):
        with_drives(lin, drives, "current")


def test_timoshenko_states_are_named_by_their_rotation_modes_from_one():
    """A Timoshenko link has a section rotation ψ per bending mode: link<i>.q_psi1 … q_psi<n_v>, as q_v."""
    m = ChainModel(ChainParams(links=thin_links(theory="timoshenko")))
    names = linearize(m, [0.0, 0.0]).state_names
    for i, lk in enumerate(m.links, start=1):
        assert lk.timoshenko and [s for s in names if s.startswith(f"link{i}.q_psi") and not s.endswith("_dot")] == \
            [f"link{i}.q_psi{k}" for k in range(1, lk.n_v + 1)]


def test_a_steady_spin_under_gravity_is_refused_naming_it():
    m = ChainModel(ChainParams(links=thin_links(), gravity=9.81))
    with pytest.raises(ValueError, match=r"^spin: a steady spin needs gravity 0 \(under gravity a turning arm"):
        linearize(m, [0.0, 0.0], spin=1.0)
