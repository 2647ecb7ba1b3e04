"""The linearised arm: state-space model and modal data about an operating point.

Operating points (no time-varying input needed to stay there):

- *at rest*: joint angles θ₀, Q̇ = 0, elastic coordinates e₀ the static
  deflection (e₀ = 0 without gravity), τ₀ the torques that hold it;
- *steady spin*: joint 1 turning at Ω (rad/s), the other joints at θ₀ and
  at rest relative to it, e₀ the centrifugal deflection, τ₀ the torques
  that keep it (friction at joint 1, the centrifugal load at the others).
  Rotation about the base axis leaves the dynamics unchanged (no gravity
  with a spin), so the linear model is time-invariant in θ₁.

With y = [Q, Q̇] (n_dof + n_dof) and u = τ (N), about (y₀, u₀), where
Q̈(y₀, u₀) = 0 makes the ∂M/∂Q term vanish::

    δẏ = A δy + B δu,   A = [[0, I], [−M⁻¹ ∂h/∂Q, −M⁻¹ ∂h/∂Q̇]],  B = [[0], [M⁻¹ B_τ]]
    δz = C δy (+ D δu, D = 0)

Jacobians: at rest without gravity ∂h/∂Q = K and ∂h/∂Q̇ = C exactly (the
velocity-product terms are quadratic in Q̇), so those are *analytic*; with
a spin or gravity they are central finite differences of the model's
h(Q, Q̇) (checked against the analytic ones at rest in the tests). Outputs
(δz, deviations from z₀): joint angles and rates, tip deflections v_i(L),
root bending moments (the strain gauges) are linear in y (analytic rows);
the end-effector position (world frame) is a finite difference.

``hold_joints`` clamps every joint at θ₀ (joint 1 still spinning at Ω):
the states are the elastic coordinates only and there is no input, as
when a lab test locks the hub.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import fsolve

from .chain import ChainModel


@dataclass(frozen=True)
class OperatingPoint:
    Q: np.ndarray      #: (n_dof,) generalised coordinates, rad / m
    Qd: np.ndarray     #: (n_dof,) rates
    tau: np.ndarray    #: (N,) N m, joint torques that keep it
    spin: float = 0.0  #: rad/s, joint 1


@dataclass
class Spectrum:
    """Flexible modes about an operating point, ascending in frequency."""
    frequencies_hz: np.ndarray   #: (m,) undamped natural frequencies |λ|/2π, Hz
    damping_ratio: np.ndarray    #: (m,) −Re λ / |λ|
    kind: list                   #: 'bending' or 'axial' (where most of the mode's strain energy is), or
                                 #: 'joint' (little strain: a joint swinging under centrifugal load in a spin)
    shapes: np.ndarray           #: (n_dof, m) real mode shapes on Q (δθ rows included), max |δv_tip| = 1
    rigid: int                   #: zero eigenvalues |λ| ≈ 0 of the rigid-body motion (two per free joint without
                                 #: friction: angle and rate; one with friction), not listed

    def as_dict(self) -> dict:
        return {"frequencies_hz": [float(f) for f in self.frequencies_hz],
                "damping_ratio": [float(z) for z in self.damping_ratio], "kind": list(self.kind),
                "rigid_modes": int(self.rigid)}


@dataclass
class LinearModel:
    """δẏ = A δy + B δu, δz = C δy + D δu about `point` (deviations; SI units, rad, m, N m)."""
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    state_names: list
    input_names: list
    output_names: list
    point: OperatingPoint
    z0: np.ndarray                       #: outputs at the operating point
    method: str                          #: 'analytic' or 'finite differences'
    hold_joints: bool = False
    model: ChainModel | None = field(default=None, repr=False)

    def statespace(self):
        """The model as a scipy.signal.StateSpace (continuous time)."""
        from scipy.signal import StateSpace

        return StateSpace(self.A, self.B, self.C, self.D)

    def arrays(self) -> dict:
        """Everything as plain arrays (what .npz and .mat files hold)."""
        return {"A": self.A, "B": self.B, "C": self.C, "D": self.D,
                "state_names": np.array(self.state_names, dtype=object),
                "input_names": np.array(self.input_names, dtype=object),
                "output_names": np.array(self.output_names, dtype=object),
                "Q0": self.point.Q, "Qd0": self.point.Qd, "tau0": self.point.tau, "spin": self.point.spin,
                "z0": self.z0, "method": self.method, "hold_joints": self.hold_joints}

    def save(self, path: str) -> None:
        """Write .npz (numpy) or .mat (scipy.io, MATLAB: load('model.mat'); ss(A, B, C, D))."""
        data = self.arrays()
        if str(path).endswith(".mat"):
            from scipy.io import savemat

            savemat(path, {k: (list(v) if k.endswith("_names") else v) for k, v in data.items()},
                    oned_as="column")
        elif str(path).endswith(".npz"):
            np.savez(path, **{k: (v.astype(str) if k.endswith("_names") else v) for k, v in data.items()})
        else:
            raise ValueError(f"out: must end in .npz or .mat, got {path!r}")

    def spectrum(self) -> Spectrum:
        return spectrum(self)


def first_order(M: np.ndarray, K: np.ndarray, C: np.ndarray, Bq: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(A, B) of M q̈ + C q̇ + K q = Bq u as x = [q, q̇]: A = [[0, I], [−M⁻¹K, −M⁻¹C]], B = [[0], [M⁻¹Bq]]."""
    m = M.shape[0]
    A = np.zeros((2 * m, 2 * m))
    A[:m, m:] = np.eye(m)
    A[m:, :m] = -np.linalg.solve(M, K)
    A[m:, m:] = -np.linalg.solve(M, C)
    B = np.zeros((2 * m, Bq.shape[1]))
    B[m:] = np.linalg.solve(M, Bq)
    return A, B


def strain_energies(model: ChainModel, Q: np.ndarray) -> tuple[float, float]:
    """(axial, bending) parts of Qᵀ K Q (J·2) for a shape on Q: stretch coordinates vs the rest.

    K has no stretch–bending coupling (config: the strain energy is exactly quadratic, per field),
    so the two add up to QᵀKQ; a mode is 'axial' when the first is the larger.
    """
    axial = bending = 0.0
    for i, lk in enumerate(model.links):
        e = Q[model.layout.link(i)]
        s, rest = lk.sl_s, slice(lk.n_s, lk.n_e)
        axial += e[s] @ lk.K[s, s] @ e[s]
        bending += e[rest] @ lk.K[rest, rest] @ e[rest]
    return float(axial), float(bending)


def _names(model: ChainModel, joint_names=None, link_names=None):
    N = model.layout.n_joints
    joints = list(joint_names or [f"joint{i + 1}" for i in range(N)])
    links = list(link_names or [f"link{i + 1}" for i in range(N)])
    if len(joints) != N or len(links) != N:
        raise ValueError(f"joint_names / link_names: need {N} each")
    q = [f"theta{i + 1}" for i in range(N)]
    for name, lk in zip(links, model.links):
        q += [f"{name}.q_s{k + 1}" for k in range(lk.n_s)] + [f"{name}.q_v{k + 1}" for k in range(lk.n_v)]
        if lk.timoshenko:
            q += [f"{name}.q_psi{k + 1}" for k in range(lk.n_v)]
    return joints, links, q


def operating_point(model: ChainModel, theta, spin: float = 0.0, hold_joints: bool = False) -> OperatingPoint:
    """The equilibrium at joint angles θ (N,), rad, with joint 1 spinning at `spin`, rad/s.

    Solves h_e(Q₀, Q̇₀) = 0 for the elastic coordinates (fsolve from e = 0) and
    returns the torques τ₀ = h_θ that keep the joints there.
    """
    lay = model.layout
    theta = np.asarray(theta, dtype=float)
    if theta.shape != (lay.n_joints,) or not np.all(np.isfinite(theta)):
        raise ValueError(f"theta: need {lay.n_joints} finite joint angles, got {theta.tolist()}")
    if not np.isfinite(spin):
        raise ValueError(f"spin: must be finite, got {spin}")
    if spin and model.gravity:
        raise ValueError("spin: a steady spin needs gravity 0 (under gravity a turning arm is not steady)")
    Q = np.zeros(model.n_dof)
    Q[lay.theta] = theta
    Qd = np.zeros(model.n_dof)
    Qd[0] = spin
    el = lay.elastic
    if spin or model.gravity:
        def residual(e):
            Q[el] = e
            return model.dynamics(Q, Qd)[1][el]

        scale = max(1.0, float(np.abs(model.K).max()))
        e, info, ok, msg = fsolve(lambda e: residual(e) / scale, np.zeros(lay.n_dof - lay.n_joints),
                                  xtol=1e-13, full_output=True)
        Q[el] = e
        if ok != 1 and np.abs(residual(e)).max() > 1e-9 * scale:
            raise ValueError(f"spin: no steady state found at {spin} rad/s ({msg.strip()}); above the "
                             "un-stiffened model's critical speed there is none")
    h = model.dynamics(Q, Qd)[1]
    return OperatingPoint(Q.copy(), Qd.copy(), h[lay.theta].copy(), float(spin))


def jacobians(model: ChainModel, point: OperatingPoint, method: str = "auto"):
    """(M, ∂h/∂Q, ∂h/∂Q̇, method) at `point`; method 'auto', 'analytic' or 'finite differences'."""
    if method == "auto":
        method = "analytic" if (point.spin == 0.0 and not model.gravity) else "finite differences"
    M, _ = model.dynamics(point.Q, point.Qd)
    if method == "analytic":
        if point.spin or model.gravity:
            raise ValueError("method: the analytic Jacobians hold at rest without gravity only")
        return M, model.K.copy(), model.C.copy(), method
    if method != "finite differences":
        raise ValueError(f"method: must be auto, analytic or finite differences, got {method!r}")
    n = model.n_dof
    dQ, dQd = np.zeros((n, n)), np.zeros((n, n))
    # coordinates are rad or m of small size: a fixed step near the cube root of ε keeps
    # the central difference's truncation (∝ eps²) and round-off (∝ 1/eps) both ≈ 1e-10 relative
    eps = 1e-6
    for j in range(n):
        d = np.zeros(n)
        d[j] = eps
        dQ[:, j] = (model.dynamics(point.Q + d, point.Qd)[1] - model.dynamics(point.Q - d, point.Qd)[1]) / (2 * eps)
        dQd[:, j] = (model.dynamics(point.Q, point.Qd + d)[1] - model.dynamics(point.Q, point.Qd - d)[1]) / (2 * eps)
    return M, dQ, dQd, method


def _output_rows(model: ChainModel, point: OperatingPoint, links, joints):
    """(C over y = [Q, Q̇], names, z0): analytic rows but the end-effector position."""
    lay = model.layout
    N, n = lay.n_joints, model.n_dof
    rows, names = [], []
    for i in range(N):
        r = np.zeros(2 * n)
        r[i] = 1.0
        rows.append(r)
        names.append(f"{joints[i]}.position")
    for i in range(N):
        r = np.zeros(2 * n)
        r[n + i] = 1.0
        rows.append(r)
        names.append(f"{joints[i]}.velocity")
    for i in range(N):
        r = np.zeros(2 * n)
        r[:n] = model.tip_deflection_rows[i]
        rows.append(r)
        names.append(f"{links[i]}.tip_deflection")
    for i, lk in enumerate(model.links):
        r = np.zeros(2 * n)
        r[lay.link(i)] = lk.root_moment
        rows.append(r)
        names.append(f"{links[i]}.root_moment")
    eps = 1e-7
    J = np.zeros((2, 2 * n))
    for j in range(n):
        d = np.zeros(n)
        d[j] = eps
        J[:, j] = (model.outputs(0.0, point.Q + d, point.Qd).tip_position
                   - model.outputs(0.0, point.Q - d, point.Qd).tip_position) / (2 * eps)
    rows += [J[0], J[1]]
    names += ["end_effector.x", "end_effector.y"]
    C = np.array(rows)
    y0 = np.concatenate([point.Q, point.Qd])
    z0 = C[:-2] @ y0
    z0 = np.concatenate([z0, model.outputs(0.0, point.Q, point.Qd).tip_position])
    return C, names, z0


def linearize(model: ChainModel, theta, spin: float = 0.0, hold_joints: bool = False, method: str = "auto",
              joint_names=None, link_names=None) -> LinearModel:
    """The linear model of `model` about θ (N,) rad (and joint-1 spin, rad/s); see the module docstring.

    States [Q, Q̇] named ``theta1 …, <link>.q_s1 …, <link>.q_v1 …`` (and their ``_dot``);
    inputs ``tau1 …``; outputs ``<joint>.position``, ``<joint>.velocity``, ``<link>.tip_deflection``
    (m), ``<link>.root_moment`` (N m), ``end_effector.x/y`` (m, world). hold_joints: elastic states
    only, no inputs.
    """
    joints, links, qnames = _names(model, joint_names, link_names)
    point = operating_point(model, theta, spin)
    M, Kq, Cq, method = jacobians(model, point, method)
    lay = model.layout
    n, N = model.n_dof, lay.n_joints
    C, onames, z0 = _output_rows(model, point, links, joints)
    keep = np.arange(n) if not hold_joints else np.arange(N, n)
    m = keep.size
    sub = np.ix_(keep, keep)
    A, B = first_order(M[sub], Kq[sub], Cq[sub], np.zeros((m, 0)) if hold_joints else model.B)
    inputs = [] if hold_joints else [f"tau{i + 1}" for i in range(N)]
    cols = np.concatenate([keep, n + keep])
    C = C[:, cols]
    names = [qnames[k] for k in keep]
    states = names + [s + "_dot" for s in names]
    return LinearModel(A, B, C, np.zeros((C.shape[0], B.shape[1])), states, inputs, onames, point, z0, method,
                       hold_joints, model)


def spectrum(lin: LinearModel, rigid_tol: float = 1e-6) -> Spectrum:
    """Flexible modes of a linear model: eigenvalues of A in complex pairs (and real ones but the rigid).

    A mode is rigid when |λ| < rigid_tol·max|λ| (rad/s, relative) and is not listed; a real,
    non-zero λ (an overdamped mode, joint friction on a free joint) is not listed either.
    """
    model = lin.model
    lam, V = np.linalg.eig(lin.A)
    big = np.abs(lam).max() if lam.size else 1.0
    rigid = int(np.sum(np.abs(lam) < rigid_tol * big))
    osc = np.flatnonzero(lam.imag > rigid_tol * big)
    osc = osc[np.argsort(np.abs(lam[osc]))]
    n, N = model.n_dof, model.layout.n_joints
    keep = np.arange(N, n) if lin.hold_joints else np.arange(n)
    m = keep.size  # the Q part of a state (drive states, with_drives, follow the Q̇ part)
    shapes = np.zeros((n, osc.size))
    kinds = []
    M = model.dynamics(lin.point.Q, lin.point.Qd)[0]
    for c, k in enumerate(osc):
        v = V[:m, k]
        v = v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))  # the real mode shape of a (lightly) damped mode
        shape = np.zeros(n)
        shape[keep] = v.real
        tipv = np.abs(model.tip_deflection_rows @ shape).max()
        shapes[:, c] = shape / (tipv if tipv > 0 else np.abs(shape).max())
        axial, bending = strain_energies(model, shape)
        # an elastic mode stores its energy as strain: sᵀKs ≈ ω² sᵀMs (equal without gyroscopic terms)
        kinetic = abs(lam[k]) ** 2 * (shape @ M @ shape)
        kinds.append("joint" if axial + bending < 0.1 * kinetic else "axial" if axial > bending else "bending")
    w = np.abs(lam[osc])
    zeta = -lam[osc].real / w
    zeta[np.abs(zeta) < 1e-12] = 0.0  # round-off of an undamped mode
    return Spectrum(w / (2 * np.pi), zeta, kinds, shapes, rigid)


def frequencies(model: ChainModel, theta, spin: float = 0.0, hold_joints: bool = False, drives=None,
                inputs: str = "torque") -> Spectrum:
    """Flexible modes at joint angles θ (rad), joint-1 spin (rad/s); hold_joints clamps every joint;
    drives (core.actuators.ActuatorParams) and inputs as :func:`with_drives` (None: ideal torque sources)."""
    lin = linearize(model, theta, spin, hold_joints)
    return spectrum(lin if drives is None else with_drives(lin, drives, inputs))


def with_drives(lin: LinearModel, drives, inputs: str = "torque") -> LinearModel:
    """The model with the joints' drives (core.actuators.ActuatorParams) in front of its torque inputs.

    inputs "torque": what ``~/effort_commands`` drives — the current-mode drive makes a motor joint's
    torque the commanded one (exact while the voltage stays inside its limit), so only the torque lag
    τ̇_L = ω_c (τ_cmd − τ_L) (ω_c = 2π·torque_bandwidth) is added, one state ``tau<i>_lag`` per lagged
    joint. inputs "voltage": what ``~/voltage_commands`` drives — a motor joint's input is its voltage
    (``volts<i>``) and its torque g (V − e θ̇) with g = η_g η_m K_g k_t / R_m (N m/V) and e = K_g k_m
    (V s/rad): the back-EMF damping g·e enters A; joints without a motor keep their torque input.
    Left out, being nonlinear: the voltage limit and Coulomb friction (the rotors' inertia is in the
    model already, ChainParams.rotors). Returns lin itself when there is nothing to add.
    """
    if inputs not in ("torque", "voltage"):
        raise ValueError(f"inputs: torque or voltage, got {inputs!r}")
    if lin.hold_joints or lin.B.shape[1] == 0:
        return lin
    from .actuators import Actuators

    N = lin.B.shape[1]
    act = Actuators(drives, dt=1e-3)  # the coefficients only (dt: unused here)
    motor = act.motor if inputs == "voltage" else np.zeros(N, dtype=bool)
    lagged = np.flatnonzero(act.lag)
    if not motor.any() and lagged.size == 0:
        return lin
    n2 = lin.A.shape[0]
    # the joint rates θ̇_i: the first N velocity states (joints come first in Q; not with hold_joints)
    half = n2 // 2
    theta_dot = np.zeros((N, n2))
    theta_dot[np.arange(N), half + np.arange(N)] = 1.0
    # drive torque d = G u − E y: G (N, N) per input, E (N, n2) the back-EMF rows
    G = np.diag(np.where(motor, act.gain, 1.0))
    E = (np.where(motor, act.gain * act.emf, 0.0)[:, None]) * theta_dot
    k = lagged.size
    A = np.zeros((n2 + k, n2 + k))
    B = np.zeros((n2 + k, N))
    direct = np.setdiff1d(np.arange(N), lagged)  # joints whose torque is the drive torque itself
    Bd = lin.B[:, direct]
    A[:n2, :n2] = lin.A - Bd @ E[direct]
    B[:n2, :] = Bd @ G[direct]
    if k:
        wc = 2 * np.pi * np.asarray(drives.torque_bandwidth, dtype=float)[lagged]
        A[:n2, n2:] = lin.B[:, lagged]                      # the lagged torque drives the arm
        A[n2:, n2:] = -np.diag(wc)
        A[n2:, :n2] = -wc[:, None] * E[lagged]               # τ̇_L = ω_c (G u − E y − τ_L)
        B[n2:, :] = wc[:, None] * G[lagged]
    C = np.hstack([lin.C, np.zeros((lin.C.shape[0], k))])
    names = [f"volts{i + 1}" if motor[i] else lin.input_names[i] for i in range(N)]
    states = lin.state_names + [f"{lin.input_names[i]}_lag" for i in lagged]
    return LinearModel(A, B, C, np.zeros((C.shape[0], N)), states, names, lin.output_names, lin.point, lin.z0,
                       lin.method, lin.hold_joints, lin.model)
