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


def bench_usage_defaults(path):
    """{flag: value} of the `[--flag VALUE]` a benchmark's docstring shows on its usage lines."""
    text = path.read_text(encoding="utf-8")
    doc = text.split('"""', 2)[1]
    usage = [ln for ln in doc.splitlines() if ln.strip().startswith(("python bench/", "[-"))]
    return {m.group(1): m.group(2) for ln in usage for m in re.finditer(r"\[(--[\w-]+)[ =]([^\]\s]+)\]", ln)}


def parser_default(text, flag):
    m = re.search(r'add_argument\(\s*"' + re.escape(flag) + r'"[^)]*?default=([^,)\n]+)', text, re.S)
    return None if m is None else m.group(1).strip()


@pytest.mark.parametrize("path", sorted((ROOT / "bench").glob("*.py")), ids=lambda p: p.name)
def test_a_benchmarks_docstring_shows_its_parsers_defaults(path):
    """`[--seconds 10]` in a usage line is the parser's default (a value that is only an example, such as
    a list of choices, is not a number and is not compared); "N s of simulation" is checked the same way."""
    text = path.read_text(encoding="utf-8")
    for flag, shown in bench_usage_defaults(path).items():
        default = parser_default(text, flag)
        assert default is not None, f"{path.name}: the docstring shows {flag}, the parser has no default for it"
        try:
            shown_v, default_v = float(shown), float(default)
        except ValueError:
            continue
        assert shown_v == default_v, f"{path.name}: the docstring says {flag} {shown}, the parser's default is {default}"
    m = re.search(r"\((\d+(?:\.\d+)?) s of simulation", text.split('"""', 2)[1])
    if m:
        durations = re.findall(r'add_argument\(\s*"--(?:duration|seconds|t-end)"[^)]*?default=([\d.]+)', text, re.S)
        assert durations and float(m.group(1)) in map(float, durations), (path.name, m.group(0), durations)


@pytest.mark.parametrize("reason, code", [("optional dependency: mujoco, bench-only", 0),
                                          ("mcap_ros2 not installed", 1)])
def test_a_skip_fails_the_run_unless_its_dependency_is_declared_optional(tmp_path, reason, code):
    """The suite's own rule (test/skipcheck.py), on a throw-away suite: a required dependency missing is
    a failure, however green the rest."""
    (tmp_path / "conftest.py").write_text(f"import sys\nsys.path.insert(0, {str(ROOT / 'test')!r})\n"
                                          "pytest_plugins = ['skipcheck']\n")
    (tmp_path / "test_x.py").write_text("import pytest\n\ndef test_ok():\n    pass\n\n"
                                        f"def test_needs():\n    pytest.skip({reason!r})\n")
    res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", str(tmp_path)],
                         capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert res.returncode == code, res.stdout[-2000:]
    assert "skipped: 1" in res.stdout and ("UNDECLARED" in res.stdout) == bool(code)
