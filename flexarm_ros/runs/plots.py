"""Drawings of a run (a recording, an offline run or evaluate's): matplotlib, Agg, PNG out. No ROS."""
from __future__ import annotations

import numpy as np


def plot_run(cols: list[str], data: np.ndarray, out: str, title: str = "", reference=None, target=None,
             fault_time: float | None = None, tolerance: float | None = None, settling_time: float | None = None,
             disturbances=(), window: tuple | None = None) -> dict:
    """The run's angles, rates, torques, tip deflections and root moments against simulation time, to a PNG.

    reference: (t (K,) s, θ_ref (K, N) rad) drawn wide and pale, in each joint's colour (evaluate's trajectory);
    target: (N,) rad drawn dashed, with tolerance (rad) its band shaded (evaluate's settling band) and
    settling_time (s) marked where the angles entered it for good; disturbances: [(t_start, t_end)] s, shaded
    on every panel (the torque pulses); window: (t0, t1) s, the part drawn; fault_time: s, the run faulted
    there — marked, and the axes end there, scaled to what came before it (a diverging state's last samples
    would flatten everything else). Returns what was drawn: {"legends": [each panel's legend entries],
    "xlim": (t0, t1) s}."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    if window is not None:
        keep = (data[:, 0] >= window[0]) & (data[:, 0] <= window[1])
        if not keep.any():
            raise ValueError(f"window {window[0]:g} … {window[1]:g} s: no sample of the run "
                             f"({data[0, 0]:g} … {data[-1, 0]:g} s)")
        data = data[keep]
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
                if tolerance:
                    ax.axhspan(target[i] - tolerance, target[i] + tolerance, color=f"C{i}", alpha=0.12, lw=0,
                               label=f"±{tolerance:g} rad" if i == 0 else None)
            if a == "theta" and reference is not None:
                # wide and pale beneath the run, in the joint's colour: visible where the run follows it
                ax.plot(reference[0], reference[1][:, i], "-", lw=5.0, color=f"C{i}", alpha=0.3, zorder=1,
                        label=f"reference{i + 1}")
        for k, (d0, d1) in enumerate(disturbances):
            ax.axvspan(d0, d1, color="0.5", alpha=0.2, lw=0, label="disturbance" if k == 0 else None)
        if a == "theta" and settling_time is not None and np.isfinite(settling_time):
            ax.axvline(settling_time, color="k", ls=":", lw=1.2, label=f"settled, {settling_time:.3f} s")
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
    elif window is not None:
        axes[-1].set_xlim(max(window[0], t[0]), min(window[1], t[-1]))
    axes[-1].set_xlabel("t [s] (simulation time)")
    if title:
        import textwrap

        axes[0].set_title("\n".join(textwrap.wrap(title, 90)), fontsize=10)
    fig.tight_layout()
    fig.savefig(out)
    drawn = {"legends": [[x.get_text() for x in ax.get_legend().get_texts()] for ax in axes],
             "xlim": tuple(float(x) for x in axes[-1].get_xlim())}
    plt.close(fig)
    return drawn
