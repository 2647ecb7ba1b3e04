"""Step-kernel benchmark: what the compiled kernel (numba) buys over the numpy reference.

    python bench/bench_kernel.py [--steps 4000]

One fixed generalised-α step of the two-link thin arm (dt = 1 ms, torque-driven, the way the node
steps it: Simulator.update, outputs included) for {EB, Timoshenko} × {stiffened, un-stiffened} and
both bases, compiled and numpy; µs per step (median of 5 repeats) and the ratio. Single core; the
machine is shared, so the timings are indicative. Also: the model evaluation M(Q), h(Q, Q̇) alone.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from flexarm_ros.core.chain import ChainModel  # noqa: E402
from flexarm_ros.core.config import ChainParams, LinkParams  # noqa: E402
from flexarm_ros.core.simulator import SimSettings, Simulator  # noqa: E402


def thin(theory, basis):
    modes = 3 if basis == "eigen" else 2
    return (LinkParams(length=8.0, area=3.84e-4, inertia=1.5e-7, theory=theory, basis=basis, modes=modes),
            LinkParams(length=8.0, area=7.3e-5, inertia=8.218e-9, theory=theory, basis=basis, modes=modes))


def per_step(sim, n) -> float:
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            sim.update()
        times.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(times)


def per_eval(model, n) -> float:
    Q = np.zeros(model.n_dof)
    Q[0] = 0.3
    Qd = np.full(model.n_dof, 1e-3)
    times = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            model.dynamics(Q, Qd)
        times.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(times)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--steps", type=int, default=4000)
    a = p.parse_args()
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    from machine import machine

    print(machine())
    print("thin two-link arm, dt = 1 ms, torque-driven, Simulator.update (step + outputs)")
    print("| theory | stiffening | basis, modes | dof | compiled µs/step | numpy µs/step | ratio "
          "| compiled µs/eval | numpy µs/eval |")
    print("|---|---|---|---|---|---|---|---|---|")
    for basis in ("eigen", "eigen+static"):
        for theory in ("euler_bernoulli", "timoshenko"):
            for stiff in (True, False):
                row = {}
                for compiled in (True, False):
                    m = ChainModel(ChainParams(links=thin(theory, basis), stiffening=stiff), compiled=compiled)
                    sim = Simulator(m, SimSettings(command_timeout=0.0))
                    sim.command_torque(np.array([20.0, 1.0]))
                    for _ in range(20):
                        sim.update()  # compile / warm up
                    n = a.steps if compiled else a.steps // 20
                    row[compiled] = (per_step(sim, n), per_eval(m, n), m.n_dof)
                c, r = row[True], row[False]
                print(f"| {theory} | {'on' if stiff else 'off'} | {basis}, {3 if basis == 'eigen' else 2} "
                      f"| {c[2]} | {c[0]:.1f} | {r[0]:.0f} | {r[0] / c[0]:.0f}× | {c[1]:.1f} | {r[1]:.0f} |",
                      flush=True)


if __name__ == "__main__":
    main()
