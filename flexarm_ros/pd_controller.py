"""Entry point of the `pd_controller` executable (example controller in the loop)."""
import sys

USAGE = """usage: pd_controller [--help] [--ros-args -p NAME:=VALUE ...]

An example joint-space PD controller for `sim`: it answers every /joint_states sample with one
torque command on <sim_node>/effort_commands (so it runs at the simulator's rate, in simulation
time, and in lockstep each state gets exactly one answer). Parameters (-p name:=value):
"""


def main(args=None) -> int:
    argv = sys.argv[1:] if args is None else list(args)
    ours = argv[: argv.index("--ros-args")] if "--ros-args" in argv else argv
    if "-h" in ours or "--help" in ours:
        from .ros.pd_controller_node import PARAMETERS

        print(USAGE)
        print("| parameter | default | description |\n|---|---|---|")
        for name, default, text in PARAMETERS:
            print(f"| `{name}` | `{default}` | {text} |")
        print("| `use_sim_time` | `false` | rclpy's: the node's clock follows /clock (the controller itself "
              "uses the stamps of the states it answers either way) |")
        return 0
    from .ros.pd_controller_node import main as run

    return run(args)


if __name__ == "__main__":
    sys.exit(main())
