"""Replays of a recording through the model: closed loop with an in-process controller, or open loop.

Closed loop (what a rig logs: its controller ran): the controller (control.protocol) is called every
`period` with the :class:`~flexarm_ros.control.protocol.Measurement` of the simulated arm and the
recorded set-points; its command is held over the period (zero-order hold). Open loop: the recorded
joint torques are applied, held over each sample (a free hub drifts: use short segments).

Both start at rest at the recording's first joint angles (elastic coordinates at the static
equilibrium of zero torque: undeformed) and return the simulated channels on the recording's
time base. The arm is a core.arm.Arm: its model, its integrator settings (rho_inf, max_iterations,
divergence_limit), its drives, and its root gauges' sensitivity (the root_wrench sensor's scale_factor:
the gauge angle is M(0)·L/(3EI) times it). Only the step may differ from the arm's dt (a replay's own).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.protocol import Measurement, check_controller, gauge_per_moment
from ..core.chain import ChainModel



def gauge_rows(model: ChainModel, gauge_scale=None) -> np.ndarray:
    """(N, n_dof): α = rows @ Q, the root strain gauge's angle M(0)·L/(3EI) of each link, rad, read with the
    sensitivity gauge_scale (N,) (None: 1, exact)."""
    rows = np.zeros((model.layout.n_joints, model.n_dof))
    scale = np.ones(model.layout.n_joints) if gauge_scale is None else np.asarray(gauge_scale, dtype=float)
    for i, (lk, per_moment) in enumerate(zip(model.links, gauge_per_moment(model))):
        rows[i, model.layout.link(i)] = lk.root_moment * per_moment * scale[i]
    return rows


@dataclass
class Replay:
    """Simulated channels at the recording's samples (K,) or (K, N); `fault` says why a run stopped early."""

    t: np.ndarray
    theta: np.ndarray
    theta_dot: np.ndarray
    gauge_angle: np.ndarray
    tip_v: np.ndarray
    command: np.ndarray
    signals: dict
    fault: str = ""


def gauge_sensitivity(arm) -> np.ndarray:
    """(N,) the root strain gauges' sensitivity of an Arm: sensors.root_wrench.scale_factor (1: exact)."""
    model = arm.settings.sensors.get("root_wrench")
    return np.ones(arm.n_joints) if model is None else np.asarray(model.scale_factor, dtype=float)


class _Stepped:
    """An Arm's Simulator for a replay (its drives; no watchdog, no disturbance, exact readings: the replay
    reads its gauges through their sensitivity itself) and what the replay reads of it."""

    def __init__(self, arm, dt: float | None = None, setpoint=None, gauge_start=None):
        changes = {"command_timeout": 0.0, "disturbance": (), "sensors": {}}
        if dt is not None:
            changes["dt"] = dt
        self.sim = arm.simulator(**changes)
        self.model = model = arm.model
        self.G = gauge_rows(model, gauge_sensitivity(arm))
        self.V = model.tip_deflection_rows
        self.N = model.layout.n_joints
        self.setpoint = np.zeros((1, self.N)) if setpoint is None else setpoint  #: (K, N) or one row for all
        #: (N,) s: each gauge reads 0 until then (None: from the start)
        self.gauge_start = None if gauge_start is None else np.asarray(gauge_start, dtype=float)

    @property
    def dt(self) -> float:
        return self.sim.settings.dt

    def hold(self, command, steps: int, output: str = "torque") -> str:
        """`steps` steps under one sample's command (the Simulator's hold: one compiled call where it can);
        the fault's text, or ""."""
        sim = self.sim
        (sim.command_voltage if output == "voltage" else sim.command_torque)(np.asarray(command, dtype=float))
        return "" if sim.hold(steps) else sim.status.fault

    def start(self, theta0) -> object:
        self.sim.reset(np.asarray(theta0, dtype=float))
        return self.sim.state

    def measure(self, st, k: int) -> Measurement:
        """The measurement at sample k (its set-point row)."""
        gauge = self.G @ st.Q
        if self.gauge_start is not None:
            gauge[st.t < self.gauge_start - 1e-9] = 0.0
        return Measurement(st.t, st.Q[: self.N].copy(), st.Qd[: self.N].copy(), gauge, self.V @ st.Q,
                           self.setpoint[min(k, len(self.setpoint) - 1)])


def _run(arm: _Stepped, t: np.ndarray, theta0, steps: int, command, output: str = "torque", controller=None) -> Replay:
    """Step the arm from rest at theta0 over the samples t, `steps` steps per sample, each sample's command
    command(k, measurement) held over it; the controller's `signals` recorded when one is given."""
    st = arm.start(np.asarray(theta0, dtype=float))
    st.t = float(t[0])
    out = {k: np.full((t.size, arm.N), np.nan) for k in ("theta", "theta_dot", "gauge_angle", "tip_v", "command")}
    sig: dict[str, list] = {}
    fault = ""
    for k in range(t.size):
        m = arm.measure(st, k)
        u = command(k, m)
        out["theta"][k], out["theta_dot"][k], out["gauge_angle"][k], out["tip_v"][k] = (m.theta, m.theta_dot,
                                                                                         m.gauge_angle, m.tip_v)
        out["command"][k] = u
        for name, v in getattr(controller, "signals", {}).items():
            sig.setdefault(name, []).append(np.array(v, dtype=float))
        fault = arm.hold(u, steps, output)
        if fault:
            break
    signals = {k: np.array(v + [np.full_like(v[0], np.nan)] * (t.size - len(v))) for k, v in sig.items()}
    return Replay(t, out["theta"], out["theta_dot"], out["gauge_angle"], out["tip_v"], out["command"], signals,
                  fault)


def closed_loop(arm, controller, t: np.ndarray, setpoint: np.ndarray, theta0, *, dt: float | None = None,
                gauge_start=None) -> Replay:
    """Closed-loop replay of an Arm on the sample times t (K,), set-points (K, N); controller.period = t's
    spacing; the arm's drives between the controller's command and the joint, its gauges' sensitivity in what
    the controller reads and the replay returns; dt s: the replay's step (None: the arm's); gauge_start (N,) s
    on t's clock: each gauge reads 0 until then, to the controller and in what the replay returns (a rig that
    switches its gauges in after removing their bias; None: from the start)."""
    t = np.asarray(t, dtype=float)
    setpoint = np.asarray(setpoint, dtype=float).reshape(t.size, -1)
    arm = _Stepped(arm, dt, setpoint, gauge_start)
    if controller.output == "current":
        raise ValueError("controller.output: 'current' needs the drive's torque per amp: return torques")
    n = check_controller(controller, arm.dt, arm.N)
    controller.reset(arm.measure(arm.start(np.asarray(theta0, dtype=float)), 0))
    return _run(arm, t, theta0, n, lambda k, m: controller(m), controller.output, controller)


def open_loop(arm, t: np.ndarray, torque: np.ndarray, theta0, *, dt: float | None = None,
              gauge_start=None) -> Replay:
    """Open-loop replay of recorded joint torques (K, N), N m, each held over its sample (as commands to the
    arm's drives); dt and gauge_start as closed_loop's."""
    t = np.asarray(t, dtype=float)
    torque = np.asarray(torque, dtype=float).reshape(t.size, -1)
    arm = _Stepped(arm, dt, gauge_start=gauge_start)
    dt = arm.dt
    spacing = float(np.median(np.diff(t))) if t.size > 1 else dt
    return _run(arm, t, theta0, max(1, round(spacing / dt)), lambda k, m: torque[k])
