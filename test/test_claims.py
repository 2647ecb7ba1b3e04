"""The README's headline figures cannot rot: each names the bench that prints it and a results file that holds
its output, and every figure in bold is found, as printed, in one of its row's results files.

A results file (bench/results/*.md) says where its output came from: a line with the date, the commit and the
machine (bench/machine.py prints it first: "measured 2026-12-24, commit 0123abcd…; this machine: a 10^7-iteration
`s += i` loop takes 0.21 s, 2 cores"). The docs' pages that quote measured figures keep to the same rule in
their own "Measured" tables (docs/gym.md, docs/sweeps.md: checked below the same way).
"""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PROVENANCE = re.compile(r"(\d{4}-\d{2}-\d{2}).*commit ([0-9a-f]{7,40})(\+modified)?.*this machine: ", re.S)
BOLD = re.compile(r"\*\*(.+?)\*\*")
LINK = re.compile(r"\((?:\.\./)?(bench/results/[\w./-]+\.md)\)")
#: the pages whose "| what | figure | measured with | results |" tables are held to their results files
PAGES = ("README.md", "docs/gym.md", "docs/sweeps.md")


def claim_rows(page: str) -> list[tuple[str, str, list[str]]]:
    """(what, figure, results files) of every row of the page's tables headed `| what | figure | measured with |
    results |`."""
    rows, in_table = [], False
    for line in (ROOT / page).read_text(encoding="utf-8").splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("|") else None
        if cells is None:
            in_table = False
        elif [c.lower() for c in cells] == ["what", "figure", "measured with", "results"]:
            in_table = True
        elif in_table and not set(line) <= set("|-: "):
            rows.append((cells[0], cells[1], LINK.findall(cells[3])))
    return rows


def _normal(text: str) -> str:
    return " ".join(text.replace("\u202f", " ").split())


def _known_commit(commit: str) -> bool | None:
    """True / False whether git knows the commit; None outside a git checkout (a release tarball)."""
    try:
        r = subprocess.run(["git", "-C", str(ROOT), "cat-file", "-e", f"{commit}^{{commit}}"], capture_output=True)
    except OSError:
        return None
    if r.returncode != 0 and not (ROOT / ".git").exists():
        return None
    return r.returncode == 0


def test_the_readme_has_a_headline_table_held_to_its_results():
    rows = claim_rows("README.md")
    assert len(rows) >= 10, "README.md: the headline table (| what | figure | measured with | results |) is missing"


CLAIMS = [(p, *r) for p in PAGES for r in claim_rows(p)]


@pytest.mark.parametrize("page,what,figure,files", CLAIMS, ids=[f"{c[0]}: {c[1][:40]}" for c in CLAIMS])
def test_every_bold_figure_is_in_its_results_file(page, what, figure, files):
    assert files, f"{page}: {what!r} names no results file (a link to bench/results/…md in its last column)"
    texts = {}
    for f in files:
        path = ROOT / f
        assert path.is_file(), f"{page}: {what!r}: {f} does not exist"
        text = path.read_text(encoding="utf-8")
        m = PROVENANCE.search(text)
        assert m, f"{f}: no line naming the date, the commit and the machine (bench/machine.py's)"
        assert _known_commit(m.group(2)) is not False, f"{f}: commit {m.group(2)} is not in this repository's history"
        texts[f] = _normal(text)
    bold = BOLD.findall(figure)
    assert bold, f"{page}: {what!r}: no figure in bold (the bold ones are checked against the results)"
    for b in bold:
        assert any(_normal(b) in t for t in texts.values()), (
            f"{page}: {what!r}: the figure {b!r} is not in {', '.join(files)}: re-run the bench and record its output")


def test_the_check_fails_on_a_figure_that_is_not_in_the_file(tmp_path, monkeypatch):
    """The checker itself: a row whose bold figure its results file does not hold is caught."""
    (tmp_path / "bench" / "results").mkdir(parents=True)
    (tmp_path / "bench" / "results" / "x.md").write_text("measured 2026-12-24, commit abcdef0; this machine: a loop\n"
                                                         "12 of 12\n")
    (tmp_path / "README.md").write_text("| what | figure | measured with | results |\n|---|---|---|---|\n"
                                        "| a | **12 of 12**, **13 of 13** | b | [x](bench/results/x.md) |\n")
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    (row,) = claim_rows("README.md")
    assert row == ("a", "**12 of 12**, **13 of 13**", ["bench/results/x.md"])
    with pytest.raises(AssertionError, match="13 of 13"):
        test_every_bold_figure_is_in_its_results_file("README.md", *row)
