"""A network namespace with loopback only, for processes that must not reach past this host (Ray).

Ray binds its head, raylets and workers to the host's detected address, whatever it is told; inside a
namespace whose only interface is loopback it finds none and binds and connects on 127.0.0.1 alone
(the machines' rule: ../shared/ROS_ON_THIS_MACHINE.md). Creating one needs root (or user namespaces)
and util-linux's ``unshare``; where they are missing the caller runs as it is.
"""
from __future__ import annotations

import os
import shutil
import socket


def only_loopback() -> bool:
    """True when this process's network namespace has no interface but lo (asked of the kernel: /sys/class/net
    shows the namespace that mounted /sys, not ours)."""
    try:
        return [name for _, name in socket.if_nameindex()] == ["lo"]
    except OSError:
        return False


def loopback_command(argv: list[str]) -> list[str] | None:
    """argv run inside a new loopback-only namespace (lo brought up), or None where that cannot be made."""
    unshare, ip = shutil.which("unshare"), shutil.which("ip")
    if unshare is None or ip is None or os.geteuid() != 0:
        return None
    return [unshare, "-n", "sh", "-c", f'{ip} link set lo up && exec "$@"', "sh", *argv]
