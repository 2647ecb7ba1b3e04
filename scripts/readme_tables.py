#!/usr/bin/env python3
"""Regenerate (or, with --check, verify) the README's generated blocks from the code they describe.

    python scripts/readme_tables.py           # rewrite the blocks in README.md
    python scripts/readme_tables.py --check   # exit 1, naming the block, when README.md is out of date

A block sits between ``<!-- generated: NAME (scripts/readme_tables.py) -->`` and ``<!-- end generated -->``:

- ``launch-args``: the arguments of launch/sim.launch.xml (name, default, description);
- ``sim-parameters``: the sim's parameter tables, as ``sim --help`` prints them (flexarm_ros.core.arm).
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


def launch_table() -> str:
    rows = ["| argument | default | what |", "|---|---|---|"]
    rows += [f"| `{n}` | `{d}` | {cell(text)} |" for n, d, text in launch_arguments()]
    return "\n".join(rows)


def sim_parameters() -> str:
    sys.path.insert(0, str(ROOT))
    from flexarm_ros.core.arm import markdown_table

    return markdown_table()


GENERATORS = {"launch-args": launch_table, "sim-parameters": sim_parameters}


def regenerated(text: str) -> tuple[str, list[str]]:
    """(the README with every block regenerated, names of the blocks that changed)."""
    changed, seen = [], set()

    def fill(m):
        name = m.group(2)
        if name not in GENERATORS:
            raise SystemExit(f"README.md: unknown generated block {name!r} (known: {', '.join(GENERATORS)})")
        seen.add(name)
        body = GENERATORS[name]().rstrip("\n") + "\n"
        if body != m.group(3):
            changed.append(name)
        return m.group(1) + body + m.group(4)

    out = BLOCK.sub(fill, text)
    missing = set(GENERATORS) - seen
    if missing:
        raise SystemExit(f"README.md: no generated block {sorted(missing)[0]!r}")
    return out, changed


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    text = README.read_text(encoding="utf-8")
    new, changed = regenerated(text)
    if "--check" in argv:
        if changed:
            print(f"README.md: the generated block(s) {', '.join(changed)} are out of date: "
                  "run python scripts/readme_tables.py", file=sys.stderr)
            return 1
        return 0
    README.write_text(new, encoding="utf-8")
    print(f"README.md: {', '.join(changed) or 'nothing'} regenerated")
    return 0


if __name__ == "__main__":
    sys.exit(main())
