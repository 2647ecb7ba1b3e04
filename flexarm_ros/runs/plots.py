"""Drawings of a run (a recording, an offline run or evaluate's): matplotlib, Agg, PNG out. No ROS."""
from __future__ import annotations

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
