"""Offline run of a configuration with a manoeuvre, written to CSV (no ROS needed).

    python -m flexarm_ros.offline --config config/thin_arm.yaml --maneuver paper --out thin.csv

Columns (SI): t [s]; theta<i> [rad]; theta_dot<i> [rad/s]; tau<i> [N m] (the joint
torques the prescribed motion needs); tip_u<i>, tip_v<i> [m] (axial and
transverse tip deflection of link i in its own body frame); root_moment<i>
[N m]; root_shear<i> [N]; tip_x, tip_y [m] (end effector, world frame).
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

from .core.config import ConfigError
from .runs import run_data
from .cli.arms import add_config_arguments, arm_of
from .core.config import assignments
from .runs.offline import (SPIN_ANGLE_PER_STEP, STEPS_PER_TS, TARGET_ERROR, WARN_ERROR, OfflineOptions, run,
                           write_csv)


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="offline", description=__doc__.split("\n\n")[0])
    add_config_arguments(p)
    p.add_argument("--maneuver", choices=("paper", "spinup"), default="paper",
                   help="paper: joint 1 deploys 90°→0° while joint 2 spins up; spinup: joint 1 spins up")
    p.add_argument("--Ts", type=float, default=15.0, help="manoeuvre time T_s, s (default 15)")
    p.add_argument("--omega-s", type=float, default=None,
                   help="final spin rate ω_s, rad/s (default: 1 for links ≥ 1 m, 100 for shorter)")
    p.add_argument("--t-end", type=float, default=20.0, help="run length, s (default 20)")
    p.add_argument("--theory", choices=("euler_bernoulli", "timoshenko"), default=None,
                   help="override every link's beam theory")
    p.add_argument("--stiffening", choices=("on", "off"), default=None, help="override the stiffening model")
    p.add_argument("--modes", type=int, default=None, help="override the number of modes per field")
    p.add_argument("--basis", choices=("eigen", "eigen+static"), default=None, help="override the bending basis")
    p.add_argument("--paper-basis", action="store_true",
                   help="the paper's discretisation: basis eigen, 3 modes (default: the converged eigen+static)")
    p.add_argument("--dt", type=float, default=None,
                   help=f"fixed step, s (default: min(T_s/{STEPS_PER_TS}, {SPIN_ANGLE_PER_STEP}/ω_s), halved until "
                        f"the step-doubling estimate is below {100 * TARGET_ERROR:g} %% of peak)")
    p.add_argument("--no-estimate", action="store_true",
                   help="skip the step-doubling error estimate (a run at 2·dt) and the refinement it drives")
    p.add_argument("--reference", action="store_true", help="use the adaptive Radau reference instead")
    p.add_argument("--every", type=int, default=1, help="write every k-th step (default 1)")
    p.add_argument("--out", default="offline.csv",
                   help="file to write, format by suffix: .csv, or .mcap (a rosbag2 directory named without the "
                        "suffix, MCAP storage, the topics `record` takes; default offline.csv)")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    return p


def main(argv=None) -> int:
    args = build_parser().parse_args(argv)
    for name in ("Ts", "t_end"):
        v = getattr(args, name)
        if not (math.isfinite(v) and v > 0):
            print(f"offline: --{name.replace('_', '-')}: must be > 0, got {v}", file=sys.stderr)
            return 2
    try:
        options = {k: v for k, v in vars(args).items() if k not in ("out", "set")}
        cols, data, info = run(OfflineOptions(**options, set=assignments(args.set)))
    except ConfigError as exc:
        print(f"offline: configuration error: {exc}", file=sys.stderr)
        return 1
    if args.out.endswith(".mcap"):
        out = str(Path(args.out).with_suffix(""))
        arm = arm_of(args)  # link and joint names as the node reads them
        run_data.write_bag(out, cols, data, arm.link_names, arm.joint_names)
        where = f"the bag {out}/"
    else:
        write_csv(args.out, cols, data)
        where = args.out
    est = info["error_estimate"]
    msg = f"wrote {len(data)} rows to {where} (dt = {info['dt']:g} s, {info['n_dof']} dof, " \
          f"{info['wall_s']:.2f} s wall, real-time factor {args.t_end / info['wall_s']:.1f}" \
          f"{'' if math.isnan(est) else f', estimated error {100 * est:.2g} % of peak (step doubling)'})"
    print(msg, file=sys.stderr)
    if est > WARN_ERROR:
        print(f"offline: warning: the estimated error {100 * est:.2g} % of peak exceeds {100 * WARN_ERROR:g} %; "
              f"pass a smaller --dt (now {info['dt']:g} s)", file=sys.stderr)
    if info["fault"]:
        print(f"offline: stopped early: {info['fault']}", file=sys.stderr)
        return 3
    return 0


if __name__ == "__main__":
    sys.exit(main())
