"""Time integration: a fixed-step implicit stepper for real time, and a reference.

Why implicit: the axial and shear modes are stiff (thin links ≈ 5e3 rad/s,
thick ≈ 1.5e5 rad/s) while the motion of interest is slow; explicit RK4 at a
control-rate step would be unstable. The fixed-step path is the
generalised-α method (Chung & Hulbert 1993, in the form of Arnold & Brüls
2007 for M(q)q̈ = f): second-order accurate, unconditionally stable for the
linear part, with high-frequency dissipation set by ρ∞ (1 → trapezoidal rule,
no dissipation; 0.8 default damps the unresolved axial/shear modes by 0.8 per
step while leaving the resolved ones alone). Each step solves the residual
with a simplified Newton method whose iteration matrix is
S = M(q) + c_v C + c_q K (the elastic stiffness is exact, constant; the
slowly varying inertia coupling is left out), so the cost per step is
bounded by `max_iterations` model evaluations.

The reference path integrates the same equations with scipy's adaptive
Radau solver at tight tolerances; tests and benchmarks measure the
fixed-step error against it.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np
from scipy.integrate import solve_ivp
from scipy.linalg import cho_factor, cho_solve

from . import kernel
from .chain import ChainModel


class SimulationFault(RuntimeError):
    """The state diverged or became non-finite; the stepper keeps the last valid state."""

    def __init__(self, kind: str, t: float, detail: str):
        super().__init__(f"{kind} at t = {t:.6g} s: {detail}")
        self.kind = kind
        self.t = t


#: a prescribed joint motion: t → (θ, θ̇, θ̈), each (N,)
Motion = Callable[[float], tuple[np.ndarray, np.ndarray, np.ndarray]]


def motion_table(motion: Motion, t: np.ndarray) -> np.ndarray:
    """(θ, θ̇, θ̈) of a motion at the instants t (k,) s: (k, 3, N); motion.table(t) when it has one."""
    table = getattr(motion, "table", None)
    if table is not None:
        return table(t)
    return np.array([np.stack(motion(float(tk))) for tk in t])


@dataclass
class StepState:
    """Mutable state of the stepper: t (s), Q, Q̇, Q̈ (n_dof,) and the α-method's pseudo-acceleration."""

    t: float
    Q: np.ndarray
    Qd: np.ndarray
    Qdd: np.ndarray
    a: np.ndarray
    tau: np.ndarray  #: joint torques of the last step (applied or, prescribed, required), N m


def divergence_check(model: ChainModel, Q: np.ndarray, Qd: np.ndarray, t: float, limit: float, theta_dot=None,
                     dt: float = 0.0) -> None:
    """Raise SimulationFault if the state is non-finite or a tip deflects more than limit·L (theta_dot, dt: the
    joint rates at the step's start and its size, for the fault's text)."""
    if not (math.isfinite(float(Q.sum())) and math.isfinite(float(Qd.sum()))):
        raise SimulationFault("non-finite state", t, "NaN or Inf in the generalised coordinates")
    ratio = np.abs(model.tip_deflection_rows @ Q) / model.link_lengths
    if ratio.max() > limit:
        i = int(ratio.argmax())
        raise SimulationFault("divergence", t, _divergence_detail(i, float(ratio[i]), limit, theta_dot, dt))


#: rad a joint may turn in one step before a divergence is put down to the step: measured on the thick
#: arm spun up to ~3 800 rad/s by a delayed, saturated PD (3.8 rad per 1 ms step), the step diverged at
#: dt = 1 ms and not at 0.25 ms, the spin itself the same at both (docs/operation.md)
TURN_PER_STEP = 0.5


def _divergence_detail(i: int, ratio: float, limit: float, theta_dot=None, dt: float = 0.0) -> str:
    """The fault text; theta_dot (N,) rad/s at the step's start and dt s say when the step was too coarse."""
    text = f"link {i + 1} tip deflection {ratio:.3g} × its length exceeds {limit:g}"
    if theta_dot is not None and dt > 0:
        rates = np.abs(np.asarray(theta_dot, dtype=float))
        j = int(rates.argmax())
        if rates[j] * dt > TURN_PER_STEP:
            return (f"{text}: joint {j + 1} turned {rates[j] * dt:.2g} rad in the step ({rates[j]:.3g} rad/s), more than "
                    f"a step of dt = {dt:g} s resolves — a smaller dt does (what drove the joint that fast is "
                    "the commands' doing: an unstable or saturated loop)")
    return (f"{text} (typical causes: the un-stiffened model spun above its first bending frequency, or an "
            "unstable control loop)")


@dataclass
class Servo:
    """Joint servo τ = τ_ff + K_p(θ_d − θ) + K_d(θ̇_d − θ̇), clamped to ±limit per joint (0: none); arrays (N,)."""

    theta_d: np.ndarray
    theta_d_dot: np.ndarray
    tau_ff: np.ndarray
    kp: np.ndarray
    kd: np.ndarray
    limit: np.ndarray | float = 0.0

    def torque(self, theta: np.ndarray, theta_dot: np.ndarray) -> np.ndarray:
        return self.torque_and_saturation(theta, theta_dot)[0]

    def torque_and_saturation(self, theta: np.ndarray, theta_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(τ, clamped) per joint: clamped joints deliver ±limit whatever θ and θ̇ do."""
        tau = self.tau_ff + self.kp * (self.theta_d - theta) + self.kd * (self.theta_d_dot - theta_dot)
        lim = np.broadcast_to(np.asarray(self.limit, dtype=float), tau.shape)
        clamped = (lim > 0) & (np.abs(tau) > lim)
        return np.where(clamped, np.copysign(lim, tau), tau), clamped


def friction_level(theta_dot, tau_c, tau_s, v_s) -> np.ndarray:
    """The friction's magnitude outside the linear zone (N,), N m: τ_c + (τ_s − τ_c) exp(−(θ̇/v_s)²) at the joint
    rates theta_dot rad/s, exactly τ_c where τ_s = τ_c (the Coulomb law; kernel.advance computes the same per
    joint). τ_c, τ_s N m, v_s rad/s: core.actuators' coulomb_friction, static_friction, stribeck_velocity."""
    if kernel.AVAILABLE:  # the compiled loop's own arithmetic (numba's exp may differ from numpy's in the last bit)
        level = np.empty(len(tau_c))
        kernel.friction_levels(np.ascontiguousarray(theta_dot, dtype=float), tau_c, tau_s, v_s, level)
        return level
    return tau_c + (tau_s - tau_c) * np.exp(-np.square(theta_dot / v_s))  # + 0.0 exactly where τ_s = τ_c


@dataclass
class JointFriction:
    """Coulomb-law friction at the joints, τ_f = −level·sat(θ̇/ω_s), arrays (N,): level N m (0: none), held over
    the step (a breakaway law's Stribeck level at the step's start: core.actuators); omega_s rad/s (> 0), the
    law's linear zone.

    Evaluated at the end of the step, inside the implicit solve: within the zone the law is a damper of
    level/ω_s N m s/rad, integrated by the same unconditionally stable scheme as `joint_friction`, so the zone
    can be as narrow as a rig's stiction whatever dt (an explicit evaluation needs level/ω_s · dt/J < ½).
    """

    level: np.ndarray
    omega_s: np.ndarray

    def torque(self, theta_dot: np.ndarray) -> np.ndarray:
        return -self.level * np.clip(theta_dot / self.omega_s, -1.0, 1.0)

    def torque_and_slope(self, theta_dot: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(τ_f, −∂τ_f/∂θ̇) per joint: the slope is level/ω_s inside the zone, 0 where the law is saturated."""
        s = theta_dot / self.omega_s
        return -self.level * np.clip(s, -1.0, 1.0), np.where(np.abs(s) < 1.0, self.level / self.omega_s, 0.0)

    def crossing_scale(self, theta_dot: np.ndarray, theta_dot_new: np.ndarray) -> float:
        """The fraction (≤ 1) of a Newton update that brings a sliding joint (|θ̇| ≥ ω_s) whose update would
        reverse it to rest, θ̇ = 0, and no further. Why: on the saturated law the iteration matrix has none of
        the zone's damping, so a full update past the zone lands on the other saturated side and the
        simplified Newton iteration can cycle between the two; from inside the zone it converges."""
        cross = (self.level > 0) & (np.abs(theta_dot) >= self.omega_s) & (theta_dot * theta_dot_new < 0)
        if not cross.any():
            return 1.0
        return float(np.min(theta_dot[cross] / (theta_dot[cross] - theta_dot_new[cross])))


class GeneralizedAlpha:
    """Fixed-step generalised-α stepper for a ChainModel.

    Parameters
    ----------
    model : ChainModel
    dt : float
        Step size, s (> 0).
    rho_inf : float
        Spectral radius at infinite frequency, 0 ≤ ρ∞ ≤ 1.
    max_iterations : int
        Newton iterations per step (bounds the cost per step).
    divergence_limit : float
        A tip deflection above this fraction of the link length is a divergence.
    """

    def __init__(self, model: ChainModel, dt: float, rho_inf: float = 0.8, max_iterations: int = 4,
                 tol: float = 1e-9, divergence_limit: float = 0.5):
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"dt: must be > 0 s, got {dt!r}")
        if not 0.0 <= rho_inf <= 1.0:
            raise ValueError(f"rho_inf: must be in [0, 1], got {rho_inf!r}")
        if max_iterations < 1:
            raise ValueError(f"max_iterations: must be >= 1, got {max_iterations!r}")
        self.model = model
        self.dt = float(dt)
        self.tol = tol
        self.max_iterations = int(max_iterations)
        self.divergence_limit = divergence_limit
        self.rho_inf = rho_inf
        am = (2 * rho_inf - 1) / (rho_inf + 1)
        af = rho_inf / (rho_inf + 1)
        self.gamma = 0.5 + af - am
        self.beta = 0.25 * (self.gamma + 0.5) ** 2
        self.alpha_m, self.alpha_f = am, af
        h = self.dt
        # Q_{n+1} and Q̇_{n+1} are affine in x = Q̈_{n+1} with these slopes
        self.c_q = h * h * self.beta * (1 - af) / (1 - am)
        self.c_v = h * self.gamma * (1 - af) / (1 - am)
        self.S_const = self.c_v * model.C + self.c_q * model.K
        self.unconverged_steps = 0
        self.last_iterations = 0
        #: the compiled step (kernel.step) when the model is compiled; outputs of its last step
        self.packed = kernel.PackedModel(model, self) if model.compiled else None
        self.last_outputs: np.ndarray | None = None
        self._cmd = np.zeros((kernel.CMD_ROWS, model.layout.n_joints))
        zero, one = np.zeros(model.layout.n_joints), np.ones(model.layout.n_joints)
        #: the compiled loops' drive law of ideal torque sources without friction (drive_law)
        self._ideal_drives = (zero, one, zero, one, zero, zero, np.full(model.layout.n_joints, np.inf))

    # ------------------------------------------------------------------
    def initial_state(self, Q0: np.ndarray, Qd0: np.ndarray | None = None, t0: float = 0.0,
                      tau0: np.ndarray | None = None, motion: Motion | None = None) -> StepState:
        """A consistent starting state (Q̈ from the equations of motion)."""
        m = self.model
        N = m.layout.n_joints
        Q0 = np.array(Q0, dtype=float)
        Qd0 = np.zeros(m.n_dof) if Qd0 is None else np.array(Qd0, dtype=float)
        if motion is not None:
            th, thd, thdd = motion(t0)
            Q0[:N], Qd0[:N] = th, thd
            e_dd, tau = m.inverse(Q0, Qd0, thdd)
            Qdd = np.concatenate([thdd, e_dd])
        else:
            tau = np.zeros(N) if tau0 is None else np.asarray(tau0, dtype=float)
            Qdd = m.forward(Q0, Qd0, tau)
        return StepState(t0, Q0, Qd0, np.array(Qdd, dtype=float), np.array(Qdd, dtype=float),
                         np.array(tau, dtype=float))

    def step(self, st: StepState, tau: np.ndarray | None = None, motion: Motion | None = None,
             servo: "Servo | None" = None, friction: JointFriction | None = None) -> StepState:
        """Advance st by dt in place: torque-driven (tau, N m), prescribed (motion), or through a joint servo.

        servo: τ = τ_ff + K_p(θ_d − θ) + K_d(θ̇_d − θ̇) evaluated at the end of the step, inside the
        implicit solve, like an analogue drive: the servo's stiffness and damping are integrated by
        the same unconditionally stable scheme as the links, whatever the gains and dt.
        A servo whose torque is clamped at ±limit delivers a constant torque, so its gains leave
        the iteration matrix for that joint (otherwise the simplified Newton iteration cannot converge).
        friction: the joints' Coulomb-law friction, added to the torque or the servo's at the end of the step
        (JointFriction; ignored under a prescribed motion, whose torque is what the motion requires).
        st.tau is the torque at the joints: the command's or the servo's, with the friction.
        Raises SimulationFault (st unchanged) on divergence or non-finite values.
        """
        if motion is not None:
            friction = None
        if self.packed is not None:
            return self._step_compiled(st, tau, motion, servo, friction)
        m = self.model
        N, nd = m.layout.n_joints, m.n_dof
        h = self.dt
        am, af, beta, gamma = self.alpha_m, self.alpha_f, self.beta, self.gamma
        t1 = st.t + h
        free = slice(N, nd) if motion is not None else slice(0, nd)
        Q1 = st.Q + h * st.Qd + h * h * (0.5 - beta) * st.a
        Qd1 = st.Qd + h * (1 - gamma) * st.a
        base_a = (af * st.Qdd - am * st.a) / (1 - am)
        # predictor: x = Q̈_n
        x = st.Qdd.copy()
        if motion is not None:
            th, thd, thdd = motion(t1)
            x[:N] = thdd
            Bt = np.zeros(nd)
        elif servo is None:
            Bt = m.B @ tau
            tau_cmd = Bt[:N].copy()
        else:
            Bt = np.zeros(nd)
        a1 = base_a + (1 - af) / (1 - am) * x
        Qp, Qdp = Q1 + h * h * beta * a1, Qd1 + h * gamma * a1
        if motion is not None:
            Qp[:N], Qdp[:N] = th, thd
        S_const = self.S_const[free, free]
        converged = False
        for it in range(self.max_iterations):
            M, hv = m.dynamics(Qp, Qdp)
            S = M[free, free] + S_const
            if servo is not None:
                Bt[:N], clamped = servo.torque_and_saturation(Qp[:N], Qdp[:N])
                S[range(N), range(N)] += np.where(clamped, 0.0, self.c_q * servo.kp + self.c_v * servo.kd)
            if friction is not None:
                tau_f, slope = friction.torque_and_slope(Qdp[:N])
                Bt[:N] = (Bt[:N] if servo is not None else tau_cmd) + tau_f
                S[range(N), range(N)] += self.c_v * slope
            r = M[free] @ x + hv[free] - Bt[free]
            # S is symmetric positive definite (M SPD, C and K PSD): Cholesky
            try:
                dx = cho_solve(cho_factor(S, check_finite=False), -r, check_finite=False)
            except np.linalg.LinAlgError:
                break
            if friction is not None:
                dx *= friction.crossing_scale(Qdp[:N], Qdp[:N] + self.c_v * dx[:N])
            x[free] += dx
            Qp[free] += self.c_q * dx
            Qdp[free] += self.c_v * dx
            step_norm = self.c_q * float(np.abs(dx).max())
            if not math.isfinite(step_norm):
                break
            if step_norm <= self.tol * (1.0 + float(np.abs(Qp[free]).max())):
                converged = True
                break
        self.last_iterations = it + 1
        if not converged:
            self.unconverged_steps += 1
        divergence_check(m, Qp, Qdp, t1, self.divergence_limit, st.Qd[:m.layout.n_joints], self.dt)
        if motion is not None:
            tau_out = M[:N] @ x + hv[:N]
        elif servo is not None:
            tau_out = servo.torque(Qp[:N], Qdp[:N])
        else:
            tau_out = np.asarray(tau, dtype=float)
        if friction is not None:
            tau_out = tau_out + friction.torque(Qdp[:N])
        st.t = t1
        st.Q, st.Qd = Qp, Qdp
        st.a = base_a + (1 - af) / (1 - am) * x
        st.Qdd = x
        st.tau = np.array(tau_out, dtype=float)
        return st

    def hold(self, st: StepState, tau: np.ndarray, n: int, drives=None) -> StepState:
        """n torque-driven steps with the joint torques tau (N,) N m commanded, in place, in one compiled call
        (kernel.advance) when the model is compiled; each step through the drives `drives` (a
        core.actuators.Actuators without a lag: torque sources or current-mode motors, and friction; None:
        ideal sources), the drive's torque and the friction level from each step's start rate. Equal to n
        calls of :meth:`step` with drives.drive_torque and drives.friction_over_step (tested). Raises
        SimulationFault on a fault, st the last valid state."""
        if n < 1:
            return st
        N = self.model.layout.n_joints
        tau = np.ascontiguousarray(tau, dtype=float)
        if self.packed is None:
            for _ in range(n):
                if drives is None:
                    self.step(st, tau=tau)
                else:
                    self.step(st, tau=drives.drive_torque(st.Qd[:N], tau),
                              friction=drives.friction_over_step(st.Qd[:N]))
            return st
        out = np.empty(self.packed.layout["size"])
        code, k, unconverged = kernel.advance(self.packed.f, self.packed.i, st.Q, st.Qd, st.Qdd, st.a, tau, n, out,
                                              *self.drive_law(drives))
        self.unconverged_steps += unconverged
        for _ in range(k):  # the clock as step() keeps it, a step at a time
            st.t = st.t + self.dt
        if k:
            st.tau = out[:N].copy()
            self.last_outputs = out
            self.last_iterations = int(out[-1])
        if code not in (kernel.OK, kernel.UNCONVERGED):
            raise self._kernel_fault(code, st.t + self.dt, out, st.Qd[:N])
        return st

    def hold_many(self, Q, Qd, Qdd, a, tau, n: int, out, drives, status, done, unconverged,
                  threads: int = 1) -> None:
        """:meth:`hold` for B states of this model at once, in place: the rows of Q, Qd, Qdd, a (B, n_dof)
        under tau (B, N) N m, each for n steps or up to its first fault. Per arm: status (B,) kernel.OK /
        NONFINITE / DIVERGED, done (B,) steps completed, unconverged (B,), out (B, kernel.output_layout size)
        the outputs of its last completed step. Compiled: one call for all — over `threads` threads
        (kernel.advance_many_threads, one block of arms a thread) or on this one (kernel.advance_many), each
        block of kernel.LANES_FROM arms or more in lanes (a structure of arrays), the same result bit for bit
        (tested) —, else hold() arm by arm."""
        if self.packed is not None:
            threads = min(int(threads), kernel.thread_count(), Q.shape[0])
            args = (self.packed.f, self.packed.i, Q, Qd, Qdd, a, tau, int(n), out, *self.drive_law(drives), status,
                    done, unconverged)
            if threads > 1:
                kernel.advance_many_threads(*args, threads)
            else:
                kernel.advance_many(*args)
            return
        for b in range(Q.shape[0]):
            st = StepState(0.0, Q[b].copy(), Qd[b].copy(), Qdd[b].copy(), a[b].copy(), np.zeros(tau.shape[1]))
            before, status[b] = self.unconverged_steps, kernel.OK
            try:
                self.hold(st, tau[b], int(n), drives)
            except SimulationFault as exc:
                status[b] = kernel.DIVERGED if exc.kind == "divergence" else kernel.NONFINITE
            done[b], unconverged[b] = int(round(st.t / self.dt)), self.unconverged_steps - before
            Q[b], Qd[b], Qdd[b], a[b] = st.Q, st.Qd, st.Qdd, st.a
            self.model.output_row(st.t, st.Q, st.Qd, st.Qdd, st.tau, out[b])

    def drive_law(self, drives) -> tuple:
        """(tau_c, omega_s, tau_s, v_s, gain, emf, v_limit) (N,) of `drives` (core.actuators.Actuators, no lag)
        for the compiled loops: the friction law and the current-mode drive (gain 0 where a joint has no
        motor); None: ideal torque sources."""
        if drives is None:
            return self._ideal_drives
        return drives.tau_c, drives.omega_s, drives.tau_s, drives.v_s, drives.gain, drives.emf, drives.v_limit

    #: steps per compiled call of :meth:`run` (bounds its command table: CHUNK × kernel.CMD_ROWS × N floats)
    CHUNK = 8192

    def run(self, st: StepState, n: int, motion: Motion | None = None, tau: np.ndarray | None = None,
            every: int = 1):
        """n steps of an input known in advance — prescribed (motion) or a held joint torque (tau, N m) —
        st advanced in place; on a compiled model the loop over steps runs in the compiled code (kernel.run,
        one call per CHUNK steps), else step by step. Returns (t (k,), Q (k, n_dof), Q̇ (k, n_dof), outputs
        (k, size: kernel.output_layout), fault: SimulationFault or None) of every `every`-th step taken; on a
        fault st is the last valid state. Equal to n calls of :meth:`step` bit for bit (tested).
        """
        if every < 1:
            raise ValueError(f"every: must be >= 1, got {every!r}")
        N, nd = self.model.layout.n_joints, self.model.n_dof
        size = kernel.output_layout(N)["size"]
        m = n // every
        keep_t, keep_Q, keep_Qd, keep_out = np.empty(m), np.empty((m, nd)), np.empty((m, nd)), np.empty((m, size))
        if self.packed is None:
            r, fault = 0, None
            for k in range(1, n + 1):
                try:
                    self.step(st, tau=tau, motion=motion)
                except SimulationFault as exc:
                    fault = exc
                    break
                if k % every == 0:
                    keep_t[r], keep_Q[r], keep_Qd[r] = st.t, st.Q, st.Qd
                    self.model.output_row(st.t, st.Q, st.Qd, st.Qdd, st.tau, keep_out[r])
                    r += 1
            return keep_t[:r], keep_Q[:r], keep_Qd[:r], keep_out[:r], fault
        mode = kernel.PRESCRIBED if motion is not None else kernel.TORQUE
        out = np.empty(size)
        done, fault = 0, None
        while done < n and fault is None:
            c = min((self.CHUNK - self.CHUNK % every) or every, n - done)
            # t accumulated step by step, as step() does, so that the motion is read at the same instants
            t1 = np.add.accumulate(np.concatenate([[st.t], np.full(c, self.dt)]))[1:]
            cmds = np.zeros((c, kernel.CMD_ROWS, N))
            if motion is not None:
                cmds[:, kernel.C_THETA:kernel.C_THETA_DDOT + 1, :] = motion_table(motion, t1)
            else:
                cmds[:, kernel.C_TAU, :] = tau
            r0 = done // every
            code, k, unconv = kernel.run(self.packed.f, self.packed.i, st.Q, st.Qd, st.Qdd, st.a, cmds, mode,
                                         every, keep_Q[r0:], keep_Qd[r0:], keep_out[r0:], out)
            self.unconverged_steps += unconv
            kept = k // every
            keep_t[r0:r0 + kept] = t1[every - 1:kept * every:every]
            done += k
            if k:
                st.t = float(t1[k - 1])
                st.tau = out[:N].copy()
                self.last_outputs = out.copy()
            if code != kernel.OK:  # kernel.run stops at a fault, step k of this chunk
                fault = self._kernel_fault(code, float(t1[k]), out, st.Qd[:N])
        r = done // every
        return keep_t[:r], keep_Q[:r], keep_Qd[:r], keep_out[:r], fault

    def _kernel_fault(self, code: int, t1: float, out: np.ndarray, theta_dot: np.ndarray) -> SimulationFault | None:
        """The SimulationFault of a kernel status (None for OK / UNCONVERGED): the failed step ends at t1, s;
        out holds its fault_link and fault_ratio; theta_dot (N,) rad/s the joint rates at its start."""
        if code == kernel.NONFINITE:
            return SimulationFault("non-finite state", t1, "NaN or Inf in the generalised coordinates")
        if code == kernel.DIVERGED:
            return SimulationFault("divergence", t1, _divergence_detail(int(out[-3]), float(out[-2]),
                                                                        self.divergence_limit, theta_dot, self.dt))
        return None

    def _step_compiled(self, st: StepState, tau, motion, servo, friction=None) -> StepState:
        """The same step through kernel.step (one call, GIL released); outputs kept in last_outputs."""
        m = self.model
        N = m.layout.n_joints
        cmd = self._cmd
        t1 = st.t + self.dt
        K = kernel
        if motion is not None:
            mode = K.PRESCRIBED
            cmd[K.C_THETA], cmd[K.C_THETA_DOT], cmd[K.C_THETA_DDOT] = motion(t1)
        elif servo is not None:
            mode = K.SERVO
            cmd[K.C_THETA_D], cmd[K.C_THETA_D_DOT], cmd[K.C_TAU_FF] = servo.theta_d, servo.theta_d_dot, servo.tau_ff
            cmd[K.C_KP], cmd[K.C_KD], cmd[K.C_LIMIT] = servo.kp, servo.kd, servo.limit
        else:
            mode = K.TORQUE
            cmd[K.C_TAU] = tau
        if friction is None:
            cmd[K.C_FRICTION] = 0.0
        else:
            cmd[K.C_FRICTION], cmd[K.C_OMEGA_S] = friction.level, friction.omega_s
        out = np.empty(self.packed.layout["size"])
        # in place: the stepper owns the state arrays (initial_state copies), and the kernel leaves them
        # unchanged on a fault
        # sensors passed, not left to its default: kernel.run passes a bool too, so one compiled step serves both
        # (an omitted argument is another signature: the whole step compiled once more)
        code = kernel.step(self.packed.f, self.packed.i, st.Q, st.Qd, st.Qdd, st.a, cmd, mode, out, True)
        self.last_iterations = int(out[-1])
        fault = self._kernel_fault(code, t1, out, st.Qd[:N])
        if fault is not None:
            raise fault
        if code == kernel.UNCONVERGED:
            self.unconverged_steps += 1
        st.t = t1
        st.tau = out[:N].copy()
        self.last_outputs = out
        return st


# --------------------------------------------------------------------------
# Reference path
# --------------------------------------------------------------------------
def _stiff_jacobian(model: ChainModel, free: slice):
    """Jacobian of the first-order system keeping its stiff part, [[0, I], [−M⁻¹K, −M⁻¹C]].

    The elastic stiffness K and damping C are what make the system stiff; the
    inertia coupling they leave out only slows Newton's convergence a little,
    while finite differences would cost 2·n_dof model evaluations per Jacobian.
    """
    N = model.layout.n_joints
    K = model.K[free, free]
    C = model.C[free, free]
    n = K.shape[0]

    def jac(t, y, motion=None):
        Q = np.zeros(model.n_dof)
        if motion is not None:
            Q[:N] = motion(t)[0]
            Q[free] = y[:n]
        else:
            Q[:] = y[:n]
        M = model.mass_matrix(Q)[free, free]
        J = np.zeros((2 * n, 2 * n))
        J[:n, n:] = np.eye(n)
        J[n:, :n] = -np.linalg.solve(M, K)
        J[n:, n:] = -np.linalg.solve(M, C)
        return J

    return jac


def reference_torque(model: ChainModel, t_eval: np.ndarray, Q0: np.ndarray, Qd0: np.ndarray,
                     torque: Callable[[float], np.ndarray], rtol: float = 1e-9, atol: float = 1e-11,
                     method: str = "Radau"):
    """Torque-driven reference: (t, Q, Qd) sampled at t_eval; Q, Qd shape (len(t), n_dof)."""
    nd = model.n_dof

    def rhs(t, y):
        Q, Qd = y[:nd], y[nd:]
        return np.concatenate([Qd, model.forward(Q, Qd, torque(t))])

    kw = {"jac": _stiff_jacobian(model, slice(0, nd))} if method in ("Radau", "BDF") else {}
    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), np.concatenate([Q0, Qd0]), method=method,
                    t_eval=t_eval, rtol=rtol, atol=atol, **kw)
    if not sol.success:
        raise SimulationFault("reference failed", float(sol.t[-1]), sol.message)
    return sol.t, sol.y[:nd].T, sol.y[nd:].T


def reference_prescribed(model: ChainModel, t_eval: np.ndarray, motion: Motion, e0: np.ndarray | None = None,
                         rtol: float = 1e-9, atol: float = 1e-11, method: str = "Radau"):
    """Prescribed-motion reference: (t, Q, Qd, tau) at t_eval; the elastic part integrated."""
    N, nd = model.layout.n_joints, model.n_dof
    ne = nd - N

    def full(t, y):
        th, thd, thdd = motion(t)
        Q = np.concatenate([th, y[:ne]])
        Qd = np.concatenate([thd, y[ne:]])
        return Q, Qd, thdd

    def rhs(t, y):
        Q, Qd, thdd = full(t, y)
        e_dd, _ = model.inverse(Q, Qd, thdd)
        return np.concatenate([y[ne:], e_dd])

    y0 = np.zeros(2 * ne) if e0 is None else np.concatenate([e0, np.zeros(ne)])
    kw = {}
    if method in ("Radau", "BDF"):
        jac = _stiff_jacobian(model, slice(N, nd))
        kw["jac"] = lambda t, y: jac(t, y, motion=motion)
    sol = solve_ivp(rhs, (t_eval[0], t_eval[-1]), y0, method=method, t_eval=t_eval, rtol=rtol, atol=atol, **kw)
    if not sol.success:
        raise SimulationFault("reference failed", float(sol.t[-1]), sol.message)
    Qs, Qds, taus = [], [], []
    for t, y in zip(sol.t, sol.y.T):
        Q, Qd, thdd = full(t, y)
        taus.append(model.inverse(Q, Qd, thdd)[1])
        Qs.append(Q)
        Qds.append(Qd)
    return sol.t, np.array(Qs), np.array(Qds), np.array(taus)
