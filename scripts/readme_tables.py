#!/usr/bin/env python3
"""Regenerate (or, with --check, verify) the docs' generated blocks from the code they describe.

    python scripts/readme_tables.py           # rewrite the blocks (README.md, docs/parameters.md, docs/ros2_control.md)
    python scripts/readme_tables.py --check   # exit 1, naming the file and block, when one is out of date

A block sits between ``<!-- generated: NAME (scripts/readme_tables.py) -->`` and ``<!-- end generated -->``:

- ``launch-args`` (README.md): the arguments of launch/sim.launch.xml (name, default, description);
- ``ros2-control-args`` (docs/ros2_control.md): those of launch/ros2_control.launch.xml;
- ``sim-parameters`` (docs/parameters.md): the sim's parameter tables, as ``sim --help`` prints them
  (flexarm_ros.core.arm).
"""
from __future__ import annotations

import re
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"
BLOCK = re.compile(r"(<!-- generated: ([\w-]+) \(scripts/readme_tables.py\) -->\n)(.*?)(<!-- end generated -->)",
                   re.S)


def launch_arguments(path: Path = ROOT / "launch" / "sim.launch.xml") -> list[tuple[str, str, str]]:
    """[(name, default, description)] of a launch file's <arg> elements, in order."""
    return [(a.get("name"), a.get("default", ""), " ".join(a.get("description", "").split()))
            for a in ET.parse(path).getroot().iter("arg")]


def cell(text: str) -> str:
    """text as a Markdown table cell (a bare | would end the cell)."""
    return text.replace("|", "\\|")


def launch_table(name: str = "sim.launch.xml") -> str:
    rows = ["| argument | default | what |", "|---|---|---|"]
    rows += [f"| `{n}` | `{d}` | {cell(text)} |" for n, d, text in launch_arguments(ROOT / "launch" / name)]
    return "\n".join(rows)


def sim_parameters() -> str:
    sys.path.insert(0, str(ROOT))
    from flexarm_ros.core.arm import markdown_table

    return markdown_table()


GENERATORS = {"launch-args": launch_table, "ros2-control-args": lambda: launch_table("ros2_control.launch.xml"),
              "sim-parameters": sim_parameters}
#: which file holds which blocks
FILES = {README: ("launch-args",), ROOT / "docs" / "parameters.md": ("sim-parameters",),
         ROOT / "docs" / "ros2_control.md": ("ros2-control-args",)}


def regenerated(text: str, names=tuple(GENERATORS), where: str = "README.md") -> tuple[str, list[str]]:
    """(text with every block regenerated, names of the blocks that changed); `names`: the blocks it must hold."""
    changed, seen = [], set()

    def fill(m):
        name = m.group(2)
        if name not in names:
            raise SystemExit(f"{where}: unknown generated block {name!r} (known here: {', '.join(names)})")
        seen.add(name)
        body = GENERATORS[name]().rstrip("\n") + "\n"
        if body != m.group(3):
            changed.append(name)
        return m.group(1) + body + m.group(4)

    out = BLOCK.sub(fill, text)
    missing = set(names) - seen
    if missing:
        raise SystemExit(f"{where}: no generated block {sorted(missing)[0]!r}")
    return out, changed


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    stale = 0
    for path, names in FILES.items():
        where = str(path.relative_to(ROOT))
        text = path.read_text(encoding="utf-8")
        new, changed = regenerated(text, names, where)
        if "--check" in argv:
            if changed:
                print(f"{where}: the generated block(s) {', '.join(changed)} are out of date: "
                      "run python scripts/readme_tables.py", file=sys.stderr)
                stale = 1
            continue
        path.write_text(new, encoding="utf-8")
        print(f"{where}: {', '.join(changed) or 'nothing'} regenerated")
    return stale


if __name__ == "__main__":
    sys.exit(main())
