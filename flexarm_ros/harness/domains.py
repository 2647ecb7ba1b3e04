"""ROS domain IDs that no two live runs on this host share.

ROS 2 documents domains 0–101 as safe on Linux (higher ones' ports can fall into the ephemeral range,
232 is the last valid one); 0 is everybody's default. :func:`reserve` takes one in 1–100 through
``domain_coordinator`` (ROS's own test helper: a domain is held by binding a TCP port derived from
it, so any number of processes on a host, of any checkout, get distinct ones) and holds it until this
process exits; the children it starts inherit it through ``ROS_DOMAIN_ID``.
"""
from __future__ import annotations

import contextlib
import os
import random

_held = contextlib.ExitStack()  # open until the interpreter exits: the reservation lives as long as we do
_mine: list[int] = []


def reserve(avoid: int | str | None = None) -> int:
    """A domain in 1–100 held by this process (not `avoid`, e.g. the shell's own ROS_DOMAIN_ID)."""
    from domain_coordinator import domain_id

    start = random.Random(os.getpid()).randrange(100)
    avoid = {int(avoid)} if avoid not in (None, "") else set()

    def selector(k=[start]):  # noqa: B006 - the selector's own counter
        while True:
            k[0] += 1
            d = k[0] % 100 + 1
            if d not in avoid and d not in _mine:
                return d

    d = _held.enter_context(domain_id(selector))
    _mine.append(d)
    return d


def reserve_into_environment() -> int:
    """reserve() a domain (not the shell's) and put it in os.environ['ROS_DOMAIN_ID'] for the children."""
    d = reserve(avoid=os.environ.get("ROS_DOMAIN_ID"))
    os.environ["ROS_DOMAIN_ID"] = str(d)
    return d
