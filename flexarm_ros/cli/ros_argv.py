"""The command line of a node executable: its own flags before ``--ros-args``, ROS's after.

    sim [--help] [--ros-args --params-file FILE -p NAME:=VALUE ... [--]] 

rclpy takes everything between ``--ros-args`` and a closing ``--`` (or the end); the rest is ours.
A flag of ours that we do not know is refused (exit 2) rather than passed on, where rclpy would
warn about a "deprecated remap rule" and run with defaults, ignoring e.g. a ``--params-file`` that
was meant for it.
"""
from __future__ import annotations

import sys


def split(argv: list[str]) -> tuple[list[str], list[str]]:
    """(our arguments, ROS arguments with their ``--ros-args`` / ``--`` markers) of argv (no program name)."""
    ours, ros, inside = [], [], False
    for a in argv:
        if a == "--ros-args":
            inside = True
            ros.append(a)
        elif inside and a == "--":
            inside = False
            ros.append(a)
        elif inside:
            ros.append(a)
        else:
            ours.append(a)
    return ours, ros


def refuse_unknown(prog: str, usage: str, argv: list[str], known=("-h", "--help")) -> int | None:
    """2 (after a usage line on stderr) when argv has an argument of ours that is not in `known`; else None."""
    ours, _ = split(argv)
    bad = [a for a in ours if a not in known]
    if not bad:
        return None
    hint = ""
    if any(a.startswith("--params-file") or a in ("-p", "--param", "-r", "--remap") or ":=" in a for a in bad):
        hint = " (ROS arguments go after --ros-args: " \
               f"{prog} --ros-args --params-file FILE -p NAME:=VALUE)"
    print(usage.strip().splitlines()[0], file=sys.stderr)
    print(f"{prog}: error: unrecognised argument {bad[0]!r}{hint}", file=sys.stderr)
    return 2
