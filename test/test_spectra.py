"""Clamped-link and rotating-link spectra (test/data/REFERENCES.md R1–R3)."""
import numpy as np
import pytest

from flexarm_ros.core import modes
from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, LinkParams
from flexarm_ros.core.linear import linearize
from flexarm_ros.core.link import LinkModel

from conftest import thin_links

BEAM = dict(length=8.0, area=7.3e-5, inertia=8.218e-9)  # the spin-up benchmark section


def test_clamped_euler_bernoulli_link_spectrum_is_exact_and_modal_matrices_diagonal():
    lp = LinkParams(**BEAM, modes=8, basis="eigen")  # the eigenbasis itself is under test
    lk = LinkModel(lp)
    rhoA, EI, EA = lp.density * lp.area, lp.youngs_modulus * lp.inertia, lp.youngs_modulus * lp.area
    bend = modes.euler_bernoulli_roots(8) ** 2 * np.sqrt(EI / (rhoA * lp.length**4))
    axial = (2 * np.arange(1, 9) - 1) * np.pi / (2 * lp.length) * np.sqrt(EA / rhoA)
    np.testing.assert_allclose(lk.clamped_frequencies, np.sort(np.concatenate([bend, axial])), rtol=1e-9)
    for Mx in (lk.M0, lk.K):
        off = Mx - np.diag(np.diag(Mx))
        assert np.abs(off).max() < 1e-9 * np.abs(np.diag(Mx)).max()


@pytest.mark.parametrize("slenderness", [10, 20, 50])
def test_clamped_timoshenko_spectrum_contains_exact_frequencies(slenderness):
    # E/(μG) = 3.12 as in the published table: ν = 0.3, μ = 5/6
    A, L = 1e-4, 1.0
    r = L / slenderness
    lp = LinkParams(length=L, area=A, inertia=A * r * r, poisson_ratio=0.3, shear_factor=5 / 6,
                    theory="timoshenko", modes=4)
    lk = LinkModel(lp)
    b = lk.clamped_frequencies * L**2 * np.sqrt(lp.density * A / (lp.youngs_modulus * lp.inertia))
    ref = {10: [3.227128, 14.468928, 31.502539, 47.909019], 20: [3.435275, 19.103623, 46.603140, 78.902218],
           50: [3.502641, 21.469824, 58.149832, 109.029143]}[slenderness]
    for bk in ref:
        assert np.min(np.abs(b - bk) / bk) < 1e-6, (bk, b)


def rotating_frequencies(gamma: float, stiffening: bool, n: int = 5):
    """In-plane frequencies λ/√(EI/ρAL⁴) of a link spinning at γ, linearised about its steady state
    (core/linear.py: the joint held spinning, the centrifugal deflection solved, finite-difference Jacobians)."""
    lp = LinkParams(**BEAM, modes=n)
    m = ChainModel(ChainParams(links=(lp,), stiffening=stiffening))
    scale = np.sqrt(lp.youngs_modulus * lp.inertia / (lp.density * lp.area * lp.length**4))
    lin = linearize(m, [0.0], spin=gamma * scale, hold_joints=True)
    ev = np.linalg.eigvals(lin.A)
    return np.sort(np.abs(ev.imag[ev.imag > 1e-9])) / scale, ev.real.max() / scale


# λ_in for an axially rigid beam, λ_in² = λ_flap² − γ² (test/data/REFERENCES.md R2, Wright et al. 1982)
IN_PLANE = {1: (3.5432, 22.1585), 2: (3.6218, 22.5263), 5: (4.0739, 24.950), 10: (5.0490, 32.120)}


@pytest.mark.parametrize("gamma", sorted(IN_PLANE))
def test_stiffened_rotating_link_in_plane_frequencies_within_half_a_percent(gamma):
    lam, growth = rotating_frequencies(gamma, True)
    np.testing.assert_allclose(lam[:2], IN_PLANE[gamma], rtol=5e-3)
    assert growth < 1e-6  # neutrally stable


def test_unstiffened_model_softens_and_goes_unstable_above_first_frequency():
    lam0 = 3.516015
    lam, growth = rotating_frequencies(2.0, False)
    assert lam[0] == pytest.approx(np.sqrt(lam0**2 - 4.0), rel=2e-3)  # λ² ≈ λ0² − γ²
    assert growth < 1e-6
    _, growth = rotating_frequencies(5.0, False)
    assert growth == pytest.approx(np.sqrt(25.0 - lam0**2), rel=2e-3)  # a real, growing root
    _, growth = rotating_frequencies(5.0, True)
    assert growth < 1e-6


def test_two_link_clamped_frequencies_of_each_link():
    m = ChainModel(ChainParams(links=thin_links()))
    for lk in m.links:
        p = lk.params
        w1 = modes.euler_bernoulli_roots(1)[0] ** 2 * np.sqrt(p.youngs_modulus * p.inertia / (p.density * p.area * p.length**4))
        assert lk.clamped_frequencies[0] == pytest.approx(w1, rel=1e-10)
