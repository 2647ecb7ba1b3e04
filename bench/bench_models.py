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
from flexarm_ros.core.actuators import ActuatorParams  # noqa: E402
from flexarm_ros.core.chain import ChainModel  # noqa: E402
from flexarm_ros.core.config import parameters_from_yaml  # noqa: E402
from flexarm_ros.core.simulator import Simulator  # noqa: E402
from flexarm_ros.core.arm import build_configuration, flat_parameters, arm_values  # noqa: E402


def settings_for(case: str):
    over = {"sensor_rate": 1000.0 if case != "sensors at 100 Hz" else 100.0, "command_timeout": 0.0}
    if case.startswith("sensors") or case == "both":
        over.update(flat_parameters(parameters_from_yaml(str(ROOT / "config" / "sensor_noise_example.yaml"))))
    chain, settings, _ = build_configuration(arm_values(str(ROOT / "config" / "thin_arm.yaml"), over))
    if case in ("actuators", "both"):
        settings.actuators = ActuatorParams.make(2, resistance=2.6, torque_constant=0.05, back_emf_constant=0.05,
                                                 gear_ratio=100.0, voltage_limit=48.0, torque_bandwidth=200.0,
                                                 coulomb_friction=0.5, coulomb_velocity=0.05)
    return chain, settings


def per_step(case: str, steps: int, repeat: int) -> float:
    chain, settings = settings_for(case)
    model = ChainModel(chain)
    best = np.inf
    for _ in range(repeat):
        sim = Simulator(model, settings)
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
