"""The arm arguments of linearize and frequencies (--config, --set, --at, --spin, --hold-joints) and the
arm, operating point and drives they name."""
from __future__ import annotations

import argparse
from typing import Any

from ..core.config import ConfigError, assignments, chain_from_mapping, parameters_from_yaml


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

    from ..core.chain import ChainModel
    from ..runs.offline import default_config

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
    from ..core.actuators import ActuatorParams

    drives = ActuatorParams.from_mapping(params, n_joints)
    if inputs == "voltage" and not drives.motors().any():
        raise ConfigError("--input voltage: no joint has a motor (actuator.torque_constant > 0)")
    return drives
