"""Entry point of the `sim` executable: ``ros2 run flexarm_ros sim`` or ``python -m flexarm_ros.sim``."""
import sys

USAGE = """usage: sim [--help] [--ros-args --params-file FILE -p NAME:=VALUE ...]

The flexible-arm simulator node (flexarm_sim). Parameters, from --params-file (config/*.yaml, every
value documented there) or -p; the arm's are read-only, the servo and watchdog ones can be set at
run time (ros2 param set /flexarm_sim servo_kp "[300.0, 30.0]"):
"""


def main(args=None) -> int:
    from .cli.ros_argv import refuse_unknown, split

    argv = sys.argv[1:] if args is None else list(args)
    code = refuse_unknown("sim", USAGE, argv)
    if code is not None:
        return code
    ours, _ = split(argv)
    if "-h" in ours or "--help" in ours:
        from .cli import default_sigpipe
        from .core.arm import markdown_table

        default_sigpipe()
        print(USAGE)
        print(markdown_table())
        return 0
    from .ros.sim.process import main as run

    return run(args)


if __name__ == "__main__":
    sys.exit(main())
