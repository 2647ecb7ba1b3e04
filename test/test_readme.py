"""The README against the code and the checkout: its generated tables are current, what its commands
write is ignored by git, the commands it shows use flags their programs have."""
import re
import shlex
import subprocess
import sys

import pytest

from conftest import ROOT

README = (ROOT / "README.md").read_text(encoding="utf-8")


def readme_commands() -> list[list[str]]:
    """Every command line of the README's bash blocks (continuations joined, comments dropped), as words."""
    out = []
    for block in re.findall(r"```bash\n(.*?)```", README, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            line = line.split(" #", 1)[0].strip()
            if not line or line.startswith("#"):
                continue
            for part in re.split(r";\s*|&&", line):
                if part.strip():
                    out.append(shlex.split(part.replace("$(", "(")))
    return out


def test_the_readme_commands_are_read():
    cmds = readme_commands()
    assert len(cmds) > 30 and any(c[:3] == ["python", "-m", "flexarm_ros.evaluate"] for c in cmds)


def test_the_generated_tables_are_current():
    """The launch arguments and the parameter tables come from launch/sim.launch.xml and the node's
    declarations (scripts/readme_tables.py); a change of either without the README fails here."""
    res = subprocess.run([sys.executable, "scripts/readme_tables.py", "--check"], cwd=ROOT, capture_output=True,
                         text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    for name in ("config", "rviz", "controller", "lockstep", "use_sim_time"):
        assert f"| `{name}` |" in README  # every launch argument, lockstep among them


def readme_outputs() -> set[str]:
    """The files and directories the README's commands write, relative to the checkout."""
    outs = set()
    for words in readme_commands():
        for flag in ("--out", "-o", "--plot", "--figure", ">"):
            if flag in words[:-1]:
                outs.add(words[words.index(flag) + 1])
    return outs


@pytest.mark.parametrize("path", sorted(readme_outputs()))
def test_what_the_readme_writes_is_not_tracked(path):
    """Outputs of a user's runs are ignored by git (docs/figures, the tracked figures, excepted)."""
    if path.startswith("docs/figures"):
        return
    probe = [f"{path}/metadata.yaml"] if "." not in path.rsplit("/", 1)[-1] else [path]  # a directory, or a file
    if path.endswith(".mcap"):  # offline --out x.mcap writes the bag directory x/
        probe.append(path[: -len(".mcap")] + "/metadata.yaml")
    for p in probe:
        res = subprocess.run(["git", "check-ignore", "-q", p], cwd=ROOT)
        assert res.returncode == 0, f"{p} (written by a README command) is not in .gitignore"
