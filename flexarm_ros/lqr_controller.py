"""Entry point of the `lqr_controller` executable (the model-based example controller)."""
import sys

USAGE = """usage: lqr_controller [--help] --ros-args -p config:=ARM.yaml -p target:="[...]" [-p NAME:=VALUE ...]

A model-based controller for `sim` (LQR + Kalman estimator on the linear model of the arm, and a
planned move that ends without vibration; docs/linear.md). It answers every /joint_states sample
with one torque command on <sim_node>/effort_commands, using the tip deflections of the same
stamp where the sim publishes them. Parameters (-p name:=value):
"""


def main(args=None) -> int:
    from .cli.controllers import main as run

    return run(USAGE, "flexarm_ros.ros.controllers.lqr", args)


if __name__ == "__main__":
    sys.exit(main())
