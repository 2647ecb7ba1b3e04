"""Quanser's LQR of the 2-DOF Serial Flexible Link, with its filters, as an in-process controller.

Per stage i, every 2 ms (../shared/data/quanser_2dsfl/README.md; it reproduces the logged commands to 5e-16):

    y_i = [θ_i, α̃_i, θ̃̇_i, α̃̇_i]          α̃, α̃̇: the gauge angle through ω_c²/(s² + 2·0.9·ω_c s + ω_c²),
                                           f_c = 2 Hz, and its rate (the same filter times s);
                                           θ̃̇: the hub angle's derivative through the same filter at 40 Hz
                                           (both discretised by forward Euler, as the rig runs them)
    u_i = K_i[0]·r_i − K_i·y_i             current command, A, saturated at ±0.94 (stage 1), ±1.2 (stage 2)
    τ_i = 8.925 · (u_1 + c_1), 0.87 · (u_2 + c_2)
                                           N m: the current-mode amplifier (0.75·K_t·K_g), c its current
                                           offset (A; zero as designed, RIG_CURRENT_OFFSET as measured)

`signals["y"]` is y (N, 4) at the last call: the rows are what the rig's logger stored as X1, X2.
"""
from __future__ import annotations

import numpy as np

from ..core.filters import SecondOrderFilter
from .protocol import Measurement

#: the rig's gains, per stage, on [θ, α, θ̇, α̇] (the data's README)
GAINS = ((15.8113883, -42.93126603, 2.18252832, -0.70654135),
         (15.8113883, -40.3349, 0.423885, -0.710903))
CURRENT_LIMIT = (0.94, 1.2)        #: A
TORQUE_PER_AMP = (8.925, 0.87)     #: N m/A at the joint
GAUGE_FILTER_HZ, RATE_FILTER_HZ, FILTER_ZETA = 2.0, 40.0, 0.9
#: the rig runs its filters as continuous blocks under Simulink's fixed-step ode1: forward Euler (its logged
#: states are that recursion to float32; test_calibration checks it on them)
FILTER_METHOD = "euler"
PERIOD = 0.002                     #: s
#: A, the rig's amplifiers: measured current − commanded current, the mean over the 20 s its currents were
#: logged (test/data/quanser_2dsfl, I1 and I2; test_calibration derives it again from them)
RIG_CURRENT_OFFSET = (-0.0159, -0.0231)


class QuanserLQR:
    """The rig's controller (torques out, the amplifier's torque per amp inside)."""

    output = "torque"
    reads = ("gauge_angle",)  #: the Measurement's channels it uses besides the joints (a host subscribes to them)

    def __init__(self, gains=GAINS, current_limit=CURRENT_LIMIT, torque_per_amp=TORQUE_PER_AMP,
                 period: float = PERIOD, gauge_hz: float = GAUGE_FILTER_HZ, rate_hz: float = RATE_FILTER_HZ,
                 zeta: float = FILTER_ZETA, current_offset=(0.0, 0.0), filter_method: str = FILTER_METHOD):
        self.K = np.asarray(gains, dtype=float)
        self.n_joints = self.K.shape[0]
        if self.K.shape != (self.n_joints, 4):
            raise ValueError(f"gains: need one row of 4 gains per stage, got shape {self.K.shape}")
        self.limit = np.broadcast_to(np.asarray(current_limit, dtype=float), (self.n_joints,)).copy()
        self.k_tau = np.broadcast_to(np.asarray(torque_per_amp, dtype=float), (self.n_joints,)).copy()
        self.offset = np.broadcast_to(np.asarray(current_offset, dtype=float), (self.n_joints,)).copy()
        self.period = float(period)
        self._k_r, self._low = self.K[:, 0].copy(), -self.limit  # (per call: a replay makes 500 a second)
        self.gauge = SecondOrderFilter(gauge_hz, zeta, self.period, self.n_joints, filter_method)
        self.hub = SecondOrderFilter(rate_hz, zeta, self.period, self.n_joints, filter_method)
        self.signals: dict[str, np.ndarray] = {}

    def reset(self, m: Measurement) -> None:
        self.gauge.reset(m.gauge_angle)
        self.hub.reset(m.theta)
        self.signals = {}

    def __call__(self, m: Measurement) -> np.ndarray:
        y = np.empty((self.n_joints, 4))  # (a column_stack, a third of this call's time)
        y[:, 0], y[:, 1], y[:, 2], y[:, 3] = m.theta, self.gauge.value, self.hub.rate, self.gauge.rate
        current = self._k_r * m.setpoint - np.einsum("ij,ij->i", self.K, y)
        current = np.minimum(np.maximum(current, self._low), self.limit)  # np.clip's values, without its wrappers
        self.signals = {"y": y, "current": current}
        self.gauge.update(m.gauge_angle)
        self.hub.update(m.theta)
        return self.k_tau * (current + self.offset)
