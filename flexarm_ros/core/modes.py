"""Galerkin shape functions of one clamped-free link.

Every function here is a plain, vectorised evaluation over the axial coordinate
x ∈ [0, L] (m). Shapes are returned with their derivatives so that the link
model can precompute everything once:

    stretch   s(x) = Σ q_s,k φ_s,k(x),   φ_s,k = sin((2k−1)πx/2L)     [-]
    bending   v(x) = Σ q_v,k φ_v,k(x)                                 [-]
    rotation  ψ(x) = Σ q_ψ,k φ_ψ,k(x)   (Timoshenko only)             [1/m]

All modal coordinates q are lengths (m). Euler–Bernoulli bending shapes are
the cantilever eigenfunctions normalised to ∫ φ² dx = L (so |φ(L)| = 2);
Timoshenko shapes are the clamped-free Timoshenko eigenfunctions (Han,
Benaroya & Wei 1999), v- and ψ-parts scaled together so that q_v = q_ψ
reproduces the exact eigenmode, with ∫ φ_v² dx = L.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import brentq

#: First roots of 1 + cos β cosh β = 0 are close to (2k − 1)π/2; the error
#: drops like e^{-β}, so brentq on a ±0.5 bracket around that is safe.


def euler_bernoulli_roots(n: int) -> np.ndarray:
    """Roots β_k, k = 1..n, of the cantilever frequency equation 1 + cos β cosh β = 0.

    Written as cos β + 1/cosh β = 0 so it stays finite for large β.
    """
    if n < 1:
        raise ValueError(f"n must be >= 1, got {n}")

    def f(b: float) -> float:
        return np.cos(b) + 1.0 / np.cosh(b)

    guesses = (2 * np.arange(1, n + 1) - 1) * np.pi / 2
    return np.array([brentq(f, g - 0.5 if k else 1.0, g + 0.5, xtol=1e-15, rtol=1e-15)
                     for k, g in enumerate(guesses)])


def _cosh_minus_sigma_sinh(z: np.ndarray, sigma_tail: float, order: int) -> np.ndarray:
    """d^m/dz^m [cosh z − σ sinh z], stable for z ≤ β with 1 − σ = sigma_tail.

    cosh z − σ sinh z = ½[(1 − σ) e^z + (1 + σ) e^{−z}]; (1 − σ) ~ e^{−β} is
    passed in precomputed, so no large terms cancel.
    """
    sign = -1.0 if order % 2 else 1.0
    return 0.5 * (sigma_tail * np.exp(z) + sign * (2.0 - sigma_tail) * np.exp(-z))


def euler_bernoulli_shapes(x: np.ndarray, L: float, n: int, order: int = 0) -> np.ndarray:
    """Cantilever eigenfunctions φ_k(x) or their `order`-th x-derivative.

    φ_k(ξ) = cosh βξ − cos βξ − σ_k (sinh βξ − sin βξ),  ξ = x/L,
    σ_k = (cosh β + cos β)/(sinh β + sin β), normalised to ∫₀ᴸ φ² dx = L.

    Returns shape (len(x), n), units 1/m^order.
    """
    x = np.asarray(x, dtype=float)
    beta = euler_bernoulli_roots(n)
    out = np.empty((x.size, n))
    for k, b in enumerate(beta):
        # 1 − σ = (sin β − cos β − e^{−β}) / (sinh β + sin β), written with e^{−β}.
        den = 0.5 * (1.0 - np.exp(-2 * b)) + np.sin(b) * np.exp(-b)
        tail = (np.sin(b) - np.cos(b) - np.exp(-b)) * np.exp(-b) / den
        sigma = 1.0 - tail
        z = b * x.ravel() / L
        hyp = _cosh_minus_sigma_sinh(z, tail, order)
        # trig part: −cos z + σ sin z, differentiated `order` times
        trig = -np.cos(z + order * np.pi / 2) + sigma * np.sin(z + order * np.pi / 2)
        out[:, k] = (hyp + trig) * (b / L) ** order
    return out


def stretch_shapes(x: np.ndarray, L: float, n: int, order: int = 0) -> np.ndarray:
    """Axial shapes φ_s,k = sin((2k − 1)πx/2L) (clamped-free rod modes), shape (len(x), n)."""
    x = np.asarray(x, dtype=float).ravel()
    k = (2 * np.arange(1, n + 1) - 1) * np.pi / (2 * L)
    return k ** order * np.sin(np.outer(x, k) + order * np.pi / 2)


# --------------------------------------------------------------------------
# Timoshenko clamped-free beam
# --------------------------------------------------------------------------
@dataclass(frozen=True)
class TimoshenkoSection:
    """Nondimensional section numbers of a Timoshenko link.

    r² = I/(A L²) (inverse slenderness squared), s² = EI/(μ G A L²) (shear
    flexibility); frequencies are b = ω L² √(ρA/EI). Below the cut-off
    b_c = 1/(r s) the spectrum is the familiar one; above it a second family
    of (shear-dominated) modes appears, which is handled too.
    """

    r2: float
    s2: float

    @property
    def cutoff(self) -> float:
        return 1.0 / np.sqrt(self.r2 * self.s2)

    def wave_numbers(self, b: float) -> tuple[float, float, bool]:
        """(κ_a, κ_b, below_cutoff): w ∝ e^{±bκ_a ξ} (below) or cos/sin(bκ_a ξ) (above), cos/sin(bκ_b ξ)."""
        r2, s2 = self.r2, self.s2
        root = np.sqrt((r2 - s2) ** 2 + 4.0 / b**2)
        a2 = 0.5 * (-(r2 + s2) + root)
        b2 = 0.5 * ((r2 + s2) + root)
        return np.sqrt(abs(a2)), np.sqrt(b2), a2 > 0

    def basis(self, b: float, xi: np.ndarray, order: int):
        """Four independent solutions (w_j, ψ_j) and their `order`-th ξ-derivative.

        Returns (W, P), each of shape (len(xi), 4). Growing exponentials are
        written as e^{bκ(ξ−1)} so that every column stays bounded on [0, 1].
        """
        ka, kb, below = self.wave_numbers(b)
        s2 = self.s2
        xi = np.asarray(xi, dtype=float).ravel()
        W = np.empty((xi.size, 4))
        P = np.empty((xi.size, 4))
        zb = b * kb * xi
        Ab = b * (kb**2 - s2) / kb
        ph = order * np.pi / 2
        # trig pair in κ_b: w = cos, sin; ψ = −A sin, A cos
        W[:, 2] = (b * kb) ** order * np.cos(zb + ph)
        W[:, 3] = (b * kb) ** order * np.sin(zb + ph)
        P[:, 2] = -Ab * (b * kb) ** order * np.sin(zb + ph)
        P[:, 3] = Ab * (b * kb) ** order * np.cos(zb + ph)
        if below:
            Aa = b * (ka**2 + s2) / ka
            e1 = np.exp(b * ka * (xi - 1.0))
            e2 = np.exp(-b * ka * xi)
            g = (b * ka) ** order
            W[:, 0] = g * e1
            W[:, 1] = g * (-1) ** order * e2
            # ψ of e^{kξ} is (k² + b²s²)/k · e^{kξ}
            P[:, 0] = Aa * g * e1
            P[:, 1] = -Aa * g * (-1) ** order * e2
        else:
            za = b * ka * xi
            Aa = b * (ka**2 - s2) / ka
            g = (b * ka) ** order
            W[:, 0] = g * np.cos(za + ph)
            W[:, 1] = g * np.sin(za + ph)
            P[:, 0] = -Aa * g * np.sin(za + ph)
            P[:, 1] = Aa * g * np.cos(za + ph)
        return W, P

    def boundary_matrix(self, b: float) -> np.ndarray:
        """Rows: w(0) = 0, ψ(0) = 0, ψ'(1) = 0 (no moment), w'(1) − ψ(1) = 0 (no shear)."""
        W0, P0 = self.basis(b, [0.0], 0)
        W1, P1 = self.basis(b, [1.0], 0)
        W1d, P1d = self.basis(b, [1.0], 1)
        B = np.vstack([W0, P0, P1d, W1d - P1])
        return B / np.linalg.norm(B, axis=0)

    def frequency_function(self, b: float) -> float:
        """det of the column-normalised boundary matrix; its zeros are the b_k."""
        return float(np.linalg.det(self.boundary_matrix(b)))

    def frequencies(self, n: int) -> np.ndarray:
        """First n nondimensional frequencies b_k (both spectra, ascending)."""
        return _timoshenko_frequencies(self, n)

    def _scan_frequencies(self, n: int) -> np.ndarray:
        roots: list[float] = []
        bc = self.cutoff
        b_lo, step = 0.05, 0.02
        f_lo = self.frequency_function(b_lo)
        while len(roots) < n:
            b_hi = b_lo + step * max(1.0, b_lo / 10)
            if b_lo < bc < b_hi:
                b_hi = bc * (1 - 1e-9)
            f_hi = self.frequency_function(b_hi)
            if np.sign(f_hi) != np.sign(f_lo) and abs(b_hi - bc) > 1e-8 * bc:
                roots.append(brentq(self.frequency_function, b_lo, b_hi, xtol=1e-13, rtol=1e-14))
            if b_hi == bc * (1 - 1e-9):
                b_hi = bc * (1 + 1e-9)
                f_hi = self.frequency_function(b_hi)
            b_lo, f_lo = b_hi, f_hi
            if b_lo > 1e5:
                raise RuntimeError(f"found only {len(roots)} Timoshenko frequencies below b = 1e5")
        return np.array(roots)

    def mode(self, b: float, xi: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
        """(w, ψ) of the eigenmode at frequency b, `order`-th ξ-derivative, unnormalised."""
        W0, P0 = self.basis(b, [0.0], 0)
        W1, P1 = self.basis(b, [1.0], 0)
        W1d, P1d = self.basis(b, [1.0], 1)
        B = np.vstack([W0, P0, P1d, W1d - P1])
        _, _, vt = np.linalg.svd(B)
        c = vt[-1]
        W, P = self.basis(b, xi, order)
        return W @ c, P @ c


@lru_cache(maxsize=64)
def _timoshenko_frequencies(section: TimoshenkoSection, n: int) -> np.ndarray:
    out = section._scan_frequencies(n)
    out.setflags(write=False)
    return out


def timoshenko_section(L: float, A: float, I: float, E: float, G: float, mu: float) -> TimoshenkoSection:
    return TimoshenkoSection(r2=I / (A * L**2), s2=E * I / (mu * G * A * L**2))


def timoshenko_shapes(L: float, section: TimoshenkoSection, n: int, x: np.ndarray,
                      order: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Clamped-free Timoshenko eigenfunctions at x (m): (φ_v, φ_ψ), each (len(x), n).

    φ_v is dimensionless with ∫ φ_v² dx = L, φ_ψ in 1/m; `order` x-derivatives.
    Sign fixed so that the tip deflection φ_v(L) is positive.
    """
    x = np.asarray(x, dtype=float).ravel()
    xi = x / L
    bs = section.frequencies(n)
    xg, wg = np.polynomial.legendre.leggauss(64)
    xg = 0.5 * (xg + 1.0)
    wg = 0.5 * wg
    phv = np.empty((x.size, n))
    php = np.empty((x.size, n))
    for k, b in enumerate(bs):
        wq, _ = section.mode(b, xg, 0)
        norm = np.sqrt(np.sum(wg * wq**2))  # ∫₀¹ w² dξ
        wt, _ = section.mode(b, [1.0], 0)
        sgn = 1.0 if wt[0] >= 0 else -1.0
        w, p = section.mode(b, xi, order)
        # v = L w(ξ), ψ = ψ(ξ); φ_v = w/norm, φ_ψ = ψ/(L norm), so q_v = q_ψ is the mode
        phv[:, k] = sgn * w / norm / L**order
        php[:, k] = sgn * p / norm / L ** (order + 1)
    return phv, php


# --------------------------------------------------------------------------
# Static correction shapes (tip force, tip moment) for inner links
# --------------------------------------------------------------------------
def static_shapes(x: np.ndarray, L: float, shear_flex: float, order: int = 0):
    """Static deflection of a cantilever under a tip force and a tip moment.

    Returns (φ_v, φ_ψ), each (len(x), 2): column 0 the tip force's, column 1
    the tip moment's, each normalised to unit tip deflection φ_v(L) = 1 (φ_ψ in
    1/m; `order` x-derivatives, 1/m^order more). shear_flex = EI/(μGA) (m²); 0
    for Euler–Bernoulli, where φ_ψ = φ_v'.
    Force F:  ψ = F(Lx − x²/2)/EI,  v = F[(Lx²/2 − x³/6)/EI + x/(μGA)];
    moment M: ψ = Mx/EI,           v = Mx²/(2EI).
    """
    x = np.asarray(x, dtype=float).ravel()
    # Tip force F: EI ψ' = F(L − x), ψ = F(Lx − x²/2)/EI, v' = ψ + F/(μGA)
    # ⇒ v = F[(Lx²/2 − x³/6)/EI + x/(μGA)]; scaled by EI/F.
    c = shear_flex
    polys_v = [np.polynomial.Polynomial([0.0, c, L / 2, -1.0 / 6]),
               np.polynomial.Polynomial([0.0, 0.0, 0.5])]   # tip moment: v = x²/2 (· M/EI)
    polys_p = [np.polynomial.Polynomial([0.0, L, -0.5]),
               np.polynomial.Polynomial([0.0, 1.0])]        # ψ = x (· M/EI)
    phv = np.empty((x.size, 2))
    php = np.empty((x.size, 2))
    for j in range(2):
        scale = polys_v[j](L)
        phv[:, j] = polys_v[j].deriv(order)(x) / scale if order else polys_v[j](x) / scale
        php[:, j] = polys_p[j].deriv(order)(x) / scale if order else polys_p[j](x) / scale
    return phv, php
