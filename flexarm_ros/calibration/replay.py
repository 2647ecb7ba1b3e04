"""Replays of a recording through the model: closed loop with an in-process controller, or open loop.

Closed loop (what a rig logs: its controller ran): the controller (control.protocol) is called every
`period` with the :class:`~flexarm_ros.control.protocol.Measurement` of the simulated arm and the
recorded set-points; its command is held over the period (zero-order hold). Open loop: the recorded
joint torques are applied, held over each sample (a free hub drifts: use short segments). Both are
runs.closed_loop's loop on the Arm's Simulator.

Both start at rest at the recording's first joint angles (elastic coordinates at the static
equilibrium of zero torque: undeformed) and return the simulated channels on the recording's
time base. The arm is a core.arm.Arm: its model, its integrator settings (rho_inf, max_iterations,
divergence_limit), its drives, and its root gauges' sensitivity (the root_wrench sensor's scale_factor:
the gauge angle is M(0)·L/(3EI) times it). The readings are exact (a replay is compared with the rig's
own readings); no watchdog, no disturbance. Only the step may differ from the arm's dt (a replay's own).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..control.protocol import check_controller, gauge_per_moment
from ..runs.closed_loop import drive, measure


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


def _replay(arm, t, setpoint, theta0, dt, gauge_start, n_of, command, output="torque", controller=None) -> Replay:
    """The arm's Simulator from rest at theta0 over the samples t, each sample's command(k, measurement) held
    over n_of(dt) steps; the controller's `signals` recorded when one is given."""
    changes = {"command_timeout": 0.0, "disturbance": (), "sensors": {}}
    sim = arm.simulator(**changes, **({} if dt is None else {"dt": dt}))
    sim.reset(np.asarray(theta0, dtype=float))
    sim.state.t = float(t[0])
    sensor = arm.settings.sensors.get("root_wrench")
    scale = gauge_per_moment(arm.model) * (1.0 if sensor is None else np.asarray(sensor.scale_factor, dtype=float))
    read = lambda k: measure(sim, setpoint[min(k, len(setpoint) - 1)], scale, gauge_start)  # noqa: E731
    out = {k: np.full((t.size, sim.N), np.nan) for k in ("theta", "theta_dot", "gauge_angle", "tip_v", "command")}
    sig: dict[str, list] = {}
    if controller is not None:
        controller.reset(read(0))

    def sample(k):
        m = read(k)
        u = command(k, m)
        out["theta"][k], out["theta_dot"][k], out["gauge_angle"][k], out["tip_v"][k] = (m.theta, m.theta_dot,
                                                                                         m.gauge_angle, m.tip_v)
        out["command"][k] = u
        for name, v in getattr(controller, "signals", {}).items():
            sig.setdefault(name, []).append(np.array(v, dtype=float))
        return u

    n = n_of(sim.settings.dt)
    fault = drive(sim, sample, n, t.size * n, output)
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
    if controller.output == "current":
        raise ValueError("controller.output: 'current' needs the drive's torque per amp: return torques")
    return _replay(arm, t, setpoint, theta0, dt, gauge_start, lambda dt: check_controller(controller, dt, arm.n_joints),
                   lambda k, m: controller(m), controller.output, controller)


def open_loop(arm, t: np.ndarray, torque: np.ndarray, theta0, *, dt: float | None = None,
              gauge_start=None) -> Replay:
    """Open-loop replay of recorded joint torques (K, N), N m, each held over its sample (as commands to the
    arm's drives); dt and gauge_start as closed_loop's."""
    t = np.asarray(t, dtype=float)
    torque = np.asarray(torque, dtype=float).reshape(t.size, -1)
    spacing = float(np.median(np.diff(t))) if t.size > 1 else None
    return _replay(arm, t, np.zeros((1, arm.n_joints)), theta0, dt, gauge_start,
                   lambda dt: 1 if spacing is None else max(1, round(spacing / dt)), lambda k, m: torque[k])
