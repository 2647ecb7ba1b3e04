"""A model-based controller designed on the linear model: LQR state feedback on a reduced
modal model, with a Kalman current estimator fed by the joints and the tip deflections (LQG).

Design (all at the target configuration θ*, at rest):

1. Reduce: p = [θ (N), η (r)] with e = Φ η, Φ the r lowest *clamped-joint* bending modes of
   the elastic part (M_ee, K_ee), mass-normalised; M_r = Tᵀ M T, K_r, C_r likewise, T =
   blockdiag(I, Φ). The modes left out are far above the loop's bandwidth (their spill-over
   is checked in the closed loop, not assumed).
2. Discretise x = [p, ṗ] with a zero-order hold at the controller period dt (expm).
3. LQR (scipy.linalg.solve_discrete_are) with Bryson weights: joint error θ_max, modal
   energy ½(η̇² + ω²η²) weighted so that a modal tip deflection v_max costs as much as
   θ_max, joint rates free, torques τ_max.
4. Kalman current estimator (dual DARE) from y = [θ, θ̇, v_tip]: sensor noise σ_θ, σ_θ̇,
   σ_v; process noise an input-torque disturbance σ_τ on every joint and a small one on
   every mode. The simulator's sensors are exact; the noise levels are a design choice that
   sets the estimator's speed (and its tolerance of real sensors, see docs/control.md).

Law, per sample k (the command answers the state it was computed from):
    x̂ₖ = x̂ₖ⁻ + L (yₖ − Cₘ x̂ₖ⁻),   τₖ = sat(τ* − K (x̂ₖ − x*)),   x̂ₖ₊₁⁻ = A_d x̂ₖ + B_d (τₖ − τ*)
with sat the actuator's clamp (the estimator must predict with the torque the arm gets).

scipy rather than python-control: the design needs expm and two DAREs, which scipy has;
python-control's lqr/dlqr call the same solver and would add a dependency for two lines.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import eigh, expm, solve_discrete_are

from .chain import ChainModel
from .linear import operating_point


@dataclass(frozen=True)
class LQGWeights:
    theta_max: float = 0.01        #: rad, joint error that costs as much as …
    tip_max: float = 1e-3          #: m, … a modal tip deflection of this size …
    tau_max: tuple = (50.0, 5.0)   #: N m, … and these torques (one per joint)
    sigma_theta: float = 1e-5      #: rad, encoder noise assumed by the estimator
    sigma_theta_dot: float = 1e-3  #: rad/s
    sigma_tip: float = 1e-5        #: m, tip-deflection sensor noise
    sigma_tau: float = 1.0         #: N m, input disturbance (process noise) per joint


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
    use_tip: bool
    M_rigid: np.ndarray      #: (N, N) joint-space inertia at the target, kg m² (feed-forward of a move)

    @property
    def closed_loop_poles(self) -> np.ndarray:
        return np.linalg.eigvals(self.Ad - self.Bd @ self.K)


def design(model: ChainModel, target, dt: float, modes: int = 2, use_tip: bool = True,
           weights: LQGWeights = LQGWeights()) -> LQGDesign:
    """LQG design for `model` holding `target` (N,) rad, sampled every dt s, keeping `modes` bending modes."""
    lay = model.layout
    N, n = lay.n_joints, model.n_dof
    if not dt > 0:
        raise ValueError(f"dt: must be > 0 s, got {dt}")
    if len(weights.tau_max) != N:
        raise ValueError(f"tau_max: need {N} values (one per joint), got {len(weights.tau_max)}")
    pt = operating_point(model, target)
    M, _ = model.dynamics(pt.Q, pt.Qd)
    el = lay.elastic
    w2, Phi = eigh(model.K[el, el], M[el, el])
    # bending modes only: the axial ones are kHz and hardly excited by joint torques in the plane
    bending = []
    for k in range(w2.size):
        e = np.zeros(n)
        e[el] = Phi[:, k]
        ax = sum(e[lay.link(i)][lk.sl_s] @ lk.K[lk.sl_s, lk.sl_s] @ e[lay.link(i)][lk.sl_s]
                 for i, lk in enumerate(model.links))
        if ax < 0.5 * w2[k]:
            bending.append(k)
        if len(bending) == modes:
            break
    Phi = Phi[:, bending]
    T = np.zeros((n, N + len(bending)))
    T[:N, :N] = np.eye(N)
    T[el, N:] = Phi
    Mr, Kr, Cr = T.T @ M @ T, T.T @ model.K @ T, T.T @ model.C @ T
    m = N + len(bending)
    A = np.zeros((2 * m, 2 * m))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -np.linalg.solve(Mr, Kr)
    A[m:, m:] = -np.linalg.solve(Mr, Cr)
    B = np.zeros((2 * m, N))
    B[m:] = np.linalg.solve(Mr, T.T @ model.B)
    E = expm(np.block([[A, B], [np.zeros((N, 2 * m + N))]]) * dt)
    Ad, Bd = E[:2 * m, :2 * m], E[:2 * m, 2 * m:]

    tipT = model.tip_deflection_rows @ T        # (N, m)
    rows = [np.hstack([np.eye(N, m), np.zeros((N, m))]), np.hstack([np.zeros((N, m)), np.eye(N, m)])]
    if use_tip:
        rows.append(np.hstack([tipT, np.zeros((N, m))]))
    Cm = np.vstack(rows)

    w = weights
    omega2 = w2[bending]
    tip_per_eta = np.abs(tipT[:, N:]).max(axis=0)  # m of tip deflection per unit η
    Qx = np.zeros((2 * m, 2 * m))
    Qx[:N, :N] = np.eye(N) / w.theta_max**2
    eta_w = tip_per_eta**2 / w.tip_max**2      # cost of η through its tip deflection …
    Qx[N:m, N:m] = np.diag(eta_w)
    Qx[m + N:, m + N:] = np.diag(eta_w / omega2)  # … and the same modal energy as velocity
    R = np.diag(1.0 / np.asarray(w.tau_max, dtype=float) ** 2)
    P = solve_discrete_are(Ad, Bd, Qx, R)
    K = np.linalg.solve(R + Bd.T @ P @ Bd, Bd.T @ P @ Ad)

    Wn = Bd @ Bd.T * w.sigma_tau**2 + np.eye(2 * m) * 1e-12
    sig = [w.sigma_theta] * N + [w.sigma_theta_dot] * N + ([w.sigma_tip] * N if use_tip else [])
    V = np.diag(np.square(sig))
    S = solve_discrete_are(Ad.T, Cm.T, Wn, V)
    L = S @ Cm.T @ np.linalg.inv(Cm @ S @ Cm.T + V)
    return LQGDesign(dt, np.asarray(target, dtype=float), pt.tau, T, np.sqrt(omega2) / (2 * np.pi),
                     Ad, Bd, Cm, K, L, use_tip, M[:N, :N].copy())


class LQGController:
    """The design's control law, one call per sample (plain numpy; the ROS node wraps it)."""

    def __init__(self, d: LQGDesign, effort_limit=None, move_time: float = 0.0):
        """effort_limit (N,), N m: the actuator clamp (0 or None: none); the estimator predicts with the
        clamped torque, as the arm receives it. move_time > 0, s: track a minimum-jerk move from the
        first measured θ to the target over that time (with its rigid feed-forward) instead of a step."""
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

    def reference(self, t: float):
        """(x_r, τ_ff): the reference state and its rigid feed-forward torque at t, s (see move_time)."""
        N = self.d.target.size
        m = self.d.T.shape[1]
        T = self.move_time
        if T <= 0 or self.t_start is None:
            return self.x_ref, self.d.tau_ref
        s, sd, sdd = min_jerk((t - self.t_start) / T)
        move = self.d.target - self.theta_start
        x = self.x_ref.copy()
        x[:N] = self.theta_start + s * move
        x[m:m + N] = sd / T * move
        return x, self.d.tau_ref + self.d.M_rigid @ (sdd / T**2 * move)

    def __call__(self, theta, theta_dot, tip=None, t: float = 0.0) -> np.ndarray:
        """τ (N,), N m, for the measurement at this sample (t, s): θ, θ̇ (N,) and v_tip (N,) m if designed with it."""
        d = self.d
        if not self.started:
            self.reset(theta)
        if self.t_start is None:
            self.t_start = t
        y = np.concatenate([theta, theta_dot] + ([tip] if d.use_tip else []))
        x = self.x_pred + d.L @ (y - d.Cm @ self.x_pred)
        x_r, tau_ff = self.reference(t)
        tau = np.clip(tau_ff - d.K @ (x - x_r), -self.limit, self.limit)
        self.x_pred = self.x_ref + d.Ad @ (x - self.x_ref) + d.Bd @ (tau - d.tau_ref)
        return tau


def min_jerk(s: float) -> tuple[float, float, float]:
    """Minimum-jerk profile 10s³ − 15s⁴ + 6s⁵ on s ∈ [0, 1] (clamped) and its first two s-derivatives."""
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    return (s**3 * (10 - 15 * s + 6 * s * s), 30 * s * s * (1 - s) ** 2, 60 * s * (1 - s) * (1 - 2 * s))
