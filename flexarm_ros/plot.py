"""`plot`: draw a recorded or offline run — bag (rosbag2 directory or .mcap) or CSV in, PNG out.

    python -m flexarm_ros.plot run/ --out run.png          # a `record` or `offline --out run.mcap` bag
    python -m flexarm_ros.plot offline.csv --out run.png
    python -m flexarm_ros.plot run/ --out part.png --window 1:3     # t = 1 … 3 s only

Five panels in the figures' style: joint angles, joint rates, joint torques, tip deflection of each
link (in its own body frame), root bending moment of each link. A recorded run that faulted (its
/diagnostics at ERROR) is drawn up to the fault, marked, and scaled to what came before it. Sensor topics recorded at a lower
rate than /joint_states are drawn sample-and-hold.
"""
from __future__ import annotations

import argparse
import sys

from .runs.plots import plot_run


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="plot", description=__doc__.split("\n\n")[0])
    p.add_argument("run", help="rosbag2 directory, .mcap file or .csv file")
    p.add_argument("--out", default="run.png", help="PNG to write (default run.png)")
    p.add_argument("--title", default=None)
    p.add_argument("--window", default=None, metavar="T0:T1", help="draw only t = T0 … T1 s (simulation time)")
    args = p.parse_args(argv)
    window = None
    if args.window is not None:
        try:
            a, b = (float(x) for x in args.window.split(":"))
            if not b > a:
                raise ValueError
            window = (a, b)
        except ValueError:
            print(f"plot: --window {args.window!r}: write T0:T1 with T0 < T1, s", file=sys.stderr)
            return 2
    from .runs.run_data import fault_time, read_run

    try:
        cols, data = read_run(args.run)
        t_fault = fault_time(args.run)
    except (OSError, ValueError) as exc:
        print(f"plot: {args.run}: {exc}", file=sys.stderr)
        return 1
    try:
        plot_run(cols, data, args.out, args.title if args.title is not None else args.run, fault_time=t_fault,
                 window=window)
    except ValueError as exc:
        if window is None:
            raise
        print(f"plot: --window: {exc}", file=sys.stderr)
        return 2
    if t_fault is not None:
        print(f"plot: the run faulted at t = {t_fault:.6f} s (/diagnostics at ERROR): marked, the axes end there",
              file=sys.stderr)
    shown = (max(window[0], data[0, 0]), min(window[1], data[-1, 0])) if window else (data[0, 0], data[-1, 0])
    print(f"wrote {args.out} ({len(data)} samples, t = {data[0, 0]:g} … {data[-1, 0]:g} s; drawn {shown[0]:g} … "
          f"{shown[1]:g} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
