"""`frequencies`: natural frequencies and damping ratios of the flexible modes, and how they move.

    python -m flexarm_ros.frequencies --config config/deluca_siciliano_two_link.yaml --plot freq.png
    python -m flexarm_ros.frequencies --config config/thin_arm.yaml --at "[0, 1.2]" --hold-joints --json

Prints the modes at one configuration (--at, default the configuration's initial_positions): frequency
(Hz), damping ratio, kind (bending / axial), then a sweep of the elbow angle θ2 (two or more links)
for each payload mass (--payload). --plot draws the sweep and the mode shapes at the configuration.
--json prints only {"frequencies_hz": [...], "damping_ratio": [...], ...} at the one configuration
(flexible modes, ascending), for scripts. Joints are free (hub inertias, joint friction included)
unless --hold-joints clamps them. --input voltage: the motor joints driven by a voltage source (their
back-EMF damps the hub; see linearize); default torque, as ~/effort_commands drives them.
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np

from .core.config import ConfigError
from .cli import default_sigpipe
from .cli.arms import add_arm_arguments, drives_for, load_arm


def sweep(arm, theta, elbow, payloads, spin=0.0, hold=False, count=4, drives=None, inputs="torque"):
    """{payload: (len(elbow), count) Hz} of the first `count` flexible modes of the Arm (core.arm) along
    θ2 = elbow (rad), for each payload mass (kg; None: the arm's own)."""
    from .core.linear import frequencies

    out = {}
    for mp in payloads:
        m = arm.model if mp is None else arm.with_values({"payload_mass": float(mp)}).model
        rows = []
        for th2 in elbow:
            th = list(theta)
            if len(th) > 1:
                th[1] = float(th2)
            f = frequencies(m, th, spin, hold, drives, inputs).frequencies_hz[:count]
            rows.append(np.pad(f, (0, count - f.size), constant_values=np.nan))
        out[mp] = np.array(rows)
    return out


def _plot(path, model, theta, sp, elbow, table, count) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from matplotlib.lines import Line2D
    from matplotlib.ticker import LogLocator, ScalarFormatter

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(12, 4.8))
    styles = ("-", "--", ":", "-.")
    # colour = mode, line style = payload: two short legends instead of one entry per (mode, payload)
    for j, (mp, f) in enumerate(table.items()):
        for k in range(count):
            # no markers on a sweep: they hid the line styles
            ax1.plot(np.degrees(elbow), f[:, k], styles[j % 4], color=f"C{k}", lw=1.4,
                     marker=None if elbow.size > 1 else "o")
    ax1.set_xlabel("elbow angle θ2 [deg]")
    ax1.set_ylabel("frequency [Hz] (log scale)")
    ax1.set_yscale("log")
    ax1.yaxis.set_major_locator(LogLocator(base=10, subs=(1.0, 2.0, 5.0)))
    ax1.yaxis.set_major_formatter(ScalarFormatter())
    ax1.yaxis.set_minor_formatter(plt.NullFormatter())
    ax1.grid(True, which="major", alpha=0.3)
    ax1.set_title("flexible modes along the elbow sweep")
    modes = [Line2D([], [], color=f"C{k}", lw=2) for k in range(count)]
    first = ax1.legend(modes, [f"mode {k + 1}" for k in range(count)], fontsize=7, loc="upper left",
                       bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, title="mode", title_fontsize=7)
    ax1.add_artist(first)
    loads = [Line2D([], [], color="k", ls=styles[j % 4]) for j in range(len(table))]
    ax1.legend(loads, [f"{model.params.payload_mass:g} kg (configured)" if mp is None else f"{mp:g} kg"
                       for mp in table], fontsize=7, loc="lower left", bbox_to_anchor=(1.01, 0.0),
               borderaxespad=0.0, title="payload", title_fontsize=7)
    Q0 = np.concatenate([theta, np.zeros(model.n_dof - len(theta))])
    base = model.centerline(Q0, 31)
    reach = float(np.hypot(*base[-1])) or 1.0
    ax2.plot(base[:, 0], base[:, 1], "k-", lw=3, alpha=0.3, label="undeformed")
    for k in range(min(count, sp.shapes.shape[1])):
        # drawn linearly scaled so that the largest displacement of the centre line is 10 % of the reach
        probe = 1e-6 / np.abs(sp.shapes[:, k]).max()
        d = np.abs(model.centerline(Q0 + probe * sp.shapes[:, k], 31) - base).max()
        c = model.centerline(Q0 + probe * (0.1 * reach / d) * sp.shapes[:, k], 31)
        ax2.plot(c[:, 0], c[:, 1], label=f"mode {k + 1}: {sp.frequencies_hz[k]:.3g} Hz ({sp.kind[k]})")
    ax2.set_aspect("equal")
    ax2.set_xlabel("x [m] (base frame)")
    ax2.set_ylabel("y [m]")
    ax2.grid(True, alpha=0.3)
    ax2.set_title(f"mode shapes at θ = [{', '.join(f'{x:.3g}' for x in theta)}] rad\n"
                  "(scaled: largest displacement 10 % of reach)", fontsize=10)
    ax2.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    fig.tight_layout()
    fig.savefig(path, dpi=110)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="frequencies", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])
    add_arm_arguments(p)
    p.add_argument("--json", action="store_true", help="print the modes at the one configuration as JSON, only")
    p.add_argument("--elbow", default="-180:180:25", metavar="FROM:TO:COUNT",
                   help="elbow sweep, degrees (default -180:180:25; write --elbow=-90:90:13 when FROM is negative)")
    p.add_argument("--payload", default=None, metavar="KG,…",
                   help="payload masses of the sweep, kg (default: the configuration's)")
    p.add_argument("--count", type=int, default=4, help="modes in the sweep and the plot (default 4)")
    p.add_argument("--plot", default=None, help="PNG of the sweep and the mode shapes")
    p.add_argument("--input", choices=("torque", "voltage"), default="torque",
                   help="torque (default) or voltage: the motor joints on a voltage source (back-EMF damping)")
    a = p.parse_args(argv)
    default_sigpipe()
    from .core.linear import frequencies

    try:
        arm, theta = load_arm(a)
        model, drives = arm.model, drives_for(arm, a.input)
        sp = frequencies(model, theta, a.spin, a.hold_joints, drives, a.input)
        if a.json:
            print(json.dumps(sp.as_dict()))
            return 0
        try:
            lo, hi, n = a.elbow.split(":")
            elbow = np.radians(np.linspace(float(lo), float(hi), int(n)))
        except ValueError:
            raise ConfigError(f"--elbow: write FROM:TO:COUNT in degrees, got {a.elbow!r}") from None
        try:
            payloads = [None] if a.payload is None else [float(x) for x in a.payload.split(",")]
        except ValueError:
            raise ConfigError(f"--payload: write masses in kg separated by commas, got {a.payload!r}") from None
        if any(mp is not None and mp < 0 for mp in payloads):
            raise ConfigError(f"--payload: masses must be >= 0 kg, got {a.payload!r}")
        if a.count < 1:
            raise ConfigError(f"--count: must be >= 1, got {a.count}")
    except (ConfigError, ValueError, OSError) as exc:
        print(f"frequencies: {exc}", file=sys.stderr)
        return 2
    held = "joints held" if a.hold_joints else "joints free" + (", motors on volts" if a.input == "voltage" else "")
    print(f"flexible modes at theta = {theta} rad, spin {a.spin:g} rad/s, {held}, payload "
          f"{model.params.payload_mass:g} kg (the configuration's; --payload sweeps others) "
          f"({sp.rigid} zero eigenvalues, the free joints' rigid-body motion, not listed)")
    print(f"{'mode':>4}  {'Hz':>12}  {'damping':>8}  kind")
    for k, (f, z, kind) in enumerate(zip(sp.frequencies_hz, sp.damping_ratio, sp.kind)):
        print(f"{k + 1:>4}  {f:>12.5g}  {z:>8.4f}  {kind}")
    table = None
    if len(theta) > 1 or a.payload is not None:
        if len(theta) == 1:
            elbow = np.zeros(1)
        table = sweep(arm, theta, elbow, payloads, a.spin, a.hold_joints, a.count, drives, a.input)
        for mp, f in table.items():
            print(f"\nsweep of θ2 (payload {model.params.payload_mass if mp is None else mp:g} kg"
                  f"{' as configured' if mp is None else ''}), Hz:")
            print(f"{'θ2 deg':>7}  " + "  ".join(f"{'mode ' + str(k + 1):>10}" for k in range(a.count)))
            for th2, row in zip(elbow, f):
                print(f"{np.degrees(th2):>7.1f}  " + "  ".join(f"{x:>10.4g}" for x in row))
    if a.plot:
        _plot(a.plot, model, np.asarray(theta, dtype=float), sp, elbow if table else np.zeros(1),
              table or sweep(arm, theta, np.zeros(1), payloads, a.spin, a.hold_joints, a.count, drives, a.input),
              a.count)
        print(f"\nwrote {a.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
