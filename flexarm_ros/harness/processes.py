"""A child process as a context manager: started, waited for (a line of its output, or a condition),
stopped with one escalation. What evaluate, the tests and the benchmarks start goes through here.

    with Process(node_command("flexarm_ros.sim", params={"lockstep": True}, workdir=tmp), log=tmp / "sim.log") as sim:
        sim.wait_for_line("waiting for the first command")
        ...                                    # leaving the block stops it (SIGINT, then SIGTERM, then SIGKILL)

Each child runs in a session of its own, so a stop reaches everything it started (a launch file's
nodes, a shell's children), as Ctrl-C in a terminal would. Parameters go to a node as a parameters
file, as launch_ros passes them (any YAML value, strings and string lists included), not as -p text.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

#: how a stop escalates: (signal, s to wait for the exit after it)
STOP_ESCALATION = ((signal.SIGINT, 15.0), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0))
#: s: the least any wait for an event may take before it fails. Waits are for events that must come
#: (machines differ run to run by 5x and more, a cold numba cache compiles for a minute), so only a
#: failure waits this long; a verdict never depends on it
EVENT_CAP = 300.0
ROOT = Path(__file__).resolve().parents[2]


class ProcessError(RuntimeError):
    """A child exited, or never did what it was waited for; the message ends with its log's tail."""


def child_environment(extra: dict | None = None) -> dict:
    """os.environ with DDS on loopback (ros.dds' rule) and this checkout first on
    PYTHONPATH (then what set-up added: the interface packages), plus `extra`."""
    from .loopback import ensure_loopback  # plain os/pathlib: no rclpy

    env = ensure_loopback(dict(os.environ))
    rest = env.get("PYTHONPATH", "")
    env["PYTHONPATH"] = str(ROOT) + (os.pathsep + rest if rest else "")
    env.update(extra or {})
    return env


def parameters_file(params: dict, path: Path) -> Path:
    """`params` ({name: value}, dotted names as a node declares them) as a ROS parameters file for every
    node (``/**``), as launch_ros writes one; an empty list (no type in YAML for ROS) is left out."""
    import yaml

    values = {k: (list(v) if isinstance(v, tuple) else v) for k, v in params.items() if v != [] and v != ()}
    path.write_text(yaml.safe_dump({"/**": {"ros__parameters": values}}, sort_keys=False))
    return path


def node_command(module: str, params_files=(), params: dict | None = None, workdir: Path | None = None,
                 python: str = sys.executable) -> list[str]:
    """`python -m module --ros-args --params-file …`: the files given, then `params` as a file of their own,
    which overrides them: in workdir as `<module>_parameters.yaml`, part of that run's record (evaluate's output
    folder), else a uniquely named temporary file (the caller removes it: NodeProcess does at stop)."""
    cmd = [python, "-m", module, "--ros-args"]
    for f in params_files:
        cmd += ["--params-file", str(f)]
    if params:
        short = module.rsplit(".", 1)[-1]
        f = (Path(workdir) / f"{short}_parameters.yaml" if workdir is not None else
             Path(os.environ.get("TMPDIR", "/tmp")) / f"{short}_{os.getpid()}_{time.time_ns()}.yaml")
        cmd += ["--params-file", str(parameters_file(params, f))]
    return cmd


def rss_mb(pid: int) -> float:
    """Resident memory of process `pid`, MB (Linux /proc; nan where it cannot be read)."""
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


class Process:
    """One child process (a command list, or a shell command line with shell=True), output to `log`."""

    def __init__(self, cmd, log: Path | None = None, env: dict | None = None, cwd=None, shell: bool = False,
                 name: str = ""):
        self.name = name or (Path(cmd[2] if cmd[:2] == [sys.executable, "-m"] else str(cmd).split()[0]).name
                             if not shell else "command")
        if log is None:  # FLEXARM_LOG_DIR: where unnamed logs go (the test suite points it at pytest's temporary dirs)
            log = (Path(os.environ.get("FLEXARM_LOG_DIR") or os.environ.get("TMPDIR", "/tmp"))
                   / f"flexarm_{self.name}_{os.getpid()}_{time.time_ns()}.log")
        self.log_path = Path(log)
        self.log = open(self.log_path, "w+")
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT, shell=shell, cwd=cwd,
                                     env=env if env is not None else child_environment(), start_new_session=True)

    def __enter__(self) -> "Process":
        return self

    def __exit__(self, *exc) -> None:
        self.stop()

    @property
    def pid(self) -> int:
        return self.proc.pid

    @property
    def returncode(self) -> int | None:
        return self.proc.poll()

    def alive(self) -> bool:
        return self.proc.poll() is None

    def output(self) -> str:
        """Everything it wrote so far."""
        if not self.log.closed:
            self.log.flush()
        return self.log_path.read_text(errors="replace")

    def tail(self, chars: int = 2000) -> str:
        return self.output()[-chars:]

    def wait_until(self, condition, what: str, timeout: float = EVENT_CAP, poll: float = 0.05,
                   while_alive: bool = True) -> None:
        """Until condition() holds; ProcessError if it exits first (while_alive) or after `timeout` s
        (raised to EVENT_CAP: a cap, never a verdict)."""
        end = time.monotonic() + max(timeout, EVENT_CAP)
        while time.monotonic() < end:
            if condition():
                return
            if while_alive and not self.alive():
                if condition():
                    return
                raise ProcessError(f"{self.name} exited with {self.proc.returncode} before {what}:\n{self.tail()}")
            time.sleep(poll)
        raise ProcessError(f"no {what} from {self.name} within {max(timeout, EVENT_CAP):g} s:\n{self.tail()}")

    def wait_for_line(self, text: str, timeout: float = EVENT_CAP) -> None:
        """Until its output contains `text`."""
        self.wait_until(lambda: text in self.output(), repr(text), timeout)

    def wait(self, timeout: float = EVENT_CAP) -> int:
        """Its exit code, once it has exited by itself (ProcessError after `timeout`, raised to EVENT_CAP)."""
        try:
            return self.proc.wait(max(timeout, EVENT_CAP))
        except subprocess.TimeoutExpired:
            raise ProcessError(f"{self.name} did not exit within {max(timeout, EVENT_CAP):g} s:\n{self.tail()}") from None

    def signal(self, sig) -> None:
        """`sig` to its whole session (what it started included)."""
        try:
            os.killpg(self.proc.pid, sig)
        except ProcessLookupError:
            pass

    def stop(self) -> int:
        """Stop it and what it started: STOP_ESCALATION until it has exited; its exit code."""
        for sig, grace in STOP_ESCALATION:
            if self.proc.poll() is not None:
                break
            self.signal(sig)
            try:
                self.proc.wait(grace)
            except subprocess.TimeoutExpired:
                continue
        code = self.proc.wait()
        if not self.log.closed:
            self.log.close()
        return code


class NodeProcess(Process):
    """A node executable (`python -m module`, or `executable`) with parameters files, `params` (a
    parameters file of their own) and `remaps` ({from: to}, as `-r from:=to`). Every instance is registered
    until stopped, so that a test session or a benchmark can stop whatever a failure left running (stop_all)."""

    running: list["NodeProcess"] = []

    def __init__(self, module: str = "flexarm_ros.sim", params_file=None, params: dict | None = None,
                 env: dict | None = None, log: Path | None = None, executable: list[str] | None = None,
                 workdir: Path | None = None, remaps: dict | None = None):
        files = [params_file] if params_file else []
        cmd = node_command(module, files, params, workdir)
        #: the parameters file of `params` written to the temporary directory (removed at stop; one written to
        #: a workdir of the caller's stays with the rest of its run)
        self.own_params = Path(cmd[-1]) if params and workdir is None else None
        cmd[4:4] = [a for old, new in (remaps or {}).items() for a in ("-r", f"{old}:={new}")]
        if executable:
            cmd = list(executable) + cmd[3:]  # the same --ros-args, another program
        super().__init__(cmd, log, child_environment(env), cwd=str(ROOT), name=module.rsplit(".", 1)[-1])
        NodeProcess.running.append(self)

    @classmethod
    def stop_all(cls) -> None:
        while cls.running:
            cls.running.pop().stop()

    def stop(self) -> int:
        if self in NodeProcess.running:
            NodeProcess.running.remove(self)
        code = super().stop()
        if self.own_params is not None:
            self.own_params.unlink(missing_ok=True)
        return code
