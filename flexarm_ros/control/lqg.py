"""The LQG law in process (control.protocol) — the same core.lqg.LQGController the `lqr_controller` node
calls, so a run with this object equals the node in lockstep to 1e-12 (tested).

    from flexarm_ros.control.lqg import LQG
    from flexarm_ros.core import lqg
    ctl = LQG(lqg.design(model, target=[0.5], dt=0.001), effort_limit=[50.0], move_time=2.0)

The tip deflections feed back at the samples the sim publishes them (every 1/sensor_rate s, by the
sample's time: :func:`tip_due`), as the node synchronises them on stamps.
"""
from __future__ import annotations

import numpy as np

from ..core.lqg import LQGController, LQGDesign
from .protocol import Measurement


def tip_due(t_ns: int, period_ns: int) -> bool:
    """Whether a sample stamped t_ns carries tip measurements published every period_ns (to 1 µs)."""
    r = t_ns % period_ns
    return min(r, period_ns - r) < 1000


class LQG:
    """design: core.lqg.LQGDesign (its dt is the period); effort_limit (N,) N m (None: none); move_time s
    (0: a step to the target); sensor_period s between tip samples (None: every sample)."""

    output = "torque"

    def __init__(self, design: LQGDesign, effort_limit=None, move_time: float = 0.0,
                 sensor_period: float | None = None):
        self.law = LQGController(design, effort_limit, move_time)
        self.period = float(design.dt)
        self.n_joints = int(design.target.size)
        self.sensor_period = float(sensor_period or design.dt)  #: s between tip samples (a host waits for them)
        self.tip_period_ns = int(round(1e9 * self.sensor_period))
        self.reads = ("tip_v",) if design.use_tip else ()  #: the tips, at their samples
        self.signals: dict = {}

    def reset(self, m: Measurement) -> None:
        """Start again; the estimate starts at rest at the first measured θ (as the node's does)."""
        self.law.reset()

    def __call__(self, m: Measurement) -> np.ndarray:
        t_ns = int(round(m.t * 1e9))
        tip = m.tip_v if self.law.d.use_tip and tip_due(t_ns, self.tip_period_ns) else None
        return self.law(m.theta, m.theta_dot, tip, t_ns * 1e-9)
