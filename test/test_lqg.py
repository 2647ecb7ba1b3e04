"""The LQG design (core/lqg.py): on its own reduced model, then in a closed loop with the nonlinear core."""
import numpy as np
import pytest

from flexarm_ros.core import lqg
from flexarm_ros.core.chain import ChainModel
from flexarm_ros.core.arm import load_yaml
from flexarm_ros.core.config import ChainParams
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


# ---------------------------------------------------------------- what mutation testing found unbacked
def _spinup_design(**kw):
    m = ChainModel(load_yaml("config/spinup_beam.yaml").with_links(damping_ratio=0.01))
    return m, lqg.design(m, np.array([0.5]), 1e-3, **kw)


def test_the_estimator_finds_a_deflection_it_was_not_told_of_with_tips_every_tenth_sample():
    """The plant starts bent (each kept mode at 1 mm, at rest), the estimator undeformed: the innovation corrects
    it, on tip samples and on the joint-only samples between them (the periodic gains); the estimate error
    (its slowest part halves every 0.5 s here) is under 1 % of the initial deflection after 3 s; a wrong sign
    on the joint-only samples diverges within 0.5 s (tried)."""
    _, d = _spinup_design(tip_every=10)
    ctl = lqg.LQGController(d)
    N, n = 1, d.Ad.shape[0]
    x = ctl.x_ref.copy()
    x[N:n // 2] = 1e-3
    ctl.reset(x[:N])
    err0 = np.abs(ctl.x_pred - x).max()
    for k in range(3000):
        y = d.Cm @ x
        tau = ctl(y[:N], y[N:2 * N], y[2 * N:] if k % 10 == 0 else None, k * d.dt)
        x = ctl.x_ref + d.Ad @ (x - ctl.x_ref) + d.Bd @ (tau - d.tau_ref)
    assert err0 == pytest.approx(1e-3) and np.abs(ctl.x_pred - x).max() < 1e-2 * err0


def test_each_sample_uses_the_gain_of_its_phase_since_the_last_tip_measurement():
    """LQGDesign.L_phase: [0] at a tip sample, [k] k samples after it, L_joints past the schedule; the estimate
    is x⁻ + L (y − C x⁻) with the rows measured (checked against that formula, sample by sample)."""
    _, d = _spinup_design(tip_every=4)
    ctl = lqg.LQGController(d)
    rng = np.random.default_rng(0)
    N = 1
    ctl.reset(np.array([0.4]))
    for k, gain in enumerate([d.L_phase[0], d.L_phase[1], d.L_phase[2], d.L_phase[3], d.L_joints, d.L_joints]):
        y = d.Cm @ ctl.x_pred + rng.normal(0.0, 1e-3, d.Cm.shape[0])
        tip = y[2 * N:] if k == 0 else None
        rows = d.Cm if k == 0 else d.Cm[:2 * N]
        meas = y if k == 0 else y[:2 * N]
        expect = ctl.x_pred + gain @ (meas - rows @ ctl.x_pred)
        tau = ctl(y[:N], y[N:2 * N], tip, k * d.dt)
        np.testing.assert_allclose(tau, -d.K @ (expect - ctl.x_ref) + d.tau_ref, rtol=1e-12, atol=1e-15)
    ctl.reset(np.array([0.4]))  # no tip measurement yet since the reset: the joints' steady gain
    y = d.Cm[:2 * N] @ ctl.x_pred + 1e-3
    expect = ctl.x_pred + d.L_joints @ (y - d.Cm[:2 * N] @ ctl.x_pred)
    np.testing.assert_allclose(ctl(y[:N], y[N:], None, 0.0), -d.K @ (expect - ctl.x_ref) + d.tau_ref, rtol=1e-12,
                               atol=1e-15)


def test_the_effort_limit_clamps_both_signs_per_joint_and_zero_or_none_is_no_clamp():
    m = ChainModel(ChainParams(links=thin_links(damping_ratio=0.01)))
    target = np.array([1.0, 0.5])
    d = lqg.design(m, target, 1e-3, modes=2, weights=lqg.LQGWeights(tau_max=(50.0, 5.0)))
    for sign in (1.0, -1.0):
        free = lqg.LQGController(d)(target - sign * 0.5, np.zeros(2), np.zeros(2))
        assert np.all(np.abs(free) > 0.5)  # half a radian off: far past either clamp
        for limit in ([0.5, 0.0], (0.5, 0.0)):
            tau = lqg.LQGController(d, effort_limit=limit)(target - sign * 0.5, np.zeros(2), np.zeros(2))
            assert tau[0] == np.sign(free[0]) * 0.5 and tau[1] == free[1]
        np.testing.assert_array_equal(lqg.LQGController(d, effort_limit=None)(target - sign * 0.5, np.zeros(2),
                                                                               np.zeros(2)), free)


def test_a_planned_move_starts_at_the_first_sample_whenever_that_is():
    """The move's clock starts at the first call (t = 5 s here): reference(t) is the plan's sample
    round((t − t_start)/dt) inside the move and the target outside it; a move under 1 s is a move."""
    _, d = _spinup_design()
    ctl = lqg.LQGController(d, move_time=0.5)
    ctl(np.array([0.1]), np.zeros(1), np.zeros(1), 5.0)
    plan = lqg.plan_move(d, [0.1], 0.5)
    for t, k in ((5.0, 0), (5.25, 250), (5.499, 499)):
        x_r, u = ctl.reference(t)
        np.testing.assert_array_equal(x_r, plan.x[k])
        np.testing.assert_array_equal(u, plan.u[k])
    assert plan.x[0][0] == pytest.approx(0.1)
    for t in (4.99, 5.5, 9.0):
        x_r, u = ctl.reference(t)
        np.testing.assert_array_equal(x_r, ctl.x_ref)
    lqg.plan_move(d, [0.1], 2e-3)  # two periods: the shortest move
    with pytest.raises(ValueError, match=r"move_time: must be at least 2 controller periods, got 0.001 s"):
        lqg.plan_move(d, [0.1], 1e-3)


def test_under_gravity_the_law_holds_the_target_with_the_holding_torque_and_its_estimate_stays_put():
    m = ChainModel(ChainParams(links=thin_links(damping_ratio=0.01), gravity=9.81))
    target = np.array([0.3, -0.2])
    d = lqg.design(m, target, 1e-3, modes=2, weights=lqg.LQGWeights(tau_max=(50.0, 5.0)))
    assert np.abs(d.tau_ref).min() > 1e-3  # an arm in a vertical plane needs torque to stand still
    ctl = lqg.LQGController(d)
    y = d.Cm @ ctl.x_ref
    for k in range(50):
        tau = ctl(y[:2], y[2:4], y[4:], k * d.dt)
        np.testing.assert_allclose(tau, d.tau_ref, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ctl.x_pred, ctl.x_ref, rtol=0, atol=1e-12)
    plan = lqg.plan_move(d, [0.2, -0.1], 1.0)
    np.testing.assert_allclose(plan.u[0], d.tau_ref, rtol=0, atol=1e-9)  # the move starts from the holding torque


def test_closed_loop_with_a_design_that_does_not_read_the_tips_and_its_refusal():
    from flexarm_ros.core.linear import linearize

    m, d = _spinup_design(use_tip=False)
    z = lqg.closed_loop_with(d, linearize(m, np.array([0.5])))
    assert np.abs(z).max() < 1.0
    with pytest.raises(ValueError, match=r"^lin: needs the joints free \(hold_joints=False\) and one input per joint$"):
        lqg.closed_loop_with(d, linearize(m, np.array([0.5]), hold_joints=True))
