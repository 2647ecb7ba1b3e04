"""Compile the step kernel into numba's cache ahead of the first start (set-up time, or the sim's first
start after an install). Above the simulator: it builds one small arm and steps it.

    python -m flexarm_ros.core.kernel_cache          # what scripts/setup.sh runs: every function
    python -m flexarm_ros.core.kernel_cache --sim    # the sim node's only (./run_sim.sh's runtime set-up)
"""
from __future__ import annotations

import time

import numpy as np

from . import kernel


def warm_up(everything: bool = True) -> float:
    """Compile every kernel function into the cache — the step, the held loop and the breakaway level
    (Simulator.update / hold with friction), the run loop (GeneralizedAlpha.run), B arms at once (ArmBatch,
    one by one and in lanes) — on a small arm; wall s taken. everything=False: only the sim node's
    (kernel.SIM_FUNCTIONS, about half the time; the rest compile at their first call). The
    signatures do not depend on the arm (float64 arrays and ints), so any configuration reuses them
    (kernel.cache_is_warm checks them)."""
    from .arm import build_arm
    from .batch import ArmBatch

    t0 = time.perf_counter()
    arm = build_arm(None, {"actuator.coulomb_friction": 0.1, "actuator.static_friction": [0.2, 0.0],
                           "command_timeout": 0.0})
    sim = arm.simulator()
    sim.command_torque(np.array([1.0, 0.1]))
    sim.update()
    sim.hold(2)
    sim.outputs  # noqa: B018 - assembling them compiles nothing more, but keeps the path whole
    arm.model.outputs(sim.t, sim.state.Q, sim.state.Qd, sim.state.Qdd)
    if not everything:
        return time.perf_counter() - t0
    sim.stepper.run(sim.state, 2, tau=np.zeros(2))
    batch = ArmBatch(arm, 2, threads=1)
    batch.reset(slice(None), [0.0, 0.0])
    batch.advance(np.zeros((2, 2)), 2)  # the threaded call compiles nothing more: its blocks are advance_many's
    return time.perf_counter() - t0


if __name__ == "__main__":
    import sys

    sim_only = "--sim" in sys.argv[1:]
    if not kernel.AVAILABLE:
        print("flexarm_ros: numba not available; the numpy step runs (no kernel to compile)")
    elif kernel.cache_is_warm(kernel.SIM_FUNCTIONS if sim_only else None):
        print("flexarm_ros: step kernel already compiled (numba cache warm)")
    else:
        which = "; the sim node's functions only" if sim_only else ""
        print(f"flexarm_ros: compiling the step kernel into numba's cache (once per install, ~1-4 min by the "
              f"machine{which}) ...", flush=True)
        print(f"flexarm_ros: compiled in {warm_up(everything=not sim_only):.1f} s")
