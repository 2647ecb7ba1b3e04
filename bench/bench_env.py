"""Gymnasium environment benchmark: env steps per second, single and vector, against SyncVectorEnv.

    python bench/bench_env.py [--seconds 3] [--rounds 5] [--sizes 1,64,1024]

FlexArmReach-v0 on its default arm (the calibrated Quanser 2-DOF Serial Flexible Link, 14 coordinates,
dt 1 ms, a 10 ms control period: 10 integration steps per env step), random actions from a seeded
generator. Prints:
- the single env: env steps/s, µs per step, and how much of a step is not the physics — the Python
  overhead, against the same period stepped by core.batch.ArmBatch alone (one compiled call); the two
  are timed in alternating windows (--rounds pairs), so that a shared machine's drift hits both alike,
  and the overhead is the median of the rounds' (its range beside it);
- the vector env (one compiled call per period for N arms, split over every core numba has:
  core.batch.ArmBatch's threads), the same on one thread, and gymnasium's SyncVectorEnv of N single envs
  (one core), for each N: arm-steps/s, the ratio vector / sync and what the threads gain.
A shared machine: indicative figures; the machine line says how fast this one was.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import gymnasium  # noqa: E402

import flexarm_ros.gym  # noqa: E402,F401 - registers the environments
from machine import machine  # noqa: E402


def rate(step, seconds: float) -> tuple[float, int]:
    """(calls per second, calls) of step() over about `seconds` s (after a warm-up call)."""
    step()
    n, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < seconds:
        step()
        n += 1
    return n / (time.perf_counter() - t0), n


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seconds", type=float, default=3.0, help="timing window per figure, s")
    p.add_argument("--rounds", type=int, default=5, help="alternating env / physics windows for the overhead")
    p.add_argument("--sizes", default="1,64,1024", help="vector sizes N, comma-separated")
    a = p.parse_args()
    print(machine())
    rng = np.random.default_rng(0)
    env = gymnasium.make("flexarm_ros.gym:FlexArmReach-v0").unwrapped
    env.reset(seed=0)
    N = env.arms.N
    substeps = env.arms.substeps

    def single():
        _, _, term, trunc, _ = env.step(rng.uniform(-1, 1, N))
        if term or trunc:
            env.reset()

    batch = env.arms.batch
    tau = np.zeros((1, N))

    def physics():
        tau[:] = rng.uniform(-1, 1, (1, N)) * env.arms.scale
        batch.advance(tau, substeps)
        if batch.status[0] >= 2:
            batch.reset(0, env.arms.initial_positions)

    window, start = a.seconds / a.rounds, rng.bit_generator.state
    pairs = []
    for _ in range(a.rounds):  # alternating windows: env, then physics alone, the same start and actions
        env.reset(seed=0)
        rng.bit_generator.state = start
        r_env, _ = rate(single, window)
        env.reset(seed=0)
        rng.bit_generator.state = start
        r_phys, _ = rate(physics, window)
        pairs.append((1e6 / r_env, 1e6 / r_phys))
    step_us, phys_us = (float(np.median([p[k] for p in pairs])) for k in (0, 1))
    share = sorted(100 * (e - p) / e for e, p in pairs)
    print(f"single env: {1e6 / step_us:,.0f} env steps/s, {step_us:.0f} µs per step ({substeps} integration steps of "
          f"{env.arms.dt * 1e3:g} ms); the physics alone (ArmBatch, one compiled call): {phys_us:.0f} µs; "
          f"Python overhead {float(np.median(share)):.0f} % of a step, median of {a.rounds} paired rounds "
          f"(range {share[0]:.0f}–{share[-1]:.0f} %; goal: under 25 %)")
    from flexarm_ros.core import kernel

    T = kernel.thread_count()
    print(f"| N | vector env arm-steps/s ({T} threads) | the same, 1 thread | SyncVectorEnv arm-steps/s | "
          "ratio vector / sync | threads' gain |\n|---|---|---|---|---|---|")
    for n in [int(x) for x in a.sizes.split(",")]:
        out = []
        for mode, threads in (("vector_entry_point", None), ("vector_entry_point", 1), ("sync", None)):
            v = gymnasium.make_vec("flexarm_ros.gym:FlexArmReach-v0", num_envs=n, vectorization_mode=mode)
            if threads is not None:
                v.unwrapped.arms.batch.threads = threads
            v.reset(seed=0)
            r, _ = rate(lambda: v.step(rng.uniform(-1, 1, (n, N)).astype(np.float32)), a.seconds)
            out.append(r * n)
            v.close()
        print(f"| {n} | {out[0]:,.0f} | {out[1]:,.0f} | {out[2]:,.0f} | {out[0] / out[2]:.2f} | {out[0] / out[1]:.2f} |")


if __name__ == "__main__":
    main()
