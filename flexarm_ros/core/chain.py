"""The planar flexible chain: constant model, state layout, equations of motion.

Generalised coordinates Q = [θ_1 … θ_N, e_1, …, e_N] (rad, then m), where
θ_i is joint i's angle (link i relative to the tip section of link i−1) and
e_i the elastic coordinates of link i (see link.py). Frames::

    Y                                     link 2 frame, at the deformed tip
    ^                               x_2  /  of link 1, turned by
    |                             ^     /   λ_2 = θ_2 + ζ_1 from frame 1
    |                 ______...--/-----
    |          ..--'' link 1     O_2
    |   ..--'' (deformed)
    O_1 -----------------> X       α_1 = θ_1,  α_{i+1} = α_i + θ_{i+1} + ζ_i

Every absolute frame angle α_i is linear in Q (α_i = a_i · Q), so the
kinetic energy is T = ½ Q̇ᵀ M(Q) Q̇ with M assembled from the partial
velocities J_k = ∂ṙ_k/∂Q̇ of mass points k, and Lagrange's equations read

    M(Q) Q̈ + h(Q, Q̇) = B τ,    h = Σ m_k J_kᵀ (a_k,vp − g) + K Q + C Q̇,

with a_k,vp the velocity-product part of each point's acceleration (Kane's
form of Lagrange's equations) and B τ the joint torques on the θ rows. The
strain energy is exactly quadratic (½ QᵀKQ); all nonlinearity sits in the
kinematics, so energy and base angular momentum are first integrals.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .config import ChainParams
from .link import LinkModel


@dataclass(frozen=True)
class StateLayout:
    """Named slices of Q (and of the state y = [Q, Q̇])."""

    n_joints: int
    n_dof: int
    link_offsets: tuple[int, ...]  #: start of e_i in Q
    link_sizes: tuple[int, ...]

    @property
    def theta(self) -> slice:
        return slice(0, self.n_joints)

    @property
    def elastic(self) -> slice:
        return slice(self.n_joints, self.n_dof)

    def link(self, i: int) -> slice:
        return slice(self.link_offsets[i], self.link_offsets[i] + self.link_sizes[i])

    def split(self, y: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(Q, Q̇) views of a state vector y of length 2·n_dof."""
        return y[: self.n_dof], y[self.n_dof:]


@dataclass
class Outputs:
    """What sensors would read at one instant (all SI; link quantities per link, in its body frame)."""

    t: float
    theta: np.ndarray         #: (N,) rad
    theta_dot: np.ndarray     #: (N,) rad/s
    tip_u: np.ndarray         #: (N,) m, axial tip displacement u(L)
    tip_v: np.ndarray         #: (N,) m, transverse tip deflection v(L)
    tip_slope: np.ndarray     #: (N,) rad, ζ
    root_moment: np.ndarray   #: (N,) N m, bending moment at the root (EI v'' or EI ψ')
    root_shear: np.ndarray    #: (N,) N, shear force at the root
    tip_position: np.ndarray  #: (2,) m, end effector in the world frame
    tip_angle: float          #: rad, end-effector section angle in the world frame
    tip_acceleration: np.ndarray  #: (2,) m/s², world frame (if Q̈ was given)
    energy: float             #: J, T + U (+ gravity potential)


class ChainModel:
    """Constant data of the chain and its equations of motion.

    Build once (mode shapes, modal integrals and constant matrices are
    precomputed), then call :meth:`dynamics` per step; the model holds no
    time-varying state.
    """

    def __init__(self, params: ChainParams):
        self.params = params.validated()
        N = len(params.links)
        self.links = [LinkModel(lp, is_last=(i == N - 1), payload_mass=params.payload_mass)
                      for i, lp in enumerate(params.links)]
        sizes = tuple(lk.n_e for lk in self.links)
        offsets = tuple(int(N + sum(sizes[:i])) for i in range(N))
        self.layout = StateLayout(N, N + sum(sizes), offsets, sizes)
        nd = self.layout.n_dof
        self.n_dof = nd
        self.stiffening = params.stiffening
        self.gravity = params.gravity

        # α_i = a_i·Q: joint angles up to i, tip slopes of links before i
        self.alpha_rows = np.zeros((N, nd))
        self.slope_rows = np.zeros((N, nd))  # ζ_i = slope_rows[i]·Q
        for i, lk in enumerate(self.links):
            self.slope_rows[i, self.layout.link(i)] = lk.slope
            self.alpha_rows[i, : i + 1] = 1.0
            if i:
                self.alpha_rows[i] += self.slope_rows[:i].sum(axis=0)

        self.K = np.zeros((nd, nd))
        self.C = np.zeros((nd, nd))
        for i, lk in enumerate(self.links):
            sl = self.layout.link(i)
            self.K[sl, sl] = lk.K
            self.C[sl, sl] = lk.C
            self.C[i, i] = lk.params.joint_friction

        # rotary inertias turn with angular rates that are linear in Q̇ with
        # constant coefficients, so their mass matrix is constant
        self.M_rot = np.zeros((nd, nd))
        for i, lk in enumerate(self.links):
            a = self.alpha_rows[i]
            self.M_rot += lk.params.hub_inertia * np.outer(a, a)
            if lk.timoshenko and lk.rot_w.size:
                b = np.zeros((lk.n_gauss, nd))
                b[:, self.layout.link(i).start + lk.sl_psi.start:
                  self.layout.link(i).start + lk.sl_psi.stop] = lk.Phi_psi_g
                if lk.params.rotary_inertia == "complete":
                    b += a
                self.M_rot += (b * lk.rot_w[:, None]).T @ b
        tip_row = self.alpha_rows[-1] + self.slope_rows[-1]
        self.tip_angle_row = tip_row
        self.M_rot += params.payload_inertia * np.outer(tip_row, tip_row)

        self.B = np.zeros((nd, N))
        self.B[:N, :N] = np.eye(N)

    # ------------------------------------------------------------------
    def _sweep(self, Q: np.ndarray, Qd: np.ndarray, collect: bool = False):
        """Assemble M and h; optionally collect per-link kinematics for outputs."""
        nd = self.n_dof
        M = self.M_rot.copy()
        h = self.K @ Q + self.C @ Qd
        JOx = np.zeros(nd)
        JOy = np.zeros(nd)
        aOx = aOy = 0.0
        g = self.gravity
        stiff = self.stiffening
        per_link = []
        for i, lk in enumerate(self.links):
            o = self.layout.link_offsets[i]
            ss = slice(o + lk.sl_s.start, o + lk.sl_s.stop)
            sv = slice(o + lk.sl_v.start, o + lk.sl_v.stop)
            qs, qv, qsd, qvd = Q[ss], Q[sv], Qd[ss], Qd[sv]
            a_i = self.alpha_rows[i]
            alpha = a_i @ Q
            omega = a_i @ Qd
            v = lk.Phi_v @ qv
            vd = lk.Phi_v @ qvd
            X = lk.x + lk.Phi_s @ qs
            Xd = lk.Phi_s @ qsd
            if stiff:
                Hq = lk.H @ qv                    # (P, n_v): ∂h/∂q_v
                X -= 0.5 * (Hq @ qv)
                Xd -= Hq @ qvd
                hdd = (lk.H @ qvd) @ qvd          # velocity-product part of ḧ
            Jx = np.outer(-v, a_i)
            Jx += JOx
            Jx[:, ss] += lk.Phi_s
            Jy = np.outer(X, a_i)
            Jy += JOy
            Jy[:, sv] += lk.Phi_v
            # body-frame acceleration: a_O − ω²p + 2ω E ṗ + p̈_vp, minus gravity
            ax = aOx - omega**2 * X - 2.0 * omega * vd
            ay = aOy - omega**2 * v + 2.0 * omega * Xd
            if stiff:
                Jx[:, sv] -= Hq
                ax -= hdd
            m = lk.m
            Jxm = Jx * m[:, None]
            Jym = Jy * m[:, None]
            M += Jxm.T @ Jx + Jym.T @ Jy
            if g:  # generalised gravity force Σ m Jᵀ g_body, g_body = Rᵀ(α)[0, −g]
                h += Jxm.T @ (ax + g * np.sin(alpha)) + Jym.T @ (ay + g * np.cos(alpha))
            else:
                h += Jxm.T @ ax + Jym.T @ ay
            if collect:
                per_link.append(dict(alpha=alpha, X=X, v=v, JLx=Jx[-1].copy(), JLy=Jy[-1].copy(),
                                     aLx=ax[-1], aLy=ay[-1]))
            if i + 1 < len(self.links):
                lam = Q[i + 1] + lk.slope @ Q[o:o + lk.n_e]
                c, s = np.cos(lam), np.sin(lam)
                JOx, JOy = c * Jx[-1] + s * Jy[-1], c * Jy[-1] - s * Jx[-1]
                aOx, aOy = c * ax[-1] + s * ay[-1], c * ay[-1] - s * ax[-1]
        return M, h, per_link

    def dynamics(self, Q: np.ndarray, Qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M, h) with M(Q) Q̈ + h(Q, Q̇) = B τ.  M (n_dof, n_dof) SPD, h (n_dof,)."""
        M, h, _ = self._sweep(Q, Qd)
        return M, h

    def mass_matrix(self, Q: np.ndarray) -> np.ndarray:
        return self._sweep(Q, np.zeros_like(Q))[0]

    def forward(self, Q: np.ndarray, Qd: np.ndarray, tau: np.ndarray) -> np.ndarray:
        """Q̈ for joint torques τ (N,), N m."""
        M, h = self.dynamics(Q, Qd)
        return np.linalg.solve(M, self.B @ tau - h)

    def inverse(self, Q: np.ndarray, Qd: np.ndarray, theta_dd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Prescribed joint accelerations θ̈ → (ë, τ): elastic accelerations and the joint torques needed."""
        M, h = self.dynamics(Q, Qd)
        th, el = self.layout.theta, self.layout.elastic
        e_dd = np.linalg.solve(M[el, el], -h[el] - M[el, th] @ theta_dd)
        tau = M[th, th] @ theta_dd + M[th, el] @ e_dd + h[th]
        return e_dd, tau

    # ------------------------------------------------------------------
    def energy(self, Q: np.ndarray, Qd: np.ndarray) -> float:
        """T + U (+ gravity potential), J."""
        return self.outputs(0.0, Q, Qd).energy

    def base_angular_momentum(self, Q: np.ndarray, Qd: np.ndarray) -> float:
        """∂T/∂θ̇_1 = angular momentum about the base joint axis, kg m²/s.

        θ_1 turns the whole chain rigidly, so its conjugate momentum is the
        z angular momentum about O_1; it is conserved when no torque acts at
        joint 1 and gravity is off.
        """
        return float(self.mass_matrix(Q)[0] @ Qd)

    def outputs(self, t: float, Q: np.ndarray, Qd: np.ndarray, Qdd: np.ndarray | None = None) -> Outputs:
        M, h, per = self._sweep(Q, Qd, collect=True)
        N = self.layout.n_joints
        tip_u, tip_v, slope, mom, shear = (np.empty(N) for _ in range(5))
        O = np.zeros(2)
        pot = 0.0
        for i, (lk, d) in enumerate(zip(self.links, per)):
            e = Q[self.layout.link(i)]
            tip_u[i] = d["X"][-1] - lk.params.length
            tip_v[i] = d["v"][-1]
            slope[i] = lk.slope @ e
            mom[i] = lk.root_moment @ e
            shear[i] = lk.root_shear @ e
            ca, sa = np.cos(d["alpha"]), np.sin(d["alpha"])
            if self.gravity:
                y_world = O[1] + sa * d["X"] + ca * d["v"]
                pot += self.gravity * float(lk.m @ y_world)
            O = O + np.array([ca * d["X"][-1] - sa * d["v"][-1], sa * d["X"][-1] + ca * d["v"][-1]])
        last = per[-1]
        acc = np.full(2, np.nan)
        if Qdd is not None:
            ab = np.array([last["JLx"] @ Qdd + last["aLx"], last["JLy"] @ Qdd + last["aLy"]])
            ca, sa = np.cos(last["alpha"]), np.sin(last["alpha"])
            acc = np.array([ca * ab[0] - sa * ab[1], sa * ab[0] + ca * ab[1]])
        energy = 0.5 * Qd @ M @ Qd + 0.5 * Q @ self.K @ Q + pot
        return Outputs(t=t, theta=Q[:N].copy(), theta_dot=Qd[:N].copy(), tip_u=tip_u, tip_v=tip_v,
                       tip_slope=slope, root_moment=mom, root_shear=shear, tip_position=O,
                       tip_angle=float(self.tip_angle_row @ Q), tip_acceleration=acc, energy=float(energy))

    def centerline(self, Q: np.ndarray, points_per_link: int = 11) -> np.ndarray:
        """Deformed centre line in the world frame, shape (N·points_per_link, 2), m."""
        out = []
        O = np.zeros(2)
        for i, lk in enumerate(self.links):
            e = Q[self.layout.link(i)]
            x = np.linspace(0.0, lk.params.length, points_per_link)
            u, v = lk.deflection(e, x, self.stiffening)
            alpha = self.alpha_rows[i] @ Q
            ca, sa = np.cos(alpha), np.sin(alpha)
            X = x + u
            pts = O + np.column_stack([ca * X - sa * v, sa * X + ca * v])
            out.append(pts)
            O = pts[-1]
        return np.vstack(out)
