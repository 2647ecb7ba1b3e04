"""`describe`: print the URDF of the arm a parameter file configures (for robot_state_publisher).

    ros2 run flexarm_ros describe --config share/flexarm_ros/config/thin_arm.yaml [--segments 10]
    python -m flexarm_ros.describe --config config/thin_arm.yaml > flexarm.urdf

Each flexible link is K rigid segments joined by passive deflection joints plus a tip frame; `sim`
publishes their angles on ~/deflection_joint_states (see flexarm_ros/ros/description.py). The
configuration is read exactly as the node reads it, so the joint and link names always match. With
--ros2-control position|effort the description carries the <ros2_control> block of
joint_state_topic_hardware_interface/JointStateTopicSystem (launch/ros2_control.launch.xml).
"""
from __future__ import annotations

import argparse
import sys

from .cli import default_sigpipe
from .cli.arms import add_config_arguments, arm_of


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="describe", description=__doc__.split("\n\n")[0])
    add_config_arguments(p)
    p.add_argument("--segments", type=int, default=None, help="segments per link (default: description_segments)")
    p.add_argument("--name", default="flexarm", help="robot name (default flexarm)")
    p.add_argument("--ros2-control", choices=("position", "effort"),
                   help="add the <ros2_control> block of JointStateTopicSystem with this command interface "
                        "(docs/ros2_control.md)")
    args = p.parse_args(argv)
    default_sigpipe()
    from .core.chain import ChainModel
    from .core.config import ConfigError
    from .ros.description import ArmDescription

    try:
        arm = arm_of(args, {} if args.segments is None else {"description_segments": args.segments})
        desc = ArmDescription(ChainModel(arm.chain, compiled=False), arm.link_names, arm.joint_names,
                              segments=arm.values["description_segments"], root=arm.values["frame_id"])
    except (ConfigError, ValueError) as exc:
        print(f"describe: configuration error: {exc}", file=sys.stderr)
        return 1
    sys.stdout.write(desc.urdf(args.name, args.ros2_control))
    return 0


if __name__ == "__main__":
    sys.exit(main())
