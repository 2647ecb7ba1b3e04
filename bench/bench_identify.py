"""What one closed-loop replay of the real rig costs: the calibration's unit of work.

    python bench/bench_identify.py [--seconds 10] [--repeat 3]
    python bench/bench_identify.py --score      # the presets' RMS errors on each half of the rig's run
    python bench/bench_identify.py --swing      # the held-back run's staircase: the amplifier's speed ceiling
    python bench/bench_identify.py --job-against REV [--runs 1]   # a whole identify job, this tree against REV

The Quanser 2-DOF Serial Flexible Link's recorded run (test/data/quanser_2dsfl) replayed through the
calibrated preset, the rig's LQR, its amplifier offsets and its forward-Euler logger filters at the
identify job's 0.5 ms step (config/identify_quanser_2dsfl.yaml), for --seconds of the recording: wall
time per replayed second, best of --repeat, (a) as identify runs it — each 2 ms sample's four steps in
one compiled call (Simulator.hold) — and (b) step by step from Python (Simulator.update), with their ratio. The two
give the same channels bit for bit (checked here). A fit costs (free parameters + 1) replays per
iteration; single core, a shared machine: quote the ratio with the machine line.

--job-against REV: REV's identify job (its config/identify_quanser_2dsfl.yaml, the same file in both trees)
run whole, as a user runs it (`python -m flexarm_ros.identify --job …`, two processes for the Jacobian), by
this tree and by a git worktree of REV, in turn A B A B: each run's wall time, the ratio pair by pair, and
each tree's replays, cost and fitted values (equal fitted values: the same fit, only faster).
"""
from __future__ import annotations

import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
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


#: the recording's halves: the job cross-validates them, then fits both (docs/lab_arms.md)
HALVES = {"first half": (0.0, 51.0), "second half": (51.0, 102.17)}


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


def swing(preset: str = "quanser_2dof_serial_flexible_link.yaml") -> int:
    """--swing: the manoeuvre of the rig's held-back run (issue #40: a stage-1 staircase 0, ±5, ±10, ±20, ±30°,
    stage 2 held at 0), each step shaped as the recorded run's set-point moves are, replayed in closed loop
    through the rig's LQR and the preset with and without its amplifiers' supply ceiling: the stage-1 hub's
    peak rate (the rig's levels off at 1.44–1.48 rad/s for 0.3 s in its +30° → −30° swing) and how long
    it stays within 3 % of it."""
    from math import radians

    from flexarm_ros import identify
    from flexarm_ros.calibration import replay
    from flexarm_ros.calibration.recording import load
    from flexarm_ros.core.arm import build_arm

    job = identify.job_options(ROOT / "config" / "identify_quanser_2dsfl.yaml")
    rec = load(job["recording"], identify._mapping_of(job["map"]))
    r1 = rec.need("setpoint")[:, 0]
    shape = r1[: int(np.searchsorted(rec.t, 0.8))] / r1[int(np.searchsorted(rec.t, 0.8))]  # the first move, 0 → 1
    levels = [0, 5, -5, 10, -10, 20, -20, 30, -30, 0]
    period, hold_s = 0.002, 4.0
    t = np.arange(0, hold_s * len(levels), period)
    sp = np.zeros((t.size, 2))
    k_hold = int(round(hold_s / period))
    for i in range(1, len(levels)):
        a, b = radians(levels[i - 1]), radians(levels[i])
        k0 = i * k_hold
        sp[k0:, 0] = b
        sp[k0:k0 + shape.size, 0] = a + (b - a) * shape
    print(machine())
    steps = ", ".join(f"{v:+d}°" for v in levels)
    print(f"the held-back run's staircase (stage 1 {steps}, {hold_s:g} s each, stage 2 at 0) through {preset} and "
          f"the rig's LQR at 0.5 ms; the stage-1 hub's rate")
    print("| drive | peak rate, rad/s | within 3 % of it for, s | peak rate in the +30° → −30° swing |")
    print("|---|---|---|---|")
    drives = (("the preset's (its 28 V ceiling)", {}),
              ("an ideal current source", {"actuator.voltage_limit": [0.0, 0.0]}))
    for label, changes in drives:
        arm = build_arm(str(ROOT / "config" / preset), changes)
        rep = replay.closed_loop(arm, identify.controller_factory(job["controller"])(), t, sp, [0.0, 0.0],
                                 dt=float(job["dt"]), gauge_start=job.get("gauge_start"))
        w = np.abs(rep.theta_dot[:, 0])
        big = (t >= 8 * hold_s) & (t < 9 * hold_s)
        print(f"| {label} | {w.max():.3f} | {np.sum(w >= 0.97 * w.max()) * period:.3f} | {w[big].max():.3f} |")
    return 0


def job_against(rev: str, runs: int) -> int:
    """--job-against REV (see the module's docstring)."""
    job = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:config/identify_quanser_2dsfl.yaml"],
                         check=True, capture_output=True, text=True).stdout
    name = "_bench_identify_job.yaml"  # in each tree's config/: the job's paths are relative to its file
    tmp = Path(tempfile.mkdtemp(prefix="bench_identify_"))
    other = tmp / "tree"
    subprocess.run(["git", "-C", str(ROOT), "worktree", "add", "-q", "--detach", str(other), rev], check=True)
    trees = {"this tree": ROOT, rev: other}
    try:
        for tree in trees.values():
            (tree / "config" / name).write_text(job)
        path = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and Path(p) != ROOT]

        def env(tree):
            return {**os.environ, "PYTHONPATH": os.pathsep.join([str(tree), *path])}

        def out_dir(k, tree):
            return tmp / f"out_{k}_{'this' if tree == ROOT else 'rev'}"

        # REV's kernel into its own numba cache first (its __pycache__), so that no run times a compile
        subprocess.run([sys.executable, "-m", "flexarm_ros.core.kernel_cache"], cwd=other, env=env(other),
                       check=True, capture_output=True)
        walls: dict[str, list[float]] = {k: [] for k in trees}
        for k in range(runs):
            for label, tree in trees.items():
                out = out_dir(k, tree)
                t0 = time.perf_counter()
                subprocess.run([sys.executable, "-m", "flexarm_ros.identify", "--job", str(tree / "config" / name),
                                "--out-dir", str(out), "--no-progress"], cwd=tree, env=env(tree), check=True,
                               capture_output=True)
                walls[label].append(time.perf_counter() - t0)
        print(machine())
        print(f"the identify job of {rev} (config/identify_quanser_2dsfl.yaml there), whole, {runs} run(s) each, "
              f"in turn; this tree against {rev}")
        print("| tree | wall s per run | replays | cost start → fitted |")
        print("|---|---|---|---|")
        results = {}
        for label, tree in trees.items():
            results[label] = json.loads((out_dir(0, tree) / "result.json").read_text())
            r = results[label]
            print(f"| {label} | {', '.join(f'{w:.1f}' for w in walls[label])} | {r['evaluations']} | "
                  f"{r['cost_start']:.4g} → {r['cost']:.4g} |")
        ratios = [a / b for a, b in zip(*walls.values())]
        print(f"wall time ratio, this tree / {rev}, pair by pair: " + ", ".join(f"{q:.2f}" for q in ratios))
        print(f"| parameter | this tree | {rev} | difference / this tree's standard error |")
        print("|---|---|---|---|")
        mine, theirs = results["this tree"], results[rev]
        for key, v in mine["values"].items():
            w = theirs["values"].get(key)
            se = mine["stderr"].get(key)
            d = "" if w is None or not se else f"{(v - w) / se:+.2f}"
            print(f"| `{key}` | {v:.5g} | {'' if w is None else f'{w:.5g}'} | {d} |")
        return 0
    finally:
        (ROOT / "config" / name).unlink(missing_ok=True)
        subprocess.run(["git", "-C", str(ROOT), "worktree", "remove", "--force", str(other)], capture_output=True)
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--seconds", type=float, default=10.0, help="recording seconds replayed")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--score", action="store_true", help="instead: each preset's RMS errors on each half of the run")
    ap.add_argument("--swing", action="store_true", help="instead: the held-back run's staircase, the stage-1 hub's "
                    "peak rate with and without the amplifiers' ceiling")
    ap.add_argument("--job-against", metavar="REV", help="instead: REV's identify job run whole by this tree and "
                    "by REV, in turn")
    ap.add_argument("--runs", type=int, default=1, help="with --job-against: runs of each tree")
    args = ap.parse_args(argv)
    if args.job_against:
        return job_against(args.job_against, args.runs)
    if args.score:
        return scores()
    if args.swing:
        return swing()
    from flexarm_ros.core.simulator import Simulator

    prob = problem(args.seconds)
    held = Simulator.hold

    def stepwise(self, n):  # the Simulator's update() per step, not its hold
        return all(self.update() for _ in range(n))

    times, outputs = {}, {}
    prob.simulate()  # warm: the kernel from numba's cache, the recording's arrays
    for name, hold in (("held (identify)", held), ("step by step", stepwise)):
        Simulator.hold = hold
        best = np.inf
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            outputs[name] = prob.simulate()
            best = min(best, time.perf_counter() - t0)
        times[name] = best
    Simulator.hold = held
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
