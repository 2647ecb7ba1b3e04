"""Train a policy on FlexArmReach-v0 with stable-baselines3's PPO and compare it with a joint PD on the same targets.

    pip install -r requirements.txt -c constraints.txt      # (scripts/setup.sh does it) SB3 + CPU torch
    python examples/train_reach.py                           # ~5 min on two cores; --timesteps for longer
    python examples/train_reach.py --timesteps 5000 --episodes 2 --out /tmp/reach   # a smoke run

Both controllers run the same 20 seeded episodes (targets drawn by the env's own generator from seeds
1000 …), each the full 3 s, logged at the 10 ms control period and scored with `evaluate`'s metrics
(flexarm_ros.runs.metrics: settling time into ±0.05 rad of the target, residual tip deflection after it)
plus the task's own: the share of episodes that reach and settle (FlexArmReach's termination) and the
mean return. Writes <out>/summary.json, <out>/reach.png (one episode: both controllers' end-effector
distance and tip deflections), the trained policy <out>/ppo_reach.zip and its observation
normaliser <out>/vecnormalize.pkl.

The PD is the in-process joint PD (flexarm_ros.control.pd.JointPD) at the env's 10 ms period, its torque
turned into the env's action (÷ the effort limit), with the best gains of a grid (kp 5–20 / 0.5–2 N m/rad,
kd 0.5–2 / 0.02–0.1 N m s/rad) on four episodes by return: kp 10, 0.5; kd 0.5, 0.05 — the baseline a
policy has to beat. (The joints' Coulomb friction, 0.92 and 0.063 N m on the shipped calibration, leaves a P law
a dead band of τ_c/k_p: 0.09 and 0.13 rad at these gains.)
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import gymnasium  # noqa: E402

import flexarm_ros.gym  # noqa: E402,F401 - registers the environments
from flexarm_ros.control.pd import JointPD  # noqa: E402
from flexarm_ros.control.protocol import Measurement  # noqa: E402
from flexarm_ros.runs.metrics import run_metrics  # noqa: E402

ENV = "flexarm_ros.gym:FlexArmReach-v0"
TOLERANCE = 0.05  # rad, the settling band of the metrics


def pd_policy(env):
    arms = env.unwrapped.arms
    pd = JointPD([10.0, 0.5], [0.5, 0.05], period=arms.task.control_period)

    def act(obs):
        N = arms.N
        m = Measurement(0.0, obs[:N], obs[N:2 * N], np.zeros(N), obs[2 * N:3 * N], obs[4 * N:5 * N])
        return (pd(m) / arms.scale).clip(-1, 1).astype(np.float32)
    return act


def episode(env, policy, seed: int):
    """(columns, data, return, reached) of one full-length episode (no early stop: the metrics need the tail)."""
    arms = env.unwrapped.arms
    N = arms.N
    obs, info = env.reset(seed=seed)
    target = info["target"]
    cols = ["t", *[f"theta{i + 1}" for i in range(N)], *[f"tip_v{i + 1}" for i in range(N)],
            *[f"root_moment{i + 1}" for i in range(N)], *[f"tau{i + 1}" for i in range(N)], "distance"]
    rows, ret, reached = [], 0.0, False
    for _ in range(arms.task.episode_steps):
        a = policy(obs)
        obs, r, term, trunc, info = env.step(a)
        ret += r
        reached |= term and "fault" not in info
        out = arms.batch.out[0]
        rows.append([info["time"], *obs[:N], *obs[2 * N:3 * N], *out[arms.batch.layout["root_moment"]],
                     *(np.clip(a, -1, 1) * arms.scale), info["distance"]])
        if "fault" in info:
            break
    return cols, np.array(rows), ret, reached, target


def evaluate(env, policy, seeds) -> tuple[dict, list]:
    runs, logs = [], []
    for s in seeds:
        cols, data, ret, reached, target = episode(env, policy, s)
        m = run_metrics(cols, data, target, None, TOLERANCE)
        runs.append({"return": ret, "reached": reached, **{k: m[k] for k in ("settling_time", "residual_tip_rms")},
                     "final_distance": float(data[-1, -1])})
        logs.append((cols, data))
    settled = [r["settling_time"] for r in runs if math.isfinite(r["settling_time"])]
    summary = {"episodes": len(runs), "reached_and_settled": sum(r["reached"] for r in runs) / len(runs),
               "mean_return": float(np.mean([r["return"] for r in runs])),
               "settled_within_tolerance": len(settled) / len(runs),
               "median_settling_time_s": float(np.median(settled)) if settled else math.inf,
               "median_residual_tip_rms_m": float(np.median([r["residual_tip_rms"] for r in runs])),
               "median_final_distance_m": float(np.median([r["final_distance"] for r in runs]))}
    return summary, logs


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--timesteps", type=int, default=1_000_000, help="PPO training steps (env steps)")
    p.add_argument("--episodes", type=int, default=20, help="evaluation episodes per controller")
    p.add_argument("--envs", type=int, default=8, help="parallel training envs (SB3 DummyVecEnv)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", default="reach_out", help="output directory")
    a = p.parse_args()
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.logger import Logger
    from stable_baselines3.common.vec_env import VecNormalize

    torch.set_num_threads(1)
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    # observations span rad, rad/s and mm of deflection: normalised (running mean and spread), as SB3 advises
    venv = VecNormalize(make_vec_env(ENV, n_envs=a.envs, seed=a.seed), norm_obs=True, norm_reward=True,
                        gamma=0.99)
    model = PPO("MlpPolicy", venv, n_steps=512, batch_size=1024, n_epochs=10, gamma=0.99, gae_lambda=0.95,
                learning_rate=3e-4, seed=a.seed, verbose=0, device="cpu",
                policy_kwargs={"log_std_init": -1.0})  # start with ±0.37 of full effort, not ±1 (faults)
    model.set_logger(Logger(folder=None, output_formats=[]))  # SB3's default makes an empty /tmp/SB3-<time> folder
    model.learn(total_timesteps=a.timesteps, progress_bar=False)
    train_s = time.perf_counter() - t0
    model.save(out / "ppo_reach.zip")
    venv.save(str(out / "vecnormalize.pkl"))
    venv.training = False
    env = gymnasium.make(ENV)
    seeds = list(range(1000, 1000 + a.episodes))
    ppo, ppo_logs = evaluate(env, lambda o: model.predict(venv.normalize_obs(o), deterministic=True)[0], seeds)
    pd, pd_logs = evaluate(env, pd_policy(env), seeds)
    summary = {"timesteps": a.timesteps, "train_seconds": round(train_s, 1), "ppo": ppo, "pd": pd}
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    print(f"trained {a.timesteps} steps in {train_s:.0f} s")
    print("metric | PPO | PD")
    for k in ppo:
        print(f"{k} | {ppo[k]:.4g} | {pd[k]:.4g}")
    figure(ppo_logs[0], pd_logs[0], out / "reach.png")


def figure(ppo, pd, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(2, 1, figsize=(8, 5), sharex=True)
    for (cols, data), name, colour in ((ppo, "PPO", "tab:blue"), (pd, "PD", "tab:orange")):
        t = data[:, 0]
        ax[0].plot(t, 100 * data[:, cols.index("distance")], color=colour, label=name)
        for i, style in ((1, "-"), (2, "--")):
            ax[1].plot(t, 1000 * data[:, cols.index(f"tip_v{i}")], style, color=colour, label=f"{name} link {i}")
    ax[0].axhline(1.0, color="k", lw=0.6, ls=":", label="1 cm: reached (reach_tolerance)")
    ax[0].set_title("FlexArmReach-v0, one evaluation episode: PPO against the joint PD")
    ax[0].set_ylabel("end-effector distance (cm)")
    ax[1].set_ylabel("tip deflection v(L) (mm)")
    ax[1].set_xlabel("t (s)")
    ax[0].legend(loc="upper right")
    ax[1].legend(loc="upper right", ncol=2, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


if __name__ == "__main__":
    main()
