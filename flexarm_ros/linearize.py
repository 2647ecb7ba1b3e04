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
from typing import Any

from .core.config import ConfigError, assignments, chain_from_mapping, parameters_from_yaml


def add_arm_arguments(p: argparse.ArgumentParser) -> None:
    """--config / --set / --at / --spin / --hold-joints, shared by linearize and frequencies."""
    p.add_argument("--config", default=None, help="parameter YAML (default: the paper's thin arm)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override an arm parameter, e.g. payload_mass=0.5 or link1.damping_ratio=0.01")
    p.add_argument("--at", default=None, metavar="[θ1, …]",
                   help="joint angles, rad (also written theta=[…]; default: the configuration's initial_positions)")
    p.add_argument("--spin", type=float, default=0.0, help="steady spin of joint 1, rad/s (default 0: at rest)")
    p.add_argument("--hold-joints", action="store_true",
                   help="hold every joint (a locked hub, as a lab test clamps it); default: joints free")


def load_arm(args) -> tuple[Any, list, dict]:
    """(ChainModel, θ, parameters) from the shared arguments; ConfigError/ValueError name the field."""
    import yaml

    from .core.chain import ChainModel
    from .offline import default_config

    params = parameters_from_yaml(args.config or default_config())
    for name, value in assignments(args.set).items():
        head, dot, field = name.partition(".")
        if dot:
            links = params.get("links", ["link1", "link2"])
            if head not in links:
                raise ConfigError(f"--set {name}: no link {head!r} (links: {', '.join(links)})")
            block = dict(params.get(head, {}))
            block[field] = value
            params[head] = block
        else:
            params[name] = value
    chain = chain_from_mapping(params)
    N = len(chain.links)
    if args.at is not None:
        text = args.at.split("=", 1)[1] if "=" in args.at else args.at
        try:
            theta = yaml.safe_load(text)
        except yaml.YAMLError:
            theta = None
        if not isinstance(theta, list) or len(theta) != N or not all(isinstance(x, (int, float)) for x in theta):
            raise ConfigError(f"--at: need {N} joint angles in rad, e.g. \"[0.0, 1.0]\", got {args.at!r}")
    else:
        theta = list(params.get("initial_positions", [0.0] * N))
    return ChainModel(chain), [float(x) for x in theta], params


def load_drives(params: dict, n_joints: int, inputs: str):
    """The joints' drives (core.actuators.ActuatorParams) of a parameter file, for --input `inputs`;
    ConfigError when voltage inputs are asked of an arm without a motor."""
    from .core.actuators import ActuatorParams

    drives = ActuatorParams.from_mapping(params, n_joints)
    if inputs == "voltage" and not drives.motors().any():
        raise ConfigError("--input voltage: no joint has a motor (actuator.torque_constant > 0)")
    return drives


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
    from .core.linear import linearize, with_drives

    try:
        if not a.out.endswith((".npz", ".mat")):
            raise ConfigError(f"--out: must end in .npz or .mat, got {a.out!r}")
        model, theta, params = load_arm(a)
        lin = linearize(model, theta, a.spin, a.hold_joints, a.method,
                        joint_names=params.get("joint_names"), link_names=params.get("links"))
        lin = with_drives(lin, load_drives(params, len(theta), a.input), a.input)
        lin.save(a.out)
    except (ConfigError, ValueError, OSError) as exc:
        print(f"linearize: {exc}", file=sys.stderr)
        return 2
    sp = lin.spectrum()
    print(f"linearised at theta = {theta} rad, spin {a.spin:g} rad/s{', joints held' if a.hold_joints else ''}: "
          f"{lin.A.shape[0]} states, {lin.B.shape[1]} inputs ({', '.join(lin.input_names)}), {lin.C.shape[0]} outputs; "
          f"Jacobians: {lin.method}")
    print("first flexible modes, Hz: " + ", ".join(f"{f:.4g}" for f in sp.frequencies_hz[:4])
          + f"; rigid-body modes: {sp.rigid}")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
