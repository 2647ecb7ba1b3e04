"""Calibration: the compliant clamp against its closed form, the rig's filters against theirs, the identification
recovering known parameters from the simulator's own recording, and its refusals of bad input."""
from __future__ import annotations

import functools
import json

import re

import numpy as np
import pytest
import yaml
from scipy.optimize import brentq

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, ConfigError, LinkParams
from flexarm_ros.core.filters import SecondOrderFilter, filtered
from flexarm_ros.core.linear import frequencies

pytestmark = pytest.mark.physics

#: a steel strip (Quanser's stage-2 beam): its axial modes lie far above the first bending ones
STRIP = dict(length=0.2, density=7850.0, area=3.387e-5, inertia=2.23e-12, youngs_modulus=2.068e11, modes=4)

#: a number as the docs print it
NUM = r"[0-9]+(?:\.[0-9]+)?"


def spring_root_roots(kappa: float, n: int) -> np.ndarray:
    """β_k of a uniform Euler–Bernoulli cantilever whose root turns on a torsional spring k, κ = kL/EI.

    v(ξ) = A cosh βξ + B sinh βξ + C cos βξ + D sin βξ; v(0) = 0, EI v''(0) = k v'(0), v''(1) = v'''(1) = 0
    (e.g. Blevins, Formulas for Natural Frequency and Mode Shape, table 8-1 spring-hinged-free): the zeros
    of the 4×4 determinant, ω = β² √(EI/(ρA L⁴)). κ → ∞ gives 1 + cos β cosh β = 0, κ → 0 tan β = tanh β.
    """
    def det(b):
        ch, sh, c, s = np.cosh(b), np.sinh(b), np.cos(b), np.sin(b)
        B = np.array([[1.0, 0.0, 1.0, 0.0],
                      [b, -kappa, -b, -kappa],
                      [ch, sh, -c, -s],
                      [sh, ch, s, -c]])
        return np.linalg.det(B) / ch

    grid = np.linspace(0.05, 4.0 * n + 4, 4000)
    vals = [det(b) for b in grid]
    roots = [brentq(det, a, b, xtol=1e-14) for a, b, fa, fb in zip(grid, grid[1:], vals, vals[1:]) if fa * fb < 0]
    return np.array(roots[:n])


def bending_hz(link: LinkParams, count: int = 2) -> np.ndarray:
    """The first flexible, non-axial frequencies, Hz, hub held (the hub's inertia, which a compliant clamp needs
    to be a model, does not enter)."""
    link = LinkParams(**{**link.__dict__, "hub_inertia": 1.0})
    sp = frequencies(ChainModel(ChainParams(links=(link,))), [0.0], hold_joints=True)
    return np.array([f for f, k in zip(sp.frequencies_hz, sp.kind) if k != "axial"][:count])


@pytest.mark.parametrize("kappa", [0.3, 3.0, 30.0])
def test_compliant_clamp_matches_the_spring_hinged_cantilever(kappa):
    """The first two frequencies of a link on a torsional root spring, hub held, against the closed form.
    Rayleigh–Ritz with 4 eigenfunctions, 2 static shapes and the root's turn bounds them from above and is
    converged to 0.1 % (the third shape the exact modes need is the spring's; measured error < 0.02 %)."""
    lk = LinkParams(**STRIP)
    EI, rhoA, L = lk.youngs_modulus * lk.inertia, lk.density * lk.area, lk.length
    f = bending_hz(LinkParams(**STRIP, root_stiffness=kappa * EI / L))
    beta = spring_root_roots(kappa, 2)
    exact = beta ** 2 * np.sqrt(EI / (rhoA * L ** 4)) / (2 * np.pi)
    assert f == pytest.approx(exact, rel=1e-3)
    assert np.all(f >= exact * (1 - 1e-9))  # an upper bound, as Rayleigh–Ritz must give


def test_compliant_clamp_limits_are_the_rigid_clamp_and_the_pinned_root():
    """k → ∞: today's rigid clamp (1 + cos β cosh β = 0: β₁ = 1.8751); k → 0: a pinned root, whose first
    flexible mode has tan β = tanh β (β = 3.9266) above a near-rigid turn about the pin (ω² ≈ 3k/(ρAL³))."""
    lk = LinkParams(**STRIP)
    EI, rhoA, L = lk.youngs_modulus * lk.inertia, lk.density * lk.area, lk.length
    scale = np.sqrt(EI / (rhoA * L ** 4)) / (2 * np.pi)
    rigid = bending_hz(lk)
    stiff = bending_hz(LinkParams(**STRIP, root_stiffness=1e7 * EI / L))
    assert stiff == pytest.approx(rigid, rel=1e-5)
    assert rigid[0] == pytest.approx(1.87510407 ** 2 * scale, rel=1e-6)
    k = 1e-4 * EI / L
    pinned = bending_hz(LinkParams(**STRIP, root_stiffness=k))
    assert pinned == pytest.approx(spring_root_roots(1e-4, 2) ** 2 * scale, rel=1e-3)
    assert pinned[0] == pytest.approx(np.sqrt(3 * k / (rhoA * L ** 3)) / (2 * np.pi), rel=2e-3)
    assert pinned[1] == pytest.approx(3.92660231 ** 2 * scale, rel=1e-3)


def test_compliant_clamp_conserves_energy_and_the_kernel_agrees():
    """Undamped, torque-free, gravity off: T + U is a first integral with the clamp's spring in U; the
    compiled kernel's M and h equal the numpy reference's to round-off."""
    from flexarm_ros.core.integrators import GeneralizedAlpha

    links = (LinkParams(**STRIP, root_stiffness=2.0, hub_inertia=1e-3),
             LinkParams(**STRIP, root_stiffness=0.5, hub_mass=0.1, hub_inertia=2e-4))
    ref = ChainModel(ChainParams(links=links, payload_mass=0.05), compiled=False)
    comp = ChainModel(ChainParams(links=links, payload_mass=0.05))
    Q, Qd = np.zeros(ref.n_dof), np.zeros(ref.n_dof)
    Q[:2], Qd[:2] = (0.3, -0.5), (1.0, -2.0)
    for i, lk in enumerate(ref.links):  # each clamp turned, each beam bent a little
        o = ref.layout.link_offsets[i]
        Q[o + lk.root_index], Qd[o + lk.sl_v.start] = 0.05, 0.01
    (M0, h0), (M1, h1) = ref.dynamics(Q, Qd), comp.dynamics(Q, Qd)
    assert np.abs(M1 - M0).max() <= 1e-12 * np.abs(M0).max() and np.abs(h1 - h0).max() <= 1e-10 * np.abs(h0).max()
    e0 = ref.energy(Q, Qd)

    def drift(dt):
        stepper = GeneralizedAlpha(comp, dt, rho_inf=1.0, max_iterations=50)
        st = stepper.initial_state(Q, Qd)
        worst = 0.0
        for k in range(round(0.4 / dt)):
            stepper.step(st, tau=np.zeros(2))
            if k % 50 == 0:
                worst = max(worst, abs(ref.energy(st.Q, st.Qd) / e0 - 1))
        return worst

    # the trapezoidal rule (ρ∞ = 1) keeps a nonlinear system's energy to O(dt²): the error shrinks with dt
    # (measured 4.7e-4 at 2e-4 s, 8.5e-5 at 5e-5 s, 8.9e-6 at 1.25e-5 s); a wrong clamp term makes it a drift
    # that does not
    coarse, fine = drift(2e-4), drift(5e-5)
    assert fine < 2e-4 and fine < coarse / 4


def test_root_damping_needs_a_compliant_clamp_and_ratios_are_checked():
    with pytest.raises(ConfigError, match=r"^links\[0\]\.root_stiffness: a compliant clamp needs inertia"):
        ChainParams(links=(LinkParams(root_stiffness=10.0),)).validated()
    with pytest.raises(ConfigError, match=r"^l\.root_damping: needs a compliant clamp"):
        LinkParams(root_damping=0.1).validated("l")
    with pytest.raises(ConfigError, match=r"^l\.damping_ratios\[1\]: must be in"):
        LinkParams(damping_ratios=(0.01, 2.0)).validated("l")


def test_per_mode_damping_ratios_give_each_clamped_mode_its_ratio():
    """damping_ratios (ζ₁, ζ₂): the hub-held link's first two modes decay with exactly those ratios (the
    modal damping of the clamped link, C = M V diag(2ζω) Vᵀ M)."""
    sp = frequencies(ChainModel(ChainParams(links=(LinkParams(**STRIP, damping_ratios=(0.03, 0.005)),))), [0.0],
                     hold_joints=True)  # rigid clamp: the hub's inertia does not matter
    bend = [z for z, k in zip(sp.damping_ratio, sp.kind) if k != "axial"]
    assert bend[:2] == pytest.approx([0.03, 0.005], rel=1e-6)


# ---------------------------------------------------------------------- filters
@pytest.mark.parametrize("f_c, zeta", [(2.0, 0.9), (40.0, 0.9), (5.0, 0.2)])
def test_second_order_filter_step_is_the_closed_form_at_the_samples(f_c, zeta):
    """A unit step held over each sample (ZOH): the discretisation is exact, so y and ẏ at the samples are
    the continuous second-order step response, y = 1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t),
    ẏ = ω/√(1−ζ²) e^{−ζωt} sin ω_d t."""
    dt, n = 0.002, 400
    y, yd = filtered(np.r_[0.0, np.ones(n)], f_c, zeta, dt)
    t = np.arange(n) * dt  # sample k + 1 has seen the step for k·dt
    w = 2 * np.pi * f_c
    wd = w * np.sqrt(1 - zeta ** 2)
    decay = np.exp(-zeta * w * t)
    assert y[1:] == pytest.approx(1 - decay * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta ** 2) * np.sin(wd * t)),
                                  abs=1e-12)
    assert yd[1:] == pytest.approx(w / np.sqrt(1 - zeta ** 2) * decay * np.sin(wd * t), abs=1e-9 * w)


def test_filter_gain_at_the_rigs_ringing_frequency():
    """The data's README: the 2 Hz, ζ 0.9 filter has gain 0.61 and phase −83° at 1.8 Hz (|H(jω)| by formula)."""
    dt = 0.002
    t = np.arange(0, 20, dt)
    u = np.sin(2 * np.pi * 1.8 * t)
    y, _ = filtered(u, 2.0, 0.9, dt)
    r = 1.8 / 2.0
    gain = 1 / np.sqrt((1 - r ** 2) ** 2 + (2 * 0.9 * r) ** 2)
    steady = t > 10
    amp = np.sqrt(2 * np.mean(y[steady] ** 2))
    assert amp == pytest.approx(gain, rel=2e-3)        # the filter against its closed form
    assert amp == pytest.approx(0.61, abs=0.005)       # and the README's figure, from the filter itself


def test_filter_rejects_a_bad_corner_an_unknown_method_and_an_unstable_euler_step():
    with pytest.raises(ValueError, match="f_c: must be > 0"):
        SecondOrderFilter(0.0, 0.9, 0.002, 1)
    with pytest.raises(ValueError, match="method: must be one of zoh, euler, got 'tustin'"):
        SecondOrderFilter(2.0, 0.9, 0.002, 1, "tustin")
    # forward Euler's poles are 1 + s·dt: outside the unit circle once ω_c·dt ≳ 2ζ (here 2π·200·0.002 = 2.5)
    with pytest.raises(ValueError, match="f_c: forward Euler is unstable at 200 Hz"):
        SecondOrderFilter(200.0, 0.9, 0.002, 1, "euler")
    SecondOrderFilter(200.0, 0.9, 0.002, 1, "zoh")  # the exact discretisation is stable at any dt


@pytest.mark.parametrize("method", ["zoh", "euler"])
def test_filter_update_and_filtered_are_the_matrix_recursion_to_the_bit(method):
    """update() and filtered() step x_{k+1} = A x_k + B u_k in Python floats (a replay's per-sample path):
    the same bits as the numpy expression A[0,0] x0 + A[0,1] x1 + B[0] u (and its second row), per channel;
    a u of the wrong length is refused, naming it."""
    rng = np.random.default_rng(4)
    u = rng.normal(size=(300, 2)).cumsum(axis=0)
    f = SecondOrderFilter([2.0, 40.0], [0.9, 0.7], 0.002, 2, method)
    A, B = f.A, f.B
    x = np.array([u[0], np.zeros(2)]).T.copy()
    f.reset(u[0])
    y, yd = filtered(u[:, 1], 40.0, 0.7, 0.002, method)
    for k in range(u.shape[0]):
        assert np.array_equal(f.x, x) and (y[k], yd[k]) == tuple(x[1])
        f.update(u[k])
        x = np.stack([A[:, 0, 0] * x[:, 0] + A[:, 0, 1] * x[:, 1] + B[:, 0] * u[k],
                      A[:, 1, 0] * x[:, 0] + A[:, 1, 1] * x[:, 1] + B[:, 1] * u[k]], axis=1)
    with pytest.raises(ValueError, match=r"u: need 2 values \(one per channel\), got shape \(3,\)"):
        f.update(np.zeros(3))


def test_euler_filter_is_the_forward_euler_recursion_of_the_continuous_filter():
    """method euler: x_{k+1} = x_k + dt·(A_c x_k + B_c u_k) with A_c = [[0, 1], [−ω², −2ζω]], B_c = [0, ω²],
    stepped here by hand on a random input; and it approaches the exact (zoh) filter as dt → 0 (first order:
    the error halves with dt)."""
    rng = np.random.default_rng(3)
    u = rng.normal(size=300)
    f_c, zeta, dt = 40.0, 0.9, 0.002
    w = 2 * np.pi * f_c
    x = np.array([u[0], 0.0])
    ref = []
    for uk in u:
        ref.append(x.copy())
        x = x + dt * np.array([x[1], -w * w * x[0] - 2 * zeta * w * x[1] + w * w * uk])
    y, yd = filtered(u, f_c, zeta, dt, "euler")
    np.testing.assert_allclose(np.column_stack([y, yd]), np.array(ref), rtol=0, atol=1e-12 * w)
    errs = []
    for step in (4e-4, 2e-4):
        k = np.arange(0, 0.5, step)
        sig = np.sin(2 * np.pi * 5 * k)
        errs.append(np.abs(filtered(sig, f_c, zeta, step, "euler")[0] - filtered(sig, f_c, zeta, step)[0]).max())
    assert errs[1] / errs[0] == pytest.approx(0.5, abs=0.05)


def test_the_rig_s_logged_filters_are_forward_euler_at_its_period():
    """The real rig (test/data/quanser_2dsfl): its logged hub rate is the logged hub angle through the 40 Hz,
    ζ 0.9 rate filter discretised by forward Euler at 2 ms, to the float32 the log keeps (measured 2e-6 of the
    signal), where the exact (zoh) discretisation is 2–4 % off; and its filtered gauge angle and rate obey
    Euler's first row, y_{k+1} = y_k + dt·ẏ_k, to float32 (6e-8 of the peak; with ẏ_{k+1}: 4e-4)."""
    from conftest import ROOT
    from flexarm_ros.control.quanser_lqr import FILTER_METHOD, FILTER_ZETA, PERIOD, RATE_FILTER_HZ

    assert FILTER_METHOD == "euler"
    d = np.load(ROOT / "test" / "data" / "quanser_2dsfl" / "lqr_full_f32.npz")
    for j in (1, 2):
        X = d[f"X{j}"].astype(float)
        for method, low, high in (("euler", 0.0, 1e-5), ("zoh", 0.02, 0.05)):
            _, rate = filtered(X[:, 0], RATE_FILTER_HZ, FILTER_ZETA, PERIOD, method)
            rel = np.sqrt(np.mean((rate[50:] - X[50:, 2]) ** 2)) / np.std(X[:, 2])
            assert low <= rel < high, (j, method, rel)
        euler_row = X[1:, 1] - X[:-1, 1] - PERIOD * X[:-1, 3]
        assert np.abs(euler_row).max() < 1e-6 * np.abs(X[:, 1]).max(), j


# ---------------------------------------------------------------------- identification
def _arm_mapping(**link1) -> dict:
    """The Rotary Flexible Link's strip on a compliant clamp, as a parameter mapping."""
    return {"links": ["link1"], "link1": dict(length=0.419, density=9163.0, area=1.6930624e-05, inertia=9.32e-13,
                                              youngs_modulus=200e9, hub_inertia=0.00228, joint_friction=0.015,
                                              damping_ratio=0.02, root_stiffness=3.0, **link1)}


def _own_recording(truth: dict, noise: float, seed: int):
    """The simulator's own closed-loop run (a PD stepping its set-point), gauge and hub read with seeded noise."""
    from flexarm_ros.calibration.identify import Problem
    from flexarm_ros.calibration.recording import Recording
    from flexarm_ros.control.pd import JointPD

    t = np.arange(0, 6.0, 0.002)
    setpoint = np.where((t > 0.5) & (t < 3.0), 0.5, 0.0)[:, None]
    seed_rec = Recording(t, {"theta": np.zeros((t.size, 1)), "gauge_angle": np.zeros((t.size, 1)),
                             "setpoint": setpoint}, "truth")
    p = Problem(_arm_mapping(**truth), [], seed_rec, [(0, 6.0)], controller=lambda: JointPD(2.0, 0.05, 0.002),
                dt=0.002)
    sim = p.simulate()
    rng = np.random.default_rng(seed)
    theta = sim["theta"] + rng.normal(0, noise * np.std(sim["theta"]), sim["theta"].shape)
    theta[0] = sim["theta"][0]  # the replay starts at the first recorded angle: noise there would be a bias
    gauge = sim["gauge_angle"] + rng.normal(0, noise * np.std(sim["gauge_angle"]), sim["gauge_angle"].shape)
    return Recording(t, {"theta": theta, "gauge_angle": gauge, "setpoint": setpoint}, "own run")


def test_identify_recovers_known_parameters_within_its_standard_errors():
    """Self-consistency: from the simulator's own recordings with seeded white noise (5 % of each signal's
    spread), fits started 2× off recover the clamp's stiffness and the damping ratio, and the standard errors
    they report are the right size (white noise: the Jacobian's errors are the right ones). A coverage check
    over four seeds, not one fit against a 3σ band (one fit sat at 2.6σ: a seed could fail it): the 8 errors in
    units of their σ, z, have an RMS below 2 (for z ~ N(0, 1), P(RMS > 2) = P(χ²₈ > 32) ≈ 1e-4) and none
    beyond 4σ; and the errors are small (the data pin both down)."""
    from flexarm_ros.calibration.identify import Problem, identify, parse_free
    from flexarm_ros.control.pd import JointPD

    truth = {"link1.root_stiffness": 3.0, "link1.damping_ratio": 0.02}
    start = _arm_mapping()
    start["link1"].update(root_stiffness=6.0, damping_ratio=0.04)
    free = [parse_free("link1.root_stiffness=0.3:30"), parse_free("link1.damping_ratio=0:0.2")]
    z = []
    for seed in (7, 8, 9, 10):
        prob = Problem(start, free, _own_recording({}, 0.05, seed=seed), [(0, 6.0)],
                       controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)
        res = identify(prob, max_evaluations=80, progress=False)
        assert res.cost < 0.1 * res.cost_start and not res.not_identifiable(), seed
        for name, true in truth.items():
            se = res.stderr[name]
            assert se < 0.05 * true, (seed, name, se)
            z.append((res.values[name] - true) / se)
    z = np.array(z)
    assert np.sqrt(np.mean(z ** 2)) < 2.0 and np.abs(z).max() < 4.0, z


class _Line:
    """A stand-in Problem whose replay is the straight line a·t + b (a linear in its bounds, b logarithmic):
    identify's fit and statistics against linear least squares' closed forms."""

    def __init__(self, y, t):
        from flexarm_ros.calibration.identify import FreeParameter

        self.t, self.y = t, y
        self.free = [FreeParameter("a", 0.0, 4.0), FreeParameter("b", 0.1, 10.0)]
        self.start_values = {"a": 1.0, "b": 1.0}

    def values(self, x):
        return {p.name: p.from_x(float(v)) for p, v in zip(self.free, x)}

    def simulate(self, values=None):
        return dict(values or self.start_values)

    def residuals(self, sim):
        return self.y - (sim["a"] * self.t + sim["b"])


def test_identify_s_fit_and_standard_errors_are_linear_least_squares_closed_forms():
    """On a replay linear in its values (y = a·t + b + noise): the fitted values are the least-squares line
    (normal equations), and the standard errors σ·√diag((AᵀA)⁻¹) with σ² = RSS / (m − n), the correlation
    the normalised covariance — through the optimiser's unit coordinates (b logarithmic) and back. Bounds:
    1e-6 on the values (the solver's tolerance on a well-posed problem); 1e-2 relative on the errors (its
    Jacobian is a forward difference, step ~1e-3 of the bounds, on b's logarithmic coordinate)."""
    from flexarm_ros.calibration.identify import identify

    t = np.linspace(0.0, 2.0, 41)
    y = 1.7 * t + 2.5 + np.random.default_rng(3).normal(0.0, 0.1, t.size)
    res = identify(_Line(y, t), max_evaluations=200, progress=False, tolerance=1e-12)
    A = np.column_stack([t, np.ones_like(t)])
    (a, b), rss = np.linalg.lstsq(A, y, rcond=None)[:2]
    assert res.values["a"] == pytest.approx(a, abs=1e-6) and res.values["b"] == pytest.approx(b, abs=1e-6)
    cov = rss[0] / (t.size - 2) * np.linalg.inv(A.T @ A)
    se = np.sqrt(np.diag(cov))
    assert res.stderr["a"] == pytest.approx(se[0], rel=1e-2) and res.stderr["b"] == pytest.approx(se[1], rel=1e-2)
    assert res.correlation[0, 1] == pytest.approx(cov[0, 1] / (se[0] * se[1]), rel=1e-2)
    assert res.cost == pytest.approx(rss[0], rel=1e-9) and res.start == {"a": 1.0, "b": 1.0}
    assert res.cost_start == pytest.approx(float(np.sum((y - t - 1.0) ** 2)))
    assert res.sim == res.values and res.sim_start == res.start and res.evaluations > 3


def test_identify_s_jacobian_is_a_forward_difference_stepping_inwards_at_a_bound_and_the_same_on_a_pool():
    """_Evaluator.jac: column i is (f(x + h e_i) − f(x)) / h in the unit coordinates, h = 1e-3·max(|x_i|, 0.05)
    (or the given step), taken inwards (h < 0) at the upper bound; the same matrix, bit for bit, when the
    columns are replayed on a pool of forked processes; every replay counted, and x itself replayed once."""
    from flexarm_ros.calibration.identify import _Evaluator

    t = np.linspace(0.0, 2.0, 11)
    prob = _Line(np.zeros_like(t), t)
    x = np.array([1.0, 0.5])  # a at its upper bound: its step must go inwards
    serial = _Evaluator(prob, 1, None)
    J = serial.jac(x)
    b = prob.free[1].from_x(0.5)
    assert np.allclose(J[:, 0], -4.0 * t, rtol=0, atol=1e-9)  # a = 4x: exact (the residual is linear in it)
    assert np.allclose(J[:, 1], -b * np.log(100.0), rtol=1.5e-3)  # b = 0.1·100^x, h = 5e-4: its curvature
    assert J[0, 1] < -b * np.log(100.0)  # forward (h > 0): the secant of the convex b(x) is steeper than its tangent
    assert serial.evaluations == 3 and serial(x) is serial(x) and serial.evaluations == 3
    wide = _Evaluator(prob, 1, None, step=0.2).jac(np.array([0.5, 0.9]))
    bb = [prob.free[1].from_x(v) for v in (0.9, 0.7)]  # 0.9 + 0.2 is past the bound: 0.9 − 0.2
    assert np.allclose(wide[:, 1], -(bb[1] - bb[0]) / -0.2, rtol=1e-12)
    pooled = _Evaluator(prob, 2, None)
    try:
        assert np.array_equal(pooled.jac(x), J) and pooled.evaluations == 3
    finally:
        pooled.close()


def test_identify_weighs_a_parameter_in_large_units_like_the_others():
    """A Young's modulus in Pa (bounds within a decade, so fitted linearly) beside a damping ratio: the fit,
    started 20 % and 2× off, recovers both within 3 standard errors. The optimiser's coordinates are each
    parameter's unit interval. In raw units the modulus's Jacobian column is 1e-11 of the ratio's, so its
    standard error came out as 1e-16 Pa (and least_squares' step tolerance, relative to |x| ≈ 2e11, ended a
    ten-parameter fit of the real rig where it started)."""
    from flexarm_ros.calibration.identify import Problem, identify, parse_free
    from flexarm_ros.control.pd import JointPD

    rec = _own_recording({}, 0.05, seed=11)
    start = _arm_mapping()
    start["link1"].update(youngs_modulus=240e9, damping_ratio=0.04)
    free = [parse_free("link1.youngs_modulus=1.5e11:3e11"), parse_free("link1.damping_ratio=0:0.2")]
    assert not free[0].log and free[1].low == 0
    prob = Problem(start, free, rec, [(0, 6.0)], controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)
    res = identify(prob, max_evaluations=80, progress=False)
    for name, true in (("link1.youngs_modulus", 200e9), ("link1.damping_ratio", 0.02)):
        se = res.stderr[name]
        assert abs(res.values[name] - true) <= 3 * se and se < 0.05 * true, (name, res.values[name], se)


def test_identify_says_when_a_parameter_is_not_identifiable():
    """The hub's inertia of a hub that never moves (set-point 0 throughout: nothing accelerates it) cannot be
    seen in the data, and the report names it."""
    from flexarm_ros.calibration.identify import Problem, identify, parse_free
    from flexarm_ros.calibration.recording import Recording
    from flexarm_ros.control.pd import JointPD

    rec = _own_recording({}, 0.05, seed=3)
    still = Recording(rec.t, {**rec.channels, "setpoint": np.zeros_like(rec.channels["setpoint"])}, "still")
    free = [parse_free("link1.hub_inertia=1e-4:1e-1")]
    prob = Problem(_arm_mapping(), free, still, [(0, 6.0)], controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)
    res = identify(prob, max_evaluations=20, progress=False)
    assert any(s.startswith("link1.hub_inertia") for s in res.not_identifiable())


def test_the_standard_errors_call_a_parameter_seen_only_in_the_last_bits_undetermined():
    """covariance: on a full-rank Jacobian σ²(JᵀJ)⁻¹ with σ² = Σr²/(m − n); a column the replay sees only in its
    last bits (1e-14 of the others: a resistance below its speed ceiling) or not at all gets an infinite error,
    and the others keep theirs (a pseudo-inverse of JᵀJ called it exact: an error of ~1e-12)."""
    from flexarm_ros.calibration.identify import covariance

    rng = np.random.default_rng(2)
    J, r = rng.normal(size=(200, 2)), rng.normal(size=200)
    cov, se = covariance(J, r)
    np.testing.assert_allclose(cov, np.sum(r ** 2) / 198 * np.linalg.inv(J.T @ J), rtol=1e-10)
    np.testing.assert_allclose(se, np.sqrt(np.diag(cov)), rtol=0)
    for scale in (1e-14, 0.0):
        J3 = np.column_stack([J, scale * rng.normal(size=200)])
        _, se3 = covariance(J3, r)
        assert se3[2] == np.inf and np.all(np.isfinite(se3[:2])), (scale, se3)
        np.testing.assert_allclose(se3[:2], se * np.sqrt(198 / 197), rtol=1e-6)


def test_a_gauge_s_scale_factor_scales_its_replayed_reading_and_identify_fits_it_beside_the_clamp(tmp_path):
    """sensors.root_wrench.scale_factor (a named parameter like any other) is the gauge's sensitivity: with a
    hub-only PD the arm moves the same and the replayed gauge reads 1.3× (to rounding); from the simulator's own
    recording with that gauge and 5 % seeded noise, a fit started at 1 (and the clamp 2× off) recovers both
    within 3 of its standard errors; the report gives the estimates' correlation (result.json: the matrix)."""
    import json

    from flexarm_ros.calibration import report
    from flexarm_ros.calibration.identify import Problem, Scan, identify, parse_free
    from flexarm_ros.calibration.recording import Recording
    from flexarm_ros.control.pd import JointPD
    from flexarm_ros.core.arm import arm_values, get_value, set_values

    name = "sensors.root_wrench.scale_factor[0]"
    assert get_value(arm_values(_arm_mapping()), name) == 1.0
    truth = set_values(arm_values(_arm_mapping()), {name: 1.3})
    assert truth["sensors.root_wrench.scale_factor"] == [1.3] and get_value(truth, name) == 1.3
    t = np.arange(0, 6.0, 0.002)
    setpoint = np.where((t > 0.5) & (t < 3.0), 0.5, 0.0)[:, None]
    blank = Recording(t, {"theta": np.zeros((t.size, 1)), "gauge_angle": np.zeros((t.size, 1)),
                          "setpoint": setpoint}, "truth")

    def replay(mapping):
        return Problem(mapping, [], blank, [(0, 6.0)], controller=lambda: JointPD(2.0, 0.05, 0.002),
                       dt=0.002).simulate()

    exact, scaled = replay(_arm_mapping()), replay(truth)
    np.testing.assert_array_equal(scaled["theta"], exact["theta"])
    np.testing.assert_allclose(scaled["gauge_angle"], 1.3 * exact["gauge_angle"], rtol=1e-12, atol=0)
    assert np.ptp(exact["gauge_angle"]) > 1e-3
    rng = np.random.default_rng(5)
    noisy = {c: scaled[c] + rng.normal(0, 0.05 * np.std(scaled[c]), scaled[c].shape) for c in ("theta", "gauge_angle")}
    noisy["theta"][0] = scaled["theta"][0]  # a replay starts at the first recorded angle: an error there is a bias
    rec = Recording(t, noisy | {"setpoint": setpoint}, "own run")
    start = _arm_mapping()
    start["link1"]["root_stiffness"] = 6.0
    free = [parse_free("link1.root_stiffness=0.3:30"), parse_free(f"{name}=0.5:2")]
    prob = Problem(start, free, rec, [(0, 6.0)], controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)
    res = identify(prob, max_evaluations=60, progress=False)
    np.testing.assert_array_equal(res.sim["gauge_angle"], prob.simulate(res.values)["gauge_angle"])  # the fit's run
    np.testing.assert_array_equal(res.sim_start["gauge_angle"], prob.simulate(res.start)["gauge_angle"])
    for p, true in (("link1.root_stiffness", 3.0), (name, 1.3)):
        se = res.stderr[p]
        assert abs(res.values[p] - true) <= 3 * se and se < 0.05 * true, (p, res.values[p], se)
    scan = Scan("link1.damping_ratio", [(0.01, 2.5), (0.02, 1.25)], 0.02, [(0.0, 6.0)])  # as apply_scans gives
    report.write(res, tmp_path, [], {}, scans=[scan])
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved["start"] == res.start and saved["values"] == res.values and saved["stderr"] == res.stderr
    assert res.evaluations >= 10 and f"{res.evaluations} replays" in (tmp_path / "report.md").read_text()
    overlay = yaml.safe_load((tmp_path / "overlay.yaml").read_text())["/**"]["ros__parameters"]
    assert overlay["link1"]["root_stiffness"] == pytest.approx(res.values["link1.root_stiffness"], rel=1e-11)
    # a scanned parameter that is held is in the overlay at the value the fit held it at (the last round's base)
    assert overlay["link1"]["damping_ratio"] == get_value(res.problem.base, "link1.damping_ratio")
    assert "damping_ratio" not in res.overlay()["/**"]["ros__parameters"]["link1"]
    assert (saved["cost_start"], saved["cost"], saved["evaluations"]) == (res.cost_start, res.cost, res.evaluations)
    assert saved["scans"] == [{"name": "link1.damping_ratio", "chosen": 0.02, "segments": [[0.0, 6.0]],
                               "trials": [[0.01, 2.5], [0.02, 1.25]]}]
    assert ("- `link1.damping_ratio` = **0.02**, chosen on 0–6 s (cost per value: 0.01: 2.5, 0.02: 1.25)"
            in (tmp_path / "report.md").read_text())
    corr = saved["correlation"]
    assert corr["names"] == ["link1.root_stiffness", name]
    r = corr["matrix"][0][1]
    assert corr["matrix"][0][0] == pytest.approx(1.0) and -1 < r < 1 and r == pytest.approx(corr["matrix"][1][0])
    text = (tmp_path / "report.md").read_text()
    assert ("`link1.root_stiffness` – `sensors.root_wrench.scale_factor[0]`" in text) == (abs(r) > 0.8), (r, text)
    written = res.overlay()["/**"]["ros__parameters"]["sensors"]["root_wrench"]["scale_factor"][0]
    assert written == pytest.approx(res.values[name], rel=1e-11) and len(repr(written)) <= 14


def test_identify_s_jacobian_step_is_an_option_of_the_command_and_the_job_and_is_checked(tmp_path):
    """--jacobian-step (a job's jacobian_step) reaches identify; one outside (0, 0.5] of the bounds is refused
    before any replay, naming it."""
    from flexarm_ros import identify as cli
    from flexarm_ros.calibration.identify import Problem, identify, parse_free
    from flexarm_ros.control.pd import JointPD

    job = tmp_path / "job.yaml"
    job.write_text("jacobian_step: 0.05\n")
    assert cli._options(["--job", str(job)])["jacobian_step"] == 0.05
    assert cli._options(["--job", str(job), "--jacobian-step", "0.02"])["jacobian_step"] == 0.02
    assert cli._options([]).get("jacobian_step") is None
    job.write_text("max_evaluations: 150\n")  # the command line overrides a job's key, this one too
    assert [cli._options(a)["max_evaluations"] for a in (["--job", str(job)], ["--job", str(job), "--max-evaluations",
                                                                                   "250"], [])] == [150, 250, 300]
    prob = Problem(_arm_mapping(), [parse_free("link1.root_stiffness=0.3:30")], _still_recording(), [(0, 1.0)],
                   controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)
    for bad in (0.0, 0.7):
        with pytest.raises(ConfigError, match=r"^jacobian_step: must be in \(0, 0\.5\]"):
            identify(prob, progress=False, jacobian_step=bad)


def test_a_trial_point_whose_configuration_is_refused_scores_as_a_failed_replay_and_the_fit_goes_on():
    """Bounds are per parameter; a rule between parameters (a breakaway peak at least its Coulomb level) can
    refuse a trial point inside them. It scores as a replay that failed at once (every residual at the NaN
    value), so the trust region steps back instead of the whole fit ending in a ConfigError."""
    from flexarm_ros.calibration.identify import Problem, _residual_at, identify, parse_free
    from flexarm_ros.control.pd import JointPD

    start = {**_arm_mapping(), "actuator": {"coulomb_friction": [0.002], "static_friction": [0.004]}}
    free = [parse_free("actuator.static_friction[0]=0.001:0.01")]
    prob = Problem(start, free, _own_recording({}, 0.05, seed=3), [(0, 6.0)],
                   controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)
    refused = _residual_at(prob, [free[0].to_x(0.0015)])  # below the Coulomb level
    ok = _residual_at(prob, [free[0].to_x(0.004)])
    assert refused.shape == ok.shape and np.all(np.abs(refused) == np.abs(refused[0])) and refused[0] != 0
    assert np.sum(refused ** 2) > 10 * np.sum(ok ** 2)
    res = identify(prob, max_evaluations=12, progress=False, jacobian_step=0.5)  # a step that reaches below
    assert res.values["actuator.static_friction[0]"] >= 0.002


def test_a_scan_keeps_the_cheapest_value_judged_on_the_fitted_segments_only():
    """--scan replays each value and keeps the cheapest: on the simulator's own run (damping ratio 0.02) it
    picks 0.02 from 0.005, 0.02, 0.08 and writes it into the base. Its costs are those of the fitted segment
    alone: wrecking the recording after it (the gauge ×3 from 3 s on) leaves every cost unchanged, while the
    same scan over the whole run sees the wreck."""
    from flexarm_ros.calibration.identify import Problem, apply_scans, get_value, parse_scan
    from flexarm_ros.calibration.recording import Recording
    from flexarm_ros.control.pd import JointPD

    rec = _own_recording({}, 0.02, seed=5)
    gauge = rec.channels["gauge_angle"].copy()
    gauge[rec.t >= 3.0] *= 3.0
    wrecked = Recording(rec.t, {**rec.channels, "gauge_angle": gauge}, "wrecked")
    spec = parse_scan("link1.damping_ratio=0.005,0.02,0.08")
    assert parse_scan("link1.damping_ratio=[0.005, 0.02, 0.08]") == spec  # a job's list

    def scanned(recording, segments):
        prob = Problem(_arm_mapping(), [], recording, segments, controller=lambda: JointPD(2.0, 0.05, 0.002),
                       dt=0.002)
        return apply_scans(prob, [spec])

    p, (sc,) = scanned(rec, [(0.0, 3.0)])
    assert sc.chosen == 0.02 and get_value(p.base, "link1.damping_ratio") == 0.02 and sc.segments == [(0.0, 3.0)]
    pooled = Problem(_arm_mapping(), [], rec, [(0.0, 3.0)], controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)
    assert apply_scans(pooled, [spec], jobs=2)[1][0].trials == sc.trials  # two processes: the same costs
    _, (sc_w,) = scanned(wrecked, [(0.0, 3.0)])
    assert [c for _, c in sc_w.trials] == [c for _, c in sc.trials]
    _, (sc_all,) = scanned(wrecked, [(0.0, 6.0)])
    assert all(a > 2 * b for (_, a), (_, b) in zip(sc_all.trials, sc.trials))
    for bad in ("link1.damping_ratio=0.01", "link1.damping_ratio", "link1.damping_ratio=a,b"):
        with pytest.raises(ConfigError, match=r"^--scan .*write NAME=V1,V2"):
            parse_scan(bad)


def test_a_frequency_fit_finds_the_stiffness_that_scales_every_mode_as_its_square_root(tmp_path):
    """identify --frequencies (fit_frequencies): the strip on a rigid clamp has K ∝ E and M free of E, so every
    mode's frequency goes as √E. Asked for 1.1× its first clamped frequency with E free, the fit returns
    1.21 E (to the solver's 1e-12), the second mode lands at 1.1× its own too, and the report and result.json
    say so."""
    import json

    from flexarm_ros.calibration import report
    from flexarm_ros.calibration.identify import fit_frequencies, flexible_frequencies, parse_free

    base = _arm_mapping()
    del base["link1"]["root_stiffness"]  # the rigid clamp: no stiffness but E's
    f0 = flexible_frequencies(base, True, 2)
    assert 0 < f0[0] < f0[1]
    res = fit_frequencies(base, [parse_free("link1.youngs_modulus=5e10:4e11")], [1.1 * f0[0]], hold_joints=True)
    assert res.targets == [1.1 * f0[0]] and res.hold_joints and res.start == {"link1.youngs_modulus": 200e9}
    assert res.values["link1.youngs_modulus"] == pytest.approx(1.21 * 200e9, rel=1e-8)
    assert res.before == pytest.approx(f0, rel=1e-12)
    assert res.after == pytest.approx([1.1 * f for f in f0], rel=1e-8)
    assert res.configuration()["link1.youngs_modulus"] == res.values["link1.youngs_modulus"]
    summary = report.write_frequency_fit(res, tmp_path)
    written = yaml.safe_load((tmp_path / "overlay.yaml").read_text())["/**"]["ros__parameters"]
    assert written["link1"]["youngs_modulus"] == pytest.approx(res.values["link1.youngs_modulus"], rel=1e-11)
    saved = json.loads((tmp_path / "result.json").read_text())
    assert saved["values"] == res.values and saved["start"] == res.start and saved["after_hz"] == res.after
    assert saved["other_hz"] == flexible_frequencies(res.configuration(), False, 2) == summary["other_hz"]
    assert f"Target {1.1 * f0[0]:g} Hz, joints held" in (tmp_path / "report.md").read_text() == summary["text"]
    assert summary["text"].startswith(f"# identify report: frequencies\n\nTarget {1.1 * f0[0]:g} Hz, joints held (")
    with pytest.raises(ConfigError, match="^--frequencies: need positive"):
        fit_frequencies(base, [parse_free("link1.youngs_modulus=5e10:4e11")], [0.0])


def test_an_open_loop_replay_holds_each_recorded_torque_over_its_sample_as_the_simulator_does():
    """replay.open_loop: the recorded torques (a 10 ms log) held over each sample at the replay's 2 ms step,
    five steps a sample: the Simulator commanded the same torques and held as long gives the same angles,
    rates and gauge bit for bit, and the run ends at the recording's last sample plus one."""
    from flexarm_ros.calibration import replay
    from flexarm_ros.control.protocol import gauge_per_moment
    from flexarm_ros.core.arm import build_arm

    arm = build_arm(_arm_mapping())
    t = 2.0 + np.arange(0, 1.0, 0.01)
    torque = (0.02 * np.sin(2 * np.pi * 1.5 * (t - t[0])))[:, None]
    one = replay.open_loop(arm, t[:1], torque[:1], [0.1], dt=0.002)  # a single sample: held one step
    assert one.fault == "" and one.theta.shape == (1, 1) and one.theta[0, 0] == 0.1
    rep = replay.open_loop(arm, t, torque, [0.1], dt=0.002)
    assert rep.fault == "" and rep.command.shape == (t.size, 1)
    np.testing.assert_array_equal(rep.command, torque)
    sim = arm.simulator(command_timeout=0.0, disturbance=(), sensors={}, dt=0.002)
    sim.reset(np.array([0.1]))
    sim.state.t = t[0]
    theta, rate, gauge = [], [], []
    for u in torque:
        theta.append(sim.state.Q[0])
        rate.append(sim.state.Qd[0])
        gauge.append(sim.outputs.root_moment[0] * gauge_per_moment(arm.model)[0])
        sim.command_torque(u)
        assert sim.hold(5)
    np.testing.assert_array_equal(rep.theta[:, 0], theta)
    np.testing.assert_array_equal(rep.theta_dot[:, 0], rate)
    np.testing.assert_array_equal(rep.gauge_angle[:, 0], gauge)
    assert sim.t == pytest.approx(t[-1] + 0.01, abs=1e-9) and np.ptp(rep.theta) > 1e-3


def _open_loop_problem(**kw):
    """(Problem, replay) of the strip's own open-loop run (1 s of a 1.5 Hz torque, 10 ms samples), its root
    moment beside the gauge (M(0) = α·3EI/L)."""
    from flexarm_ros.calibration import replay
    from flexarm_ros.calibration.identify import Problem
    from flexarm_ros.calibration.recording import Recording
    from flexarm_ros.core.arm import build_arm

    arm = build_arm(_arm_mapping())
    t = np.arange(0, 1.0, 0.01)
    torque = (0.02 * np.sin(2 * np.pi * 1.5 * t))[:, None]
    rep = replay.open_loop(arm, t, torque, [0.1], dt=0.002)
    lk = arm.model.links[0]
    rec = Recording(t, {"theta": rep.theta, "gauge_angle": rep.gauge_angle, "torque": torque,
                        "root_moment": rep.gauge_angle * 3 * lk.EI / lk.params.length}, "own")
    base = _arm_mapping()
    base["link1"].update(kw.pop("link1", {}))
    return Problem(base, kw.pop("free", []), rec, kw.pop("segments", [(0.0, 1.0)]), mode="open_loop", dt=0.002,
                   **kw), rep


def test_an_open_loop_problem_replays_its_recorded_torques_and_a_closed_loop_one_needs_a_controller():
    """Problem(mode="open_loop"): simulate() is replay.open_loop of the recorded torques (this tool's own
    recordings, torque_ends_step: the torque stamped t_k+1 acted over [t_k, t_k+1)), so a recording made by
    that replay is fitted exactly (residuals 0); a closed-loop Problem without a controller is refused."""
    from flexarm_ros.calibration import replay
    from flexarm_ros.calibration.identify import Problem
    from flexarm_ros.calibration.recording import Recording
    from flexarm_ros.core.arm import build_arm

    prob, rep = _open_loop_problem()
    rec = prob.recording
    t, torque, arm = rec.t, rec.need("torque"), build_arm(_arm_mapping())
    sim = prob.simulate()
    np.testing.assert_array_equal(sim["theta"], rep.theta)
    np.testing.assert_array_equal(sim["gauge_angle"], rep.gauge_angle)
    assert not np.any(prob.residuals(sim)) and np.ptp(rep.theta) > 1e-3
    ends = Recording(t, rec.channels, "own", torque_ends_step=True)
    shifted = replay.open_loop(arm, t, np.vstack([torque[1:], torque[-1:]]), [0.1], dt=0.002)
    np.testing.assert_array_equal(Problem(_arm_mapping(), [], ends, [(0.0, 1.0)], mode="open_loop",
                                          dt=0.002).simulate()["theta"], shifted.theta)
    with pytest.raises(ConfigError, match="^controller: a closed-loop replay needs an in-process controller$"):
        Problem(_arm_mapping(), [], Recording(t, {**rec.channels, "setpoint": 0 * torque}), [(0.0, 1.0)])
    with pytest.raises(ConfigError, match="^torque: the recording own has no such channel"):
        Problem(_arm_mapping(), [], Recording(t, {"theta": rep.theta, "gauge_angle": rep.gauge_angle}, "own"),
                [(0.0, 1.0)], mode="open_loop")


def test_the_fit_figure_has_a_signal_and_a_residual_panel_per_channel_and_joint(tmp_path, monkeypatch):
    """report._figure: per compared channel and joint, the signals (measured, before, after) over their
    residuals, the fitted windows shaded; one column; the title says what it shows."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from flexarm_ros.calibration import report

    prob, rep = _open_loop_problem(segments=[(0.1, 0.4)])
    sim = prob.simulate()
    figures = []
    monkeypatch.setattr(plt, "close", figures.append)
    report._figure(prob, sim, sim, tmp_path / "fit.png", {"theta": (180 / np.pi, "deg")},
                   checks=[(0.4, 0.45), (0.45, 0.5)], fitted=[(0.1, 0.2), (0.2, 0.4)])  # one legend entry each
    (fig,) = figures
    assert len(fig.axes) == 4 and all(ax.get_subplotspec().colspan.stop == 1 for ax in fig.axes)
    assert [ax.get_ylabel() for ax in fig.axes] == ["theta 1 (deg)", "residual (deg)", "gauge_angle 1 ()", "residual ()"]
    assert fig.axes[0].get_title() == ("identify: the recording against the model before and after the fit "
                                       "(residuals below each)")
    assert [t.get_text() for t in fig.axes[0].get_legend().get_texts()] == ["measured", "before", "after", "fitted",
                                                                           "checked"]
    np.testing.assert_allclose(fig.axes[0].get_lines()[0].get_ydata(), rep.theta[:prob.k1, 0] * 180 / np.pi)  # to 0.4 s
    np.testing.assert_allclose(fig.axes[0].get_lines()[1].get_ydata(), sim["theta"][:, 0] * 180 / np.pi)  # before
    assert fig.axes[1].get_legend() is not None and fig.axes[2].get_legend() is None  # the residuals' legend: once
    assert fig.axes[1].yaxis.label.get_fontsize() == 8 and fig.axes[0].yaxis.label.get_fontsize() == 8
    spans = [p for p in fig.axes[0].patches]
    assert [round(p.get_alpha(), 2) for p in spans] == [0.08, 0.08, 0.12, 0.12]  # fitted green, checked grey
    assert fig.axes[-1].get_xlabel() == "t (s)" and (tmp_path / "fit.png").stat().st_size > 5_000


def test_identify_s_report_of_an_open_loop_fit_of_the_root_moment(tmp_path):
    """An open-loop fit of the damping ratio from 2× off on the strip's own run, compared on θ and the root
    moment (the gauge through 3EI/L): it returns to the run (cost ~0), and the report says so — the files,
    result.json's keys, the identifiability line."""
    from flexarm_ros.calibration import report
    from flexarm_ros.calibration.identify import identify, parse_free

    prob, rep = _open_loop_problem(link1={"damping_ratio": 0.04}, free=[parse_free("link1.damping_ratio=0.001:0.2")],
                                   compare={"theta": 1.0, "root_moment": 1.0})
    assert np.abs(prob.residuals(prob.simulate({"link1.damping_ratio": 0.02}))).max() < 1e-12  # the truth: exact
    res = identify(prob, max_evaluations=40, progress=False, tolerance=1e-10)
    assert res.values["link1.damping_ratio"] == pytest.approx(0.02, rel=1e-4) and res.cost < 1e-8 * res.cost_start
    res.stderr = {k: np.float32(v) for k, v in res.stderr.items()}  # numpy scalars (no float subclass): numbers
    summary = report.write(res, tmp_path, [], {})
    assert {p.name for p in tmp_path.iterdir()} == {"overlay.yaml", "report.md", "fit.png", "result.json"}
    assert json.loads((tmp_path / "result.json").read_text())["stderr"] == {k: float(v) for k, v in res.stderr.items()}
    assert set(json.loads((tmp_path / "result.json").read_text())) == {
        "values", "start", "stderr", "not_identifiable", "cost_start", "cost", "evaluations", "scores_before",
        "scores_after", "modes_held_after", "modes_free_after", "ringing", "scans", "cross_validation", "correlation"}
    assert ("Not identifiable from these data: none (every relative standard error < 1, every correlation ≤ 0.99). "
            "Standard errors assume white residuals; a closed-loop replay's are correlated, so they are a lower "
            "bound.") in summary["text"]
    assert summary["scores_after"][1][:3] == ((0.0, 1.0), "root_moment", 0) and summary["scores_after"][1][3] > 99.99


def test_a_late_start_s_gauge_times_count_on_the_recording_s_clock_and_nrmse_is_matlab_s_fit():
    from flexarm_ros.calibration import replay
    from flexarm_ros.calibration.identify import nrmse_fit
    from flexarm_ros.core.arm import build_arm

    prob, _ = _open_loop_problem(start=0.2, gauge_start=(0.5,), segments=[(0.2, 1.0)])
    rec, k0 = prob.recording, prob.k0
    direct = replay.open_loop(build_arm(_arm_mapping()), rec.t[k0:] - rec.t[k0], rec.need("torque")[k0:],
                              rec.need("theta")[k0], dt=0.002, gauge_start=[0.3])
    got = prob.simulate()["gauge_angle"]
    np.testing.assert_array_equal(got, direct.gauge_angle)
    assert not np.any(got[:30]) and np.all(got[31:] != 0)  # zero until 0.5 s on the recording's clock
    y = np.array([[0.0, 1.0], [2.0, 1.0], [4.0, 1.0]])
    np.testing.assert_array_equal(nrmse_fit(y, y)[:1], [100.0])
    np.testing.assert_allclose(nrmse_fit(y, np.full_like(y, 2.0))[:1], [0.0], atol=1e-12)
    np.testing.assert_allclose(nrmse_fit(y, y + [[1.0, 0.0]])[:1], [100 * (1 - np.sqrt(3 / 8))])
    assert np.isnan(nrmse_fit(y, y)[1])  # a constant signal: no fit to give


def test_a_scan_outside_its_parameter_s_free_bounds_is_refused_naming_them_and_an_empty_recording_says_so():
    from flexarm_ros.calibration.identify import ScanSpec, apply_scans, parse_free
    from flexarm_ros.calibration.recording import Recording

    prob, _ = _open_loop_problem(link1={"damping_ratio": 0.005}, free=[parse_free("link1.root_stiffness=0.3:30"),
                                       parse_free("link1.damping_ratio=0.001:0.01")])
    with pytest.raises(ConfigError, match=r"^--scan link1.damping_ratio: the chosen 0.02 is outside its --free "
                                          r"bounds \[0.001, 0.01\]$"):
        apply_scans(prob, [ScanSpec("link1.damping_ratio", (0.02, 0.2))])
    with pytest.raises(ConfigError, match=r"^theta: the recording empty has no such channel \(it has: none\)"):
        Recording(np.arange(3.0), {}, "empty").need("theta")
    with pytest.raises(ConfigError, match=r"^segment 0.5:0.5: the start must be before the end$"):
        prob.recording.segment(0.5, 0.5)


def test_identify_s_report_reads_as_written_line_by_line(tmp_path):
    """report.write's text for a fit stated by hand (values, errors, costs, 7 replays) on the strip's own
    open-loop run: its heading, what was fitted and checked, the values table, the identifiability and
    correlation lines, the per-channel table's heading and rows, the modes before → after; and
    strong_correlations: the pairs above 0.8, strongest first."""
    from flexarm_ros.calibration import report
    from flexarm_ros.calibration.identify import Result, parse_free, replay_through

    prob, _ = _open_loop_problem(free=[parse_free("link1.damping_ratio=0.001:0.2")], segments=[(0.0, 0.5)])
    start, values = {"link1.damping_ratio": 0.04}, {"link1.damping_ratio": 0.02}
    res = Result(prob, start, values, {"link1.damping_ratio": 0.001}, np.eye(1), 2.0, 0.001, 7, "xtol",
                 prob.simulate(start), prob.simulate(values))
    text = report.write(res, tmp_path, [(0.5, 1.0)], {"theta": (180 / np.pi, "deg")})["text"]
    lines = text.splitlines()
    assert lines[:7] == ["# identify report", "",
                         "Recording `own`, open loop replay, dt 0.002 s; fitted on 0–0.5 s, checked on 0.5–1 s. "
                         "7 replays; cost 2 → 0.001 (xtol).", "",
                         "| parameter | start | fitted | standard error |", "|---|---|---|---|",
                         "| `link1.damping_ratio` | 0.04 | 0.02 | 0.001 |"]
    assert "Correlations of the estimates above 0.8 (result.json has them all): none." in lines
    k = lines.index("## Fit per channel, before → after")
    assert lines[k + 2:k + 4] == ["| window | channel | joint | NRMSE fit % | RMS error | RMS error / RMS signal |",
                                  "|---|---|---|---|---|---|"]
    windows = [(0.0, 0.5), (0.5, 1.0)]
    before, after = (replay_through(prob, v, windows)[2].rows for v in (start, values))
    b, a, deg = before[0], after[0], 180 / np.pi
    assert lines[k + 4] == (f"| 0–0.5 s | theta | 1 | {b[3]:.1f} → {a[3]:.1f} | {b[4] * deg:.4g} → {a[4] * deg:.4g} deg "
                            f"| {100 * b[5]:.1f} → {100 * a[5]:.1f} % |") and a[4] == 0 < b[4]
    assert lines[k + 5].startswith("| 0–0.5 s | gauge_angle | 1 | ") and lines[k + 5].endswith(" % |")
    assert lines[k + 6].startswith("| 0.5–1 s | theta | 1 | ")  # the checked window after the fitted one
    assert lines[lines.index("## First flexible modes, Hz") - 1] == "" and "## First flexible modes, Hz" in lines
    held = report._modes(prob.configuration(values))[0]
    assert f"- joints held: {report._fmt(report._modes(prob.configuration(start))[0])} → {report._fmt(held)}" in lines
    assert report._fmt([1.23456, "(refused)"]) == "1.235, (refused)" and report._fmt([]) == "–"
    res.values = {"a": 1.0, "b": 2.0, "c": 3.0}
    res.correlation = np.array([[1.0, 0.85, -0.95], [0.85, 1.0, 0.5], [-0.95, 0.5, 1.0]])
    assert report.strong_correlations(res) == [("a", "c", -0.95), ("a", "b", 0.85)]
    assert report.strong_correlations(res, above=0.9) == [("a", "c", -0.95)]


def test_a_problem_s_scales_are_its_segments_own_its_filters_are_the_logger_s_and_a_replay_keeps_the_signals():
    """Problem.scale: each channel's RMS about its mean over the fitted segments' samples only; filters: the
    logger's filter applied to the replayed channel (core.filters.filtered, NaN where the replay faulted);
    replay.closed_loop: the controller's `signals` at every sample; a current law is refused."""
    from flexarm_ros.calibration import replay
    from flexarm_ros.calibration.identify import Problem
    from flexarm_ros.core.arm import build_arm

    prob, rep = _open_loop_problem(segments=[(0.3, 0.6), (0.8, 1.0)])
    rec = prob.recording
    pick = np.r_[30:60, 80:100]
    for c in prob.compare:
        y = rec.need(c)[pick]
        np.testing.assert_allclose(prob.scale[c], np.sqrt(np.mean((y - y.mean(axis=0)) ** 2, axis=0)), rtol=1e-12)
    filt = Problem(prob.base, [], rec, [(0.0, 1.0)], mode="open_loop", dt=0.002, filters={"gauge_angle": (20.0, 0.7)})
    got = filt.simulate()["gauge_angle"]
    np.testing.assert_allclose(got, filtered(rep.gauge_angle, 20.0, 0.7, 0.01)[0], rtol=0, atol=1e-15)
    assert np.abs(got - rep.gauge_angle).max() > 1e-3 * np.abs(rep.gauge_angle).max()  # it did filter

    class Logged:
        output, period = "torque", 0.01

        def __init__(self):
            self.signals = {}

        def reset(self, m):
            self.k = 0

        def __call__(self, m):
            self.k += 1
            self.signals = {"count": np.array([float(self.k)]), "seen": m.theta.copy()}
            return np.array([0.01])

    t = np.arange(0, 0.2, 0.01)
    arm = build_arm(_arm_mapping())
    run = replay.closed_loop(arm, Logged(), t, np.zeros((t.size, 1)), [0.1], dt=0.002)
    assert set(run.signals) == {"count", "seen"} and run.signals["count"][:, 0].tolist() == list(range(1, t.size + 1))
    np.testing.assert_array_equal(run.signals["seen"], run.theta)
    Logged.output = "current"
    with pytest.raises(ValueError, match="^controller.output: 'current' needs the drive's torque per amp: return "
                                         "torques$"):
        replay.closed_loop(arm, Logged(), t, np.zeros((t.size, 1)), [0.1], dt=0.002)


def test_the_flexible_frequencies_skip_axial_modes_and_the_report_gives_joints_held_and_free():
    """identify.flexible_frequencies: bending (and joint) modes only — the thick arm's second mode with its
    joints free is axial (3715 Hz, linear.frequencies' kind) and is skipped; report._modes: held, then free."""
    from flexarm_ros.calibration import report
    from flexarm_ros.calibration.identify import flexible_frequencies
    from flexarm_ros.core.arm import build_arm, shipped_config

    data = build_arm(shipped_config("thick_arm.yaml")).values
    sp = frequencies(build_arm(data).model, list(data["initial_positions"]), hold_joints=False)
    assert sp.kind[:3] == ["bending", "axial", "bending"]
    assert flexible_frequencies(data, False, 2) == [float(sp.frequencies_hz[0]), float(sp.frequencies_hz[2])]
    held, free = report._modes(data)
    assert held == flexible_frequencies(data, True, 3) and free == flexible_frequencies(data, False, 3)
    assert held[0] < 0.2 * free[0]  # held joints: the clamped modes, far below the free ones
    assert report._modes({"links": ["link1"], "link1": {"length": -1.0}})[1] == []  # refused: said, no modes


def test_a_replay_that_starts_late_lines_its_residuals_and_scores_up_with_the_recording():
    """Problem(start=1 s): the replay covers the recording's samples from 1 s (k0 > 0). On a recording that is
    that replay itself every residual and RMS error is 0; with the gauge read b = 0.1 of its RMS too high,
    each segment costs w·(b / RMS)² = 0.01 whatever its length (a segment's residuals are weighed by 1/K)."""
    from flexarm_ros.calibration.identify import Problem, score
    from flexarm_ros.calibration.recording import Recording
    from flexarm_ros.control.pd import JointPD

    base = _own_recording({}, 0.0, seed=0)
    segments = [(1.0, 3.0), (3.0, 5.5)]

    def problem(rec):
        return Problem(_arm_mapping(), [], rec, segments, controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002,
                       start=1.0)

    p0 = problem(base)
    assert p0.k0 > 0
    sim = p0.simulate()
    own = {c: base.channels[c].copy() for c in ("theta", "gauge_angle")}
    for c in own:
        own[c][p0.k0:p0.k1] = sim[c]
    rec = Recording(base.t, {**own, "setpoint": base.channels["setpoint"]}, "its own replay")
    p = problem(rec)
    assert np.all(p.residuals(p.simulate()) == 0.0)
    assert all(row[4] == 0.0 for row in score(p, p.simulate()).rows)
    b = 0.1 * p.scale["gauge_angle"][0]
    biased = problem(Recording(base.t, {**own, "gauge_angle": own["gauge_angle"] + b,
                                        "setpoint": base.channels["setpoint"]}, "biased"))
    assert np.sum(biased.residuals(biased.simulate()) ** 2) == pytest.approx(len(segments) * 0.1 ** 2, rel=1e-9)


def test_identify_shows_its_progress_when_asked(capsys):
    """progress=True (the command's default): a tqdm bar counting the replays on stderr; False: nothing."""
    from flexarm_ros.calibration.identify import Problem, identify, parse_free
    from flexarm_ros.control.pd import JointPD

    rec = _own_recording({}, 0.02, seed=5)
    prob = Problem(_arm_mapping(), [parse_free("link1.root_stiffness=0.3:30")], rec, [(0.0, 1.0)],
                   controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)
    identify(prob, max_evaluations=3, progress=False)
    assert capsys.readouterr().err == ""
    identify(prob, max_evaluations=3, progress=True)
    assert "identify" in capsys.readouterr().err


def test_cross_validation_fits_each_fold_without_its_left_out_segment_and_reports_it(tmp_path):
    """--cross-validate (k-fold over the segments): on the simulator's own run with white noise, each fold,
    fitted on one half from 2× off, recovers the clamp's stiffness (3.0) within 5 %, and its error on the half
    it left out is within 20 % of its error on the half it was fitted on (noise of one level on both: no
    over-fit). A fold never sees its left-out half: fitted on a recording whose second half is wrecked, fold 1
    (which leaves that half out) finds what it finds on the clean one, while fold 2 (fitted on the wreck) does
    not. The report has the fold table, every fold's values beside the fit on all segments, and the JSON."""
    import json

    from flexarm_ros.calibration import report
    from flexarm_ros.calibration.identify import Problem, cross_validate, identify, parse_free, staged
    from flexarm_ros.calibration.recording import Recording
    from flexarm_ros.control.pd import JointPD
    from flexarm_ros.identify import UNITS

    start = _arm_mapping()
    start["link1"].update(root_stiffness=6.0)
    free = [parse_free("link1.root_stiffness=0.3:30")]
    rec = _own_recording({}, 0.05, seed=12)
    halves = [(0.0, 3.0), (3.0, 6.0)]

    def problem(recording):
        return Problem(start, free, recording, halves, controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)

    def fit(p):
        return staged(p, lambda q: identify(q, max_evaluations=40, progress=False))

    prob = problem(rec)
    folds = cross_validate(prob, fit)
    assert [f.left_out for f in folds] == halves
    assert [f.result.problem.segments for f in folds] == [[halves[1]], [halves[0]]]
    for f in folds:
        assert f.result.values["link1.root_stiffness"] == pytest.approx(3.0, rel=0.05)
        rms = {(tuple(seg), c, j): r for seg, c, j, _, r, _ in f.scores.rows}
        for c in ("theta", "gauge_angle"):
            fitted_seg = f.result.problem.segments[0]
            assert rms[(tuple(f.left_out), c, 0)] == pytest.approx(rms[(fitted_seg, c, 0)], rel=0.2), (f.left_out, c)
    gauge = rec.channels["gauge_angle"].copy()
    gauge[rec.t >= 3.0] *= 3.0
    wrecked = cross_validate(problem(Recording(rec.t, {**rec.channels, "gauge_angle": gauge}, "w")), fit)
    assert wrecked[1].result.values == folds[1].result.values
    assert wrecked[0].result.values != folds[0].result.values
    res, _ = fit(prob)
    summary = report.write(res, tmp_path, [], UNITS, folds=folds)
    text = (tmp_path / "report.md").read_text()
    assert "## Cross-validation: each segment left out in turn\n\n" in text and text.count("**left out**") == 2
    assert "| fold 1 (without 0–3 s) | fold 2 (without 3–6 s) | all segments |" in text
    assert "| fold | window | role | theta 1 | gauge_angle 1 |\n|---|---|---|---|---|\n| 1 | 3–6 s | fitted | " in text
    assert re.search(r"\n\| 1 \| 0–3 s \| \*\*left out\*\* \| [0-9.]+ ° \([0-9.]+ %\) \| [0-9.]+ ° \([0-9.]+ %\) \|\n", text)
    saved = json.loads((tmp_path / "result.json").read_text())["cross_validation"]
    assert [s["left_out"] for s in saved] == [list(h) for h in halves] and summary["values"] == res.values
    assert all(set(s) == {"left_out", "fitted_on", "values", "scans", "scores"} for s in saved)
    assert [len(s["scores"]) for s in saved] == [len(f.scores.rows) for f in folds]
    with pytest.raises(ConfigError, match="^--cross-validate: needs two segments"):
        cross_validate(Problem(start, free, rec, [(0, 6.0)], controller=lambda: JointPD(2.0, 0.05, 0.002),
                               dt=0.002), fit)


def test_gauge_start_zeroes_each_gauge_to_the_controller_and_the_logger_until_its_time():
    """Problem.gauge_start (identify --gauge-start, the rig's job): a gauge reads 0 until its time, to the
    controller and in the replayed channel, and its true reading after. With a hub-only PD (blind to the
    gauge) the arm moves the same as without; the replayed gauge (ringing from the 0.5 s step) is 0 before
    1 s and the ungated one's after; a controller that records what it reads saw those same zeros. The real rig's logged gauges are
    exactly 0 until 1.004 s and 0.204 s: switched in at the job's 1.0 and 0.2 s."""
    from flexarm_ros import identify as cli
    from flexarm_ros.calibration.identify import Problem
    from flexarm_ros.calibration.recording import load
    from flexarm_ros.control.pd import JointPD
    from conftest import ROOT

    seen = []

    class Spy:  # the PD, recording the gauge it reads
        def __init__(self, law):
            self.law = law

        def __getattr__(self, name):
            return getattr(self.law, name)

        def __call__(self, m):
            seen.append((m.t, float(m.gauge_angle[0])))
            return self.law(m)

    rec = _own_recording({}, 0.0, seed=1)
    kw = dict(controller=lambda: Spy(JointPD(2.0, 0.05, 0.002)), dt=0.002)
    free_run = Problem(_arm_mapping(), [], rec, [(0, 6.0)], **kw).simulate()
    seen.clear()
    gated = Problem(_arm_mapping(), [], rec, [(0, 6.0)], gauge_start=(1.0,), **kw).simulate()
    t = rec.t
    np.testing.assert_array_equal(gated["theta"], free_run["theta"])
    assert np.all(gated["gauge_angle"][t < 1.0] == 0) and np.any(free_run["gauge_angle"][t < 1.0] != 0)
    np.testing.assert_array_equal(gated["gauge_angle"][t >= 1.0], free_run["gauge_angle"][t >= 1.0])
    read = np.array(seen)
    assert np.all(read[read[:, 0] < 1.0, 1] == 0) and np.any(read[read[:, 0] >= 1.0, 1] != 0)
    with pytest.raises(ConfigError, match=r"^gauge_start: need 1 finite times"):
        Problem(_arm_mapping(), [], rec, [(0, 6.0)], gauge_start=(0.5, 0.2), **kw)
    with pytest.raises(ConfigError, match=r"^--gauge-start 'a,b': write T1,T2"):
        cli._times_of("a,b", "--gauge-start")
    job = cli.job_options(ROOT / "config" / "identify_quanser_2dsfl.yaml")
    raw = load(job["recording"], cli._mapping_of(job["map"])).need("gauge_angle")
    t_rig = load(job["recording"], cli._mapping_of(job["map"])).t
    first = [float(t_rig[np.nonzero(raw[:, j])[0][0]]) for j in range(2)]
    # a forward-Euler second-order filter's output leaves 0 two samples (4 ms) after its input does
    assert first == pytest.approx([1.004, 0.204], abs=1e-6) and job["gauge_start"] == [1.0, 0.2]


def test_staged_passes_start_each_round_from_the_last_and_keep_the_first_start():
    """--passes N: each round's scans and fit start from the previous round's values. Two short rounds (6
    replays each, the first one cut off far from the truth) end where the second left off, report the first
    round's start and starting cost and count every replay; the second starts where the first ended."""
    from flexarm_ros.calibration.identify import Problem, identify, parse_free, staged
    from flexarm_ros.control.pd import JointPD

    start = _arm_mapping()
    start["link1"].update(root_stiffness=20.0)
    prob = Problem(start, [parse_free("link1.root_stiffness=0.3:30")], _own_recording({}, 0.02, seed=4),
                   [(0, 6.0)], controller=lambda: JointPD(2.0, 0.05, 0.002), dt=0.002)
    rounds = []

    def fit(p):
        rounds.append(p.start_values["link1.root_stiffness"])
        return identify(p, max_evaluations=6, progress=False)

    one, _ = staged(prob, fit)
    two, _ = staged(prob, fit, passes=2)
    assert rounds[:2] == [20.0, 20.0] and rounds[2] == pytest.approx(one.values["link1.root_stiffness"], rel=1e-12)
    assert two.start == one.start and two.cost_start == one.cost_start
    assert two.cost < one.cost and two.evaluations > one.evaluations
    with pytest.raises(ConfigError, match=r"^passes: need 1 or more"):
        staged(prob, fit, passes=0)


def _still_recording():
    """1 s of a one-joint arm at rest (θ, gauge angle, set-point all zero), 500 Hz: input for the refusals."""
    from flexarm_ros.calibration.recording import Recording

    t = np.arange(0, 1, 0.002)
    return Recording(t, {"theta": np.zeros((t.size, 1)), "gauge_angle": np.zeros((t.size, 1)),
                         "setpoint": np.zeros((t.size, 1))}, "r")


@pytest.mark.parametrize("free, match", [
    ("link1.root_stiffnes=1:10", r"^link1\.root_stiffnes: unknown link parameter"),
    ("link3.length=1:2", r"^link3\.length: unknown parameter \('link3' is not one of the links link1\)"),
    ("link1.root_stiffness=5:10", r"^--free link1\.root_stiffness: the starting value 3 is outside the bounds"),
    ("link1.root_stiffness=10", r"^--free 'link1\.root_stiffness=10': write NAME=LOW:HIGH"),
    ("sensors.gauge.scale_factor[0]=0.5:2", r"^sensors\.gauge\.scale_factor\[0\]: unknown sensor 'gauge'"),
    ("sensors.root_wrench.scale[0]=0.5:2", r"^sensors\.root_wrench\.scale\[0\]: unknown sensor field"),
    ("sensors.root_wrench.scale_factor=0.5:2", r"^--free sensors\.root_wrench\.scale_factor: holds 1 value \(one "
                                               r"per joint\); free one, e\.g\. sensors\.root_wrench\.scale_factor\[0\]"),
    ("sensors.root_wrench.scale_factor[1]=0.5:2", r"^sensors\.root_wrench\.scale_factor\[1\]: "
                                                  r"sensors\.root_wrench\.scale_factor has 1 value, no \[1\]"),
    ("actuator.coulomb_friction=0:1", r"^--free actuator\.coulomb_friction: holds 1 value \(one per joint\); "
                                      r"free one, e\.g\. actuator\.coulomb_friction\[0\]"),
])
def test_identify_refuses_bad_free_parameters_naming_them(free, match):
    from flexarm_ros.calibration.identify import Problem, parse_free
    from flexarm_ros.control.pd import JointPD

    rec = _still_recording()
    with pytest.raises(ConfigError, match=match):
        Problem(_arm_mapping(), [parse_free(free)], rec, [(0, 1)], controller=lambda: JointPD(1.0, 0.1, 0.002))


@pytest.mark.parametrize("controller, match", [
    ("quanser_lqr:-0.01", r"--controller 'quanser_lqr:-0\.01': write quanser_lqr, quanser_lqr:rig"),
    ("quanser_lqr:a,b", r"--controller 'quanser_lqr:a,b': write quanser_lqr, quanser_lqr:rig"),
    ("lqr", r"--controller 'lqr': one of pd:KP,KD\[,PERIOD\], quanser_lqr\[:rig \| :C1,C2\] or lqg"),
    ("pd:1,x", r"--controller 'pd:1,x': write pd:KP,KD or pd:KP,KD,PERIOD"),
])
def test_identify_refuses_a_bad_controller_naming_it(controller, match):
    from flexarm_ros.identify import controller_factory

    with pytest.raises(ConfigError, match=match):
        controller_factory(controller)


def test_identify_s_quanser_lqr_suffix_is_its_amplifiers_current_offset():
    """quanser_lqr: as designed (no offset); :rig, the recorded rig's measured offsets; :C1,C2 given ones: the
    torque at rest with a zero command is k_τ·c."""
    from flexarm_ros.control.protocol import Measurement
    from flexarm_ros.control.quanser_lqr import RIG_CURRENT_OFFSET, TORQUE_PER_AMP
    from flexarm_ros.identify import controller_factory

    m = Measurement(0.0, np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2), np.zeros(2))
    for spec, offset in (("quanser_lqr", (0.0, 0.0)), ("quanser_lqr:rig", RIG_CURRENT_OFFSET),
                         ("quanser_lqr:0.1,-0.2", (0.1, -0.2))):
        ctl = controller_factory(spec)()
        ctl.reset(m)
        np.testing.assert_allclose(ctl(m), np.multiply(TORQUE_PER_AMP, offset), rtol=0, atol=1e-15, err_msg=spec)


@pytest.mark.parametrize("item, match", [
    ("gauge_angle=2:0.9:tustin", r"filters\.gauge_angle: need a channel of .* and a method of zoh, euler"),
    ("gauge_angle=2", r"--filter 'gauge_angle=2': write CHANNEL=F_C:ZETA\[:METHOD\]"),
    ("gauge_angle=2:0.9:euler:x", r"--filter 'gauge_angle=2:0\.9:euler:x': write CHANNEL=F_C:ZETA\[:METHOD\]"),
])
def test_identify_refuses_a_bad_logger_filter_naming_it(item, match):
    from flexarm_ros.calibration.identify import Problem
    from flexarm_ros.control.pd import JointPD
    from flexarm_ros.identify import _filters_of

    rec = _still_recording()
    with pytest.raises(ConfigError, match=match):
        Problem(_arm_mapping(), [], rec, [(0, 1)], controller=lambda: JointPD(1.0, 0.1, 0.002),
                filters=_filters_of([item]))


def test_identify_refuses_a_segment_outside_the_recording_and_a_missing_channel(tmp_path):
    from flexarm_ros.calibration.identify import Problem
    from flexarm_ros.calibration.recording import Recording, load
    from flexarm_ros.control.pd import JointPD

    t = np.arange(0, 1, 0.002)
    rec = Recording(t, {"theta": np.zeros((t.size, 1)), "setpoint": np.zeros((t.size, 1))}, "r")
    with pytest.raises(ConfigError, match=r"^gauge_angle: the recording r has no such channel"):
        Problem(_arm_mapping(), [], rec, [(0, 1)], controller=lambda: JointPD(1.0, 0.1, 0.002))
    rec.channels["gauge_angle"] = np.zeros((t.size, 1))
    with pytest.raises(ConfigError, match=r"^segment 0:5: outside the recording"):
        Problem(_arm_mapping(), [], rec, [(0, 5)], controller=lambda: JointPD(1.0, 0.1, 0.002))
    np.savez(tmp_path / "r.npz", t=t, X=np.zeros((t.size, 4)))
    with pytest.raises(ConfigError, match=r"^theta: .*r\.npz has no array 'Y'"):
        load(str(tmp_path / "r.npz"), {"theta": ["Y[:,0]"]})
    with pytest.raises(ConfigError, match=r"^theta: X has shape \(500, 4\), no column 7"):
        load(str(tmp_path / "r.npz"), {"theta": ["X[:,7]"]})


def test_the_guide_runs_as_written_and_recovers_the_clamp(tmp_path):
    """docs/calibration.md's first recipe, its commands as written (in a scratch directory): the simulator's
    own recording through `offline`, `identify` from a start 2× off. Open loop on the recorded torques the
    replay is the recording's own run, so the fit is exact: the preset's clamp to 1e-3, and the overlay
    it writes is a parameter file that loads."""
    import re
    import subprocess
    import sys

    import yaml

    from conftest import ROOT

    text = (ROOT / "docs" / "calibration.md").read_text()
    block = re.search(r"```bash\n(.*?)```", text, re.S).group(1)
    commands = [ln for ln in block.replace("\\\n", " ").split("\n") if ln.startswith("python ")]
    assert len(commands) == 2 and all(c.startswith("python -m flexarm_ros.") for c in commands), commands
    for cmd in commands:
        argv = cmd.replace("config/", f"{ROOT}/config/").split()
        res = subprocess.run([sys.executable, *argv[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=300)
        assert res.returncode == 0, res.stderr[-2000:]
    overlay = yaml.safe_load((tmp_path / "own_fit" / "overlay.yaml").read_text())
    k = overlay["/**"]["ros__parameters"]["link1"]["root_stiffness"]
    preset = yaml.safe_load((ROOT / "config" / "quanser_rotary_flexible_link.yaml").read_text())
    assert k == pytest.approx(preset["/**"]["ros__parameters"]["link1"]["root_stiffness"], rel=1e-3)
    assert (tmp_path / "own_fit" / "fit.png").stat().st_size > 10_000


#: the rig's run in halves: the shipped job cross-validates them (each fitted on the other), then fits both
HALVES = ((0.0, 51.0), (51.0, 102.17))


@functools.lru_cache(maxsize=None)  # a whole-run replay at the job's 0.5 ms step is seconds: once per preset
def rig_replay(preset: str):
    """The real rig's run (0–102 s, scored in halves) replayed through `preset` in closed loop with the rig's LQR,
    its amplifiers, its gauges' late start and its logger filters, as config/identify_quanser_2dsfl.yaml sets
    them: (Problem, simulated channels)."""
    from conftest import ROOT
    from flexarm_ros import identify
    from flexarm_ros.core.config import parameters_from_yaml

    job = identify.job_options(ROOT / "config" / "identify_quanser_2dsfl.yaml")
    prob = identify.problem_of(job, parameters_from_yaml(str(ROOT / "config" / preset)), segments=list(HALVES))
    return prob, prob.simulate()


def rig_check(preset: str) -> dict:
    """rig_replay's RMS errors: {(channel, stage, half 0 | 1): (RMS error, relative)}."""
    from flexarm_ros.calibration.identify import score

    prob, sim = rig_replay(preset)
    return {(r[1], r[2] + 1, HALVES.index(tuple(r[0]))): (r[4], r[5]) for r in score(prob, sim).rows}


def test_the_calibrated_2dof_preset_meets_the_goals_on_both_halves_of_the_real_rig_s_run():
    """A real Quanser 2-DOF Serial Flexible Link (test/data/quanser_2dsfl, MIT), replayed whole: on each half
    the calibrated preset (the job's fit on both) beats the data-sheet preset on every channel and meets the
    calibration issue's goals (hubs within 0.25° RMS, deflections within 25 % RMS of the signal); on the second
    half it beats Quanser's own lumped stage-1 model (0.42° / 44 %) and a lumped model calibrated on the first
    half (0.26° / 31 %) on both. Its numbers are the ones its comment states, to their printed
    digits' half and a BLAS's last bits (a value at a rounding boundary passes on every machine)."""
    from math import degrees

    from conftest import ROOT

    cal = rig_check("quanser_2dof_serial_flexible_link.yaml")
    sheet = rig_check("quanser_2dof_serial_flexible_link_datasheet.yaml")
    for key in cal:
        assert cal[key][0] < sheet[key][0], key
    for half in (0, 1):
        for stage in (1, 2):
            assert degrees(cal[("theta", stage, half)][0]) <= 0.25, (stage, half)
            assert cal[("gauge_angle", stage, half)][1] <= 0.25, (stage, half)
    assert degrees(cal[("theta", 1, 1)][0]) < 0.26 and cal[("gauge_angle", 1, 1)][1] < 0.31  # the lumped models'
    text = (ROOT / "config" / "quanser_2dof_serial_flexible_link.yaml").read_text()
    for half, (t0, t1) in enumerate(HALVES):
        line = re.search(rf"{t0:g}–{t1:g} s: +" + "; ".join(
            [rf"stage {k} hub ({NUM})° → ({NUM})°, deflection ({NUM}) % → ({NUM}) %" for k in (1, 2)]), text)
        assert line, (t0, t1)
        stated = [float(x) for x in line.groups()]
        got = [v for k in (1, 2) for v in (degrees(sheet[("theta", k, half)][0]), degrees(cal[("theta", k, half)][0]),
                                          100 * sheet[("gauge_angle", k, half)][1], 100 * cal[("gauge_angle", k, half)][1])]
        for x, y, digit in zip(stated, got, (1e-3, 1e-3, 0.1, 0.1) * 2):
            assert abs(x - y) <= 0.6 * digit, (half, stated, got)


def test_the_ringing_after_stage_2_steps_is_what_docs_lab_arms_states():
    """The held-out half's ringing (report.ringing_rows: the damped-sinusoid estimator on every window after a
    stage-2 step) for the rig, the data-sheet preset and the calibrated one, as docs/lab_arms.md's table gives
    it; and what that table says of it: the calibrated model rings within 3 % of the rig's frequency (the
    issue's goal; closer than the data sheet on stage 2's gauge) with a damping ratio within 0.01 of the rig's
    (the other goal; the stage-1 hub sticks, docs/lab_arms.md), where the data sheet's is ten times it."""
    from conftest import ROOT
    from flexarm_ros.calibration.report import ringing_rows

    prob, sheet = rig_replay("quanser_2dof_serial_flexible_link_datasheet.yaml")
    _, cal = rig_replay("quanser_2dof_serial_flexible_link.yaml")
    rows = [r for r in ringing_rows(prob, sheet, cal, [(51.0, 102.17)]) if r["steps_of"] == 2]
    assert [r["gauge"] for r in rows] == [1, 2] and all(r["count"] == 10 for r in rows)
    text = (ROOT / "docs" / "lab_arms.md").read_text()
    for r in rows:
        line = re.search(rf"\| stage {r['gauge']} gauge \| " + r" \| ".join([rf"({NUM}) Hz, ζ ({NUM})"] * 3), text)
        assert line, r["gauge"]
        stated = [float(x) for x in line.groups()]
        got = [v for k in ("measured", "before", "after") for v in r[k]]
        assert all(abs(x - y) <= 0.6e-3 for x, y in zip(stated, got)), (stated, got)  # 3 printed decimals
        assert abs(r["after"][0] / r["measured"][0] - 1) < 0.03  # the frequency goal: met
        assert abs(r["after"][1] - r["measured"][1]) < 0.01  # the damping goal: met
        assert r["before"][1] > 5 * r["measured"][1]
    stage2 = rows[1]
    assert abs(stage2["after"][0] - stage2["measured"][0]) < abs(stage2["before"][0] - stage2["measured"][0])


def test_a_recording_reads_the_same_from_csv_mcap_and_sqlite3(tmp_path):
    """identify's inputs: one run written as CSV, an MCAP bag and a sqlite3 bag (what `ros2 bag record`
    wrote before Iron) loads as the same channels, by the bag's directory or its storage file."""
    from flexarm_ros.calibration.recording import load
    from flexarm_ros.runs import run_data
    from flexarm_ros.runs.offline import OfflineOptions, run, write_csv

    cols, data, _ = run(OfflineOptions(t_end=0.2, Ts=0.2))
    write_csv(str(tmp_path / "run.csv"), cols, data)
    names = dict(link_names=["link1", "link2"], joint_names=["joint1", "joint2"])
    run_data.write_bag(str(tmp_path / "mcap"), cols, data, storage="mcap", **names)
    run_data.write_bag(str(tmp_path / "sqlite"), cols, data, storage="sqlite3", **names)
    db3 = next((tmp_path / "sqlite").glob("*.db3"))
    assert db3.read_bytes()[:15] == b"SQLite format 3"  # a real sqlite3 bag, not MCAP renamed
    ref = load(str(tmp_path / "run.csv"))
    assert {"theta", "theta_dot", "torque"} <= set(ref.channels) and ref.t.size == data.shape[0]
    assert np.ptp(ref.channels["theta"][:, 1]) > 1e-3  # the manoeuvre moved joint 2 (7.7 mrad)
    bag = load(str(tmp_path / "mcap"))
    for path in (next((tmp_path / "mcap").glob("*.mcap")), tmp_path / "sqlite", db3):
        rec = load(str(path))
        np.testing.assert_array_equal(rec.t, bag.t)
        assert set(rec.channels) == set(bag.channels) == set(ref.channels), path
        for name in ref.channels:
            np.testing.assert_array_equal(rec.channels[name], bag.channels[name], err_msg=f"{path}: {name}")
    np.testing.assert_allclose(bag.t, ref.t, rtol=0, atol=1e-9)  # stamps: whole nanoseconds
    for name in ref.channels:  # the CSV keeps 10 significant digits
        np.testing.assert_allclose(bag.channels[name], ref.channels[name], rtol=1e-9, atol=1e-12, err_msg=name)
    with pytest.raises(ValueError, match="storage: must be one of mcap, sqlite3"):
        run_data.write_bag(str(tmp_path / "x"), cols, data, storage="db3", **names)


def _npz(tmp_path, **arrays):
    path = tmp_path / "r.npz"
    np.savez(path, **{"t": np.arange(5) * 0.1, **arrays})
    return str(path)


_X = np.arange(10.0).reshape(5, 2)


@pytest.mark.parametrize("arrays, column_map, message", [
    ({}, {"theta": "X[:,0]"}, "^theta: .*r.npz has no array 'X' \\(it has: t\\)$"),
    ({"X": _X}, {"theta": "X[0]"}, "^theta: 'X\\[0\\]' is not KEY or KEY\\[:,j\\]$"),
    ({"X": _X}, {"theta": "X[:,2]"}, "^theta: X has shape \\(5, 2\\), no column 2$"),
    ({"X": _X}, {"theta": "X[:,-3]"}, "^theta: X has shape \\(5, 2\\), no column -3$"),
    ({"X": _X}, {"theta": "X"}, "^theta: X has shape \\(5, 2\\); pick a column with X\\[:,j\\]$"),
    ({"X": _X}, {"thetas": "X[:,0]"}, "^thetas: unknown channel \\(known: theta, theta_dot, gauge_angle, "),
    ({"X": _X}, None, "^recording: .*r.npz is an .npz: give a column map \\(--map theta=KEY"),
    ({"X": np.ones((4, 2))}, {"theta": "X[:,0]"},
     "^recording: channel lengths \\{'theta': 4\\} differ from the time base \\(5\\)$"),
    ({"X": _X, "t": np.array([0.0, 0.1, 0.1, 0.2, 0.3])}, {"theta": "X[:,0]"},
     "^recording: .*r.npz: the time base is not increasing$"),
])
def test_a_recording_is_refused_naming_the_channel_and_what_is_wrong(tmp_path, arrays, column_map, message):
    from flexarm_ros.calibration.recording import load

    with pytest.raises(ConfigError, match=message):
        load(_npz(tmp_path, **arrays), column_map)


def test_a_recording_reads_npz_columns_and_refuses_a_missing_file_time_base_csv_column_and_channel(tmp_path):
    """An .npz through a map: per joint KEY or KEY[:,j] (negative j from the end), "A,B[:,1]" split on the
    commas between sources only; its torque held over the step after each sample. The refusals name the
    path, the column or the channel."""
    from flexarm_ros.calibration.recording import load, sources

    assert sources("A, B[:,1],C[:, -1]") == ["A", "B[:,1]", "C[:, -1]"] and sources(["A", "B"]) == ["A", "B"]
    rec = load(_npz(tmp_path, X=_X, Y=np.arange(5.0)), {"theta": "X[:,-1], Y", "setpoint": ["X[:,0]", "X[:,0]"]})
    np.testing.assert_array_equal(rec.channels["theta"], np.column_stack([_X[:, 1], np.arange(5.0)]))
    assert rec.n_joints == 2 and not rec.torque_ends_step and rec.source.endswith("r.npz")
    with pytest.raises(ConfigError, match="^recording: no such file or directory '.*nothing.csv'$"):
        load(str(tmp_path / "nothing.csv"))
    with pytest.raises(ConfigError, match="^recording: .*r.npz has no time array 'time'$"):
        load(_npz(tmp_path, X=_X), {"theta": "X[:,0]"}, time_key="time")
    (tmp_path / "a.csv").write_text("t,theta1\n0,0\n0.1,0.5\n")
    csv = load(str(tmp_path / "a.csv"))
    assert set(csv.channels) == {"theta"} and csv.torque_ends_step
    with pytest.raises(ConfigError, match="^theta_dot: .*a.csv has no column 'w1' \\(it has: t, theta1\\)$"):
        load(str(tmp_path / "a.csv"), {"theta_dot": "w1"})
    (tmp_path / "b.csv").write_text("time,theta1\n0,0\n")
    with pytest.raises(ConfigError, match="^recording: .*b.csv has no column 't'$"):
        load(str(tmp_path / "b.csv"))
    with pytest.raises(ConfigError, match="^gauge_angle: the recording .*a.csv has no such channel \\(it has: "
                                          "theta\\); map it with --map gauge_angle=...$"):
        csv.need("gauge_angle")


def test_the_ringing_estimator_recovers_a_damped_sinusoid_on_a_settling_signal():
    """A closed form: y = c + e·exp(−λt) + A·exp(−ζω_n t)·cos(ω_d t + φ), with white noise of 2 % of A;
    the fit returns f_d and ζ to 1 % and 0.003 (noise-free: 1e-6)."""
    from flexarm_ros.calibration.ringing import damped_sinusoid

    f_n, zeta = 1.98, 0.045
    w_n = 2 * np.pi * f_n
    w_d = w_n * np.sqrt(1 - zeta ** 2)
    t = np.arange(0, 2.0, 0.002) + 61.0
    tau = t - t[0]
    y = 0.43 + 0.004 * np.exp(-5.0 * tau) + 0.003 * np.exp(-zeta * w_n * tau) * np.cos(w_d * tau + 0.7)
    exact = damped_sinusoid(t, y)
    assert abs(exact.frequency - w_d / (2 * np.pi)) < 1e-6 and abs(exact.zeta - zeta) < 1e-6
    assert abs(exact.amplitude - 0.003) < 1e-7 and exact.residual < 1e-6 and exact.t0 == t[0]
    y_noisy = y + np.random.default_rng(5).normal(0, 0.02 * 0.003, t.size)
    noisy = damped_sinusoid(t, y_noisy)
    assert abs(noisy.frequency / (w_d / (2 * np.pi)) - 1) < 0.01 and abs(noisy.zeta - zeta) < 0.003
    # the residual is the fit's RMS error over the signal's RMS: here the noise's, 6e-5 over std(y)
    assert noisy.residual == pytest.approx(0.02 * 0.003 / np.std(y_noisy), rel=0.1)
    with pytest.raises(ValueError, match="t, y: need two equal 1-D arrays"):
        damped_sinusoid(t[:10], y[:10])


def test_step_windows_run_from_a_step_s_end_to_the_next_move():
    from flexarm_ros.calibration.ringing import step_windows

    t = np.arange(0, 20.0, 0.01)
    ramp = lambda t0: np.clip((t - t0) / 0.5, 0, 1)  # noqa: E731 - a 0.5 s ramp from t0
    sp = np.column_stack([ramp(2.0) - ramp(12.0), 0.2 * (ramp(5.0) - ramp(15.0))])
    got = step_windows(t, sp, 1, delay=0.2)
    # joint 2's steps end at 5.5 and 15.5; joint 1 moves again at 12.0, and nothing moves after 15.5
    assert [(round(a, 6), round(b, 6)) for a, b in got] == [(5.7, 12.0), (15.7, 19.99)]
    assert [(round(a, 6), round(b, 6)) for a, b in step_windows(t, sp, 0, delay=0.2)] == [(2.7, 5.0), (12.7, 15.0)]
    with pytest.raises(ValueError, match="column: the set-point has 2 columns, got 2"):
        step_windows(t, sp, 2)


def test_the_estimator_reads_the_real_rig_s_ringing_as_its_data_readme_states():
    """test/data/quanser_2dsfl/README.md (damped-sinusoid fits after stage-2 steps of this run and its siblings):
    1.965 Hz (1.95–1.99), ζ ≈ 0.039 (stage 1) and 1.994 Hz, ζ ≈ 0.032 (stage 2). Ours, on the held-out half's
    ten windows: within that frequency range (stage 2: ±1.5 %) and ζ within 0.015 (friction makes ζ depend on
    the window, so two estimators agree only so far)."""
    from flexarm_ros.calibration.recording import load
    from flexarm_ros.calibration.ringing import ringing_after_steps, summary

    from conftest import ROOT
    rec = load(str(ROOT / "test" / "data" / "quanser_2dsfl" / "lqr_full_f32.npz"),
               {"theta": ["X1[:,0]", "X2[:,0]"], "gauge_angle": ["X1[:,1]", "X2[:,1]"], "setpoint": ["r1", "r2"]})
    g, sp = rec.channels["gauge_angle"], rec.channels["setpoint"]
    f1, z1, n1 = summary(ringing_after_steps(rec.t, g[:, 0], sp, 1, within=(51.0, 102.17)))
    f2, z2, n2 = summary(ringing_after_steps(rec.t, g[:, 1], sp, 1, within=(51.0, 102.17)))
    assert n1 == n2 == 10
    assert 1.95 <= f1 <= 1.99 and abs(z1 - 0.039) < 0.015, (f1, z1)
    assert abs(f2 / 1.994 - 1) < 0.015 and abs(z2 - 0.032) < 0.015, (f2, z2)


def test_identify_decay_reads_a_window_s_frequency_and_damping(capsys):
    """`identify --decay`: the rig's ringing after one stage-2 step (58.23–60.18 s, the window step_windows
    gives) read per gauge, the same fit as the report's ringing table; a window outside is refused."""
    from flexarm_ros import identify
    from flexarm_ros.calibration.recording import load
    from flexarm_ros.calibration.ringing import ringing_after_steps
    from flexarm_ros.core.config import ConfigError

    from conftest import ROOT
    npz = str(ROOT / "test" / "data" / "quanser_2dsfl" / "lqr_full_f32.npz")
    args = [npz, "--map", "gauge_angle=X1[:,1],X2[:,1]", "--map", "setpoint=r1,r2", "--map", "theta=X1[:,0],X2[:,0]"]
    rec = load(npz, {"gauge_angle": ["X1[:,1]", "X2[:,1]"], "setpoint": ["r1", "r2"], "theta": ["X1[:,0]", "X2[:,0]"]})
    ref = [ringing_after_steps(rec.t, rec.channels["gauge_angle"][:, j], rec.channels["setpoint"], 1,
                               within=(58.0, 60.5))[0] for j in (0, 1)]
    out = identify.run(identify._options(args + ["--decay", f"{ref[0].t0}:{ref[0].t1}"]))
    assert [r["gauge"] for r in out["decay"]] == [1, 2]
    for r, want in zip(out["decay"], ref):
        assert r["frequency"] == pytest.approx(want.frequency, rel=1e-9) and r["zeta"] == pytest.approx(want.zeta, rel=1e-9)
    assert 1.9 < out["decay"][0]["frequency"] < 2.1 and 0.01 < out["decay"][0]["zeta"] < 0.1
    assert "| f_d Hz | ζ |" in capsys.readouterr().out
    with pytest.raises(ConfigError, match=r"--decay 200:201: outside the recording"):
        identify.run(identify._options(args + ["--decay", "200:201"]))


def test_the_rig_s_logged_currents_are_its_lqr_s_commands_and_its_amplifiers_follow_them():
    """The real rig's currents (test/data/quanser_2dsfl I1, I2: t, commanded, measured; t = 82.17–102.17 s):
    the commanded current is control.quanser_lqr's law on the logged states, u = K₀r − K·X clipped, to the
    float32 the log keeps (1e-6 A); the measured one follows it with gain 1 (±2 %) and a constant offset,
    RIG_CURRENT_OFFSET (to 2e-4 A, the mean of 10 000 samples quantised at 6.1e-4 A), one sample's delay
    leaving a residual under 8 % of the signal (6.1 and 1.4 %) — so the amplifier adds an offset, not a lag that matters at
    the 2 Hz ringing (a one-sample delay is 1.4° there)."""
    from conftest import ROOT
    from flexarm_ros.control.quanser_lqr import CURRENT_LIMIT, GAINS, RIG_CURRENT_OFFSET

    d = np.load(ROOT / "test" / "data" / "quanser_2dsfl" / "lqr_full_f32.npz")
    t = d["t"].astype(float)
    for i in range(2):
        X, r, cur = d[f"X{i + 1}"].astype(float), d[f"r{i + 1}"].astype(float), d[f"I{i + 1}"].astype(float)
        k0 = int(np.searchsorted(t, cur[0, 0] - 1e-4))
        rows = slice(k0, k0 + cur.shape[0])
        np.testing.assert_allclose(t[rows], cur[:, 0], atol=1e-5)
        K = np.asarray(GAINS[i])
        law = np.clip(K[0] * r[rows] - X[rows] @ K, -CURRENT_LIMIT[i], CURRENT_LIMIT[i])
        commanded, measured = cur[:, 1], cur[:, 2]
        assert np.abs(law - commanded).max() < 1e-6, i
        assert np.ptp(commanded) > 0.5, i  # the window holds steps, not a rest
        gain, offset = np.polyfit(commanded[:-1], measured[1:], 1)
        assert abs(gain - 1) < 0.02, (i, gain)
        assert abs(np.mean(measured - commanded) - RIG_CURRENT_OFFSET[i]) < 2e-4, i
        residual = measured[1:] - (commanded[:-1] + RIG_CURRENT_OFFSET[i])
        assert np.sqrt(np.mean(residual ** 2)) < 0.08 * np.std(measured), i


def test_the_rig_s_currents_at_its_top_rate_bound_its_amplifier_s_resistance_and_the_preset_holds_one_inside():
    """The amplifier's ceiling against the rig's own currents (t = 82–102 s, never fitted): at stage 1's top rates
    (|θ̇| ≥ 1.3 rad/s, 1.48 at most) the measured current still follows the command (mean shortfall under 0.01 A:
    no ceiling reached). A current-mode drive delivers i at θ̇ only while R·i + Km·Kg·θ̇ ≤ V_MAX, so every fast
    sample bounds R ≤ (V_MAX − Km·Kg·|θ̇|)/|i|: 16.4 Ω (0.69 A at 1.41 rad/s). The preset's stage-1 resistance
    (held by the job, which cannot see it) sits under that bound; the previous fit's 20.6 Ω did not."""
    from conftest import ROOT
    from flexarm_ros.control.quanser_lqr import RIG_CURRENT_OFFSET
    from flexarm_ros.core.arm import build_arm

    d = np.load(ROOT / "test" / "data" / "quanser_2dsfl" / "lqr_full_f32.npz")
    cur = d["I1"].astype(float)
    rate = np.interp(cur[:, 0], d["t"].astype(float), d["X1"][:, 2].astype(float))
    commanded, measured = cur[:-1, 1], cur[1:, 2]  # one sample late
    fast = np.abs(rate[1:]) >= 1.3
    assert fast.sum() > 300 and np.abs(rate).max() < 1.5
    shortfall = (np.abs(commanded + RIG_CURRENT_OFFSET[0]) - np.abs(measured))[fast]
    assert abs(shortfall.mean()) < 0.01, shortfall.mean()
    act = build_arm(str(ROOT / "config" / "quanser_2dof_serial_flexible_link.yaml")).settings.actuators
    emf = act.back_emf_constant[0] * act.gear_ratio[0]
    bound = np.min((act.voltage_limit[0] - emf * np.abs(rate[1:][fast])) / np.abs(measured[fast]))
    assert 16.0 < bound < 16.7 and act.resistance[0] <= bound < 20.6, (bound, act.resistance)


def test_compare_weights_scale_each_channel_s_residuals_per_joint_and_bad_ones_are_named():
    """compare {channel: w}: a channel's residuals are √w times its unweighted ones (a weight per joint, or one for
    all); a weight that is negative, not finite or not one per joint is refused as compare.<channel>; the CLI's
    NAME=W / NAME=W1:W2 grammar gives the same mapping, and a weight that is not a number names --compare."""
    from dataclasses import replace

    from flexarm_ros.identify import _weights_of

    prob, _ = _open_loop_problem(link1={"damping_ratio": 0.03}, compare={"theta": 1.0, "gauge_angle": 1.0})
    sim = prob.simulate()
    r1 = prob.residuals(sim).reshape(2, -1)  # one segment: theta's rows, then the gauge's
    for w in (4.0, [4.0]):
        r4 = replace(prob, compare={"theta": w, "gauge_angle": 1.0}).residuals(sim).reshape(2, -1)
        assert np.abs(r1[0]).max() > 0 and np.array_equal(r4[0], 2.0 * r1[0]) and np.array_equal(r4[1], r1[1])
    for bad in (-1.0, float("nan"), [1.0, 2.0]):
        with pytest.raises(ConfigError, match=r"^compare\.theta: need a weight >= 0, or one per joint \(1\)"):
            replace(prob, compare={"theta": bad, "gauge_angle": 1.0})
    assert [_weights_of(s) for s in ("theta", "theta=568", "theta=568:93")] == [1.0, 568.0, [568.0, 93.0]]
    with pytest.raises(ConfigError, match=r"^--compare: theta's weight must be W or W1:W2"):
        _weights_of("theta=heavy")
