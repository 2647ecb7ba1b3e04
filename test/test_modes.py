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
