"""`linearize`: the linear state-space model (A, B, C, D) of a configured arm, to a .npz or .mat file.

    python -m flexarm_ros.linearize --config config/thin_arm.yaml --at "[0.0, 1.0]" --out model.mat
    python -m flexarm_ros.linearize --config config/thin_arm.yaml --spin 0.5 --out spinning.npz

About joint angles at rest (--at, default the configuration's initial_positions) or a steady spin of
joint 1 (--spin, rad/s). Inputs: joint torques (N m), as ~/effort_commands takes them; with a torque
lag configured (actuator.torque_bandwidth) one lag state per lagged joint is added. --input voltage:
the motor joints' inputs are their voltages (V), as ~/voltage_commands takes them, with the motor's
back-EMF damping in A (core.linear.with_drives; the voltage limit and Coulomb friction are left out). Outputs: joint angles (rad) and rates (rad/s),
tip deflections (m), root bending moments (N m, the strain gauges), end-effector x, y (m, world),
all as deviations from the operating point (kept in the file: Q0, Qd0, tau0, z0). MATLAB:
``load('model.mat'); sys = ss(A, B, C, D)``; Python: ``numpy.load('model.npz')`` or the API
(``flexarm_ros.core.linear.linearize``). Which Jacobians were used (analytic at rest without
gravity, finite differences otherwise) is printed and stored as ``method``.
"""
from __future__ import annotations

import argparse
import sys

from .cli import default_sigpipe
from .cli.arms import add_arm_arguments, drives_for, load_arm
from .core.config import ConfigError


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="linearize", description=__doc__.split("\n\n")[0],
                                formatter_class=argparse.RawDescriptionHelpFormatter,
                                epilog=__doc__.split("\n\n", 1)[1])
    add_arm_arguments(p)
    p.add_argument("--method", choices=("auto", "analytic", "finite differences"), default="auto",
                   help="Jacobians (auto: analytic where exact — at rest, no gravity — else finite differences)")
    p.add_argument("--out", default="model.npz", help="file to write, .npz or .mat (default model.npz)")
    p.add_argument("--input", choices=("torque", "voltage"), default="torque",
                   help="torque (~/effort_commands, default) or voltage (~/voltage_commands: the motor joints' volts)")
    a = p.parse_args(argv)
    default_sigpipe()
    from .core.linear import linearize, with_drives

    try:
        if not a.out.endswith((".npz", ".mat")):
            raise ConfigError(f"--out: must end in .npz or .mat, got {a.out!r}")
        arm, theta = load_arm(a)
        lin = linearize(arm.model, theta, a.spin, a.hold_joints, a.method, joint_names=arm.joint_names,
                        link_names=arm.link_names)
        lin = with_drives(lin, drives_for(arm, a.input), a.input)
        lin.save(a.out)
    except (ConfigError, ValueError, OSError) as exc:
        print(f"linearize: {exc}", file=sys.stderr)
        return 2
    sp = lin.spectrum()
    print(f"linearised at theta = {theta} rad, spin {a.spin:g} rad/s{', joints held' if a.hold_joints else ''}: "
          f"{lin.A.shape[0]} states, {lin.B.shape[1]} inputs ({', '.join(lin.input_names)}), {lin.C.shape[0]} outputs; "
          f"Jacobians: {lin.method}")
    print("first flexible modes, Hz: " + ", ".join(f"{f:.4g}" for f in sp.frequencies_hz[:4])
          + f"; zero eigenvalues (the free joints' rigid-body motion): {sp.rigid}")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
