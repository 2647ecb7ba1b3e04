"""The sim's process: parse, build the node, spin it supervised, stop everything on Ctrl-C or SIGTERM;
exit 1 on a bad configuration (the message names the field), non-zero when the stepping loop died."""
from __future__ import annotations

import gc
import signal
import sys

from ...core.config import ConfigError
from ...harness.loopback import ensure_loopback

import rclpy  # noqa: E402
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor

from .node import SimNode


def spin_supervised(node: SimNode, executor) -> None:
    """Spin until shutdown; an exception escaping a callback is logged and spinning resumes."""
    while node.context.ok():
        try:
            executor.spin()
            return
        except (KeyboardInterrupt, ExternalShutdownException):
            return
        except Exception as exc:  # noqa: BLE001 - e.g. rclpy's own callbacks on a malformed request
            if not node.context.ok():
                return
            node.callback_guards.failed("executor", exc)


def main(args=None) -> int:
    ensure_loopback()
    rclpy.init(args=args)
    try:
        node = SimNode()
    except (ConfigError, ValueError) as exc:
        print(f"flexarm_sim: configuration error: {exc}", file=sys.stderr)
        rclpy.try_shutdown()
        return 1
    # rclpy 7.1.6's EventsExecutor busy-waits (a full core while idle, measured): the classic executor
    # is idle when idle, and the stepping thread leaves it the GIL (it sleeps, and the kernel is nogil)
    executor = SingleThreadedExecutor(context=node.context)
    # the stepping thread must get the GIL back within a fraction of a step when it wakes, not after
    # CPython's default 5 ms switch interval
    sys.setswitchinterval(1e-4)
    executor.add_node(node)
    # everything built so far (modules, numba's compiled code, the model) lives as long as the
    # process: out of the collector's sight, a full collection scans only what the run allocates
    # (measured: 2 full collections of ~31 ms each in the first 12 s without this, each a stall
    # of the stepping thread, which holds the GIL to publish)
    gc.collect()
    gc.freeze()
    node.start()
    try:
        spin_supervised(node, executor)
    except KeyboardInterrupt:
        pass
    finally:
        # a second Ctrl-C (a launch file and a terminal both send one) must not interrupt the cleanup
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        node.stop()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    if node.exit_code:
        print(f"flexarm_sim: exiting with code {node.exit_code}: {node.loop.error!r}", file=sys.stderr)
    return node.exit_code


if __name__ == "__main__":
    sys.exit(main())
