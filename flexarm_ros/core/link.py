"""One flexible link: its shape functions sampled once, its constant matrices.

Body frame of link i (origin at the joint, x along the undeformed link)::

        y_i
        ^            deformed centre line: (x + u(x), v(x))
        |        . - ~ ~ - .
        |   . ~             ~ .  <- tip: u(L), v(L), slope ζ
        O_i ------------------------> x_i
     joint i (θ_i measured from the tip section of link i−1)

u = s − h with h(x) = ½∫₀ˣ v'² dη (stiffened) or u = s (conventional).

Elastic coordinates of the link, e = [q_s (n_s), q_v (n_v), q_ψ (n_v, Timoshenko)],
all in metres. Everything here is constant; the per-step work is in chain.py.

A compliant clamp (root_stiffness k_r > 0) adds one bending shape, the rigid turn of the
beam about its root relative to the hub: φ_r(x) = x (and ψ_r = 1, no shear), its
coordinate q_r the root rotation in rad (the last of q_v; Timoshenko: of q_ψ, the section's
turn, whose twin in q_v is the root's shear). It bends nothing
(φ_r'' = 0, ψ_r' = 0), so its only strain energy is the clamp's, ½ k_r q_r², and the
clamped-free shapes stay admissible for the rest. The hub (mass, rotor, joint torque)
stays on the joint side of the clamp.
"""
from __future__ import annotations

import numpy as np
from scipy.linalg import eigh

from . import modes
from .config import LinkParams

_GL_CACHE: dict[int, tuple[np.ndarray, np.ndarray]] = {}


def gauss_legendre(n: int, a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    """n-point Gauss–Legendre nodes and weights on [a, b]."""
    if n not in _GL_CACHE:
        _GL_CACHE[n] = np.polynomial.legendre.leggauss(n)
    x, w = _GL_CACHE[n]
    return 0.5 * (b - a) * (x + 1.0) + a, 0.5 * (b - a) * w


class PointRows:
    """Stacked per-point data of a subset of a link's sample points, for the chain sweep.

    G (2P, n_s + n_v) maps [q_s, q_v] to [u_s; v] (rows x then y), H (P, n_v, n_v),
    x (P,), m2 (2P,) the point masses repeated for both components.
    """

    def __init__(self, link: "LinkModel", rows: slice):
        Ps, Pv = link.Phi_s[rows], link.Phi_v[rows]
        P = Ps.shape[0]
        self.P = P
        self.G = np.zeros((2 * P, link.n_s + link.n_v))
        self.G[:P, : link.n_s] = Ps
        self.G[P:, link.n_s:] = Pv
        self.H = np.ascontiguousarray(link.H[rows])
        self.x = link.x[rows].copy()
        self.m2 = np.concatenate([link.m[rows], link.m[rows]])


class LinkModel:
    """Sampled shapes and constant matrices of one link.

    Attributes (P = number of sample points: Gauss points, then root, then tip):
      x (P,) m; m (P,) kg, lumped mass of each point (ρA·weight; root/tip carry
      hub/payload mass); Phi_s (P, n_s), Phi_v (P, n_v); H (P, n_v, n_v) with
      H[k] = ∫₀^{x_k} φ_v' φ_v'ᵀ dη (1/m); slope (n_e,) so that tip slope
      ζ = slope · e; K, C0 (n_e, n_e) stiffness and structural damping;
      rot_w (G,) ρI weights and Phi_psi (G, n_v) for the rotary inertia.
    """

    def __init__(self, p: LinkParams, *, is_last: bool = False, payload_mass: float = 0.0,
                 n_gauss: int | None = None):
        self.params = p
        L = p.length
        n = p.modes
        self.timoshenko = p.theory == "timoshenko"
        G = n_gauss or max(24, 6 * n + 8)
        xg, wg = gauss_legendre(G, 0.0, L)
        self.n_gauss = G
        # sample points: Gauss points, root, tip
        self.x = np.concatenate([xg, [0.0, L]])
        self.m = np.concatenate([p.density * p.area * wg, [p.hub_mass, payload_mass if is_last else 0.0]])

        EI = p.youngs_modulus * p.inertia
        muGA = p.shear_factor * p.shear_modulus * p.area
        self.EI, self.EA, self.muGA = EI, p.youngs_modulus * p.area, muGA
        self.shear_flex = EI / muGA if self.timoshenko else 0.0
        self.section = (modes.timoshenko_section(L, p.area, p.inertia, p.youngs_modulus, p.shear_modulus,
                                                 p.shear_factor) if self.timoshenko else None)

        self.n_s = n
        self.compliant_root = p.root_stiffness > 0.0
        self.n_v = n + (2 if p.basis == "eigen+static" else 0) + (1 if self.compliant_root else 0)
        self.n_e = self.n_s + self.n_v * (2 if self.timoshenko else 1)
        self.sl_s = slice(0, self.n_s)
        self.sl_v = slice(self.n_s, self.n_s + self.n_v)
        self.sl_psi = slice(self.n_s + self.n_v, self.n_e) if self.timoshenko else slice(0, 0)

        self.Phi_s = modes.stretch_shapes(self.x, L, n)
        self.Phi_v = self.bending(self.x, 0)[0]
        # H(x_k) = ∫₀^{x_k} φ_v'φ_v'ᵀ by a Gauss rule on each [0, x_k]
        self.H = self.foreshortening_kernel(self.x)
        self.H_tip = self.H[-1]

        # tip slope ζ: v'(L) (EB) or ψ(L) (Timoshenko), as a row over e
        self.slope = np.zeros(self.n_e)
        if self.timoshenko:
            self.slope[self.sl_psi] = self.bending(np.array([L]), 0)[1][0]
        else:
            self.slope[self.sl_v] = self.bending(np.array([L]), 1)[0][0]

        # strain energy U = ½ eᵀ K e
        dS = modes.stretch_shapes(xg, L, n, 1)
        K = np.zeros((self.n_e, self.n_e))
        K[self.sl_s, self.sl_s] = self.EA * (dS * wg[:, None]).T @ dS
        if self.timoshenko:
            dv = self.bending(xg, 1)[0]
            psi, dpsi = self.bending(xg, 0)[1], self.bending(xg, 1)[1]
            K[self.sl_psi, self.sl_psi] += EI * (dpsi * wg[:, None]).T @ dpsi
            gam = np.hstack([dv, -psi])  # shear strain v' − ψ over [q_v, q_ψ]
            sl = slice(self.n_s, self.n_e)
            K[sl, sl] += muGA * (gam * wg[:, None]).T @ gam
            self.rot_w = p.density * p.inertia * wg
            self.Phi_psi_g = psi
        else:
            d2 = self.bending(xg, 2)[0]
            K[self.sl_v, self.sl_v] = EI * (d2 * wg[:, None]).T @ d2
            self.rot_w = np.zeros(0)
            self.Phi_psi_g = np.zeros((0, self.n_v))
        if self.compliant_root:
            # q_r in e (rad): the root section's turn, ψ(0) for Timoshenko (its v-twin then only shears), v'(0) for EB
            self.root_index = (self.sl_psi if self.timoshenko else self.sl_v).stop - 1
            K[self.root_index, self.root_index] += p.root_stiffness
        self.K = 0.5 * (K + K.T)

        # mass of the clamped link in e (for modal damping and spectra)
        rhoA = p.density * p.area
        Pg_s, Pg_v = self.Phi_s[:G], self.Phi_v[:G]
        M0 = np.zeros((self.n_e, self.n_e))
        M0[self.sl_s, self.sl_s] = rhoA * (Pg_s * wg[:, None]).T @ Pg_s
        M0[self.sl_v, self.sl_v] = rhoA * (Pg_v * wg[:, None]).T @ Pg_v
        if self.timoshenko:
            M0[self.sl_psi, self.sl_psi] = (self.Phi_psi_g * self.rot_w[:, None]).T @ self.Phi_psi_g
        self.M0 = 0.5 * (M0 + M0.T)
        w2, V = eigh(self.K, self.M0)
        self.clamped_frequencies = np.sqrt(np.clip(w2, 0.0, None))  # rad/s, ascending
        # C = M0 V diag(2ζω) Vᵀ M0 gives every clamped mode the ratio ζ
        MV = self.M0 @ V
        zeta = np.full(self.n_e, p.damping_ratio)
        given = np.asarray(p.damping_ratios, dtype=float)[: self.n_e]
        zeta[: given.size] = given
        self.damping_ratios = zeta
        self.C = (MV * (2.0 * zeta * self.clamped_frequencies)) @ MV.T
        if self.compliant_root:
            self.C[self.root_index, self.root_index] += p.root_damping

        # root strain-gauge rows: bending moment M(0) and shear force V(0) over e
        self.root_axial = np.zeros(self.n_e)
        self.root_axial[self.sl_s] = self.EA * modes.stretch_shapes(np.array([0.0]), L, n, 1)[0]
        self.root_moment = np.zeros(self.n_e)
        self.root_shear = np.zeros(self.n_e)
        x0 = np.array([0.0])
        if self.timoshenko:
            self.root_moment[self.sl_psi] = EI * self.bending(x0, 1)[1][0]
            self.root_shear[self.sl_v] = muGA * self.bending(x0, 1)[0][0]
            self.root_shear[self.sl_psi] = -muGA * self.bending(x0, 0)[1][0]
        else:
            self.root_moment[self.sl_v] = EI * self.bending(x0, 2)[0][0]
            self.root_shear[self.sl_v] = -EI * self.bending(x0, 3)[0][0]

        self.all_rows = PointRows(self, slice(None))
        self.tip_rows = PointRows(self, slice(-1, None))

    # ------------------------------------------------------------------
    def bending(self, x: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
        """(φ_v, φ_ψ) bending shapes at x, `order`-th derivative; φ_ψ empty for EB."""
        p = self.params
        n = p.modes
        if self.timoshenko:
            phv, php = modes.timoshenko_shapes(p.length, self.section, n, x, order)
        else:
            phv = modes.euler_bernoulli_shapes(x, p.length, n, order)
            php = np.zeros((np.size(x), 0))
        if p.basis == "eigen+static":
            sv, sp = self._static_residual_shapes(x, order)
            phv = np.hstack([phv, sv])
            php = np.hstack([php, sp]) if self.timoshenko else php
        if self.compliant_root:  # the rigid turn about the root: v = x q_r, ψ = q_r
            xr = np.asarray(x, dtype=float).reshape(-1, 1)
            rv = xr if order == 0 else (np.ones_like(xr) if order == 1 else np.zeros_like(xr))
            phv = np.hstack([phv, rv])
            if self.timoshenko:
                php = np.hstack([php, np.ones_like(xr) if order == 0 else np.zeros_like(xr)])
        return phv, php

    def _static_residual_shapes(self, x: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
        """Tip-force and tip-moment static shapes minus their projection on the eigenmodes.

        Projection in ∫ φ_v φ_v dx (the modes are orthogonal in it for EB, nearly so
        for Timoshenko), then scaled to ∫ φ² dx = L: only what the modes miss is added.
        """
        if not hasattr(self, "_static_coef"):
            p = self.params
            L = p.length
            xq, wq = gauss_legendre(64, 0.0, L)
            ev = self.bending_eigen(xq, 0)[0]
            sv = modes.static_shapes(xq, L, self.shear_flex)[0]
            gram = (ev * wq[:, None]).T @ ev
            proj = np.linalg.solve(gram, (ev * wq[:, None]).T @ sv)
            resid = sv - ev @ proj
            # moment shape minus its part along the force shape (Gram–Schmidt)
            c = (wq @ (resid[:, 0] * resid[:, 1])) / (wq @ resid[:, 0] ** 2)
            r = np.column_stack([resid[:, 0], resid[:, 1] - c * resid[:, 0]])
            scale = np.sqrt(L / (wq @ r**2))
            self._static_coef = (proj, c, scale)
        proj, c, scale = self._static_coef
        ev, ep = self.bending_eigen(x, order)
        sv, sp = modes.static_shapes(x, self.params.length, self.shear_flex, order)
        rv = sv - ev @ proj
        rp = sp - ep @ proj if self.timoshenko else np.zeros_like(sp)
        rv[:, 1] -= c * rv[:, 0]
        rp[:, 1] -= c * rp[:, 0]
        return rv * scale, rp * scale

    def bending_eigen(self, x: np.ndarray, order: int) -> tuple[np.ndarray, np.ndarray]:
        p = self.params
        if self.timoshenko:
            return modes.timoshenko_shapes(p.length, self.section, p.modes, x, order)
        ev = modes.euler_bernoulli_shapes(x, p.length, p.modes, order)
        # EB: ψ = v' (used only for the static projection); keep same shape
        return ev, modes.euler_bernoulli_shapes(x, p.length, p.modes, order + 1)

    def foreshortening_kernel(self, x: np.ndarray) -> np.ndarray:
        """H(x_k) = ∫₀^{x_k} φ_v'φ_v'ᵀ dη, shape (len(x), n_v, n_v), 1/m; h = ½ q_vᵀ H q_v."""
        x = np.atleast_1d(np.asarray(x, dtype=float))
        ng = self.n_gauss + 8
        pts = [gauss_legendre(ng, 0.0, xk) for xk in x]
        d = self.bending(np.concatenate([p[0] for p in pts]), 1)[0].reshape(x.size, ng, self.n_v)
        w = np.stack([p[1] for p in pts])
        return np.einsum("kgi,kg,kgj->kij", d, w, d)

    def deflection(self, e: np.ndarray, x: np.ndarray, stiffening: bool) -> tuple[np.ndarray, np.ndarray]:
        """(u, v) at x (m) for elastic coordinates e: axial and transverse displacement, m."""
        Ps = modes.stretch_shapes(x, self.params.length, self.n_s)
        Pv = self.bending(x, 0)[0]
        qs, qv = e[self.sl_s], e[self.sl_v]
        u = Ps @ qs
        if stiffening:
            u = u - 0.5 * np.einsum("kij,i,j->k", self.foreshortening_kernel(x), qv, qv)
        return u, Pv @ qv
