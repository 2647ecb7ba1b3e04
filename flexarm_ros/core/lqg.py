"""A model-based controller designed on the linear model: LQR state feedback on a reduced
modal model, with a Kalman current estimator fed by the joints and the tip deflections (LQG).

Design (all at the target configuration θ*, at rest):

1. Reduce: p = [θ (N), η (r)] with e = Φ η, Φ the r lowest *clamped-joint* bending modes of
   the elastic part (M_ee, K_ee), each scaled to 1 m of tip deflection (η in metres); M_r = Tᵀ M T, K_r, C_r likewise, T =
   blockdiag(I, Φ). The modes left out are far above the loop's bandwidth (their spill-over
   is checked in the closed loop, not assumed).
2. Discretise x = [p, ṗ] with a zero-order hold at the controller period dt (expm).
3. LQR (scipy.linalg.solve_discrete_are) with Bryson weights on outputs: joint error
   θ_max, tip deflection v_max, tip-deflection rate v̇_max (the vibration), torques τ_max.
4. Kalman current estimator (dual DARE) from y = [θ, θ̇, v_tip]: sensor noise σ_θ, σ_θ̇,
   σ_v; process noise an input-torque disturbance σ_τ on every joint and a small one on
   every mode. The simulator's sensors are exact; the noise levels are a design choice that
   sets the estimator's speed (and its tolerance of real sensors, see docs/control.md).

5. A move (:func:`plan_move`): the feed-forward torque u_ff(t), smooth (a sine series that
   starts and ends at zero) and of least Σ u̇², that brings the reduced model from rest at
   θ₀ to rest at θ* in exactly T seconds — every kept mode included, so the reference ends
   without vibration — and the state x_r(t) it produces. The loop tracks it; the LQR only
   corrects what the model did not predict.

Law, per sample k (the command answers the state it was computed from):
    x̂ₖ = x̂ₖ⁻ + L (yₖ − Cₘ x̂ₖ⁻),   τₖ = sat(u_ff,k − K (x̂ₖ − x_r,k)),   x̂ₖ₊₁⁻ = A_d x̂ₖ + B_d (τₖ − τ*)
with sat the actuator's clamp (the estimator must predict with the torque the arm gets).

scipy rather than python-control: the design needs expm and two DAREs, which scipy has;
python-control's lqr/dlqr call the same solver and would add a dependency for two lines.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh, expm, solve_discrete_are

from .chain import ChainModel
from .linear import first_order, operating_point, strain_energies


@dataclass(frozen=True)
class LQGWeights:
    """Bryson's rule: each output at its 'max' costs as much as each torque at its tau_max."""
    theta_max: float = 0.01        #: rad, joint error
    tip_max: float = 0.01          #: m, tip deflection v(L)
    tip_rate_max: float = 0.3      #: m/s, tip-deflection rate (what damps the vibration)
    tau_max: tuple = (20.0,)       #: N m, one per joint (one value: every joint)
    sigma_theta: float = 1e-5      #: rad, encoder noise assumed by the estimator
    sigma_theta_dot: float = 0.1   #: rad/s: large, the hub rate carries the unmodelled modes
    sigma_tip: float = 1e-5        #: m, tip-deflection sensor noise
    sigma_tau: float = 1.0         #: N m, input disturbance (process noise) per joint
    design_damping: float = 0.005  #: modal damping ratio the design assumes at least (the model may have less)
    sigma_state: float = 1e-4      #: m or rad per sample, process noise on every state (the model's own error)


@dataclass
class LQGDesign:
    dt: float                #: s, controller period
    target: np.ndarray       #: (N,) rad
    tau_ref: np.ndarray      #: (N,) N m, torques that hold the target (0 without gravity)
    T: np.ndarray            #: (n_dof, N + r) reduction e = Φ η
    mode_hz: np.ndarray      #: (r,) clamped-joint frequencies of the kept modes, Hz
    Ad: np.ndarray
    Bd: np.ndarray
    Cm: np.ndarray           #: (3N or 2N, 2(N + r)) measurement rows [θ, θ̇, v_tip]
    K: np.ndarray            #: (N, 2(N + r)) LQR gain
    L: np.ndarray            #: (2(N + r), n_meas) Kalman gain (current estimator)
    L_joints: np.ndarray     #: (2(N + r), 2N) the gain for a sample without tip measurements
    L_phase: list            #: tip_every > 1: the periodic Kalman gains, [0] at a tip sample, [k] k samples after
    use_tip: bool

    @property
    def closed_loop_poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.Ad - self.Bd @ self.K)



def dare(A, B, Q, R) -> np.ndarray:
    """The stabilising solution of the discrete algebraic Riccati equation (scipy's QZ method).

    scipy balances the pencil first; on some machines' LAPACK the balanced pencil of these lightly
    damped models fails to reorder ("too far from generalized Schur form": seen for the thin arm
    at 2 modes); unbalanced it solves to a residual of 1e-10. The residual is checked either way.
    """
    try:
        P = solve_discrete_are(A, B, Q, R)
    except ValueError:
        P = solve_discrete_are(A, B, Q, R, balanced=False)
    BtP = B.T @ P
    res = A.T @ P @ A - P - (A.T @ P @ B) @ np.linalg.solve(R + BtP @ B, BtP @ A) + Q
    if not np.abs(res).max() <= 1e-6 * max(1.0, np.abs(P).max()):
        raise ValueError(f"the Riccati equation did not solve (relative residual {np.abs(res).max() / np.abs(P).max():.1e})")
    return P


def design(model: ChainModel, target, dt: float, modes: int = 4, use_tip: bool = True,
           weights: LQGWeights = LQGWeights(), tip_every: int = 1) -> LQGDesign:
    """LQG design for `model` holding `target` (N,) rad, sampled every dt s, keeping `modes` bending modes.

    tip_every: the tip deflections arrive every tip_every-th sample (sensor_rate = publish_rate/tip_every);
    the estimator then uses the periodic steady-state Kalman gains of that schedule (switching between
    two steady-state gains instead can be unstable: measured, a divergence at 100 Hz tips).
    """
    if isinstance(tip_every, bool) or not isinstance(tip_every, int) or tip_every < 1:
        raise ValueError(f"tip_every: must be an integer >= 1, got {tip_every!r}")
    lay = model.layout
    N, n = lay.n_joints, model.n_dof
    if not dt > 0:
        raise ValueError(f"dt: must be > 0 s, got {dt}")
    tau_max = np.broadcast_to(np.asarray(weights.tau_max, dtype=float), (N,)) if len(weights.tau_max) in (1, N) \
        else None
    if tau_max is None or not np.all(tau_max > 0):
        raise ValueError(f"tau_max: need {N} positive values (one per joint) or one, got {list(weights.tau_max)}")
    pt = operating_point(model, target)
    M, _ = model.dynamics(pt.Q, pt.Qd)
    el = lay.elastic
    w2, Phi = eigh(model.K[el, el], M[el, el])
    # bending modes only: the axial ones are kHz and hardly excited by joint torques in the plane
    bending = []
    for k in range(w2.size):
        e = np.zeros(n)
        e[el] = Phi[:, k]
        axial, flexural = strain_energies(model, e)
        if axial < flexural:
            bending.append(k)
        if len(bending) == modes:
            break
    Phi = Phi[:, bending]
    # η in metres of tip deflection (the largest over the links): every state of the reduced model is then
    # rad or m of similar size, which keeps both Riccati equations well conditioned
    tip_of = np.abs(model.tip_deflection_rows[:, el] @ Phi).max(axis=0)
    Phi = Phi / np.where(tip_of > 0, tip_of, 1.0)
    T = np.zeros((n, N + len(bending)))
    T[:N, :N] = np.eye(N)
    T[el, N:] = Phi
    Mr, Kr, Cr = T.T @ M @ T, T.T @ model.K @ T, T.T @ model.C @ T
    m = N + len(bending)
    # a design floor on the modal damping: an undamped model puts the Riccati equations' eigenvalues on
    # the unit circle (ill-conditioned); real links are never undamped
    mk = np.diag(Mr)[N:]
    zeta_now = np.diag(Cr)[N:] / (2.0 * np.sqrt(w2[bending]) * mk)
    Cr[N:, N:] += np.diag(2.0 * np.maximum(0.0, weights.design_damping - zeta_now) * np.sqrt(w2[bending]) * mk)
    Ad, Bd = zoh(*first_order(Mr, Kr, Cr, T.T @ model.B), dt)

    tipT = model.tip_deflection_rows @ T        # (N, m)
    zero = np.zeros((N, m))
    theta_rows, rate_rows = np.hstack([np.eye(N, m), zero]), np.hstack([zero, np.eye(N, m)])
    tip_rows, tip_rate_rows = np.hstack([tipT, zero]), np.hstack([zero, tipT])
    Cm = np.vstack([theta_rows, rate_rows] + ([tip_rows] if use_tip else []))

    w = weights
    omega2 = w2[bending]
    # Bryson weights on outputs: joint error, tip deflection and tip-deflection rate (the vibration)
    Cy = np.vstack([theta_rows, tip_rows, tip_rate_rows])
    qy = np.concatenate([np.full(N, 1 / w.theta_max**2), np.full(N, 1 / w.tip_max**2),
                         np.full(N, 1 / w.tip_rate_max**2)])
    Qx = Cy.T @ (qy[:, None] * Cy)
    Qx += 1e-9 * np.abs(Qx).max() * np.eye(2 * m)  # positive definite: every state weighs a little
    R = np.diag(1.0 / tau_max**2)
    P = dare(Ad, Bd, Qx, R)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)

    Wn = Bd @ Bd.T * w.sigma_tau**2 + np.eye(2 * m) * w.sigma_state**2
    sig = [w.sigma_theta] * N + [w.sigma_theta_dot] * N + ([w.sigma_tip] * N if use_tip else [])
    V = np.diag(np.square(sig))
    S = dare(Ad.T, Cm.T, Wn, V)
    L = S @ Cm.T @ np.linalg.inv(Cm @ S @ Cm.T + V)
    Cj, Vj = Cm[: 2 * N], V[: 2 * N, : 2 * N]
    Sj = dare(Ad.T, Cj.T, Wn, Vj)
    L_joints = Sj @ Cj.T @ np.linalg.inv(Cj @ Sj @ Cj.T + Vj)
    L_phase = [L]
    if use_tip and tip_every > 1:  # the Riccati recursion over the schedule, run to its periodic limit
        P = Sj
        for _ in range(2000):
            gains = []
            for k in range(tip_every):
                C, Vk = (Cm, V) if k == 0 else (Cj, Vj)
                G = P @ C.T @ np.linalg.inv(C @ P @ C.T + Vk)
                gains.append(G)
                P = Ad @ (P - G @ C @ P) @ Ad.T + Wn
                P = 0.5 * (P + P.T)
            if len(L_phase) == tip_every and max(np.abs(g - h).max() for g, h in zip(gains, L_phase)) < 1e-12:
                break
            L_phase = gains
    return LQGDesign(dt, np.asarray(target, dtype=float), pt.tau, T, np.sqrt(omega2) / (2 * np.pi),
                     Ad, Bd, Cm, K, L, L_joints, L_phase, use_tip)


class LQGController:
    """The design's control law, one call per sample (plain numpy; the ROS node wraps it)."""

    def __init__(self, d: LQGDesign, effort_limit=None, move_time: float = 0.0):
        """effort_limit (N,), N m: the actuator clamp (0 or None: none); the estimator predicts with the
        clamped torque, as the arm receives it. move_time > 0, s: track a planned move (plan_move) from
        the first measured θ to the target in that time instead of a step."""
        self.d = d
        self.move_time = float(move_time)
        lim = np.zeros(d.target.size) if effort_limit is None else np.asarray(effort_limit, dtype=float)
        self.limit = np.where(lim > 0, lim, np.inf)
        m = d.T.shape[1]
        self.x_ref = np.zeros(2 * m)
        self.x_ref[: d.target.size] = d.target
        self.reset()

    def reset(self, theta=None) -> None:
        """Start the estimate at rest at `theta` (rad; None: the target), undeformed."""
        self.x_pred = self.x_ref.copy()
        if theta is not None:
            self.x_pred[: len(theta)] = theta
        self.started = theta is not None
        self.theta_start = None if theta is None else np.array(theta, dtype=float)
        self.t_start = None
        self.plan = None
        self.since_tip = 10**9  #: samples since the last tip measurement

    def reference(self, t: float):
        """(x_r, u_ff): the reference state and feed-forward torque at t, s (after the move: the target)."""
        if self.plan is None or self.t_start is None:
            return self.x_ref, self.d.tau_ref
        k = int(round((t - self.t_start) / self.d.dt))
        if k >= self.plan.u.shape[0] or k < 0:
            return self.x_ref, self.d.tau_ref
        return self.plan.x[k], self.plan.u[k]

    def __call__(self, theta, theta_dot, tip=None, t: float = 0.0) -> np.ndarray:
        """τ (N,), N m, for the measurement at sample time t, s: θ, θ̇ (N,), and v_tip (N,) m or None when
        this sample has no tip measurement (the estimator then corrects with the joints alone)."""
        d = self.d
        if not self.started:
            self.reset(theta)
        if self.t_start is None:
            self.t_start = t
            if self.move_time > 0:
                self.plan = plan_move(d, self.theta_start, self.move_time)
        if d.use_tip and tip is not None:
            self.since_tip = 0
            y = np.concatenate([theta, theta_dot, tip])
            x = self.x_pred + d.L_phase[0] @ (y - d.Cm @ self.x_pred)
        else:  # a sample without tip measurements (sensor_rate below the loop rate): joints only
            self.since_tip += 1
            gain = d.L_phase[self.since_tip] if self.since_tip < len(d.L_phase) else d.L_joints
            y = np.concatenate([theta, theta_dot])
            x = self.x_pred + gain @ (y - d.Cm[: y.size] @ self.x_pred)
        x_r, tau_ff = self.reference(t)
        tau = np.clip(tau_ff - d.K @ (x - x_r), -self.limit, self.limit)
        self.x_pred = self.x_ref + d.Ad @ (x - self.x_ref) + d.Bd @ (tau - d.tau_ref)
        return tau


def zoh(A: np.ndarray, B: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """(A_d, B_d) of ẋ = Ax + Bu with u held over each period dt, s (one expm of the augmented matrix)."""
    n, k = B.shape
    E = expm(np.block([[A, B], [np.zeros((k, n + k))]]) * dt)
    return E[:n, :n], E[:n, n:]


@dataclass
class Move:
    u: np.ndarray   #: (K, N) N m, feed-forward torque per sample
    x: np.ndarray   #: (K, 2(N + r)) reference state per sample (reduced coordinates)


def plan_move(d: LQGDesign, theta_start, duration: float, n_basis: int = 16) -> Move:
    """The smooth feed-forward that takes the design's reduced model from rest at θ_start to rest at the target.

    u_j(t) = τ*_j + Σ_i c_ij sin(iπt/T) (zero at both ends), c of least Σ u̇² subject to
    x(T) = x* exactly (a KKT system; n_basis ≥ the reduced model's order per joint).
    """
    N = d.target.size
    n = d.Ad.shape[0]
    K = int(round(duration / d.dt))
    if K < 2:
        raise ValueError(f"move_time: must be at least 2 controller periods, got {duration} s")
    n_basis = max(n_basis, n)
    t = np.arange(K) * d.dt
    phi = np.sin(np.outer(t, np.arange(1, n_basis + 1)) * np.pi / (K * d.dt))       # (K, n_basis)
    dphi = np.diff(phi, axis=0, prepend=0.0)
    # final state x_K = Ad^K x0 + Σ_k Ad^(K−1−k) Bd u_k: the impulse responses once, backwards
    imp = np.zeros((K, n, N))  # zeros, not empty: a fill that went wrong reads as no response, not as old memory
    M = d.Bd.copy()
    for k in range(K - 1, -1, -1):
        imp[k] = M
        M = d.Ad @ M
    AdK = np.linalg.matrix_power(d.Ad, K)
    G = np.einsum("knj,ki->nji", imp, phi).reshape(n, N * n_basis)
    x0 = np.zeros(n)
    x0[:N] = np.asarray(theta_start, dtype=float) - d.target  # deviations from the target at rest
    rhs = -AdK @ x0
    H = np.kron(np.eye(N), dphi.T @ dphi)
    H += 1e-12 * np.trace(H) / H.shape[0] * np.eye(H.shape[0])
    kkt = np.block([[H, G.T], [G, np.zeros((n, n))]])
    sol = np.linalg.lstsq(kkt, np.concatenate([np.zeros(N * n_basis), rhs]), rcond=None)[0]
    c = sol[: N * n_basis].reshape(N, n_basis)
    du = phi @ c.T                                                                   # (K, N)
    xs = np.empty((K, n))
    x = x0.copy()
    x_ref = np.zeros(n)
    x_ref[:N] = d.target
    for k in range(K):
        xs[k] = x + x_ref
        x = d.Ad @ x + d.Bd @ du[k]
    return Move(u=d.tau_ref + du, x=xs)


def closed_loop_with(d: LQGDesign, lin) -> np.ndarray:
    """Eigenvalues (z-plane) of the design's LQG law closed around a full linear model of the arm.

    lin: core.linear.LinearModel of the plant (every mode the simulator has, not only the kept
    ones), zero-order held at d.dt. All |z| < 1 means no spill-over instability from the modes
    the design left out or from a plant that differs from the design model.
    """
    N = d.target.size
    if lin.B.shape[1] != N:
        raise ValueError("lin: needs the joints free (hold_joints=False) and one input per joint")
    Ap, Bp = zoh(lin.A, lin.B, d.dt)
    names = lin.output_names
    pos = [k for k, s in enumerate(names) if s.endswith(".position")]
    vel = [k for k, s in enumerate(names) if s.endswith(".velocity")]
    tip = [k for k, s in enumerate(names) if s.endswith(".tip_deflection")]
    Cp = lin.C[pos + vel + (tip if d.use_tip else [])]
    nc = d.Ad.shape[0]
    G = np.eye(nc) - d.L @ d.Cm        # x̂ = G x̂⁻ + L y
    F = d.Ad - d.Bd @ d.K              # x̂⁻' = F x̂  (deviations; u = −K x̂)
    return np.linalg.eigvals(np.block([[Ap - Bp @ d.K @ d.L @ Cp, -Bp @ d.K @ G],
                                       [F @ d.L @ Cp, F @ G]]))
