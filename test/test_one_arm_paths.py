"""One arm, every path: the calibrated Quanser 2-DOF preset under the rig's own LQR (control.quanser_lqr,
its filters, from the registry) through every harness that runs an in-process controller, each against
runs.closed_loop on the Arm's Simulator (the reference; the node in lockstep is test_ros_controller_host):

    path                         what differs from the reference, and its bound
    Simulator.hold loop          nothing: bit for bit (the engine's hold on the Simulator, the replay's loop)
    an in-process sweep case     nothing: bit for bit (sweep.cases on the sweep's own Arm)
    the gym env (torque through  the action is τ/effort_limit, scaled back by the env: the torque differs
      its actions)               by the rounding of that division (≤ 1 ulp), bounded below
    identify's replay            the controller reads the model's exact hub angle, not the encoder counts
      (calibration.replay)       the preset models (a replay compares with the rig's own readings), bounded

The bounds are an order above what each difference gave when written (stated beside them), far below
the rig's own scatter (docs/lab_arms.md: 0.19–0.24° hub RMS).
"""
import numpy as np
import pytest

from flexarm_ros.control.registry import factory
from flexarm_ros.core.arm import build_arm

from conftest import ROOT

pytestmark = pytest.mark.physics

PRESET = str(ROOT / "config" / "quanser_2dof_serial_flexible_link.yaml")
SETPOINT = [0.25, 0.1]  # rad, a step of both stages at t = 0 (stage 2 rings to ~5 % of its length)
T = 3.0                 # s
CONTROLLER = "quanser_lqr"


@pytest.fixture(scope="module")
def reference():
    """(θ (K, N) at the controller's samples, K) from runs.closed_loop on the preset's Simulator."""
    from flexarm_ros.runs import closed_loop

    arm = build_arm(PRESET)
    ctl = factory(CONTROLLER)()
    n = round(ctl.period / arm.settings.dt)
    cols, data, fault = closed_loop.run(arm.simulator(), ctl, T, setpoint=SETPOINT, every=n)
    assert fault == ""
    theta = data[:, [cols.index("theta1"), cols.index("theta2")]]
    assert np.abs(theta[-1] - SETPOINT).max() < 0.02  # it made the move
    return theta, n


def _hold_loop():
    """The controller at its samples and the Simulator's hold between them (the measurement as closed_loop's)."""
    from flexarm_ros.control.protocol import Measurement, gauge_per_moment

    arm = build_arm(PRESET)
    sim, ctl = arm.simulator(), factory(CONTROLLER)()
    n = round(ctl.period / arm.settings.dt)
    per_moment = gauge_per_moment(arm.model)

    def measure():
        r = sim.readings
        return Measurement(sim.t, r.joint_position.copy(), sim.state.Qd[:2].copy(),
                           r.root_wrench[:, 2] * per_moment, np.array(sim.outputs.tip_v), np.array(SETPOINT))

    ctl.reset(measure())
    rows = [sim.state.Q[:2].copy()]
    for _ in range(int(round(T / arm.settings.dt)) // n):
        sim.command_torque(ctl(measure()))
        assert sim.hold(n)
        rows.append(sim.state.Q[:2].copy())
    return np.array(rows)


def _sweep_case():
    from flexarm_ros.runs.scenario import Scenario
    from flexarm_ros.sweep.cases import run_in_process
    from flexarm_ros.sweep.spec import SweepSpec

    spec = SweepSpec(PRESET, Scenario(target=SETPOINT, duration=T), {"in_process": CONTROLLER}, {})
    metrics, failed, cols, data = run_in_process(spec, {"case": 0, "seed": 0})
    every = round(0.002 / 0.001)  # the case's rows are joint_states samples (1 kHz); the controller's 2 ms
    return data[::every][:, [cols.index("theta1"), cols.index("theta2")]]


def _gym():
    import gymnasium

    from flexarm_ros.control.protocol import Measurement, gauge_per_moment
    from flexarm_ros.core.sensors import encoder_step

    env = gymnasium.make("flexarm_ros.gym:FlexArmReach-v0", control_period=0.002, episode_time=T + 1.0,
                         settle_time=T + 1.0).unwrapped
    arm = env.arms.arm
    assert env.arms.batch is not None  # the compiled path (the preset's encoders are applied by the env)
    scale = env.arms.scale
    q = encoder_step(arm.settings.sensors["joint_position"].counts_per_revolution)
    gauge = arm.settings.sensors["root_wrench"].scale_factor * gauge_per_moment(arm.model)
    ctl = factory(CONTROLLER)()
    env.reset(seed=0)

    def measure():
        x = env.state_vector()
        Q, Qd = x[: arm.model.n_dof], x[arm.model.n_dof:]
        moment = np.array([lk.root_moment @ Q[arm.model.layout.link(i)] for i, lk in enumerate(arm.model.links)])
        return Measurement(0.0, np.rint(Q[:2] / q) * q, Qd[:2], moment * gauge, np.zeros(2), np.array(SETPOINT))

    ctl.reset(measure())
    rows = [env.state_vector()[:2]]
    for _ in range(int(round(T / 0.002))):
        env.step(ctl(measure()) / scale)
        rows.append(env.state_vector()[:2])
    return np.array(rows)


def _replay():
    from flexarm_ros.calibration import replay

    arm = build_arm(PRESET)
    t = np.arange(int(round(T / 0.002)) + 1) * 0.002
    rep = replay.closed_loop(arm, factory(CONTROLLER)(), t, np.tile(SETPOINT, (t.size, 1)), [0.0, 0.0])
    assert rep.fault == ""
    return rep.theta


def test_the_rig_s_lqr_on_the_calibrated_arm_is_one_trajectory_on_every_path(reference):
    ref, _ = reference
    bit_for_bit = {"Simulator.hold loop": _hold_loop(), "an in-process sweep case": _sweep_case()}
    for path, theta in bit_for_bit.items():
        assert theta.shape == ref.shape, path
        np.testing.assert_array_equal(theta, ref, err_msg=path)
    # named differences, bounded (the figure each gave when written: gym 4e-15 rad, replay 3.1e-5 rad max and
    # 8.6e-6 rad RMS, where one encoder count is 1.5e-5 / 3.1e-5 rad)
    gym, rep = _gym(), _replay()
    assert gym.shape == rep.shape == ref.shape
    assert np.abs(gym - ref).max() <= 1e-12, np.abs(gym - ref).max()
    assert np.abs(rep - ref).max() <= 3e-4, np.abs(rep - ref).max()
    assert np.abs(rep - ref).max() > 0  # the encoder counts matter, so the bound is about something
