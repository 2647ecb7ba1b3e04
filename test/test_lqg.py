"""The LQG design (core/lqg.py): on its own reduced model, then in a closed loop with the nonlinear core."""
import numpy as np
import pytest

from flexarm_ros.core import lqg
from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.config import ChainParams, load_yaml
from flexarm_ros.core.linear import frequencies
from flexarm_ros.core.simulator import SimSettings, Simulator

from conftest import thin_links


def test_design_keeps_the_lowest_clamped_modes_and_is_stable_with_its_estimators():
    m = ChainModel(ChainParams(links=thin_links()))  # undamped: clamped modes = the held spectrum exactly
    target = np.array([1.0, 0.5])
    d = lqg.design(m, target, 1e-3, modes=2, weights=lqg.LQGWeights(tau_max=(50.0, 5.0)))
    held = frequencies(m, target, hold_joints=True).frequencies_hz
    np.testing.assert_allclose(d.mode_hz, held[:2], rtol=1e-9)
    assert np.abs(d.closed_loop_poles).max() < 1.0
    for L, rows in ((d.L, d.Cm), (d.L_joints, d.Cm[:4])):
        assert np.abs(np.linalg.eigvals(d.Ad - L @ rows @ d.Ad)).max() < 1.0


@pytest.mark.parametrize("config, target, tau_max", [("config/spinup_beam.yaml", [0.5], (20.0,)),
                                                     ("config/thin_arm.yaml", [2.0, 0.5], (50.0, 5.0))])
def test_the_law_closed_around_every_mode_of_the_simulator_is_stable(config, target, tau_max):
    from flexarm_ros.core.linear import linearize

    m = ChainModel(load_yaml(config).with_links(damping_ratio=0.01))
    d = lqg.design(m, np.array(target), 1e-3, weights=lqg.LQGWeights(tau_max=tau_max))
    z = lqg.closed_loop_with(d, linearize(m, target))
    assert z.size == 2 * m.n_dof + d.Ad.shape[0]
    assert np.abs(z).max() < 1.0  # the modes left out (and the axial ones) do not go unstable


def test_a_planned_move_brings_the_reduced_model_to_rest_at_the_target():
    m = ChainModel(ChainParams(links=thin_links(damping_ratio=0.01)))
    target = np.array([1.0, 0.5])
    d = lqg.design(m, target, 1e-3, weights=lqg.LQGWeights(tau_max=(50.0, 5.0)))
    plan = lqg.plan_move(d, [0.6, 0.2], 3.0)
    assert plan.u.shape == (3000, 2)
    np.testing.assert_allclose(plan.x[0, :2], [0.6, 0.2])
    x = plan.x[-1] - np.r_[target, np.zeros(d.Ad.shape[0] - 2)]
    x = d.Ad @ x + d.Bd @ (plan.u[-1] - d.tau_ref)  # one step past the last sample: the end of the move
    assert np.abs(x).max() < 1e-9
    assert np.abs(plan.u[0]).max() < 1e-9  # a sine series: no torque step at the start


def test_the_control_law_brings_its_linear_model_to_the_target_and_the_estimate_to_the_state():
    m = ChainModel(ChainParams(links=thin_links(damping_ratio=0.01)))
    target = np.array([1.0, 0.5])
    d = lqg.design(m, target, 1e-3, modes=2, weights=lqg.LQGWeights(tau_max=(50.0, 5.0)))
    ctl = lqg.LQGController(d)
    x = np.zeros(d.Ad.shape[0])
    N = 2
    x[:N] = target - 0.01  # 10 mrad off, at rest
    for k in range(20000):
        y = d.Cm @ x
        tau = ctl(y[:N], y[N:2 * N], y[2 * N:] if k % 10 == 0 else None, k * d.dt)  # tips every 10th sample
        x = ctl.x_ref + d.Ad @ (x - ctl.x_ref) + d.Bd @ (tau - d.tau_ref)
    assert np.abs(x[:N] - target).max() < 0.02 * 0.01  # 20 s: the 0.35 Hz mode's time scale, many times
    assert np.abs(ctl.x_pred - x).max() < 1e-9         # the estimator has locked on


def closed_loop(m, controller, theta0, t_end, limit):
    """A deterministic offline loop on the nonlinear core: (t, θ, v_tip) per sample."""
    sim = Simulator(m, SimSettings(dt=1e-3, initial_positions=tuple(theta0), command_timeout=0.0, effort_limit=limit,
                                   kp=(1.0,) * len(theta0), kd=(1.0,) * len(theta0)))
    rows = []
    for _ in range(int(round(t_end / 1e-3))):
        o = sim.outputs
        rows.append(np.r_[sim.t, o.theta, o.tip_v])
        sim.command_torque(controller(o.theta, o.theta_dot, o.tip_v, sim.t))
        assert sim.update(), sim.status.fault
    return np.array(rows)


def test_lqg_move_on_the_nonlinear_beam_ends_with_a_fraction_of_the_pd_vibration():
    # one 8 m link on a free joint (config/spinup_beam.yaml), 0.5 rad in 2 s; the PD tracks the same
    # minimum-jerk angle; the LQG its planned move. Vibration after the move: peak |v(L)| over 3–5 s.
    m = ChainModel(load_yaml("config/spinup_beam.yaml").with_links(damping_ratio=0.01))
    target, T = np.array([0.5]), 2.0
    d = lqg.design(m, target, 1e-3)
    lq = closed_loop(m, lqg.LQGController(d, (50.0,), move_time=T), [0.0], 5.0, (50.0,))

    def pd(th, thd, tip, t):
        s = min(t / T, 1.0)
        r, rd = target * s**3 * (10 - 15 * s + 6 * s * s), target * 30 * s * s * (1 - s) ** 2 / T
        return 200.0 * (r - th) + 100.0 * (rd - thd)

    pdr = closed_loop(m, pd, [0.0], 5.0, (50.0,))
    after = lq[:, 0] >= 3.0
    vib_lq, vib_pd = np.abs(lq[after, 2]).max(), np.abs(pdr[after, 2]).max()
    assert abs(lq[-1, 1] - 0.5) < 5e-3
    # measured 282x (the README's 15.8x is the RMS over 12 s after settling: bench/controller_design.py);
    # an LQR that ignores the tip (LQGWeights(tip_max=1e6, tip_rate_max=1e6)) gives 31x and must fail here
    assert vib_pd / vib_lq > 100.0, (vib_lq, vib_pd)


def test_periodic_gains_for_tips_every_tenth_sample_keep_the_loop_stable():
    # the law with the periodic gains, closed around its own model over whole periods: the monodromy
    # (one period's transition) has spectral radius < 1; switching two steady-state gains would not be optimal
    m = ChainModel(load_yaml("config/spinup_beam.yaml").with_links(damping_ratio=0.01))
    d = lqg.design(m, np.array([0.5]), 1e-3, tip_every=10)
    assert len(d.L_phase) == 10
    n = d.Ad.shape[0]
    Phi = np.eye(2 * n)
    for k in range(10):
        C = d.Cm if k == 0 else d.Cm[:2]
        L = d.L_phase[k]
        G = np.eye(n) - L @ C
        F = d.Ad - d.Bd @ d.K
        step = np.block([[d.Ad - d.Bd @ d.K @ L @ C, -d.Bd @ d.K @ G], [F @ L @ C, F @ G]])
        Phi = step @ Phi
    assert np.abs(np.linalg.eigvals(Phi)).max() < 1.0
    with pytest.raises(ValueError, match="tip_every"):
        lqg.design(m, np.array([0.5]), 1e-3, tip_every=0)
