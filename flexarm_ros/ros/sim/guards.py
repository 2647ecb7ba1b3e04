"""Callback guards: nothing a message, a request or rclpy itself throws ends the sim's executor or loop.

Each guarded callback that raises is counted (``errors``, reported in /diagnostics as
``callback_errors``), logged at most once a second per call site, and answered with a fallback (a
service: a failed response naming the cause). The node, its action server and its
simulation_interfaces services all wrap their callbacks here.
"""
from __future__ import annotations

from rcl_interfaces.msg import SetParametersResult

#: longest text kept from a rejected command or a fault in /diagnostics and the log
MAX_TEXT = 300
#: rclpy's parameter services, which raise on some malformed requests (e.g. an unknown ParameterValue type)
PARAMETER_SERVICES = ("set_parameters", "set_parameters_atomically", "get_parameters", "describe_parameters",
                      "get_parameter_types", "list_parameters")


def bounded(text: str, limit: int = MAX_TEXT) -> str:
    """text cut to `limit` characters (an attacker's or a bug's megabyte stays out of the log)."""
    return text if len(text) <= limit else text[: limit - 3] + "..."


class CallbackGuards:
    """The guards of one node; ``errors`` counts what they caught."""

    def __init__(self, logger):
        self.logger = logger
        self.errors = 0

    def failed(self, where: str, exc: BaseException) -> None:
        """Count and log an exception a callback raised (throttled: once a second)."""
        self.errors += 1
        self.logger.error(bounded(f"{where}: {exc!r} (the node keeps serving)"), throttle_duration_sec=1.0)

    def guarded(self, fn, fallback=None, where: str | None = None):
        """fn(*args), or `fallback` once an unexpected exception is counted and logged: a callback (a
        subscription, a timer, a goal callback, a parser run by the stepping thread) must never end the
        executor or the loop."""
        def guarded(*args):
            try:
                return fn(*args)
            except Exception as exc:  # noqa: BLE001
                self.failed(where or fn.__name__, exc)
                return fallback
        return guarded

    def service(self, fn, where: str | None = None):
        """A service callback fn(request, response) whose exception becomes a failed response naming it."""
        def guarded(request, response):
            try:
                return fn(request, response)
            except Exception as exc:  # noqa: BLE001
                self.failed(where or fn.__name__, exc)
                reason = bounded(f"request refused: {exc}")
                if hasattr(response, "success"):
                    response.success = False
                    response.message = reason
                elif hasattr(response, "results"):  # set_parameters: one failed result per parameter
                    response.results = [SetParametersResult(successful=False, reason=reason)
                                        for _ in request.parameters]
                elif hasattr(response, "result"):
                    response.result = SetParametersResult(successful=False, reason=reason)
                return response
        return guarded

    def guard_parameter_services(self, node) -> None:
        """Wrap rclpy's own parameter services of `node`, which would otherwise end the executor."""
        for srv in node.services:
            name = srv.srv_name.rsplit("/", 1)[-1]
            if name in PARAMETER_SERVICES:
                srv.callback = self.service(srv.callback, where=name)
