"""B arms of one model stepped together under held joint torques: the compiled run loop.

The per-step path of :class:`simulator.Simulator` is Python around one kernel call; for work that needs
millions of steps (reinforcement learning, Monte-Carlo runs) the loop itself belongs in compiled code.
:meth:`ArmBatch.advance` holds each arm's torques (B, N) for n steps of dt and runs all B × n steps in
one call to kernel.advance_many (numba, GIL released), or, without the kernel, the same
generalised-α steps through integrators.GeneralizedAlpha one by one (slow, identical physics to 1e-12).
The joints' friction (actuators.Actuators' law: Coulomb, breakaway) acts inside the loop; torque sources
are otherwise ideal (no motor, no lag: those are Simulator's).

State: arrays (B, n_dof) Q, Q̇, Q̈ and the α-method's a, rows = arms, the chain's layout along the
columns (``ChainModel.layout``: joint angles θ first, then each link's modal coordinates q).
Outputs of each arm's last completed step: :attr:`out` (B, kernel.output_layout size), read through
:meth:`tip_v`, :meth:`tip_position`. Exact readings: sensor models live in Simulator.

An arm that faults (non-finite state or a tip past divergence_limit·L) keeps its last valid state;
its :attr:`status` says which fault, :attr:`done` how many steps it completed.
"""
from __future__ import annotations

import numpy as np

from . import kernel
from .chain import ChainModel
from .integrators import SimulationFault

STATUS_TEXT = {kernel.OK: "ok", kernel.UNCONVERGED: "ok", kernel.NONFINITE: "non-finite state",
               kernel.DIVERGED: "divergence"}


class ArmBatch:
    """B copies of `model` (constant) with their own mutable states, stepped by :meth:`advance`.

    dt s, rho_inf, max_iterations, divergence_limit as integrators.GeneralizedAlpha; drives: the joints'
    ActuatorParams with friction only (None: none); the kernel when the model is compiled.
    """

    def __init__(self, model: ChainModel, B: int, dt: float = 0.001, rho_inf: float = 0.8,
                 max_iterations: int = 4, divergence_limit: float = 0.5, drives=None):
        if int(B) < 1:
            raise ValueError(f"B: need at least one arm, got {B!r}")
        from .actuators import Actuators
        from .simulator import SimSettings

        self.model = model
        self.B = int(B)
        self.N = model.layout.n_joints
        self.stepper = SimSettings(dt=dt, rho_inf=rho_inf, max_iterations=max_iterations,
                                   divergence_limit=divergence_limit).stepper(model)
        self.dt = self.stepper.dt
        nd = model.n_dof
        self.Q = np.zeros((self.B, nd))
        self.Qd = np.zeros((self.B, nd))
        self.Qdd = np.zeros((self.B, nd))
        self.a = np.zeros((self.B, nd))
        self.t = np.zeros(self.B)
        self.layout = kernel.output_layout(self.N)
        self.out = np.zeros((self.B, self.layout["size"]))
        self.status = np.zeros(self.B, dtype=np.int64)
        self.done = np.zeros(self.B, dtype=np.int64)
        self.unconverged = np.zeros(self.B, dtype=np.int64)
        self.compiled = self.stepper.packed is not None
        if drives is not None and drives.active and not drives.friction_only:
            raise ValueError("drives: ArmBatch steps torque sources with friction only; a motor or a "
                             "torque lag needs core.simulator.Simulator")
        #: the joints' drives (core.actuators.Actuators: the law's arrays are read from it, never copied);
        #: None: no friction
        self.drives = Actuators(drives, self.dt) if drives is not None and drives.active else None
        zero, one = np.zeros(self.N), np.ones(self.N)
        d = self.drives
        self._law = (zero, one, zero, one) if d is None else (d.tau_c, d.omega_s, d.tau_s, d.v_s)

    @classmethod
    def of(cls, arm, B: int) -> "ArmBatch":
        """B copies of an Arm (core.arm): its model, integrator settings and drives (friction at most)."""
        s = arm.settings
        return cls(arm.model, B, s.dt, s.rho_inf, s.max_iterations, s.divergence_limit,
                   s.actuators if s.actuators.active else None)

    def reset(self, index, theta0: np.ndarray) -> None:
        """Arms `index` (an int, a slice or an index array) at rest at joint angles theta0 (N,) or (k, N) rad,
        zero torque, t = 0, their outputs computed."""
        idx = np.arange(self.B)[index]
        theta0 = np.broadcast_to(np.asarray(theta0, dtype=float), (np.size(idx), self.N))
        for b, th in zip(np.atleast_1d(idx), theta0):
            Q0 = np.zeros(self.model.n_dof)
            Q0[:self.N] = th
            st = self.stepper.initial_state(Q0)
            self.Q[b], self.Qd[b], self.Qdd[b], self.a[b] = st.Q, st.Qd, st.Qdd, st.a
            self.t[b] = 0.0
            self.status[b] = kernel.OK
            self._outputs(b, 0.0)

    def _outputs(self, b: int, t: float) -> None:
        """Arm b's outputs at time t (s) into its row of :attr:`out` (the kernel's step writes them itself)."""
        o = self.model.outputs(t, self.Q[b], self.Qd[b], self.Qdd[b])
        L = self.layout
        row = self.out[b]
        for name in ("tip_u", "tip_v", "tip_slope", "root_axial", "root_moment", "root_shear"):
            row[L[name]] = getattr(o, name)
        row[L["tip_position"]] = o.tip_position
        row[L["tip_angle"]] = o.tip_angle
        row[L["tip_acceleration"]] = o.tip_acceleration

    def advance(self, tau: np.ndarray, n: int, active: np.ndarray | None = None) -> None:
        """Hold tau (B, N) N m for n steps on every arm (or only where `active` (B,) is True).

        Afterwards :attr:`status` (B,) is each stepped arm's kernel status (OK, NONFINITE, DIVERGED),
        :attr:`done` its completed steps, :attr:`t` its time.
        """
        tau = np.ascontiguousarray(tau, dtype=float).reshape(self.B, self.N)
        f, ic = (self.stepper.packed.f, self.stepper.packed.i) if self.compiled else (None, None)
        if self.compiled and (active is None or np.all(active)):
            kernel.advance_many(f, ic, self.Q, self.Qd, self.Qdd, self.a, tau, int(n), self.out, *self._law,
                                self.status, self.done, self.unconverged)
            self.t += self.done * self.dt
            return
        rows = np.arange(self.B) if active is None else np.flatnonzero(active)
        if not rows.size:
            return
        if self.compiled:  # a subset: step it in contiguous copies, then put them back
            Q, Qd, Qdd, a, out = (np.ascontiguousarray(x[rows]) for x in (self.Q, self.Qd, self.Qdd, self.a, self.out))
            status, done, unc = (np.zeros(rows.size, dtype=np.int64) for _ in range(3))
            kernel.advance_many(f, ic, Q, Qd, Qdd, a, np.ascontiguousarray(tau[rows]), int(n), out, *self._law,
                                status, done, unc)
            self.Q[rows], self.Qd[rows], self.Qdd[rows], self.a[rows], self.out[rows] = Q, Qd, Qdd, a, out
            self.status[rows], self.done[rows], self.unconverged[rows] = status, done, unc
        else:
            for b in rows:
                self._advance_numpy(b, tau[b], int(n))
        self.t[rows] += self.done[rows] * self.dt

    def _advance_numpy(self, b: int, tau: np.ndarray, n: int) -> None:
        from .integrators import StepState

        st = StepState(self.t[b], self.Q[b].copy(), self.Qd[b].copy(), self.Qdd[b].copy(), self.a[b].copy(),
                       np.zeros(self.N))
        self.status[b], self.done[b], self.unconverged[b] = kernel.OK, 0, 0
        before = self.stepper.unconverged_steps
        for _ in range(n):
            try:
                self.stepper.step(st, tau=tau, friction=None if self.drives is None
                                  else self.drives.friction_over_step(st.Qd[:self.N]))
            except SimulationFault as exc:
                self.status[b] = kernel.DIVERGED if exc.kind == "divergence" else kernel.NONFINITE
                break
            self.done[b] += 1
        self.unconverged[b] = self.stepper.unconverged_steps - before
        self.Q[b], self.Qd[b], self.Qdd[b], self.a[b] = st.Q, st.Qd, st.Qdd, st.a
        self._outputs(b, st.t)  # (advance() adds the completed steps to t)

    # outputs of the last completed step --------------------------------------------------------
    def tip_v(self) -> np.ndarray:
        """(B, N) m: each link's transverse tip deflection v_i(L) in its own frame."""
        return self.out[:, self.layout["tip_v"]]

    def tip_v_rate(self) -> np.ndarray:
        """(B, N) m/s: v̇_i(L) (v_i(L) is linear in the modal coordinates: tip_deflection_rows · Q̇)."""
        return self.Qd @ self.model.tip_deflection_rows.T

    def tip_position(self) -> np.ndarray:
        """(B, 2) m: the end effector (last link's tip) in the world frame."""
        return self.out[:, self.layout["tip_position"]]
