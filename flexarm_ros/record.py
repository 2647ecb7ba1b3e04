"""Entry point of the `record` executable: ``ros2 run flexarm_ros record`` or ``python -m flexarm_ros.record``."""
import sys


def main(args=None) -> int:
    from .ros.recorder import main as run

    return run(args if args is not None else sys.argv[1:])


if __name__ == "__main__":
    sys.exit(main())
