"""A closed-loop run in one process: a controller of the in-process protocol (control.protocol) driving a
core.simulator.Simulator, as a controller node drives the sim in lockstep — each state answered, the
answer applied `delay_steps` steps later (the sim's command_delay_steps; 0: over the next step).

    from flexarm_ros.control.pd import JointPD
    from flexarm_ros.runs.closed_loop import run
    cols, data, fault = run(simulator, JointPD([5.0, 0.5], [0.2, 0.02]), t_end=3.0, setpoint=[0.6, -0.8])

The controller sees what the sim would publish: the modelled sensors' readings where the configuration
models them (core.sensors), else the exact values; gauge_angle = M(0)·L/(3EI) per link. The rows are
those of a recorded run (run_data.columns) every `every` steps, so runs.metrics grades them as
`evaluate` grades a bag. Before the first delayed answer the joints get zero torque.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from ..control.protocol import Measurement, check_controller, gauge_per_moment
from ..core.simulator import Simulator
from . import run_data


def _measure(sim: Simulator, setpoint: np.ndarray, gauge_scale: np.ndarray) -> Measurement:
    st, out, r, N = sim.state, sim.outputs, sim.readings, sim.N
    theta = st.Q[:N].copy() if r is None or r.joint_position is None else r.joint_position.copy()
    rate = st.Qd[:N].copy() if r is None or r.joint_velocity is None else r.joint_velocity.copy()
    tip_v = np.array(out.tip_v) if r is None or r.tip_deflection is None else r.tip_deflection[:, 1].copy()
    moment = np.array(out.root_moment) if r is None or r.root_wrench is None else r.root_wrench[:, 2].copy()
    return Measurement(st.t, theta, rate, moment * gauge_scale, tip_v, setpoint)


def _row(sim: Simulator) -> np.ndarray:
    st, N = sim.state, sim.N
    return run_data.row(st.t, st.Q[:N], st.Qd[:N], st.tau, sim.outputs)


def run(sim: Simulator, controller, t_end: float, setpoint=None, delay_steps: int = 0,
        every: int = 1) -> tuple[list[str], np.ndarray, str]:
    """Run from the simulator's current state to t_end (s of simulation time); (columns, rows, fault text
    or ""). setpoint (N,) rad: the Measurement's set-point (None: zeros); every: steps between rows."""
    N = sim.N
    n = check_controller(controller, sim.settings.dt, N)
    if controller.output == "current":
        raise ValueError("controller.output: 'current' needs the drive's torque per amp: return torques")
    command = sim.command_voltage if controller.output == "voltage" else sim.command_torque
    setpoint = np.zeros(N) if setpoint is None else np.asarray(setpoint, dtype=float)
    if setpoint.shape != (N,):
        raise ValueError(f"setpoint: need {N} joint angles, got shape {setpoint.shape}")
    if delay_steps < 0 or every < 1:
        raise ValueError(f"delay_steps: must be >= 0 and every >= 1, got {delay_steps}, {every}")
    gauge_scale = gauge_per_moment(sim.model)
    controller.reset(_measure(sim, setpoint, gauge_scale))
    queue: deque = deque([np.zeros(N)] * delay_steps)
    rows = [_row(sim)]
    steps = int(round((t_end - sim.t) / sim.settings.dt))
    u = np.zeros(N)
    for k in range(steps):
        if k % n == 0:
            u = np.asarray(controller(_measure(sim, setpoint, gauge_scale)), dtype=float)
        queue.append(u)
        command(queue.popleft())
        if not sim.update():
            return run_data.columns(N), np.array(rows), sim.status.fault or sim.status.state
        if (k + 1) % every == 0:
            rows.append(_row(sim))
    return run_data.columns(N), np.array(rows), ""
