"""Shape functions against closed-form and published values (test/data/REFERENCES.md R1, R3)."""
import numpy as np
import pytest

from flexarm_ros.core import modes

BETA_REF = [1.87510406871196, 4.69409113297417, 7.85475743823761, 10.9955407348755,
            14.1371683910465, 17.2787595320882]

# Timoshenko cantilever, E/(μG) = 3.12: b_k against slenderness L/r (test/data/REFERENCES.md R3, Huang 1961)
TIMO_REF = {
    10: [3.227128, 14.468928, 31.502539, 47.909019],
    20: [3.435275, 19.103623, 46.603140, 78.902218],
    50: [3.502641, 21.469824, 58.149832, 109.029143],
    100: [3.512655, 21.888897, 60.740943, 117.516063],
}


def test_euler_bernoulli_roots_match_published_values():
    beta = modes.euler_bernoulli_roots(6)
    # the published values (Blevins 1979, Table 8-1: R1) carry 15 significant digits
    np.testing.assert_allclose(beta, BETA_REF, rtol=1e-13)
    # and each is a root of the frequency equation 1 + cos β cosh β = 0, solved here independently
    from scipy.optimize import brentq

    f = lambda b: 1.0 + np.cos(b) * np.cosh(b)  # noqa: E731
    roots = [brentq(f, (k + 0.5) * np.pi - 1.0, (k + 0.5) * np.pi + 1.0, xtol=1e-15) for k in range(6)]
    np.testing.assert_allclose(beta, roots, rtol=1e-12)


def test_euler_bernoulli_shapes_orthonormal_and_satisfy_boundary_conditions_up_to_12_modes():
    L, n = 2.0, 12
    x, w = np.polynomial.legendre.leggauss(120)
    x, w = (x + 1) * L / 2, w * L / 2
    phi = modes.euler_bernoulli_shapes(x, L, n)
    gram = (phi * w[:, None]).T @ phi / L
    # exact eigenfunctions are orthogonal; the unstable printed form loses this by k ≈ 5
    np.testing.assert_allclose(gram, np.eye(n), atol=1e-10)
    ends = np.array([0.0, L])
    assert np.abs(modes.euler_bernoulli_shapes(ends, L, n)[0]).max() < 1e-10         # v(0) = 0
    assert np.abs(modes.euler_bernoulli_shapes(ends, L, n, 1)[0]).max() < 1e-9       # v'(0) = 0
    beta = modes.euler_bernoulli_roots(n)
    # zero moment and shear at the tip, relative to the scale of each derivative
    assert np.all(np.abs(modes.euler_bernoulli_shapes(ends, L, n, 2)[1]) < 1e-9 * (beta / L) ** 2)
    assert np.all(np.abs(modes.euler_bernoulli_shapes(ends, L, n, 3)[1]) < 1e-9 * (beta / L) ** 3)
    np.testing.assert_allclose(np.abs(modes.euler_bernoulli_shapes(ends, L, n)[1]), 2.0, rtol=1e-10)


def test_euler_bernoulli_shapes_solve_the_beam_equation():
    # φ'''' = (β/L)⁴ φ, checked through the second derivative by finite differences
    L, n = 1.0, 8
    x = np.linspace(0.1, 0.9, 7)
    d2 = modes.euler_bernoulli_shapes(x, L, n, 2)
    h = 1e-3
    d4 = (modes.euler_bernoulli_shapes(x + h, L, n, 2) - 2 * d2 + modes.euler_bernoulli_shapes(x - h, L, n, 2)) / h**2
    beta = modes.euler_bernoulli_roots(n)
    np.testing.assert_allclose(d4, modes.euler_bernoulli_shapes(x, L, n) * (beta / L) ** 4,
                               rtol=2e-3, atol=2e-3 * (beta[-1] / L) ** 4 * 1e-3)


@pytest.mark.parametrize("slenderness", sorted(TIMO_REF))
def test_timoshenko_frequencies_match_published_table(slenderness):
    r2 = 1.0 / slenderness**2
    sec = modes.TimoshenkoSection(r2=r2, s2=3.12 * r2)
    np.testing.assert_allclose(sec.frequencies(4), TIMO_REF[slenderness], rtol=3e-7)  # table: 7 digits


def test_timoshenko_frequencies_below_and_above_cutoff_at_slenderness_5():
    r2 = 1.0 / 25
    sec = modes.TimoshenkoSection(r2=r2, s2=3.12 * r2)
    b = sec.frequencies(4)
    np.testing.assert_allclose(b[:2], [2.683787, 8.593854], rtol=3e-7)
    assert sec.cutoff == pytest.approx(14.15, abs=0.01)
    assert b[2] > b[1] and b[3] > b[2]  # the spectrum continues past the cut-off


def test_timoshenko_shapes_satisfy_clamped_free_conditions():
    L, n = 0.25, 6
    sec = modes.timoshenko_section(L, 3.84e-4, 1.5e-7, 68.952e9, 68.952e9 / 2.66, 5 / 6)
    v0, p0 = modes.timoshenko_shapes(L, sec, n, [0.0])
    v1d, p1d = modes.timoshenko_shapes(L, sec, n, [L], 1)
    v1, p1 = modes.timoshenko_shapes(L, sec, n, [L])
    assert np.abs(v0).max() < 1e-10 and np.abs(p0).max() < 1e-8
    assert np.all(np.abs(p1d) < 1e-8 * (1 + np.abs(modes.timoshenko_shapes(L, sec, n, np.linspace(0, L, 50), 1)[1]).max(0)))
    assert np.all(np.abs(v1d - p1) < 1e-8 * (1 + np.abs(p1)))  # no shear at the tip
    assert np.all(v1 > 0)


# --------------------------------------------------------------------------- what mutation testing found unbacked
def _gauss(L, n=96):
    x, w = np.polynomial.legendre.leggauss(n)
    return (x + 1) * L / 2, w * L / 2


def test_euler_bernoulli_roots_refuse_no_modes_and_give_the_first_alone():
    with pytest.raises(ValueError, match="n must be >= 1, got 0"):
        modes.euler_bernoulli_roots(0)
    np.testing.assert_allclose(modes.euler_bernoulli_roots(1), BETA_REF[:1], rtol=1e-13)


@pytest.mark.parametrize("order", [0, 1, 2, 3])
def test_stretch_shapes_are_the_clamped_free_rod_modes(order):
    """φ_k = sin(k_k x), k_k = (2k − 1)π/2L: the rod's eigenfunctions (u(0) = 0, u'(L) = 0, u'' = −k² u),
    orthogonal with ∫ φ_i φ_j = L/2 δ_ij; the order-th derivative of the closed form, term by term."""
    L, n = 0.7, 5
    k = (2 * np.arange(1, n + 1) - 1) * np.pi / (2 * L)
    x = np.linspace(0.0, L, 13)
    closed = [np.sin(np.outer(x, k)), np.cos(np.outer(x, k)) * k, -np.sin(np.outer(x, k)) * k ** 2,
              -np.cos(np.outer(x, k)) * k ** 3]
    np.testing.assert_allclose(modes.stretch_shapes(x, L, n, order), closed[order], rtol=0, atol=1e-12 * k[-1] ** order)
    assert np.abs(modes.stretch_shapes([0.0], L, n)).max() < 1e-15                       # clamped root
    assert np.abs(modes.stretch_shapes([L], L, n, 1)).max() < 1e-12 * k[-1]              # free tip: no force
    xg, wg = _gauss(L)
    phi = modes.stretch_shapes(xg, L, n)
    np.testing.assert_allclose((phi * wg[:, None]).T @ phi, np.eye(n) * L / 2, atol=1e-13)


@pytest.mark.parametrize("shear_flex", [0.0, 2.5e-3])
def test_static_shapes_are_the_cantilevers_tip_force_and_tip_moment_deflections(shear_flex):
    """Closed forms (strength of materials, a cantilever of length L, EI = 1, shear flexibility c = EI/μGA):
    tip force F = 1: ψ = Lx − x²/2, v = cx + Lx²/2 − x³/6; tip moment M = 1: ψ = x, v = x²/2; each pair
    divided by its own tip deflection v(L) (so φ_v(L) = 1), and the order-th derivatives of those."""
    L, c = 0.4, shear_flex
    x = np.linspace(0.0, L, 9)
    sF, sM = c * L + L ** 3 / 3, L ** 2 / 2
    vF = [c * x + L * x ** 2 / 2 - x ** 3 / 6, c + L * x - x ** 2 / 2, L - x, -np.ones_like(x)]
    pF = [L * x - x ** 2 / 2, L - x, -np.ones_like(x), np.zeros_like(x)]
    vM = [x ** 2 / 2, x, np.ones_like(x), np.zeros_like(x)]
    pM = [x, np.ones_like(x), np.zeros_like(x), np.zeros_like(x)]
    for order in range(4):
        phv, php = modes.static_shapes(x, L, c, order)
        np.testing.assert_allclose(phv, np.column_stack([vF[order] / sF, vM[order] / sM]), rtol=1e-13, atol=1e-13)
        np.testing.assert_allclose(php, np.column_stack([pF[order] / sF, pM[order] / sM]), rtol=1e-13, atol=1e-13)
    phv, php = modes.static_shapes(np.array([L]), L, c)
    np.testing.assert_allclose(phv, [[1.0, 1.0]], rtol=1e-14)
    # the shear strain v' − ψ: F/μGA along a force-loaded link (c/sF here), none under a pure moment
    d1, _ = modes.static_shapes(x, L, c, 1)
    _, p0 = modes.static_shapes(x, L, c)
    np.testing.assert_allclose(d1 - p0, np.column_stack([np.full_like(x, c / sF), np.zeros_like(x)]), atol=1e-13)


def _fe_timoshenko(r2: float, s2: float, n: int, elements: int) -> np.ndarray:
    """First n nondimensional frequencies b of a clamped-free Timoshenko beam (L = EI = ρA = 1, rotary inertia
    r², shear stiffness 1/s²) by finite elements: two-node elements, linear w and ψ, the shear term on one
    Gauss point (no locking), consistent mass. An independent route to the spectrum, converging as h²."""
    import scipy.linalg

    h, nd = 1.0 / elements, 2 * (elements + 1)
    K, M = np.zeros((nd, nd)), np.zeros((nd, nd))
    kb = np.zeros((4, 4))
    kb[1, 1] = kb[3, 3] = 1 / h
    kb[1, 3] = kb[3, 1] = -1 / h
    g = np.array([-1 / h, -0.5, 1 / h, -0.5])  # w' − ψ at the element's midpoint, dofs (w1, ψ1, w2, ψ2)
    ke = kb + np.outer(g, g) * h / s2
    me = np.zeros((4, 4))
    mc = h / 6 * np.array([[2.0, 1.0], [1.0, 2.0]])
    me[np.ix_([0, 2], [0, 2])], me[np.ix_([1, 3], [1, 3])] = mc, r2 * mc
    for e in range(elements):
        i = np.arange(2 * e, 2 * e + 4)
        K[np.ix_(i, i)] += ke
        M[np.ix_(i, i)] += me
    lam = scipy.linalg.eigh(K[2:, 2:], M[2:, 2:], eigvals_only=True, subset_by_index=[0, n - 1])
    return np.sqrt(lam)


@pytest.mark.parametrize("slenderness", [5, 10])
def test_timoshenko_spectrum_is_complete_past_the_cutoff_against_finite_elements(slenderness):
    """Every frequency, none skipped or doubled, both families (slenderness 5: the cut-off b_c = 14.15 lies
    between the 2nd and 3rd), against a finite-element solution Richardson-extrapolated from 200 and 400
    elements (its error there: < 1e-7 of b, from the h² convergence)."""
    r2 = 1.0 / slenderness ** 2
    sec = modes.TimoshenkoSection(r2=r2, s2=3.12 * r2)
    fe = (4 * _fe_timoshenko(r2, 3.12 * r2, 6, 400) - _fe_timoshenko(r2, 3.12 * r2, 6, 200)) / 3
    found = sec._scan_frequencies(6)  # the search itself: frequencies() is its cached result
    np.testing.assert_allclose(found, fe, rtol=1e-6)
    np.testing.assert_array_equal(sec.frequencies(6), found)
    assert (found > sec.cutoff).sum() == (4 if slenderness == 5 else 2)
    # each is a zero of the frequency function (the column-normalised determinant, O(1) between roots)
    assert max(abs(sec.frequency_function(b)) for b in found) < 1e-9
    assert min(abs(sec.frequency_function(b)) for b in 0.5 * (found[1:] + found[:-1])) > 1e-3


def test_timoshenko_shapes_are_orthogonal_and_their_rayleigh_quotients_are_the_frequencies():
    """The eigenmodes (φ_v, φ_ψ) of a clamped-free Timoshenko beam are orthogonal in mass
    ∫ (ρA φ_v,i φ_v,j + ρI φ_ψ,i φ_ψ,j) dx and in stiffness ∫ (EI φ_ψ,i' φ_ψ,j' + μGA γ_i γ_j) dx, γ = φ_v' − φ_ψ,
    with K_ii / M_ii = ω_i² = (b_i/L²)² EI/ρA; ∫ φ_v² = L; each derivative order against central differences."""
    L, A, I, E, G, mu, n = 0.25, 3.84e-4, 1.5e-7, 68.952e9, 68.952e9 / 2.66, 5 / 6, 6
    sec = modes.timoshenko_section(L, A, I, E, G, mu)
    xg, wg = _gauss(L)
    v, p = modes.timoshenko_shapes(L, sec, n, xg)
    v1, p1 = modes.timoshenko_shapes(L, sec, n, xg, 1)
    rho = 2710.0
    M = (v * wg[:, None]).T @ v * rho * A + (p * wg[:, None]).T @ p * rho * I
    gam = v1 - p
    K = (p1 * wg[:, None]).T @ p1 * E * I + (gam * wg[:, None]).T @ gam * mu * G * A
    np.testing.assert_allclose(np.diag((v * wg[:, None]).T @ v), L, rtol=1e-12)
    off = ~np.eye(n, dtype=bool)
    assert np.abs(M[off]).max() < 1e-9 * np.diag(M).min()
    assert np.abs(K[off]).max() < 1e-8 * np.diag(K).min()
    omega2 = (sec.frequencies(n) / L ** 2) ** 2 * E * I / (rho * A)
    np.testing.assert_allclose(np.diag(K) / np.diag(M), omega2, rtol=1e-9)
    x, h = np.linspace(0.02, 0.23, 8), 1e-5
    for order in (1, 2, 3):
        lo, hi = modes.timoshenko_shapes(L, sec, n, x - h, order - 1), modes.timoshenko_shapes(L, sec, n, x + h, order - 1)
        got = modes.timoshenko_shapes(L, sec, n, x, order)
        for j in range(2):
            fd = (hi[j] - lo[j]) / (2 * h)
            np.testing.assert_allclose(got[j], fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_euler_bernoulli_shape_derivatives_against_central_differences(order):
    L, n, h = 1.3, 6, 1e-5
    x = np.linspace(0.05, 1.25, 9)
    fd = (modes.euler_bernoulli_shapes(x + h, L, n, order - 1) - modes.euler_bernoulli_shapes(x - h, L, n, order - 1)) / (2 * h)
    np.testing.assert_allclose(modes.euler_bernoulli_shapes(x, L, n, order), fd, rtol=1e-5, atol=1e-6 * np.abs(fd).max())


def _tip_deflection_row(lk):
    """v(L) as a row over the link's elastic coordinates e: its bending shapes at the tip (the last point of
    lk.x), as chain.tip_deflection_rows holds them."""
    row = np.zeros(lk.n_e)
    row[lk.sl_v] = lk.Phi_v[-1]
    return row


@pytest.mark.parametrize("theory", ["euler_bernoulli", "timoshenko"])
def test_the_static_shapes_hold_a_tip_force_exactly(theory):
    """basis "eigen+static" adds the tip-force and tip-moment static shapes, so a static tip force P is in
    the trial space and Ritz finds it exactly (beam theory, e.g. Timoshenko & Gere, Mechanics of Materials):
    tip deflection P L³/(3 EI) (+ P L/(κ G A) for Timoshenko's shear), root moment P L, root shear P.
    The eigenmodes alone miss all three (by 0.1–21 % on this short, thick link)."""
    from flexarm_ros.core.config import LinkParams
    from flexarm_ros.core.link import LinkModel

    P = 2.0
    for basis, exact in (("eigen+static", True), ("eigen", False)):
        lk = LinkModel(LinkParams(length=0.25, area=3.84e-4, inertia=1.5e-7, modes=3, theory=theory, basis=basis,
                                  poisson_ratio=0.3))
        L = lk.params.length
        tip = _tip_deflection_row(lk)
        e = np.linalg.solve(lk.K, tip * P)        # K e = f, f the generalised force of P at the tip
        v_tip = P * L**3 / (3 * lk.EI) + (P * L / lk.muGA if theory == "timoshenko" else 0.0)
        got = np.array([tip @ e, lk.root_moment @ e, lk.root_shear @ e])
        want = np.array([v_tip, P * L, P])
        if exact:
            np.testing.assert_allclose(got, want, rtol=1e-11)
        else:
            assert np.all(np.abs(got / want - 1) > 1e-3), got / want


@pytest.mark.parametrize("theory", ["euler_bernoulli", "timoshenko"])
def test_a_compliant_clamp_under_a_tip_moment_adds_its_rigid_turn_exactly(theory):
    """A tip moment M on a link whose root is a torsional spring k (root_stiffness): the clamped beam's bending
    plus the rigid turn M/k about the root, both in the trial space (static shapes, the root's turn), so
    exact: tip slope M L/EI + M/k, tip deflection M L²/(2 EI) + M L/k (no shear under a pure moment)."""
    from flexarm_ros.core.config import LinkParams
    from flexarm_ros.core.link import LinkModel

    M, k = 0.5, 40.0
    lk = LinkModel(LinkParams(length=0.25, area=3.84e-4, inertia=1.5e-7, modes=3, theory=theory, basis="eigen+static",
                              poisson_ratio=0.3, root_stiffness=k))
    L = lk.params.length
    tip = _tip_deflection_row(lk)
    e = np.linalg.solve(lk.K, lk.slope * M)       # the generalised force of a moment: the tip slope's row
    np.testing.assert_allclose([lk.slope @ e, tip @ e], [M * L / lk.EI + M / k, M * L**2 / (2 * lk.EI) + M * L / k],
                               rtol=1e-11)


def test_the_modal_mass_of_many_modes_is_the_identity_the_shapes_are_normalised_to():
    """The clamped-free modes are orthogonal with ∫φ_iφ_j dx = L δ_ij, so the link's elastic mass block is
    ρ A L · I; at 12 modes the integrands oscillate ~74 half-waves over the link, and the quadrature the
    link sizes by its mode count (6 n + 8 points) keeps them to round-off (24 points would be 2e-4 off)."""
    from flexarm_ros.core.config import LinkParams
    from flexarm_ros.core.link import LinkModel

    lk = LinkModel(LinkParams(length=0.5, area=3.84e-4, inertia=1.5e-7, modes=12, basis="eigen"))
    p = lk.params
    np.testing.assert_allclose(lk.M0[lk.sl_v, lk.sl_v] / (p.density * p.area * p.length), np.eye(12), rtol=0, atol=1e-12)


def test_the_root_axial_force_of_a_static_tip_pull_is_the_ritz_partial_sum():
    """A static axial tip force P on the n clamped-free rod shapes sin(β_k x), β_k = (2k − 1)π/2L: Ritz gives
    q_k = 2 P (−1)^{k+1} / (EA β_k² L), so the root axial force EA Σ β_k q_k is (4P/π) Σ_{k≤n} (−1)^{k+1}/(2k − 1)
    — Leibniz's series, P in the limit (the rod's exact force) and within 2/(π n) of it at n shapes."""
    from flexarm_ros.core.config import LinkParams
    from flexarm_ros.core.link import LinkModel

    P = 3.0
    for n in (1, 3, 8):
        lk = LinkModel(LinkParams(length=0.5, area=3.84e-4, inertia=1.5e-7, modes=n, basis="eigen"))
        tip = np.zeros(lk.n_e)
        tip[lk.sl_s] = modes.stretch_shapes(np.array([lk.params.length]), lk.params.length, n)[0]
        e = np.linalg.solve(lk.K, tip * P)
        k = np.arange(1, n + 1)
        partial = 4 * P / np.pi * np.sum((-1.0) ** (k + 1) / (2 * k - 1))
        assert lk.root_axial @ e == pytest.approx(partial, rel=1e-12) and abs(partial - P) < 2 * P / (np.pi * n)
