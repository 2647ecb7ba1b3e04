"""The command line of the example controllers: --help prints usage and the parameter table, else the node runs."""
from __future__ import annotations

import importlib
import sys


def main(usage: str, node_module: str, args=None) -> int:
    """usage: the text before the table; node_module: the ROS node module (PARAMETERS and main)."""
    from .ros_argv import refuse_unknown, split

    argv = sys.argv[1:] if args is None else list(args)
    code = refuse_unknown(usage.split()[1], usage, argv)
    if code is not None:
        return code
    ours, _ = split(argv)
    if "-h" in ours or "--help" in ours:
        from . import default_sigpipe

        default_sigpipe()
        parameters = importlib.import_module(node_module).PARAMETERS  # rclpy loads only with the node
        print(usage)
        print("| parameter | default | description |\n|---|---|---|")
        for name, default, text in parameters:
            print(f"| `{name}` | `{default}` | {text} |")
        print("| `use_sim_time` | `false` | rclpy's: the node's clock follows /clock (the controller itself "
              "uses the stamps of the states it answers either way) |")
        return 0
    return importlib.import_module(node_module).main(args)
