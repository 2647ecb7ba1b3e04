"""What the sensor and actuator models cost per step: Simulator.update on the thin arm at dt = 1 ms.

    python bench/bench_models.py [--steps 5000] [--repeat 5]

Cases: exact (the default); every sensor model of config/sensor_noise_example.yaml (joint sensors
sampled every step, the flexible-arm sensors at the default sensor_rate of 100 Hz, and at 1 kHz, the
dearest setting; that file also turns the torque lag on); the actuator models alone (DC motor on both
joints, torque lag, Coulomb friction); and all of them. Printed: µs per step (best
of --repeat), and each case's ratio to the exact one. Single core, a shared machine: the ratios are
the figure to quote, with the machine line.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench.machine import machine  # noqa: E402
from flexarm_ros.core.arm import build_arm, flat_parameters  # noqa: E402
from flexarm_ros.core.config import parameters_from_yaml  # noqa: E402

#: the drive models of the "actuators" cases: a geared DC motor behind a torque lag, with Coulomb friction
DRIVES = {"actuator.resistance": 2.6, "actuator.torque_constant": 0.05, "actuator.back_emf_constant": 0.05,
          "actuator.gear_ratio": 100.0, "actuator.voltage_limit": 48.0, "actuator.torque_bandwidth": 200.0,
          "actuator.coulomb_friction": 0.5, "actuator.coulomb_velocity": 0.05}


def arm_for(case: str):
    """The thin arm (core.arm) with the case's models: the sensor example's, the drives above, or both."""
    over = {"sensor_rate": 1000.0 if case != "sensors at 100 Hz" else 100.0, "command_timeout": 0.0}
    if case.startswith("sensors") or case == "both":
        over.update(flat_parameters(parameters_from_yaml(str(ROOT / "config" / "sensor_noise_example.yaml"))))
    if case in ("actuators", "both"):
        over.update(DRIVES)
    return build_arm(str(ROOT / "config" / "thin_arm.yaml"), over)


def per_step(case: str, steps: int, repeat: int) -> float:
    arm = arm_for(case)
    best = np.inf
    for _ in range(repeat):
        sim = arm.simulator()
        sim.command_torque(np.array([50.0, 5.0]))
        t0 = time.perf_counter()
        for k in range(steps):
            sim.update()
            if k % 10 == 0:  # a controller's rate of new commands
                sim.command_torque(np.array([50.0, 5.0]))
        best = min(best, (time.perf_counter() - t0) / steps)
    return best * 1e6


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--steps", type=int, default=5000)
    p.add_argument("--repeat", type=int, default=5)
    a = p.parse_args()
    print(machine())
    per_step("exact", 50, 1)  # warm: the kernel's first call
    rows = [(case, per_step(case, a.steps, a.repeat)) for case in ("exact", "sensors at 100 Hz", "sensors",
                                                               "actuators", "both")]
    print(f"\nSimulator.update, thin arm, dt = 1 ms, {a.steps} steps, best of {a.repeat}")
    print("| models | µs per step | ratio to exact |")
    print("|---|---|---|")
    for case, us in rows:
        label = {"sensors": "sensors at 1 kHz", "both": "sensors at 1 kHz + actuators"}.get(case, case)
        print(f"| {label} | {us:.1f} | {us / rows[0][1]:.2f} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
