"""A README command timed as a user runs it: the machine line, the command's own output, its wall time.

    python bench/timed.py [--runs 1] -- python -m flexarm_ros.sweep config/sweep_example.yaml --out sweep_out

For the figures that are a whole command's duration (the sweep example, training, an identify job): the
results file then holds the output the figure is read from, under the date, commit and machine. Runs the
command --runs times (its output is printed for the first only) and prints each wall time, min and max,
and the exit codes (a command may exit 1 by design: the sweep when a case fails).
"""
from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
import time

from machine import machine


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--runs", type=int, default=1)
    p.add_argument("command", nargs=argparse.REMAINDER, help="-- then the command")
    a = p.parse_args()
    cmd = a.command[1:] if a.command[:1] == ["--"] else a.command
    if not cmd:
        p.error("command: give it after --")
    print(machine())
    print(f"$ {shlex.join(cmd)}")
    walls, codes = [], []
    for k in range(a.runs):
        t0 = time.perf_counter()
        r = subprocess.run(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
        walls.append(time.perf_counter() - t0)
        codes.append(r.returncode)
        if k == 0:
            print(r.stdout.rstrip())
    print(f"wall time over {a.runs} run(s): " + ", ".join(f"{w:.1f} s" for w in walls)
          + f" (min {min(walls):.1f} s, max {max(walls):.1f} s); exit codes {codes}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
