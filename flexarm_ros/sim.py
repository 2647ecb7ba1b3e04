"""Entry point of the `sim` executable: ``ros2 run flexarm_ros sim`` or ``python -m flexarm_ros.sim``."""
import sys


def main(args=None) -> int:
    from .ros.sim_node import main as run

    return run(args)


if __name__ == "__main__":
    sys.exit(main())
