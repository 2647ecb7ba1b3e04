"""The LQG design (core/lqg.py) on its own reduced model: stable regulator and estimator, converging loop."""
import numpy as np

from flexarm_ros.core import lqg
from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams
from flexarm_ros.core.linear import frequencies

from conftest import thin_links


def test_design_keeps_the_lowest_clamped_modes_and_is_stable_with_its_estimator():
    m = ChainModel(ChainParams(links=thin_links()))  # undamped: clamped modes = the held spectrum exactly
    target = np.array([1.0, 0.5])
    d = lqg.design(m, target, 1e-3, modes=2)
    held = frequencies(m, target, hold_joints=True).frequencies_hz
    np.testing.assert_allclose(d.mode_hz, held[:2], rtol=1e-9)
    assert np.abs(d.closed_loop_poles).max() < 1.0
    assert np.abs(np.linalg.eigvals(d.Ad - d.L @ d.Cm @ d.Ad)).max() < 1.0


def test_the_control_law_brings_its_linear_model_to_the_target_and_the_estimate_to_the_state():
    m = ChainModel(ChainParams(links=thin_links(damping_ratio=0.01)))
    target = np.array([1.0, 0.5])
    d = lqg.design(m, target, 1e-3, modes=2)
    ctl = lqg.LQGController(d)
    x = np.zeros(d.Ad.shape[0])
    N, nr = 2, d.T.shape[1]
    x[:N] = target - 0.01  # 10 mrad off, at rest
    x_ref = ctl.x_ref
    for k in range(20000):
        y = d.Cm @ x
        tau = ctl(y[:N], y[N:2 * N], y[2 * N:], k * d.dt)
        x = x_ref + d.Ad @ (x - x_ref) + d.Bd @ (tau - d.tau_ref)
    assert np.abs(x[:N] - target).max() < 0.02 * 0.01  # 20 s: the 0.35 Hz mode's time scale, many times
    assert np.abs(ctl.x_pred - x).max() < 1e-9         # the estimator has locked on
    assert nr == N + 2
