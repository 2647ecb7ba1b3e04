"""Every installed executable answers --help with its usage and exits 0 (no node started, nothing run)."""
import re
from pathlib import Path
import subprocess
import sys

import pytest

from conftest import ROOT


def console_scripts() -> dict[str, str]:
    """{executable: module} from setup.py's console_scripts (what colcon installs to lib/flexarm_ros/)."""
    text = (ROOT / "setup.py").read_text()
    return dict(re.findall(r'"(\w+) = ([\w.]+):main"', text))


def test_the_entry_point_list_is_read():
    scripts = console_scripts()
    assert {"sim", "pd_controller", "offline", "record", "plot"} <= set(scripts), scripts


@pytest.mark.parametrize("name", sorted(console_scripts()))
def test_every_executable_answers_help(name):
    module = console_scripts()[name]
    res = subprocess.run([sys.executable, "-m", module, "--help"], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 0, f"{name} --help exited {res.returncode}:\n{res.stderr[-2000:]}"
    assert "usage" in res.stdout.lower() and name in res.stdout, res.stdout[:500]
    assert "Traceback" not in res.stderr


@pytest.mark.parametrize("name", ["sim", "pd_controller", "lqr_controller", "lqg_controller", "controller"])
@pytest.mark.parametrize("argv, named", [(["--bogus-flag"], "--bogus-flag"),
                                         # the README's old LQG hint: ROS arguments without --ros-args
                                         (["--params-file", "config/spinup_beam.yaml", "-p", "lockstep:=true"],
                                          "--params-file"),
                                         (["--ros-args", "-p", "x:=1", "--", "stray"], "stray")])
def test_a_node_refuses_what_is_not_its_own_before_ros_args(name, argv, named):
    """Refused with a usage line and exit 2, before any node starts (rclpy would run on defaults)."""
    module = console_scripts()[name]
    res = subprocess.run([sys.executable, "-m", module, *argv], cwd=ROOT, capture_output=True, text=True,
                         timeout=120)
    assert res.returncode == 2, (res.returncode, res.stdout[-500:], res.stderr[-500:])
    assert res.stderr.startswith(f"usage: {name}"), res.stderr
    assert repr(named) in res.stderr, res.stderr
    if named == "--params-file":
        assert "after --ros-args" in res.stderr


def test_ros_argv_split_keeps_what_follows_a_closing_double_dash_ours():
    from flexarm_ros.cli.ros_argv import split

    assert split(["-h", "--ros-args", "-p", "a:=1", "--", "x"]) == (["-h", "x"], ["--ros-args", "-p", "a:=1", "--"])
    assert split(["--ros-args", "--params-file", "f.yaml"]) == ([], ["--ros-args", "--params-file", "f.yaml"])


SHELL_STATE = '{ set +o; echo "trap:$(trap -p ERR EXIT)"; echo "umask:$(umask)"; }'


def test_sourcing_setup_sh_leaves_the_callers_shell_options_alone():
    """`. scripts/setup.sh` in a user's terminal: no `set -e` (the next failing command would close the
    terminal), no other option or trap changed, and a failing command afterwards is just a failing command."""
    script = (f'{SHELL_STATE} > before.txt; . "{ROOT}/scripts/setup.sh" || exit 9; {SHELL_STATE} > after.txt; '
              'false; echo "still here after a failing command"')
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        res = subprocess.run(["bash", "-c", script], cwd=tmp, capture_output=True, text=True, timeout=600)
        assert res.returncode == 0, (res.stdout[-1000:], res.stderr[-2000:])
        assert "still here after a failing command" in res.stdout
        before = (Path(tmp) / "before.txt").read_text()
        after = (Path(tmp) / "after.txt").read_text()
    assert "set +o errexit" in before  # the test's own premise
    assert before == after, "scripts/setup.sh changed the caller's shell state:\n" + "\n".join(
        sorted(set(after.splitlines()) ^ set(before.splitlines())))


def test_a_failed_setup_step_returns_to_the_callers_shell():
    """A setup step that fails (here: no Python to make the venv with) says so and returns 1 to a
    sourcing shell, which stays open; nothing is made."""
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        fake = Path(tmp) / "checkout"
        (fake / "scripts").mkdir(parents=True)
        (fake / "scripts" / "setup.sh").write_text((ROOT / "scripts" / "setup.sh").read_text())
        script = f'PYTHON=/nonexistent/python3 . "{fake}/scripts/setup.sh"; echo "rc=$?"; set +o | grep errexit'
        res = subprocess.run(["bash", "-c", script], capture_output=True, text=True, timeout=120)
    assert "rc=1" in res.stdout, (res.stdout, res.stderr)
    assert "set +o errexit" in res.stdout
    assert "python3 -m venv" in res.stderr and "failed" in res.stderr, res.stderr
