"""The in-process controller protocol: a control law called at its own period inside the simulator's process.

A controller is any object with

    period : float               s between calls (a multiple of the simulator's dt)
    output : str                 "torque" (N m at the joints), "current" (A, times torque_per_amp) or "voltage" (V)
    reset(measurement) -> None   start of a run: clear its state, settle its filters at the first measurement
    __call__(measurement) -> u   (N,) the command held until the next call (zero-order hold)
    signals : dict               optional: {name: (N,) array} of what it computed at the last call (its filtered
                                 measurements, for a comparison with what a rig's logger stored)

and the :class:`Measurement` it is called with holds what the rig's sensors give at that instant.
Nothing here imports ROS; the closed-loop replay of `identify` (calibration.replay) calls it, and a
controller node can wrap the same object.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

OUTPUTS = ("torque", "current", "voltage")


@dataclass
class Measurement:
    """One instant's sensor values, SI units, one entry per joint (and link).

    gauge_angle is what a root strain gauge calibrated as a tip angle reads: α = M(0)·L/(3EI), the root
    bending moment mapped to an angle by the static tip-force shape (positive: the link ahead of the hub).
    """

    t: float                  #: s
    theta: np.ndarray         #: (N,) rad, joint angles
    theta_dot: np.ndarray     #: (N,) rad/s
    gauge_angle: np.ndarray   #: (N,) rad, α per link
    tip_v: np.ndarray         #: (N,) m, tip deflection in the link frame
    setpoint: np.ndarray      #: (N,) rad, the recorded (or scheduled) joint set-points


def gauge_per_moment(model) -> np.ndarray:
    """(N,) rad per N m: a root strain gauge's angle α = M(0)·L/(3EI) per unit root bending moment, per link
    of a core.chain.ChainModel."""
    return np.array([lk.params.length / (3.0 * lk.EI) for lk in model.links])


@runtime_checkable
class Controller(Protocol):
    period: float
    output: str

    def reset(self, measurement: Measurement) -> None: ...

    def __call__(self, measurement: Measurement) -> np.ndarray: ...


def check_controller(controller, dt: float, n_joints: int) -> int:
    """Simulator steps per controller call; ValueError naming what is wrong with the controller."""
    for attr in ("period", "output", "reset"):
        if not hasattr(controller, attr):
            raise ValueError(f"controller: has no {attr!r} (see flexarm_ros.control.protocol)")
    if controller.output not in OUTPUTS:
        raise ValueError(f"controller.output: must be one of {', '.join(OUTPUTS)}, got {controller.output!r}")
    n = round(controller.period / dt)
    if n < 1 or abs(n * dt - controller.period) > 1e-9 * max(1.0, controller.period):
        raise ValueError(f"controller.period: {controller.period:g} s must be a whole multiple of dt = {dt:g} s")
    size = getattr(controller, "n_joints", n_joints)
    if size != n_joints:
        raise ValueError(f"controller: drives {size} joints, the arm has {n_joints}")
    return n
