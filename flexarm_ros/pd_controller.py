"""Entry point of the `pd_controller` executable (example controller in the loop)."""
import sys

USAGE = """usage: pd_controller [--help] [--ros-args -p NAME:=VALUE ...]

An example joint-space PD controller for `sim`: it answers every /joint_states sample with one
torque command on <sim_node>/effort_commands (so it runs at the simulator's rate, in simulation
time, and in lockstep each state gets exactly one answer). Parameters (-p name:=value):
"""


def main(args=None) -> int:
    from .cli.controllers import main as run

    return run(USAGE, "flexarm_ros.ros.controllers.pd", args)


if __name__ == "__main__":
    sys.exit(main())
