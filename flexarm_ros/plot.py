"""`plot`: draw a recorded or offline run — bag (rosbag2 directory or .mcap) or CSV in, PNG out.

    python -m flexarm_ros.plot run/ --out run.png          # a `record` or `offline --out run.mcap` bag
    python -m flexarm_ros.plot offline.csv --out run.png

Four panels in the figures' style: joint angles and rates, joint torques, tip deflection of each
link (in its own body frame), root bending moment of each link. Sensor topics recorded at a lower
rate than /joint_states are drawn sample-and-hold.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np


def plot_run(cols: list[str], data: np.ndarray, out: str, title: str = "", reference=None) -> None:
    """The run's angles, torques, tip deflections and root moments against simulation time, to a PNG.

    reference: (t (K,) s, θ_ref (K, N) rad) drawn dotted on the angle panel (evaluate's trajectory)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = data[:, 0]
    N = sum(c.startswith("theta") and not c.startswith("theta_dot") for c in cols)
    fig, axes = plt.subplots(4, 1, figsize=(7.0, 9.0), dpi=110, sharex=True)
    panels = [("theta", "theta_dot", "θ [rad], θ̇ [rad/s] (dashed)"), ("tau", None, "τ [N m]"),
              ("tip_v", None, "tip deflection v(L) [m]"), ("root_moment", None, "root moment [N m]")]
    for ax, (a, b, label) in zip(axes, panels):
        for i in range(N):
            line = ax.plot(t, data[:, cols.index(f"{a}{i + 1}")], lw=1.3, label=f"{a}{i + 1}")[0]
            if b:
                ax.plot(t, data[:, cols.index(f"{b}{i + 1}")], "--", lw=1.0, color=line.get_color(),
                        label=f"{b}{i + 1}")
        if a == "theta" and reference is not None:
            for i in range(N):
                ax.plot(reference[0], reference[1][:, i], ":", lw=1.6, color="k", label=f"θ_ref{i + 1}")
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="best")
    axes[-1].set_xlabel("t [s] (simulation time)")
    if title:
        axes[0].set_title(title)
    fig.tight_layout()
    fig.savefig(out)
    plt.close(fig)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="plot", description=__doc__.split("\n\n")[0])
    p.add_argument("run", help="rosbag2 directory, .mcap file or .csv file")
    p.add_argument("--out", default="run.png", help="PNG to write (default run.png)")
    p.add_argument("--title", default=None)
    args = p.parse_args(argv)
    from .records import read_run

    try:
        cols, data = read_run(args.run)
    except (OSError, ValueError) as exc:
        print(f"plot: {args.run}: {exc}", file=sys.stderr)
        return 1
    plot_run(cols, data, args.out, args.title if args.title is not None else args.run)
    print(f"wrote {args.out} ({len(data)} samples, t = {data[0, 0]:g} … {data[-1, 0]:g} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
