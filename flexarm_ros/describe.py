"""`describe`: print the URDF of the arm a parameter file configures (for robot_state_publisher).

    ros2 run flexarm_ros describe --config share/flexarm_ros/config/thin_arm.yaml [--segments 10]
    python -m flexarm_ros.describe --config config/thin_arm.yaml > flexarm.urdf

Each flexible link is K rigid segments joined by passive deflection joints plus a tip frame; `sim`
publishes their angles on ~/deflection_joint_states (see flexarm_ros/ros/description.py). The
configuration is read exactly as the node reads it, so the joint and link names always match.
"""
from __future__ import annotations

import argparse
import sys


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="describe", description=__doc__.split("\n\n")[0])
    p.add_argument("--config", default=None, help="parameter YAML (default: the installed thin_arm.yaml)")
    p.add_argument("--segments", type=int, default=None, help="segments per link (default: description_segments)")
    p.add_argument("--name", default="flexarm", help="robot name (default flexarm)")
    args = p.parse_args(argv)
    from .core.chain import ChainModel
    from .core.config import ConfigError
    from .runs.offline import default_config
    from .ros.description import ArmDescription
    from .ros.sim.params import build_configuration, values_from_file

    try:
        values = values_from_file(args.config or default_config())
        if args.segments is not None:
            values["description_segments"] = args.segments
        chain, _, cfg = build_configuration(values)
        desc = ArmDescription(ChainModel(chain, compiled=False), values["links"], cfg["joint_names"],
                              segments=values["description_segments"], root=cfg["frame_id"])
    except (ConfigError, ValueError) as exc:
        print(f"describe: configuration error: {exc}", file=sys.stderr)
        return 1
    sys.stdout.write(desc.urdf(args.name))
    return 0


if __name__ == "__main__":
    sys.exit(main())
