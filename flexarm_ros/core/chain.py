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

import math
from dataclasses import dataclass

import numpy as np

from . import kernel
from .config import ChainParams
from .link import LinkModel
from .modes import stretch_shapes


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
    root_axial: np.ndarray    #: (N,) N, axial force at the root (EA s'(0))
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

    compiled: use the numba kernel (kernel.py) for dynamics and outputs when
    it is available (None: when available; False: this module's numpy
    code, the reference the kernel is tested against).
    """

    def __init__(self, params: ChainParams, compiled: bool | None = None):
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
        for i, lk in enumerate(self.links):  # tip bodies turn with the tip section, α_i + ζ_i
            r = self.alpha_rows[i] + self.slope_rows[i]
            self.M_rot += lk.params.tip_inertia * np.outer(r, r)
        for i, (Jm, Kg) in enumerate(params.rotors):  # geared rotors: ω = ω_stator + K_g θ̇_i
            r = self.alpha_rows[i - 1] + self.slope_rows[i - 1] if i else np.zeros(nd)
            r = r.copy()
            r[i] += Kg
            self.M_rot += Jm * np.outer(r, r)
        tip_row = self.alpha_rows[-1] + self.slope_rows[-1]
        self.tip_angle_row = tip_row
        self.M_rot += params.payload_inertia * np.outer(tip_row, tip_row)

        # v_i(L) = tip_deflection_rows[i]·Q
        self.tip_deflection_rows = np.zeros((N, nd))
        for i, lk in enumerate(self.links):
            o = self.layout.link_offsets[i]
            self.tip_deflection_rows[i, o + lk.sl_v.start:o + lk.sl_v.stop] = lk.Phi_v[-1]
        self.link_lengths = np.array([lk.params.length for lk in self.links])

        self._centerline_cache: dict = {}
        self.B = np.zeros((nd, N))
        self.B[:N, :N] = np.eye(N)
        if compiled and not kernel.AVAILABLE:
            raise ValueError("compiled: numba is not installed (or FLEXARM_KERNEL=0)")
        self.compiled = kernel.AVAILABLE if compiled is None else bool(compiled)
        self.packed = kernel.PackedModel(self) if self.compiled else None
        lay = kernel.output_layout(N)
        self._out_slices = tuple(lay[k] for k in ("tip_u", "tip_v", "tip_slope", "root_axial", "root_moment",
                                                  "root_shear", "tip_position")) + (
            lay["tip_angle"].start, lay["tip_acceleration"])

    # ------------------------------------------------------------------
    def _sweep(self, Q: np.ndarray, Qd: np.ndarray, collect: bool = False, assemble: bool = True):
        """Assemble M and h over all mass points (assemble=False: only the tip rows, for outputs).

        Per link, in its body frame, with p = (X, v) = (x + u, v) and E the 90° turn:
        J_k = J_O + E p_k a_iᵀ + ∂ṗ_k/∂ė_i,   a_k,vp = a_O,vp − ω² p_k + 2ω E ṗ_k + (−ḣ_vp, 0).
        Rows [0:P] are x components, [P:2P] y components.
        """
        nd = self.n_dof
        M = self.M_rot.copy() if assemble else None
        h = self.K @ Q + self.C @ Qd if assemble else None
        JOx = np.zeros(nd)
        JOy = np.zeros(nd)
        aOx = aOy = 0.0
        g = self.gravity
        stiff = self.stiffening
        per_link = []
        QQ = np.empty((nd, 2))
        QQ[:, 0] = Q
        QQ[:, 1] = Qd
        for i, lk in enumerate(self.links):
            o = self.layout.link_offsets[i]
            pts = lk.all_rows if assemble else lk.tip_rows
            P = pts.P
            sv = slice(o + lk.sl_v.start, o + lk.sl_v.stop)
            esv = slice(o, o + lk.n_s + lk.n_v)
            a_i = self.alpha_rows[i]
            alpha = a_i @ Q
            omega = a_i @ Qd
            # [X − x; v] and their rates in one product: G (2P, n_s + n_v) @ [e, ė]
            E2 = QQ[esv]
            pv = pts.G @ E2
            if stiff:
                V2 = E2[lk.n_s:]
                HV = pts.H @ V2                      # (P, n_v, 2): H q_v, H q̇_v
                VHV = V2.T @ HV                      # (P, 2, 2): q_vᵀHq_v, q_vᵀHq̇_v, q̇_vᵀHq̇_v
                pv[:P, 0] -= 0.5 * VHV[:, 0, 0]
                pv[:P, 1] -= VHV[:, 0, 1]
            pv[:P, 0] += pts.x
            # J = J_O + (−v, X) a_iᵀ + shape part
            pE = np.empty(2 * P)
            np.negative(pv[P:, 0], out=pE[:P])
            pE[P:] = pv[:P, 0]
            J = pE[:, None] * a_i
            J[:P] += JOx
            J[P:] += JOy
            J[:, esv] += pts.G
            # acceleration (velocity-product part): a_O − ω²(X, v) + 2ω(−v̇, Ẋ)
            acc = pv[:, 0] * (-omega * omega)
            acc[:P] += aOx - 2.0 * omega * pv[P:, 1]
            acc[P:] += aOy + 2.0 * omega * pv[:P, 1]
            if stiff:
                J[:P, sv] -= HV[:, :, 0]
                acc[:P] -= VHV[:, 1, 1]
            if assemble:
                Jm = J * pts.m2[:, None]
                M += Jm.T @ J
                if g:  # generalised gravity force Σ m Jᵀ g_body, g_body = Rᵀ(α)[0, −g]
                    acc_g = acc.copy()
                    acc_g[:P] += g * np.sin(alpha)
                    acc_g[P:] += g * np.cos(alpha)
                    h += Jm.T @ acc_g
                else:
                    h += Jm.T @ acc
            if collect:
                per_link.append(dict(alpha=alpha, X=pv[:P, 0], v=pv[P:, 0], JLx=J[P - 1].copy(),
                                     JLy=J[2 * P - 1].copy(), aLx=acc[P - 1], aLy=acc[2 * P - 1]))
            if i + 1 < len(self.links):
                lam = Q[i + 1] + lk.slope @ Q[o:o + lk.n_e]
                c, s = np.cos(lam), np.sin(lam)
                JLx, JLy = J[P - 1], J[2 * P - 1]
                JOx, JOy = c * JLx + s * JLy, c * JLy - s * JLx
                aLx, aLy = acc[P - 1], acc[2 * P - 1]
                aOx, aOy = c * aLx + s * aLy, c * aLy - s * aLx
        return M, h, per_link

    def dynamics(self, Q: np.ndarray, Qd: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(M, h) with M(Q) Q̈ + h(Q, Q̇) = B τ.  M (n_dof, n_dof) SPD, h (n_dof,)."""
        if self.packed is not None:
            M = np.empty((self.n_dof, self.n_dof))
            h = np.empty(self.n_dof)
            kernel.dynamics(self.packed.f, self.packed.i, np.asarray(Q, dtype=float),
                            np.asarray(Qd, dtype=float), M, h)
            return M, h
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
        return self.outputs(0.0, Q, Qd, energy=True).energy

    def base_angular_momentum(self, Q: np.ndarray, Qd: np.ndarray) -> float:
        """∂T/∂θ̇_1 = angular momentum about the base joint axis, kg m²/s.

        θ_1 turns the whole chain rigidly, so its conjugate momentum is the
        z angular momentum about O_1; it is conserved when no torque acts at
        joint 1 and gravity is off.
        """
        return float(self.mass_matrix(Q)[0] @ Qd)

    def outputs(self, t: float, Q: np.ndarray, Qd: np.ndarray, Qdd: np.ndarray | None = None,
                energy: bool = False) -> Outputs:
        """Sensor values at (Q, Q̇) (and Q̈ for the tip acceleration); energy (costs one assembly) on request."""
        if self.packed is not None and not energy:
            buf = np.empty(self.packed.layout["size"])
            have = Qdd is not None
            kernel.outputs(self.packed.f, self.packed.i, np.asarray(Q, dtype=float), np.asarray(Qd, dtype=float),
                           np.asarray(Qdd if have else Qd, dtype=float), have, buf)
            return self.outputs_from_buffer(t, Q, Qd, buf)
        M, h, per = self._sweep(Q, Qd, collect=True, assemble=energy)
        N = self.layout.n_joints
        tip_u, tip_v, slope, axial, mom, shear = (np.empty(N) for _ in range(6))
        O = np.zeros(2)
        pot = 0.0
        for i, (lk, d) in enumerate(zip(self.links, per)):
            e = Q[self.layout.link(i)]
            tip_u[i] = d["X"][-1] - lk.params.length
            tip_v[i] = d["v"][-1]
            slope[i] = lk.slope @ e
            axial[i] = lk.root_axial @ e
            mom[i] = lk.root_moment @ e
            shear[i] = lk.root_shear @ e
            ca, sa = np.cos(d["alpha"]), np.sin(d["alpha"])
            if self.gravity and energy:  # all points are in d only when assembled
                y_world = O[1] + sa * d["X"] + ca * d["v"]
                pot += self.gravity * float(lk.m @ y_world)
            O = O + np.array([ca * d["X"][-1] - sa * d["v"][-1], sa * d["X"][-1] + ca * d["v"][-1]])
        last = per[-1]
        acc = np.full(2, np.nan)
        if Qdd is not None:
            ab = np.array([last["JLx"] @ Qdd + last["aLx"], last["JLy"] @ Qdd + last["aLy"]])
            ca, sa = np.cos(last["alpha"]), np.sin(last["alpha"])
            acc = np.array([ca * ab[0] - sa * ab[1], sa * ab[0] + ca * ab[1]])
        E = 0.5 * Qd @ M @ Qd + 0.5 * Q @ self.K @ Q + pot if energy else float("nan")
        return Outputs(t=t, theta=Q[:N].copy(), theta_dot=Qd[:N].copy(), tip_u=tip_u, tip_v=tip_v,
                       tip_slope=slope, root_axial=axial, root_moment=mom, root_shear=shear, tip_position=O,
                       tip_angle=float(self.tip_angle_row @ Q), tip_acceleration=acc, energy=float(E))

    def output_row(self, t: float, Q: np.ndarray, Qd: np.ndarray, Qdd: np.ndarray | None, tau: np.ndarray,
                   row: np.ndarray) -> np.ndarray:
        """The outputs at a state written into row (kernel.output_layout, as the compiled step writes them),
        with the joint torques tau (N,) N m; row."""
        o = self.outputs(t, Q, Qd, Qdd)
        s = self._out_slices
        row[:self.layout.n_joints] = tau
        for k, v in zip(s[:7], (o.tip_u, o.tip_v, o.tip_slope, o.root_axial, o.root_moment, o.root_shear,
                                o.tip_position)):
            row[k] = v
        row[s[7]], row[s[8]] = o.tip_angle, o.tip_acceleration
        return row

    def outputs_from_buffer(self, t: float, Q: np.ndarray, Qd: np.ndarray, buf: np.ndarray) -> Outputs:
        """Outputs over a kernel output vector (kernel.output_layout); the arrays are views of buf."""
        N = self.layout.n_joints
        s = self._out_slices
        return Outputs(t, Q[:N].copy(), Qd[:N].copy(), buf[s[0]], buf[s[1]], buf[s[2]], buf[s[3]], buf[s[4]],
                       buf[s[5]], buf[s[6]], float(buf[s[7]]), buf[s[8]], math.nan)

    def link_centerlines(self, Q: np.ndarray, points_per_link: int = 11) -> list[tuple[np.ndarray, np.ndarray]]:
        """Deformed centre line of every link in its own body frame: [(X, v)], each (points_per_link,), m.

        Sample points x = 0 … L equally spaced; the shapes there are computed once per
        points_per_link and cached (the node draws markers and the URDF segments at tens of Hz).
        """
        if points_per_link not in self._centerline_cache:
            rows = []
            for lk in self.links:
                x = np.linspace(0.0, lk.params.length, points_per_link)
                rows.append((x, stretch_shapes(x, lk.params.length, lk.n_s), lk.bending(x, 0)[0],
                             lk.foreshortening_kernel(x)))
            self._centerline_cache[points_per_link] = rows
        out = []
        for i, (lk, (x, Ps, Pv, H)) in enumerate(zip(self.links, self._centerline_cache[points_per_link])):
            e = Q[self.layout.link(i)]
            qv = e[lk.sl_v]
            u = Ps @ e[lk.sl_s]
            if self.stiffening:
                u = u - 0.5 * (H @ qv) @ qv
            out.append((x + u, Pv @ qv))
        return out

    def centerline(self, Q: np.ndarray, points_per_link: int = 11) -> np.ndarray:
        """Deformed centre line in the world frame, shape (N·points_per_link, 2), m."""
        out = []
        O = np.zeros(2)
        for i, (X, v) in enumerate(self.link_centerlines(Q, points_per_link)):
            alpha = self.alpha_rows[i] @ Q
            ca, sa = np.cos(alpha), np.sin(alpha)
            pts = O + np.column_stack([ca * X - sa * v, sa * X + ca * v])
            out.append(pts)
            O = pts[-1]
        return np.vstack(out)
