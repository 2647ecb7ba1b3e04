"""Entry point of the `lqg_controller` executable (the model-based example controller, an LQG);
`lqr_controller` is the same node under its old name."""
import sys

USAGE = """usage: {name} [--help] --ros-args -p config:=ARM.yaml -p target:="[...]" [-p NAME:=VALUE ...]

A model-based controller for `sim`: an LQG (LQR state feedback + Kalman estimator on the linear model of
the arm, and a planned move that ends without vibration; docs/linear.md). It answers every /joint_states
sample with one torque command on <sim_node>/effort_commands, using the tip deflections of the same
stamp where the sim publishes them. (`lqr_controller` is its old name.) Parameters (-p name:=value):
"""


def main(args=None, name: str = "lqg_controller") -> int:
    from .cli.controllers import main as run

    return run(USAGE.format(name=name), "flexarm_ros.ros.controllers.lqr", args)


if __name__ == "__main__":
    sys.exit(main())
