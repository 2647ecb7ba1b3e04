"""The Gymnasium environments (flexarm_ros.gym): the API contract, seeding, one physics, the task's terms.

Physics: the env's compiled run loop (core.batch.ArmBatch) is the simulator's step — checked against
core.simulator.Simulator (the node's path) to 1e-12 — and a vector env's arm i is the single env seeded
s + i, bit for bit. The reward and the ends are checked against their definitions (gym/task.py) on states
built by hand.
"""
import math

import numpy as np
import pytest

import gymnasium  # a required dependency: missing, the module fails to import and the run fails

import flexarm_ros.gym  # noqa: F401 - registers the environments
from flexarm_ros.gym.task import ReachTask, at_goal, goal_point, step_reward

from conftest import ROOT

IDS = ("flexarm_ros.gym:FlexArmReach-v0", "flexarm_ros.gym:FlexArmReachReference-v0")


@pytest.mark.parametrize("env_id", IDS)
def test_both_environments_pass_gymnasium_s_and_stable_baselines3_s_checkers(env_id):
    from gymnasium.utils.env_checker import check_env
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gymnasium.make(env_id)
    check_env(env.unwrapped, skip_render_check=True)
    sb3_check_env(env.unwrapped, warn=True)
    obs, info = env.reset(seed=3)
    assert obs.dtype == np.float32 and obs.shape == (10,) and env.action_space.shape == (2,)
    assert env.action_space.dtype == np.float32 and np.all(env.action_space.low == -1) and np.all(env.action_space.high == 1)
    # at rest at the initial positions, the target in the observation's last N entries
    np.testing.assert_array_equal(obs[:8], 0.0)
    np.testing.assert_allclose(obs[8:], info["target"], rtol=1e-7)
    env.close()


def test_a_seed_reproduces_an_episode_bit_for_bit_and_all_randomness_is_the_env_s():
    def episode(seed):
        env = gymnasium.make(IDS[0])
        obs, _ = env.reset(seed=seed)
        env.action_space.seed(seed)
        out = [obs]
        for _ in range(40):
            obs, r, term, trunc, _ = env.step(env.action_space.sample())
            out.append(np.append(obs, r))
        return out

    a, b, c = episode(11), episode(11), episode(12)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    assert not np.array_equal(a[0], c[0])  # another seed: another target
    # an unseeded reset continues the env's own stream: a new target, reproducible from the first seed
    env = gymnasium.make(IDS[0])
    t1 = env.reset(seed=5)[1]["target"]
    t2 = env.reset()[1]["target"]
    env2 = gymnasium.make(IDS[0])
    env2.reset(seed=5)
    np.testing.assert_array_equal(env2.reset()[1]["target"], t2)
    assert not np.array_equal(t1, t2)


def test_the_vector_env_is_n_single_envs_to_1e_12_with_next_step_autoreset():
    n, steps = 3, 330  # past the 3 s (300 steps) truncation: every arm autoresets at least once
    vec = gymnasium.make_vec(IDS[0], num_envs=n, vectorization_mode="vector_entry_point")
    singles = [gymnasium.make(IDS[0]) for _ in range(n)]
    vo, _ = vec.reset(seed=100)
    so = np.array([s.reset(seed=100 + i)[0] for i, s in enumerate(singles)])
    np.testing.assert_array_equal(vo, so)
    rng = np.random.default_rng(0)
    pending = [False] * n
    ended = 0
    for _ in range(steps):
        act = rng.uniform(-1, 1, (n, 2)).astype(np.float32)
        vo, vr, vt, vtr, _ = vec.step(act)
        for i, s in enumerate(singles):
            if pending[i]:  # Gymnasium's next-step autoreset: this step is the reset
                o, _ = s.reset()
                r, t, tr = 0.0, False, False
            else:
                o, r, t, tr, _ = s.step(act[i])
            pending[i] = t or tr
            ended += pending[i]
            np.testing.assert_allclose(vo[i], o, rtol=0, atol=1e-12)
            assert abs(vr[i] - r) <= 1e-12 and vt[i] == t and vtr[i] == tr
    assert ended >= n


@pytest.mark.parametrize("breakaway", [False, True])
def test_the_compiled_run_loop_is_the_simulator_s_step(breakaway):
    """core.batch.ArmBatch (kernel.advance_many: all arms' steps of a period in one call, the joints' Coulomb
    friction inside, and a breakaway peak with its Stribeck decay when set) against Simulator (the node's
    per-step path, core.actuators' friction) under the same held torques: to 1e-12; the numpy path alike."""
    from flexarm_ros.core.batch import ArmBatch
    from flexarm_ros.core.chain import ChainModel
    from flexarm_ros.gym.env import arm_config

    preset = arm_config(None, None)
    assert preset.settings.actuators.active and any(preset.settings.actuators.coulomb_friction)
    # the preset's drives with levels of our own, below the torques held below (its stage 1 holds 0.87 N m);
    # with a breakaway, peaks between those torques and v_s within the rates they reach
    arm = preset.with_values({"actuator.coulomb_friction": [0.2, 0.1],
                              "actuator.static_friction": [0.5, 0.3] if breakaway else 0.0,
                              "actuator.stribeck_velocity": [0.3, 0.5], "initial_positions": [0.2, -0.4],
                              "command_timeout": 0.0})
    taus = np.array([[0.4, -0.2], [-0.3, 0.1]])
    batch = ArmBatch(arm, 2)
    batch.reset(slice(None), [0.2, -0.4])
    sims = [arm.simulator(sensors={}, disturbance=()) for _ in taus]
    numpy = ArmBatch(arm, 2, model=ChainModel(arm.chain, compiled=False))
    numpy.reset(slice(None), [0.2, -0.4])
    for period in range(30):
        batch.advance(taus, 10)
        numpy.advance(taus, 10)
        for sim, tau in zip(sims, taus):
            sim.command_torque(tau)
            for _ in range(10):
                assert sim.update()
    for b, sim in enumerate(sims):
        np.testing.assert_allclose(batch.Q[b], sim.state.Q, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.Qd[b], sim.state.Qd, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.tip_v()[b], sim.outputs.tip_v, rtol=0, atol=1e-12)
        np.testing.assert_allclose(batch.tip_position()[b], sim.outputs.tip_position, rtol=0, atol=1e-12)
    np.testing.assert_allclose(numpy.Q, batch.Q, rtol=0, atol=1e-10)
    np.testing.assert_allclose(numpy.tip_v(), batch.tip_v(), rtol=0, atol=1e-10)
    assert np.all(batch.t == pytest.approx(0.3)) and np.ptp(batch.Q[:, 0]) > (1e-3 if breakaway else 0.01)  # they moved, differently (less where they stick)
    # without the friction the run differs: the friction acted
    plain = ArmBatch(arm.with_values({"actuator.coulomb_friction": 0.0, "actuator.static_friction": 0.0}), 2)
    plain.reset(slice(None), [0.2, -0.4])
    for _ in range(30):
        plain.advance(taus, 10)
    assert np.max(np.abs(plain.Q[:, :2] - batch.Q[:, :2])) > 1e-4


def test_the_compiled_env_is_the_simulator_env_with_its_encoders():
    """The same episodes through the compiled loop and through Simulator (its SensorSuite reading the encoder
    counts, its drives the friction): observations and rewards to 1e-12. The preset's gauges have a scale factor,
    which the observation does not read, so it keeps the compiled loop."""
    from flexarm_ros.gym.arms import ReachArms
    from flexarm_ros.gym.env import arm_config

    cfg = arm_config(None, None)
    assert "root_wrench" in cfg.settings.sensors  # the gauges' scale factor: a reading the observation does not hold
    fast, slow = ReachArms(cfg, ReachTask(), 2), ReachArms(cfg, ReachTask(), 2, compiled=False)
    assert fast.sims is None and slow.sims is not None
    for arms in (fast, slow):
        for i in range(2):
            arms.seed(i, 40 + i)
            arms.reset(i)
    rng = np.random.default_rng(1)
    count = 2 * np.pi / np.array([409600.0, 204800.0])
    for _ in range(60):
        act = rng.uniform(-0.3, 0.3, (2, 2))
        got = []
        for arms in (fast, slow):  # the compiled period end against observe + outcome in Python
            arms.act(act)
            got.append(arms.period_end())
        np.testing.assert_array_equal(got[0][0], fast.observation(fast.observe()))
        np.testing.assert_allclose(got[0][0], got[1][0], rtol=0, atol=1e-6)  # float32 observations
        for k in (1, 4):  # reward, distance
            np.testing.assert_allclose(got[0][k], got[1][k], rtol=0, atol=1e-12)
        for k in (2, 3):  # terminated, truncated
            np.testing.assert_array_equal(got[0][k], got[1][k])
    theta = fast.observe()["theta"]
    np.testing.assert_allclose(theta / count, np.round(theta / count), atol=1e-6)  # whole counts
    np.testing.assert_allclose(fast.observe()["theta"], slow.observe()["theta"], rtol=0, atol=1e-12)


def test_a_fault_terminates_with_a_reward_that_never_pays():
    """Full effort on the file's own limits (10 / 5 N m) bends a tip past 0.5 L within 0.2 s: the episode
    terminates, the info names the fault, and the reward is −(time left + the step)·(the largest cost rate)."""
    env = gymnasium.make(IDS[0], config=str(ROOT / "config" / "deluca_siciliano_two_link.yaml")).unwrapped
    env.reset(seed=0)
    for k in range(100):
        obs, r, term, trunc, info = env.step(np.array([1.0, -1.0], dtype=np.float32))
        if term:
            break
    assert term and not trunc and info["fault"].startswith("divergence at t = ")
    task, arms = env.task, env.arms
    worst = task.worst_rate(1.0, 2, 0.5 * 0.5)
    assert worst == pytest.approx(1.0 * 2 * 1.0 + 100.0 * 2 * 2 * 0.25 ** 2 + 0.01)
    left = (task.episode_steps - (k + 1)) * task.control_period
    assert r == pytest.approx(-(left + task.control_period) * worst)
    assert r < -((task.episode_steps - k - 1) * task.control_period) * 2.0  # worse than the worst distance after
    assert np.all(np.isfinite(obs)) and arms.faulted[0]


def test_reward_and_ends_follow_their_definitions():
    t = ReachTask()
    L = np.array([0.5, 0.5])
    np.testing.assert_allclose(goal_point(L, np.array([[0.0, 0.0], [math.pi / 2, -math.pi / 2]])),
                               [[1.0, 0.0], [0.5, 0.5]], atol=1e-15)
    d = np.array([0.02])
    v, vd, a = np.array([[0.01, -0.002]]), np.array([[0.1, 0.0]]), np.array([[0.5, -1.0]])
    expect = -0.01 * (1.0 * 0.02 + 100.0 * (0.01 ** 2 + 0.002 ** 2 + (0.05 * 0.1) ** 2) + 0.01 * (0.25 + 1.0) / 2)
    assert step_reward(t, d, v, vd, a)[0] == pytest.approx(expect, rel=1e-12)
    ref = ReachTask(reward="reference")
    assert step_reward(ref, d, v, vd, a)[0] == pytest.approx(-0.02 * 0.01, rel=1e-12)
    near = np.array([0.005])
    assert at_goal(ref, near, np.array([[3.0, 3.0]]), v)[0]  # the reference asks no settling
    assert not at_goal(t, near, np.array([[0.1, 0.0]]), np.array([[1e-4, 0.0]]))[0]  # moving
    assert not at_goal(t, near, np.array([[0.0, 0.0]]), np.array([[2e-3, 0.0]]))[0]  # ringing
    assert at_goal(t, near, np.array([[0.01, -0.01]]), np.array([[5e-4, 0.0]]))[0]
    assert not at_goal(t, np.array([0.011]), np.zeros((1, 2)), np.zeros((1, 2)))[0]
    assert ReachTask().settle_steps == 3 and ReachTask().episode_steps == 300


def test_reaching_and_settling_terminates_the_episode():
    """Started at its own target (target range a single point: θ* = the initial positions) the arm is at the goal
    and at rest: three steps of zero torque (30 ms) end the episode; the reference task likewise."""
    for env_id in IDS:
        env = gymnasium.make(env_id, target_low=(0.0, 0.0), target_high=(0.0, 0.0))
        obs, info = env.reset(seed=1)
        assert info["distance"] == pytest.approx(0.0, abs=1e-12)
        ends = [env.step(np.zeros(2, dtype=np.float32))[2] for _ in range(3)]
        assert ends == [False, False, True], env_id


def test_bad_input_is_refused_naming_it():
    env = gymnasium.make(IDS[0]).unwrapped
    with pytest.raises(RuntimeError, match="step: call reset"):
        env.step(np.zeros(2, dtype=np.float32))
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action: need shape \(2,\), got \(3,\)"):
        env.step(np.zeros(3))
    with pytest.raises(ValueError, match=r"action\[1\]: must be finite, got nan"):
        env.step(np.array([0.0, np.nan]))
    obs, *_ = env.step(np.zeros(2, dtype=np.float32))  # it keeps running after a refusal
    assert np.all(np.isfinite(obs))
    from flexarm_ros.core.config import ConfigError

    with pytest.raises(ValueError, match="not_a_field: not a task field"):
        gymnasium.make(IDS[0], not_a_field=1)
    with pytest.raises(ConfigError, match=r"link1\.damping_ratioo: unknown link parameter"):
        gymnasium.make(IDS[0], set={"link1.damping_ratioo": 0.1})
    with pytest.raises(ConfigError, match="effort_limit: the action is scaled to it"):
        gymnasium.make(IDS[0], set={"effort_limit": [0.0, 0.5]})
    with pytest.raises(ConfigError, match="control_period: 0.0105 s must be a whole multiple of dt"):
        gymnasium.make(IDS[0], control_period=0.0105)
    with pytest.raises(ValueError, match="render_mode: must be one of"):
        gymnasium.make(IDS[0], render_mode="video")


def test_rgb_array_draws_the_bent_arm():
    env = gymnasium.make(IDS[0], render_mode="rgb_array")
    env.reset(seed=2)
    first = env.render()
    for _ in range(30):
        env.step(np.array([1.0, -1.0], dtype=np.float32))
    moved = env.render()
    assert first.shape == (400, 400, 3) and first.dtype == np.uint8
    assert np.mean(first != moved) > 1e-3  # the arm moved on the picture
    # the vector env draws its first arm as the single env draws the same arm (same seed, same actions)
    vec = gymnasium.make_vec(IDS[0], num_envs=2, vectorization_mode="vector_entry_point", render_mode="rgb_array")
    vec.reset(seed=3)
    env.reset(seed=3)
    a = np.array([0.3, -0.3], dtype=np.float32)
    for _ in range(10):  # the second arm driven otherwise: the picture is the first arm's
        assert not env.step(a)[2] and not vec.step(np.stack([a, -a]))[2].any()
    np.testing.assert_array_equal(vec.render(), env.render())
    one = gymnasium.make_vec(IDS[0], num_envs=1, vectorization_mode="vector_entry_point")
    assert one.reset(seed=0)[0].shape == (1, 10)
    one.close()
    with pytest.raises(ValueError, match=r"^actions: need shape \(2, 2\), got \(2, 3\)$"):
        vec.step(np.zeros((2, 3), dtype=np.float32))
    vec.close()
    env.close()


def test_an_encoder_beside_another_sensor_model_takes_the_simulator_and_an_inactive_arm_stands_still():
    """The compiled loop applies encoder counts only: joint_position's counts beside a joint_velocity noise
    model send every arm through Simulator. There, an arm left out of act(active=...) is not stepped (the vector
    env's autoreset of a finished arm), while the others are."""
    from flexarm_ros.gym.arms import ReachArms
    from flexarm_ros.gym.env import arm_config

    counts = arm_config(None, None)
    assert ReachArms(counts, ReachTask(), 1).sims is None  # the preset's encoders alone: compiled
    noisy = arm_config(None, {"sensors.joint_velocity.type": "gaussian", "sensors.joint_velocity.stddev": 1e-3})
    arms = ReachArms(noisy, ReachTask(), 2)
    assert arms.sims is not None and arms.batch is None
    for i in range(2):
        arms.seed(i, i)
        arms.reset(i)
    still = arms.state(1)[0].copy()
    arms.act(np.full((2, 2), 0.5), active=np.array([True, False]))
    np.testing.assert_array_equal(arms.state(1)[0], still)
    assert arms.sims[1].t == 0.0 and arms.sims[0].t > 0 and list(arms.steps) == [1, 0]


def test_a_fault_in_one_vector_arm_is_named_in_the_info_for_that_arm_only():
    import gymnasium as gym

    env = gym.make_vec(IDS[0], num_envs=2, vectorization_mode="vector_entry_point",
                       config=str(ROOT / "config" / "deluca_siciliano_two_link.yaml"))
    env.reset(seed=0)
    for _ in range(100):
        obs, r, term, trunc, info = env.step(np.array([[1.0, -1.0], [0.0, 0.0]], dtype=np.float32))
        if term[0]:
            break
    assert term[0] and not term[1] and list(info["_fault"]) == [True, False]
    assert info["fault"][0].startswith("divergence at t = ") and info["fault"][1] == ""
    env.close()


def test_a_task_is_a_variant_name_or_a_reach_task_with_its_fields_checked():
    from flexarm_ros.gym.env import make_task

    mine = ReachTask(reach_tolerance=0.02)
    assert make_task(mine, {}) == mine and make_task(mine, {"episode_time": 3.0}).episode_time == 3.0
    assert make_task("reference", {}).reward == "reference"
    with pytest.raises(ValueError, match="^task: must be one of"):
        make_task(3, {})
    for name in ("control_period", "episode_time", "reach_tolerance"):
        with pytest.raises(ValueError, match=f"^{name}: must be > 0, got -1.0$"):
            ReachTask(**{name: -1.0})
    with pytest.raises(ValueError, match="^episode_time: must be at least one control_period"):
        ReachTask(control_period=0.1, episode_time=0.05)
    # the fault's worst cost rate: the shaped reward's terms at their largest; the reference task's distance alone
    shaped = ReachTask()
    assert ReachTask(reward="reference").worst_rate(0.6, 2, 0.1) == 1.2
    assert shaped.worst_rate(0.6, 2, 0.1) == pytest.approx(shaped.w_distance * 1.2 + shaped.w_vibration * 2 * 2 * 0.01
                                                            + shaped.w_effort)


def test_a_drive_model_config_runs_through_the_simulator_with_volts():
    """A preset with DC motors (the Rotary Flexible Link): the action is volts (± voltage_limit), stepped through
    Simulator with its drives and encoder — the observation's angle is the encoder's whole counts."""
    env = gymnasium.make(IDS[0], config=str(ROOT / "config" / "quanser_rotary_flexible_link.yaml"),
                         target_low=0.5, target_high=0.5).unwrapped
    assert env.arms.voltage and env.arms.sims is not None
    obs, _ = env.reset(seed=0)
    for _ in range(20):
        obs, r, term, trunc, info = env.step(np.array([0.5], dtype=np.float32))
    count = 2 * math.pi / 4096
    assert obs[0] > 0.01 and abs(obs[0] / count - round(obs[0] / count)) < 1e-4
    assert env.arms.sims[0].state.tau[0] != 0.0


def test_the_training_example_runs_as_written(tmp_path):
    """examples/train_reach.py end to end at a smoke size (the learning itself is measured in docs/gym.md):
    it trains, evaluates both controllers on the same seeded episodes and writes its summary and figure."""
    import json
    import subprocess
    import sys

    res = subprocess.run([sys.executable, str(ROOT / "examples" / "train_reach.py"), "--timesteps", "2048",
                          "--episodes", "2", "--envs", "2", "--out", str(tmp_path)], capture_output=True, text=True,
                         timeout=600, cwd=ROOT)
    assert res.returncode == 0, res.stderr[-2000:]
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["timesteps"] == 2048 and summary["ppo"]["episodes"] == summary["pd"]["episodes"] == 2
    assert -3.0 < summary["pd"]["mean_return"] < 0 and (tmp_path / "reach.png").stat().st_size > 10_000
    assert (tmp_path / "ppo_reach.zip").is_file() and (tmp_path / "vecnormalize.pkl").is_file()


def test_arms_split_over_threads_are_the_serial_arms_bit_for_bit():
    """ArmBatch over two threads (kernel.advance_many_threads, the vector env's default where there are cores)
    and on one: the same states, outputs, status and step counts bit for bit, a subset of active arms and a
    fault included (each arm's steps are the serial path's whatever thread takes them). The fault: one arm
    at its amplifiers' full torque (the supply caps 500 N m at ~23 N m) against a divergence limit of 1 % of
    a link's length, which the others' torques stay inside."""
    from flexarm_ros.core import kernel
    from flexarm_ros.core.batch import ArmBatch
    from flexarm_ros.gym.env import arm_config

    arm = arm_config(None, {"divergence_limit": 0.01})
    B = 9
    rng = np.random.default_rng(3)
    one, two = ArmBatch(arm, B, threads=1), ArmBatch(arm, B, threads=2)
    start = rng.uniform(-0.5, 0.5, (B, 2))
    for b in (one, two):
        b.reset(slice(None), start)
    for period in range(20):
        tau = rng.uniform(-1.0, 1.0, (B, 2)) * [0.9, 0.1]
        tau[4] = [500.0, 500.0] if period == 10 else tau[4]  # one arm driven into a fault
        active = None if period % 3 else rng.random(B) < 0.6
        for b in (one, two):
            b.advance(tau, 10, active)
        for name in ("Q", "Qd", "Qdd", "a", "out", "t", "status", "done", "unconverged"):
            np.testing.assert_array_equal(getattr(one, name), getattr(two, name), err_msg=f"{name}, period {period}")
    assert two.status[4] >= kernel.NONFINITE and one.status[4] == two.status[4]  # the fault happened, alike
    assert np.all(np.delete(one.status, 4) == kernel.OK)
    assert np.ptp(one.Q[:, 0]) > 1e-3  # the arms went their own ways
    if kernel.thread_count() > 1:
        assert two.threads == 2


def test_a_simulator_arm_that_faults_stops_its_own_period_only_and_time_and_seeds_read_as_documented():
    """On the Simulator path an arm whose step fails stops there, named, while the other arms go on and every
    arm's period counts; the info's time is the periods done × the control period; a vector reset without a
    seed draws fresh targets (arm i is not seeded); the picture spans 1.1 × the arm's reach each way."""
    from flexarm_ros.gym.arms import ReachArms
    from flexarm_ros.gym.env import arm_config

    noisy = arm_config(None, {"sensors.joint_velocity.type": "gaussian", "sensors.joint_velocity.stddev": 1e-3})
    arms = ReachArms(noisy, ReachTask(), 2)
    for i in range(2):
        arms.seed(i, i)
        arms.reset(i)
    calls = []
    arms.sims[0].update = lambda: calls.append(0) or False  # arm 0's first step fails
    arms.sims[0].status.fault = "divergence (stood in)"
    arms.act(np.full((2, 2), 0.5))
    assert calls == [0] and list(arms.faulted) == [True, False] and arms.fault_text[0] == "divergence (stood in)"
    assert arms.sims[1].t == pytest.approx(arms.substeps * arms.dt) and list(arms.steps) == [1, 1]
    env = gymnasium.make(IDS[0])
    env.reset(seed=1)
    for k in range(3):
        info = env.step(np.zeros(2, dtype=np.float32))[4]
    assert info["time"] == pytest.approx(3 * env.unwrapped.task.control_period)
    model = env.unwrapped.arms.model
    env.close()
    from flexarm_ros.gym.render import ArmRenderer

    reach = 1.1 * float(np.sum(model.link_lengths))
    r = ArmRenderer(model)
    assert r.ax.get_xlim() == pytest.approx((-reach, reach)) and r.ax.get_ylim() == pytest.approx((-reach, reach))
    picture = r.draw(np.zeros(model.n_dof), np.array([0.1, 0.2]), 1.234)
    assert picture.shape == (400, 400, 3) and r.text.get_text() == "t = 1.23 s"
    assert r.text.get_transform() is r.ax.transAxes and r.text.get_position() == (0.02, 0.95)  # top left, always
    assert list(r.goal.get_xdata()) == [0.1] and list(r.goal.get_ydata()) == [0.2] and r.goal.get_markeredgewidth() == 2
    assert len(r.joints.get_xdata()) == len(model.link_lengths) and r.joints.get_xdata()[0] == 0.0  # a dot a joint
    r.close()
    vec = gymnasium.make_vec(IDS[0], num_envs=2, vectorization_mode="vector_entry_point")
    first = vec.reset(seed=None)[0]
    again = vec.reset(seed=None)[0]
    assert first.shape == again.shape == (2, 10) and not np.array_equal(first[:, -2:], again[:, -2:])
    vec.close()
