"""`plot`: draw a recorded or offline run — bag (rosbag2 directory or .mcap) or CSV in, PNG out.

    python -m flexarm_ros.plot run/ --out run.png          # a `record` or `offline --out run.mcap` bag
    python -m flexarm_ros.plot offline.csv --out run.png

Five panels in the figures' style: joint angles, joint rates, joint torques, tip deflection of each
link (in its own body frame), root bending moment of each link. A recorded run that faulted (its
/diagnostics at ERROR) is drawn up to the fault, marked, and scaled to what came before it. Sensor topics recorded at a lower
rate than /joint_states are drawn sample-and-hold.
"""
from __future__ import annotations

import argparse
import sys

import numpy as np


def plot_run(cols: list[str], data: np.ndarray, out: str, title: str = "", reference=None, target=None,
             fault_time: float | None = None) -> None:
    """The run's angles, rates, torques, tip deflections and root moments against simulation time, to a PNG.

    reference: (t (K,) s, θ_ref (K, N) rad) drawn wide and pale, in each joint's colour (evaluate's trajectory);
    target: (N,) rad drawn dashed; fault_time: s, the run faulted there — marked, and the axes end there,
    scaled to what came before it (a diverging state's last samples would flatten everything else)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = data[:, 0]
    N = sum(c.startswith("theta") and not c.startswith("theta_dot") for c in cols)
    before = np.ones(t.size, bool) if fault_time is None else t <= fault_time
    if fault_time is not None and before.sum() > 20:
        # the divergence that the fault detector caught grows over the last samples before it
        before[np.flatnonzero(before)[-max(2, before.sum() // 50):]] = False
    fig, axes = plt.subplots(5, 1, figsize=(8.6, 10.5), dpi=110, sharex=True)
    panels = [("theta", "θ [rad]"), ("theta_dot", "θ̇ [rad/s]"), ("tau", "τ [N m]"),
              ("tip_v", "tip deflection v(L) [m]"), ("root_moment", "root moment [N m]")]
    for ax, (a, label) in zip(axes, panels):
        lo, hi = np.inf, -np.inf
        for i in range(N):
            y = data[:, cols.index(f"{a}{i + 1}")]
            ax.plot(t, y, lw=1.3, color=f"C{i}", label=f"{a}{i + 1}")
            if np.isfinite(y[before]).any():
                lo, hi = min(lo, np.nanmin(y[before])), max(hi, np.nanmax(y[before]))
            if a == "theta" and target is not None:
                ax.axhline(target[i], ls="--", lw=1.0, color=f"C{i}", alpha=0.8, label=f"target{i + 1}")
                lo, hi = min(lo, target[i]), max(hi, target[i])
            if a == "theta" and reference is not None:
                # wide and pale beneath the run, in the joint's colour: visible where the run follows it
                ax.plot(reference[0], reference[1][:, i], "-", lw=5.0, color=f"C{i}", alpha=0.3, zorder=1,
                        label=f"reference{i + 1}")
        if fault_time is not None:
            ax.axvline(fault_time, color="r", lw=1.2)
            if np.isfinite(lo) and hi > lo:
                pad = 0.08 * (hi - lo)
                ax.set_ylim(lo - pad, hi + pad)
        ax.set_ylabel(label)
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    if fault_time is not None:
        axes[0].annotate(f"fault at t = {fault_time:.3f} s", (fault_time, 1.0), xycoords=("data", "axes fraction"),
                         xytext=(-4, -4), textcoords="offset points", ha="right", va="top", color="r", fontsize=8)
        axes[-1].set_xlim(t[0], fault_time + 0.02 * max(fault_time - t[0], 1e-9))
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
    from .records import fault_time, read_run

    try:
        cols, data = read_run(args.run)
        t_fault = fault_time(args.run)
    except (OSError, ValueError) as exc:
        print(f"plot: {args.run}: {exc}", file=sys.stderr)
        return 1
    plot_run(cols, data, args.out, args.title if args.title is not None else args.run, fault_time=t_fault)
    if t_fault is not None:
        print(f"plot: the run faulted at t = {t_fault:.6f} s (/diagnostics at ERROR): marked, the axes end there",
              file=sys.stderr)
    print(f"wrote {args.out} ({len(data)} samples, t = {data[0, 0]:g} … {data[-1, 0]:g} s)", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
