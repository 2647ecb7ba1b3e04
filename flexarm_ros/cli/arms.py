"""The arm arguments of the offline tools (--config, --set; linearize and frequencies add --at, --spin,
--hold-joints) and the Arm (core.arm) they name."""
from __future__ import annotations

import argparse

from ..core.arm import Arm, build_arm, default_config
from ..core.config import ConfigError, assignments


def add_config_arguments(p: argparse.ArgumentParser) -> None:
    """--config / --set: the parameter file and NAME=VALUE overrides, in the node's names (core.arm)."""
    p.add_argument("--config", default=None, help="parameter YAML (default: the paper's thin arm)")
    p.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                   help="override a parameter by its sim name, e.g. payload_mass=0.5, link1.damping_ratio=0.01, "
                        "actuator.coulomb_friction[0]=0.5 (repeatable)")


def add_arm_arguments(p: argparse.ArgumentParser) -> None:
    """--config / --set / --at / --spin / --hold-joints, shared by linearize and frequencies."""
    add_config_arguments(p)
    p.add_argument("--at", default=None, metavar="[θ1, …]",
                   help="joint angles, rad (also written theta=[…]; default: the configuration's initial_positions)")
    p.add_argument("--spin", type=float, default=0.0, help="steady spin of joint 1, rad/s (default 0: at rest)")
    p.add_argument("--hold-joints", action="store_true",
                   help="hold every joint (a locked hub, as a lab test clamps it); default: joints free")


def arm_of(args, extra: dict | None = None) -> Arm:
    """The Arm of --config and --set (then `extra`); ConfigError naming the field."""
    overrides = assignments(args.set)
    overrides.update(extra or {})
    return build_arm(args.config or default_config(), overrides)


def load_arm(args) -> tuple[Arm, list]:
    """(Arm, θ rad) from the shared arguments: θ from --at, else the arm's initial_positions."""
    import yaml

    arm = arm_of(args)
    N = arm.n_joints
    if args.at is None:
        return arm, [float(x) for x in arm.values["initial_positions"]]
    text = args.at.split("=", 1)[1] if "=" in args.at else args.at
    try:
        theta = yaml.safe_load(text)
    except yaml.YAMLError:
        theta = None
    if not isinstance(theta, list) or len(theta) != N or not all(isinstance(x, (int, float)) for x in theta):
        raise ConfigError(f"--at: need {N} joint angles in rad, e.g. \"[0.0, 1.0]\", got {args.at!r}")
    return arm, [float(x) for x in theta]


def drives_for(arm: Arm, inputs: str):
    """The joints' drives (core.actuators.ActuatorParams) for --input `inputs`; ConfigError when voltage
    inputs are asked of an arm without a motor."""
    drives = arm.settings.actuators
    if inputs == "voltage" and not drives.motors().any():
        raise ConfigError("--input voltage: no joint has a motor (actuator.torque_constant > 0)")
    return drives
