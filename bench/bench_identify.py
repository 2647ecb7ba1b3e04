"""What one closed-loop replay of the real rig costs: the calibration's unit of work.

    python bench/bench_identify.py [--seconds 10] [--repeat 3]
    python bench/bench_identify.py --score      # the presets' RMS errors on the fit and the held-out half

The Quanser 2-DOF Serial Flexible Link's recorded run (test/data/quanser_2dsfl) replayed through the
calibrated preset, the rig's LQR, its amplifier offsets and its forward-Euler logger filters at the
identify job's 0.5 ms step (config/identify_quanser_2dsfl.yaml), for --seconds of the recording: wall
time per replayed second, best of --repeat, (a) as identify runs it — each 2 ms sample's four steps in
one compiled call (Simulator.hold) — and (b) step by step from Python (Simulator.update), with their ratio. The two
give the same channels bit for bit (checked here). A fit costs (free parameters + 1) replays per
iteration; single core, a shared machine: quote the ratio with the machine line.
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


def problem(seconds: float, preset: str = "quanser_2dof_serial_flexible_link.yaml", start: float = 0.0):
    from flexarm_ros import identify
    from flexarm_ros.core.config import parameters_from_yaml

    job = identify.job_options(ROOT / "config" / "identify_quanser_2dsfl.yaml")
    values = parameters_from_yaml(str(ROOT / "config" / preset))
    return identify.problem_of(job, values, segments=[(start, start + seconds)])


#: the recording's halves: the job fits the first, the second is held out (docs/lab_arms.md)
HALVES = {"fit half": (0.0, 51.0), "held-out half": (51.0, 102.17)}


def scores() -> int:
    """--score: the data-sheet and the calibrated presets replayed over the whole run (from t = 0, as identify
    replays), RMS error of each half: hubs in degrees, deflections (gauge angles) in % of the signal."""
    from math import degrees

    from flexarm_ros.calibration.identify import score

    print(machine())
    print("the rig's recording replayed from t = 0 through each preset (the rig's LQR, its amplifier offsets and "
          "logger filters, 0.5 ms); RMS error per half")
    print("| preset | half | stage 1 hub | stage 1 deflection | stage 2 hub | stage 2 deflection |")
    print("|---|---|---|---|---|---|")
    for preset in ("quanser_2dof_serial_flexible_link_datasheet.yaml", "quanser_2dof_serial_flexible_link.yaml"):
        prob = problem(102.17, preset)
        sim = prob.simulate()
        for half, seg in HALVES.items():
            r = {(c, j): (rms, rel) for _, c, j, _, rms, rel in score(prob, sim, [seg]).rows}
            cells = [f"{degrees(r[('theta', j)][0]):.3f}° | {100 * r[('gauge_angle', j)][1]:.1f} %" for j in (0, 1)]
            print(f"| {preset} | {half} ({seg[0]:g}–{seg[1]:g} s) | " + " | ".join(cells) + " |")
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="recording seconds replayed")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--score", action="store_true", help="instead: each preset's RMS errors on each half of the run")
    args = ap.parse_args(argv)
    if args.score:
        return scores()
    from flexarm_ros.calibration import replay

    prob = problem(args.seconds)
    held = replay._Stepped.hold

    def stepwise(self, command, steps, output="torque"):  # the Simulator's update() per step, not its hold
        sim = self.sim
        (sim.command_voltage if output == "voltage" else sim.command_torque)(np.asarray(command, dtype=float))
        for _ in range(steps):
            if not sim.update():
                return sim.status.fault
        return ""

    times, outputs = {}, {}
    prob.simulate()  # warm: the kernel from numba's cache, the recording's arrays
    for name, hold in (("held (identify)", held), ("step by step", stepwise)):
        replay._Stepped.hold = hold
        best = np.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            outputs[name] = prob.simulate()
            best = min(best, time.perf_counter() - t0)
        times[name] = best
    replay._Stepped.hold = held
    a, b = outputs.values()
    same = all(np.array_equal(a[k], b[k], equal_nan=True) if isinstance(a[k], np.ndarray) else a[k] == b[k]
               for k in a)
    print(machine())
    print(f"closed-loop replay of {args.seconds:g} s of the rig's recording at 0.5 ms (best of {args.repeat}); "
          f"outputs identical: {same}")
    print("| replay | s per replayed s | ratio to held |")
    print("|---|---|---|")
    for name, t in times.items():
        print(f"| {name} | {t / args.seconds:.3f} | {t / times['held (identify)']:.2f} |")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
