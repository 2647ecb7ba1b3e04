"""Entry point of the `lqr_controller` executable: the LQG controller's old name (`lqg_controller`)."""
import sys

from .lqg_controller import main as _main


def main(args=None) -> int:
    return _main(args, "lqr_controller")


if __name__ == "__main__":
    sys.exit(main())
