"""A controller in one process with a core.simulator.Simulator: the one loop behind runs.closed_loop.run
(a sweep's in-process case, the tests' references) and calibration.replay (identify's replays).

    from flexarm_ros.control.pd import JointPD
    from flexarm_ros.runs.closed_loop import run
    cols, data, fault = run(simulator, JointPD([5.0, 0.5], [0.2, 0.02]), t_end=3.0, setpoint=[0.6, -0.8])

The controller (control.protocol) is called every `period`, as a controller node answers the sim in
lockstep; its answer is applied `delay_steps` steps later (the sim's command_delay_steps; 0: over the
next step; zero torque before the first) and held. It reads what the sim would publish: the modelled
sensors' readings where the configuration models them (core.sensors), else the exact values;
gauge_angle = M(0)·L/(3EI) per link. Between the loop's events (a call, a delayed answer, a row) the
Simulator's hold steps the arm: one compiled call where nothing else changes.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from ..control.protocol import Measurement, check_controller, gauge_per_moment
from ..core.simulator import Simulator
from . import run_data


def measure(sim: Simulator, setpoint, gauge_scale, gauge_start=None) -> Measurement:
    """What a controller reads of sim now: θ, θ̇ (joint_position / joint_velocity readings or exact), α
    (root_wrench's moment or the exact one, times gauge_scale (N,) rad/(N m)), v(L) (tip_deflection's or
    exact); gauge_start (N,) s: each gauge reads 0 before it (None: from the start)."""
    st, out, r, N = sim.state, sim.outputs, sim.readings, sim.N
    theta = st.Q[:N].copy() if r is None or r.joint_position is None else r.joint_position.copy()
    rate = st.Qd[:N].copy() if r is None or r.joint_velocity is None else r.joint_velocity.copy()
    tip_v = np.array(out.tip_v) if r is None or r.tip_deflection is None else r.tip_deflection[:, 1].copy()
    moment = np.array(out.root_moment) if r is None or r.root_wrench is None else r.root_wrench[:, 2].copy()
    gauge = moment * gauge_scale
    if gauge_start is not None:
        gauge[st.t < np.asarray(gauge_start) - 1e-9] = 0.0
    return Measurement(st.t, theta, rate, gauge, tip_v, np.asarray(setpoint, dtype=float))


def drive(sim: Simulator, command, n: int, steps: int, output: str = "torque", delay_steps: int = 0,
          every: int = 0, row=None) -> str:
    """Step sim `steps` steps: u = command(k) (N,) at step k·n (its k-th call, reading sim), commanded as
    torques (or volts: output "voltage") from step k·n + delay_steps on and held; row() after every
    `every`-th step (0: never). The fault's text (or the sim's state if it stopped), or ""."""
    apply = sim.command_voltage if output == "voltage" else sim.command_torque
    queue: deque = deque()  # (step from which it applies, command)
    if delay_steps:
        apply(np.zeros(sim.N))
    j = 0
    while j < steps:
        if j % n == 0:
            queue.append((j + delay_steps, np.asarray(command(j // n), dtype=float)))
        while queue and queue[0][0] <= j:
            apply(queue.popleft()[1])
        end = min(steps, (j // n + 1) * n, queue[0][0] if queue else steps,
                  (j // every + 1) * every if every else steps)
        if not sim.hold(end - j):
            return sim.status.fault or sim.status.state
        j = end
        if every and j % every == 0:
            row()
    return ""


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
    setpoint = np.zeros(N) if setpoint is None else np.asarray(setpoint, dtype=float)
    if setpoint.shape != (N,):
        raise ValueError(f"setpoint: need {N} joint angles, got shape {setpoint.shape}")
    if delay_steps < 0 or every < 1:
        raise ValueError(f"delay_steps: must be >= 0 and every >= 1, got {delay_steps}, {every}")
    gauge_scale = gauge_per_moment(sim.model)
    controller.reset(measure(sim, setpoint, gauge_scale))
    rows = [_row(sim)]
    steps = int(round((t_end - sim.t) / sim.settings.dt))
    fault = drive(sim, lambda k: controller(measure(sim, setpoint, gauge_scale)), n, steps, controller.output,
                  delay_steps, every, lambda: rows.append(_row(sim)))
    return run_data.columns(N), np.array(rows), fault
