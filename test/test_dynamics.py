"""Equations of motion: structure, first integrals, inverse/forward consistency, rigid limit."""
import numpy as np
import pytest
from scipy.interpolate import CubicSpline

from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, LinkParams
from flexarm_ros.core.integrators import GeneralizedAlpha, reference_prescribed, reference_torque
from flexarm_ros.core.trajectories import paper_maneuver

from conftest import thick_links, thin_links
from helpers import random_state

VARIANTS = [(th, st) for th in ("euler_bernoulli", "timoshenko") for st in (True, False)]


def world_points(m, Q):
    """World positions of every mass point, built from link.deflection (independent of the sweep)."""
    out, O = [], np.zeros(2)
    for i, lk in enumerate(m.links):
        u, v = lk.deflection(Q[m.layout.link(i)], lk.x, m.stiffening)
        a = m.alpha_rows[i] @ Q
        X = lk.x + u
        pts = O + np.column_stack([np.cos(a) * X - np.sin(a) * v, np.sin(a) * X + np.cos(a) * v])
        out.append(pts)
        O = pts[-1]
    return out


@pytest.mark.parametrize("theory,stiff", VARIANTS)
def test_mass_matrix_symmetric_positive_definite(theory, stiff):
    rng = np.random.default_rng(1)
    m = ChainModel(ChainParams(links=thin_links(theory=theory), stiffening=stiff, payload_mass=2.0,
                               payload_inertia=0.1))
    for _ in range(5):
        Q, _ = random_state(m, rng)
        M = m.mass_matrix(Q)
        assert np.abs(M - M.T).max() <= 1e-12 * np.abs(M).max()
        assert np.linalg.eigvalsh(M).min() > 0


@pytest.mark.parametrize("stiff", [True, False])
def test_kinetic_energy_and_angular_momentum_match_finite_differences_of_positions(stiff):
    rng = np.random.default_rng(2)
    m = ChainModel(ChainParams(links=thin_links(), stiffening=stiff, payload_mass=1.5))
    Q, Qd = random_state(m, rng, 0.05)
    eps = 1e-6
    rp, rm = world_points(m, Q + eps * Qd), world_points(m, Q - eps * Qd)
    r0 = world_points(m, Q)
    T = H = 0.0
    for lk, a, b, c in zip(m.links, rp, rm, r0):
        vel = (a - b) / (2 * eps)
        T += 0.5 * lk.m @ np.sum(vel**2, axis=1)
        H += lk.m @ (c[:, 0] * vel[:, 1] - c[:, 1] * vel[:, 0])
    M = m.mass_matrix(Q)
    assert 0.5 * Qd @ M @ Qd == pytest.approx(T, rel=1e-7)
    assert m.base_angular_momentum(Q, Qd) == pytest.approx(H, rel=1e-7)


@pytest.mark.parametrize("theory,stiff", VARIANTS)
def test_power_balance_holds_at_random_states(theory, stiff):
    """dE/dt = Q̇ᵀBτ − Q̇ᵀCQ̇ and dH_base/dt = τ_1 along the equations of motion.

    Differentiating E and H along (Q̇, Q̈ = forward(Q, Q̇, τ)) by central differences is a
    check, at any state, that M and h come from one Lagrangian: an inconsistent
    Coriolis or stiffening term breaks it at first order.
    """
    # the eigenbasis: bending_only states are its exact modes, so the stiff shear modes start quiet
    links = tuple(LinkParams(**{**lk.__dict__, "damping_ratio": 0.02, "joint_friction": 3.0, "hub_mass": 2.0,
                                "hub_inertia": 0.3}) for lk in thin_links(theory=theory, basis="eigen", modes=3))
    m = ChainModel(ChainParams(links=links, stiffening=stiff, gravity=9.81, payload_mass=1.0, payload_inertia=0.1))
    rng = np.random.default_rng(5)
    for _ in range(3):
        # axial coordinates at rest: their ~5e3 rad/s oscillation would swamp the difference quotient
        Q, Qd = random_state(m, rng, 1e-2, bending_only=True)
        Qd[2:] = rng.normal(0, 1e-2, m.n_dof - 2)
        tau = rng.normal(0, 20, 2)
        Qdd = m.forward(Q, Qd, tau)
        eps = 1e-5  # central differences: truncation ~eps² (5e-8 here), round-off ~|E|·1e-16/eps
        dE = (m.energy(Q + eps * Qd, Qd + eps * Qdd) - m.energy(Q - eps * Qd, Qd - eps * Qdd)) / (2 * eps)
        power = Qd[:2] @ tau - Qd @ m.C @ Qd
        scale = np.abs(Qd[:2] * tau).sum() + abs(Qd @ m.C @ Qd) + 1.0
        assert abs(dE - power) < 1e-6 * scale
    # no gravity: H_base changes only by the torque at joint 1 (and its friction)
    m = ChainModel(ChainParams(links=links, stiffening=stiff))
    for _ in range(3):
        Q, Qd = random_state(m, rng, 1e-2)
        tau = rng.normal(0, 20, 2)
        Qdd = m.forward(Q, Qd, tau)
        eps = 1e-6
        dH = (m.base_angular_momentum(Q + eps * Qd, Qd + eps * Qdd)
              - m.base_angular_momentum(Q - eps * Qd, Qd - eps * Qdd)) / (2 * eps)
        assert dH == pytest.approx(tau[0] - m.C[0, 0] * Qd[0], rel=1e-6, abs=1e-6)


@pytest.mark.parametrize("stiff", [True, False])
def test_free_chain_conserves_energy_and_base_angular_momentum(stiff):
    """Integrated with the adaptive reference: E and H_base stay constant to the solver's tolerance."""
    m = ChainModel(ChainParams(links=thin_links(modes=2), stiffening=stiff))
    rng = np.random.default_rng(3)
    Q0, Qd0 = random_state(m, rng, 2e-2, bending_only=True)
    t = np.linspace(0, 1.0, 11)
    # DOP853: the slender links' stiffest modes (~3e3 rad/s with 2 modes) are cheap for an explicit method
    _, Q, Qd = reference_torque(m, t, Q0, Qd0, lambda t: np.array([0.0, 5.0 * np.sin(3 * t)]),
                                rtol=1e-9, atol=1e-11, method="DOP853")
    H = np.array([m.base_angular_momentum(q, qd) for q, qd in zip(Q, Qd)])
    assert np.abs(H - H[0]).max() < 1e-7 * abs(H[0])  # joint 2's torque is internal
    _, Q, Qd = reference_torque(m, t, Q0, Qd0, lambda t: np.zeros(2), rtol=1e-9, atol=1e-11, method="DOP853")
    E = np.array([m.energy(q, qd) for q, qd in zip(Q, Qd)])
    assert np.abs(E - E[0]).max() < 1e-7 * abs(E[0])
    assert np.ptp(Q[:, 2:]) > 1e-3  # the links really vibrated


def test_a_three_link_chain_keeps_the_invariants_of_a_free_chain():
    """Three links (every joint after the first feels only internal torques): the mass matrix symmetric
    positive definite, base angular momentum conserved under the inner joints' torques, energy conserved
    without them, the kinetic energy equal to ½ Q̇ᵀ M Q̇ of independently differentiated positions."""
    from dataclasses import replace

    from flexarm_ros.core.config import THIN_LINKS

    links = thin_links(modes=2) + (replace(THIN_LINKS[1], length=4.0, modes=2),)
    m = ChainModel(ChainParams(links=links, payload_mass=0.5))
    assert m.layout.n_joints == 3
    rng = np.random.default_rng(7)
    Q0, Qd0 = random_state(m, rng, 1e-2, bending_only=True)
    M = m.mass_matrix(Q0)
    assert np.abs(M - M.T).max() <= 1e-12 * np.abs(M).max() and np.linalg.eigvalsh(M).min() > 0
    eps = 1e-6
    rp, rm = world_points(m, Q0 + eps * Qd0), world_points(m, Q0 - eps * Qd0)
    # (the payload is a mass point of the last link's)
    T = sum(0.5 * lk.m @ np.sum(((a - b) / (2 * eps)) ** 2, axis=1) for lk, a, b in zip(m.links, rp, rm))
    assert 0.5 * Qd0 @ M @ Qd0 == pytest.approx(T, rel=1e-6)
    t = np.linspace(0, 0.5, 6)
    _, Q, Qd = reference_torque(m, t, Q0, Qd0, lambda t: np.array([0.0, 3.0 * np.sin(3 * t), -np.cos(2 * t)]),
                                rtol=1e-9, atol=1e-11, method="DOP853")
    H = np.array([m.base_angular_momentum(q, qd) for q, qd in zip(Q, Qd)])
    assert np.abs(H - H[0]).max() < 1e-7 * abs(H[0])
    _, Q, Qd = reference_torque(m, t, Q0, Qd0, lambda t: np.zeros(3), rtol=1e-9, atol=1e-11, method="DOP853")
    E = np.array([m.energy(q, qd) for q, qd in zip(Q, Qd)])
    assert np.abs(E - E[0]).max() < 1e-7 * abs(E[0])
    assert np.ptp(Q[:, 3:]) > 1e-4  # the links really vibrated


def test_fixed_step_energy_error_converges_at_second_order():
    # the eigenbasis: bending_only random states are exact modes in it, so the stiff modes start quiet
    m = ChainModel(ChainParams(links=thin_links(basis="eigen", modes=3)))
    rng = np.random.default_rng(3)
    Q0, Qd0 = random_state(m, rng, 2e-2, bending_only=True)
    drift = []
    for dt in (4e-3, 2e-3, 1e-3):
        ga = GeneralizedAlpha(m, dt, rho_inf=1.0, tol=1e-12, max_iterations=20)
        st = ga.initial_state(Q0, Qd0)
        E0 = m.energy(st.Q, st.Qd)
        worst = 0.0
        for _ in range(int(round(0.5 / dt))):
            ga.step(st, tau=np.zeros(2))
            worst = max(worst, abs(m.energy(st.Q, st.Qd) - E0))
        drift.append(worst / E0)
    # halving dt cuts the error ~4× (second order); measured 3.8× and 7×
    assert drift[0] / drift[1] > 3.0 and drift[1] / drift[2] > 3.0
    assert drift[2] < 1e-3


def test_the_shipped_integrator_converges_at_second_order():
    """At the shipped ρ∞ (SimSettings' default, 0.8: where γ = ½ + α_f − α_m is not ½ whatever the formula,
    unlike ρ∞ = 1) the joint angles after 0.5 s converge at second order in dt: each halving of the step
    cuts the difference to a run at dt/8 of the finest by more than 3× (first order would give 2×;
    measured 17.7× and 7.1× from 2 ms down, still pre-asymptotic above 2 ms)."""
    from flexarm_ros.core.simulator import SimSettings

    rho = SimSettings().rho_inf
    assert rho < 1.0  # the premise: numerical damping on, as shipped
    m = ChainModel(ChainParams(links=thin_links(basis="eigen", modes=3)))
    Q0, Qd0 = random_state(m, np.random.default_rng(3), 2e-2, bending_only=True)

    def run(dt, t_end=0.5):
        ga = GeneralizedAlpha(m, dt, rho_inf=rho, tol=1e-13, max_iterations=30)
        st = ga.initial_state(Q0, Qd0)
        for _ in range(int(round(t_end / dt))):
            ga.step(st, tau=np.zeros(2))
        return st.Q[:2].copy()

    ref = run(1.25e-4)
    errs = [np.abs(run(dt) - ref).max() for dt in (2e-3, 1e-3, 5e-4)]
    assert errs[0] / errs[1] > 3.0 and errs[1] / errs[2] > 3.0, errs


def test_energy_conserved_with_gravity_payload_and_hubs():
    links = tuple(LinkParams(**{**lk.__dict__, "hub_mass": 3.0, "hub_inertia": 0.2, "tip_inertia": 0.1})
                  for lk in thin_links(modes=2))
    m = ChainModel(ChainParams(links=links, gravity=9.81, payload_mass=1.0, payload_inertia=0.05))
    Q0 = np.zeros(m.n_dof)
    Q0[:2] = [0.3, -0.5]
    t = np.linspace(0, 1.0, 11)
    _, Q, Qd = reference_torque(m, t, Q0, np.zeros(m.n_dof), lambda t: np.zeros(2), rtol=1e-9, atol=1e-11,
                                method="DOP853")
    E = np.array([m.energy(q, qd) for q, qd in zip(Q, Qd)])
    assert np.ptp(Q[:, 0]) > 0.1  # it really fell
    assert np.abs(E - E[0]).max() < 1e-7 * np.abs(E).max()


def rigid_two_link(L1, L2, m1, m2, th, thd, thdd):
    """Closed-form inverse dynamics of two uniform rods (horizontal plane)."""
    c2, s2 = np.cos(th[1]), np.sin(th[1])
    M = np.array([[m1 * L1**2 / 3 + m2 * (L1**2 + L2**2 / 3 + L1 * L2 * c2), m2 * (L2**2 / 3 + L1 * L2 * c2 / 2)],
                  [m2 * (L2**2 / 3 + L1 * L2 * c2 / 2), m2 * L2**2 / 3]])
    h = np.array([-m2 * L1 * L2 * s2 * (thd[0] * thd[1] + thd[1] ** 2 / 2), m2 * L1 * L2 * s2 * thd[0] ** 2 / 2])
    return M @ thdd + h


def test_undeformed_chain_has_rigid_two_link_dynamics():
    m = ChainModel(ChainParams(links=thin_links()))
    rng = np.random.default_rng(4)
    L1, L2 = (lk.params.length for lk in m.links)
    m1, m2 = (lk.params.mass for lk in m.links)
    for _ in range(5):
        Q = np.zeros(m.n_dof)
        Qd = np.zeros(m.n_dof)
        Q[:2], Qd[:2] = rng.uniform(-3, 3, 2), rng.uniform(-2, 2, 2)
        thdd = rng.uniform(-1, 1, 2)
        M, h = m.dynamics(Q, Qd)
        np.testing.assert_allclose(M[:2, :2] @ thdd + h[:2], rigid_two_link(L1, L2, m1, m2, Q[:2], Qd[:2], thdd),
                                   rtol=1e-10, atol=1e-10)


def test_torques_approach_rigid_inverse_dynamics_as_links_stiffen():
    motion = paper_maneuver(2, Ts=15.0, omega_s=1.0)
    errs = []
    for factor in (1.0, 100.0, 1e4):
        links = thin_links(youngs_modulus=68.952e9 * factor)
        m = ChainModel(ChainParams(links=links))
        ga = GeneralizedAlpha(m, 0.01)
        st = ga.initial_state(np.zeros(m.n_dof), motion=motion)
        err, peak = 0.0, 0.0
        L1, L2 = (lk.params.length for lk in m.links)
        m1, m2 = (lk.params.mass for lk in m.links)
        for _ in range(1500):  # through the peak torques (T_s = 15 s)
            ga.step(st, motion=motion)
            rigid = rigid_two_link(L1, L2, m1, m2, *motion(st.t))
            err = max(err, np.abs(st.tau - rigid).max())
            peak = max(peak, np.abs(rigid).max())
        errs.append(err / peak)
    # The (1 − cos) profile starts with a jump in jerk, so the residual vibration in the
    # torques falls like 1/ω ∝ E^(-1/2): ×100 stiffer links, ~10× closer to rigid.
    assert errs[0] > errs[1] * 5 > errs[2] * 25
    assert errs[2] < 1e-3


def test_prescribed_motion_torques_fed_back_reproduce_the_motion():
    m = ChainModel(ChainParams(links=thin_links()))
    motion = paper_maneuver(2, Ts=15.0, omega_s=1.0)
    t = np.linspace(0.0, 4.0, 801)
    _, Qp, Qdp, tau = reference_prescribed(m, t, motion, rtol=1e-10, atol=1e-12)
    spline = CubicSpline(t, tau)
    Q0, Qd0 = Qp[0], Qdp[0]
    _, Qt, _ = reference_torque(m, t[::40], Q0, Qd0, spline, rtol=1e-10, atol=1e-12)
    theta_ref = np.array([motion(tk)[0] for tk in t[::40]])
    assert np.abs(Qt[:, :2] - theta_ref).max() < 1e-5  # rad, over a 1.2 rad deployment
    # and the elastic response matches too (tip deflection of the order of centimetres)
    np.testing.assert_allclose(Qt[:, 2:], Qp[::40, 2:], atol=1e-6)


def test_timoshenko_and_euler_bernoulli_agree_for_slender_links_differ_for_thick():
    """Shear and rotary inertia matter only for thick links (the paper's central comparison)."""
    res = {}
    for name, links in (("thin", thin_links), ("thick", thick_links)):
        for th in ("euler_bernoulli", "timoshenko"):
            lk = ChainModel(ChainParams(links=links(theory=th))).links[0]
            res[name, th] = lk.clamped_frequencies
    thin = res["thin", "timoshenko"][0] / res["thin", "euler_bernoulli"][0]
    thick = res["thick", "timoshenko"][0] / res["thick", "euler_bernoulli"][0]
    assert 1 - thin < 1e-4
    assert 1 - thick > 5e-3


@pytest.mark.parametrize("theory", ["euler_bernoulli", "timoshenko"])
def test_centerline_and_tip_outputs_agree_with_independent_kinematics(theory):
    m = ChainModel(ChainParams(links=thin_links(theory=theory)))
    rng = np.random.default_rng(7)
    Q, Qd = random_state(m, rng, 0.05)
    line = m.centerline(Q, 11)
    tip = world_points(m, Q)[-1][-1]          # the last link's tip sample point
    np.testing.assert_allclose(line[-1], tip, atol=1e-12)
    np.testing.assert_allclose(m.outputs(0.0, Q, Qd).tip_position, tip, atol=1e-12)
    o = m.outputs(0.0, Q, Qd)
    for i, lk in enumerate(m.links):
        u, v = lk.deflection(Q[m.layout.link(i)], np.array([lk.params.length]), m.stiffening)
        assert o.tip_u[i] == pytest.approx(u[0], abs=1e-12) and o.tip_v[i] == pytest.approx(v[0], abs=1e-12)
    # tip acceleration: finite difference of the tip velocity along (Q̇, Q̈)
    Qdd = m.forward(Q, Qd, np.array([3.0, -1.0]))
    eps = 1e-6

    def tip_vel(Q_, Qd_):
        return (m.outputs(0, Q_ + 1e-7 * Qd_, Qd_).tip_position - m.outputs(0, Q_ - 1e-7 * Qd_, Qd_).tip_position) / 2e-7

    acc_fd = (tip_vel(Q + eps * Qd, Qd + eps * Qdd) - tip_vel(Q - eps * Qd, Qd - eps * Qdd)) / (2 * eps)
    np.testing.assert_allclose(m.outputs(0.0, Q, Qd, Qdd).tip_acceleration, acc_fd, rtol=1e-4, atol=1e-4)


# --- the stepper's guards and helpers, each against its documented text (what mutation testing found unbacked)

def test_divergence_check_names_what_diverged_when_and_why():
    """Non-finite coordinates or rates: kind "non-finite state"; a tip past limit·L: kind "divergence" with
    the link, its ratio and the bound in the text, and the too-coarse-step hint only when a joint turned
    more than TURN_PER_STEP in a step of the given dt; exactly at the bound is not past it."""
    import math

    from flexarm_ros.core.integrators import TURN_PER_STEP, SimulationFault, divergence_check

    m = ChainModel(ChainParams(links=thin_links()))
    Q, Qd = np.zeros(m.n_dof), np.zeros(m.n_dof)
    for bad in ("Q", "Qd"):
        q, qd = Q.copy(), Qd.copy()
        (q if bad == "Q" else qd)[-1] = math.nan
        with pytest.raises(SimulationFault) as exc:
            divergence_check(m, q, qd, 1.25, 0.1)
        assert (exc.value.kind, exc.value.t) == ("non-finite state", 1.25), bad
        assert str(exc.value) == "non-finite state at t = 1.25 s: NaN or Inf in the generalised coordinates"
    # link 2's first bending coordinate sized so that its tip deflects 0.2 × its length
    k = int(np.flatnonzero(m.tip_deflection_rows[1])[0])
    q = Q.copy()
    q[k] = 0.2 * m.link_lengths[1] / m.tip_deflection_rows[1, k]
    with pytest.raises(SimulationFault) as exc:
        divergence_check(m, q, Qd, 0.5, 0.1, theta_dot=np.array([0.0, 1000.0]))   # dt not given: no hint
    assert exc.value.kind == "divergence" and exc.value.t == 0.5
    assert str(exc.value).startswith("divergence at t = 0.5 s: link 2 tip deflection 0.2 × its length exceeds "
                                     "0.1 (typical causes:")
    with pytest.raises(SimulationFault) as exc:
        divergence_check(m, q, Qd, 0.5, 0.1, theta_dot=np.array([0.0, 1000.0]), dt=1e-3)
    assert "joint 2 turned 1 rad in the step (1e+03 rad/s)" in str(exc.value) and 1.0 > TURN_PER_STEP
    with pytest.raises(SimulationFault) as exc:
        divergence_check(m, q, Qd, 0.5, 0.1, theta_dot=np.array([0.0, 0.4 / 1e-3]), dt=1e-3)   # 0.4 rad: resolved
    assert "typical causes" in str(exc.value)
    divergence_check(m, q, Qd, 0.5, abs(m.tip_deflection_rows[1] @ q) / m.link_lengths[1])   # at the bound: fine


def test_a_motion_without_a_table_is_tabulated_call_by_call():
    """motion_table on a plain callable: (k, 3, N), row j = (θ, θ̇, θ̈) at t_j, as the motion gives them."""
    from flexarm_ros.core.integrators import motion_table

    def motion(t):
        return np.array([t, 2 * t]), np.array([1.0, 2.0]), np.array([0.0, -t])

    t = np.array([0.0, 0.5, 2.0])
    tab = motion_table(motion, t)
    assert tab.shape == (3, 3, 2)
    for j, tj in enumerate(t):
        np.testing.assert_array_equal(tab[j], np.stack(motion(tj)))
    table = paper_maneuver(2, Ts=2.0, omega_s=0.5)
    np.testing.assert_array_equal(motion_table(table, t), table.table(t))   # one with a table: its own


def _added_mass(theta, **change):
    """The thin arm with `change` (ChainParams fields), undeformed at joint angles theta: (the changed model,
    its mass matrix minus the plain arm's, the tolerance of that difference — the two matrices' round-off,
    1e-13 of the plain one's largest entry, not the difference's own scale)."""
    from dataclasses import replace

    p = ChainParams(links=thin_links())
    plain, changed = ChainModel(p), ChainModel(replace(p, **change))
    Q = np.zeros(plain.n_dof)
    Q[:2] = theta
    M0 = plain.mass_matrix(Q)
    return changed, changed.mass_matrix(Q) - M0, 1e-13 * np.abs(M0).max()


def test_geared_rotors_add_their_kinetic_energy_to_the_mass_matrix():
    """ChainParams.rotors (J_m, K_g) per joint: rotor i sits on its stator (the base, or link i−1's tip section)
    and turns at ω_stator + K_g θ̇_i, so it adds J_m r rᵀ with r = α_{i−1} + ζ_{i−1} + K_g e_i to M — on the
    undeformed arm's joint block J_m1 K_g1² at (1, 1) and J_m2 [[1, K_g2], [K_g2, K_g2²]]."""
    J1, K1, J2, K2 = 2e-5, 70.0, 1e-5, 50.0
    geared, dM, tol = _added_mass(np.zeros(2), rotors=((J1, K1), (J2, K2)))
    np.testing.assert_allclose(dM[:2, :2], [[J1 * K1**2 + J2, J2 * K2], [J2 * K2, J2 * K2**2]], rtol=0, atol=tol)
    # and the whole matrix: rotor 2 turns with link 1's tip section, so it couples to link 1's elastic coordinates
    r = geared.alpha_rows[0] + geared.slope_rows[0]
    r[1] += K2
    r1 = np.zeros(geared.n_dof)
    r1[0] = K1
    np.testing.assert_allclose(dM, J1 * np.outer(r1, r1) + J2 * np.outer(r, r), rtol=0, atol=tol)


def test_the_python_step_keeps_time_and_names_a_too_coarse_step_like_the_kernel():
    """The numpy stepper (compiled=False) advances t by dt, as the kernel does, bit for bit; a divergence
    with a joint turning more than TURN_PER_STEP in the step gives the same text from both: joint, angle,
    rate and the step that does not resolve it."""
    from flexarm_ros.core.integrators import SimulationFault

    p = ChainParams(links=thin_links())
    texts = []
    for compiled in (False, True):
        m = ChainModel(p, compiled=compiled)
        g = GeneralizedAlpha(m, 1e-3)
        assert (g.packed is None) == (not compiled) and m.compiled == compiled
        st = g.initial_state(np.zeros(m.n_dof), t0=0.25)
        for _ in range(3):
            g.step(st, tau=np.array([0.1, 0.0]))
        assert st.t == 0.25 + 1e-3 + 1e-3 + 1e-3
        g = GeneralizedAlpha(m, 1e-3, divergence_limit=1e-9)
        Qd0 = np.zeros(m.n_dof)
        Qd0[1] = 800.0      # 0.8 rad in a 1 ms step
        st = g.initial_state(np.zeros(m.n_dof), Qd0)
        with pytest.raises(SimulationFault) as exc:
            g.step(st, tau=np.zeros(2))
        texts.append(str(exc.value))
    assert texts[0] == texts[1] and "joint 2 turned 0.8 rad in the step (800 rad/s)" in texts[0], texts


def test_a_payload_is_a_point_mass_at_the_last_tip():
    """payload_mass m_p at the tip of link 2 of the undeformed arm adds a point mass's joint-space inertia:
    m_p [[L1² + L2² + 2 L1 L2 cos θ2, L2² + L1 L2 cos θ2], [·, L2²]] (the two-link closed form)."""
    mp, theta2 = 0.3, -1.1
    loaded, dM, tol = _added_mass(np.array([0.4, theta2]), payload_mass=mp)
    L1, L2 = (lk.params.length for lk in loaded.links)
    c2 = np.cos(theta2)
    want = mp * np.array([[L1**2 + L2**2 + 2 * L1 * L2 * c2, L2**2 + L1 * L2 * c2], [L2**2 + L1 * L2 * c2, L2**2]])
    np.testing.assert_allclose(dM[:2, :2], want, rtol=0, atol=tol)


def test_a_link_keeps_its_per_mode_damping_ratios_and_the_scalar_for_the_rest():
    from flexarm_ros.core.config import LinkParams
    from flexarm_ros.core.link import LinkModel

    lk = LinkModel(LinkParams(length=0.5, area=3.84e-4, inertia=1.5e-7, modes=3, basis="eigen",
                              damping_ratio=0.005, damping_ratios=(0.01, 0.02)))
    np.testing.assert_array_equal(lk.damping_ratios, [0.01, 0.02] + [0.005] * (lk.n_e - 2))
