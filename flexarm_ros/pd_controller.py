"""Entry point of the `pd_controller` executable (example controller in the loop)."""
import sys


def main(args=None) -> int:
    from .ros.pd_controller_node import main as run

    return run(args)


if __name__ == "__main__":
    sys.exit(main())
