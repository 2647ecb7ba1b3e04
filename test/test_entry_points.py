"""Every installed executable answers --help with its usage and exits 0 (no node started, nothing run)."""
import re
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
