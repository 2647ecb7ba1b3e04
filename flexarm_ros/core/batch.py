"""B arms of one model stepped together under held joint torques: the compiled run loop.

The per-step path of :class:`simulator.Simulator` is Python around one kernel call; for work that needs
millions of steps (reinforcement learning, Monte-Carlo runs) the loop itself belongs in compiled code.
:meth:`ArmBatch.advance` holds each arm's torques (B, N) for n steps of dt and runs all B × n steps in
one call of the engine (integrators.GeneralizedAlpha.hold_many: kernel.advance_many, numba, GIL released;
without the kernel the same generalised-α steps one by one, identical physics to 1e-12).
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

STATUS_TEXT = {kernel.OK: "ok", kernel.UNCONVERGED: "ok", kernel.NONFINITE: "non-finite state",
               kernel.DIVERGED: "divergence"}


class ArmBatch:
    """B copies of an Arm's model (constant) with their own mutable states, stepped by :meth:`advance`: the
    Arm's integrator settings and drives (torque commands through torque sources or current-mode motors,
    with friction: a torque lag needs core.simulator.Simulator); `model` replaces the Arm's (e.g. an uncompiled one, for comparisons);
    threads: how many the arms are split over (None: every core numba has, kernel.thread_count; 1: this
    thread) — the same result bit for bit whatever the count."""

    def __init__(self, arm, B: int, model: ChainModel | None = None, threads: int | None = None):
        if int(B) < 1:
            raise ValueError(f"B: need at least one arm, got {B!r}")
        from .actuators import Actuators

        s = arm.settings
        self.model = model = arm.model if model is None else model
        self.B = int(B)
        self.threads = kernel.thread_count() if threads is None else int(threads)
        if self.threads < 1:
            raise ValueError(f"threads: need at least 1, got {threads!r}")
        self.N = model.layout.n_joints
        self.stepper = s.stepper(model)
        self.dt = self.stepper.dt
        nd = model.n_dof
        self.Q, self.Qd, self.Qdd, self.a = (np.zeros((self.B, nd)) for _ in range(4))
        self.t = np.zeros(self.B)
        self.layout = kernel.output_layout(self.N)
        self.out = np.zeros((self.B, self.layout["size"]))
        self.status, self.done, self.unconverged = (np.zeros(self.B, dtype=np.int64) for _ in range(3))
        drives = s.actuators
        if drives is not None and drives.active and not drives.lag_free:
            raise ValueError("actuator.torque_bandwidth: ArmBatch steps torque commands through drives without a "
                             "lag; a torque lag needs core.simulator.Simulator")
        #: the joints' drives (core.actuators.Actuators: the law's arrays are read from it, never copied);
        #: None: no friction
        self.drives = Actuators(drives, self.dt) if drives is not None and drives.active else None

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
            self.model.output_row(0.0, st.Q, st.Qd, st.Qdd, st.tau, self.out[b])

    def advance(self, tau: np.ndarray, n: int, active: np.ndarray | None = None) -> None:
        """Hold tau (B, N) N m for n steps on every arm (or only where `active` (B,) is True), in one call
        of the engine (GeneralizedAlpha.hold_many).

        Afterwards :attr:`status` (B,) is each stepped arm's kernel status (OK, NONFINITE, DIVERGED),
        :attr:`done` its completed steps, :attr:`t` its time.
        """
        tau = np.ascontiguousarray(tau, dtype=float).reshape(self.B, self.N)
        if active is None or np.all(active):
            self.stepper.hold_many(self.Q, self.Qd, self.Qdd, self.a, tau, n, self.out, self.drives, self.status,
                                   self.done, self.unconverged, self.threads)
            self.t += self.done * self.dt
            return
        rows = np.flatnonzero(active)
        if not rows.size:
            return
        # a subset: step it in contiguous copies, then put them back
        Q, Qd, Qdd, a, out = (np.ascontiguousarray(x[rows]) for x in (self.Q, self.Qd, self.Qdd, self.a, self.out))
        status, done, unc = (np.zeros(rows.size, dtype=np.int64) for _ in range(3))
        self.stepper.hold_many(Q, Qd, Qdd, a, np.ascontiguousarray(tau[rows]), n, out, self.drives, status, done, unc,
                               self.threads)
        self.Q[rows], self.Qd[rows], self.Qdd[rows], self.a[rows], self.out[rows] = Q, Qd, Qdd, a, out
        self.status[rows], self.done[rows], self.unconverged[rows] = status, done, unc
        self.t[rows] += self.done[rows] * self.dt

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
