"""Every measured number in the hand-written docs says where it comes from.

README.md, ``docs/*.md`` and ``pipeline/differences.md`` are prose, not generated: a number
measured by a run there goes stale when the run is redone. So each paragraph, list item or
table that states a measured number (a decimal with a unit of coverage, RSS or time, or an
interval) must carry the date of the run it comes from: in itself, in a heading above it,
or in an earlier block of its section (a section that opens "Run on 2026-12-22" dates what
follows); or hold only the paper's own numbers (``pipeline/paper.yaml``), or numbers it
says are derived from them and none of ours. The generated report,
``REPRODUCTION.md``, takes its numbers from the artifacts and is not checked here.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
DOCS = [
    ROOT / "README.md",
    ROOT / "pipeline" / "differences.md",
    *sorted((ROOT / "docs").glob("*.md")),
]
#: A measured number: a decimal with a unit of coverage, RSS, time or speed-up, or an
#: interval of decimals.
MEASURED = re.compile(
    r"(?<![\w.])[-+−]?\d+\.\d+\s?(?:%|pp\b|dB\b|min\b|h\b|x\b|×)"
    r"|\[[-+−]?\d+\.\d+, [-+−]?\d+\.\d+\]"
)
DECIMAL = re.compile(r"(?<![\w.])[-+−]?(\d+\.\d+)")
DATE = re.compile(r"\b20\d\d-\d\d-\d\d\b")


def _paper_values() -> set[str]:
    """The paper's numbers as text, to two decimals and as written."""
    out: set[str] = set()

    def walk(node) -> None:
        if isinstance(node, dict):
            for v in node.values():
                walk(v)
        elif isinstance(node, list):
            for v in node:
                walk(v)
        elif isinstance(node, float | int) and not isinstance(node, bool):
            out.update({f"{abs(node):.2f}", f"{abs(node):g}", f"{abs(node):.1f}"})

    walk(yaml.safe_load((ROOT / "pipeline" / "paper.yaml").read_text(encoding="utf-8")))
    return out


PAPER = _paper_values()


def undated_blocks(text: str) -> list[str]:
    """The blocks of ``text`` (Markdown) that state a measured number and are neither dated
    (in themselves, a heading above them or an earlier block of their section) nor the
    paper's."""
    headings: list[tuple[int, str, bool]] = []  # level, heading, dated so far
    found = []
    in_code = False
    for block in re.split(r"\n\s*\n", text):
        lines = block.strip().splitlines()
        if not lines:
            continue
        if "```" in block:
            in_code ^= block.count("```") % 2 == 1
            continue
        if in_code:
            continue
        if lines[0].startswith("#"):
            level = len(lines[0]) - len(lines[0].lstrip("#"))
            headings = [h for h in headings if h[0] < level]
            headings.append((level, lines[0], bool(DATE.search(lines[0]))))
        dated = bool(DATE.search(block)) or any(d for *_, d in headings)
        if DATE.search(block) and headings:
            level, heading, _ = headings[-1]
            headings[-1] = (level, heading, True)
        if not MEASURED.search(block) or dated:
            continue
        numbers = {m.group(1) for m in DECIMAL.finditer(block)}
        if numbers <= PAPER:
            continue
        if re.search(r"\bderived\b", block) and not re.search(r"\bours?\b|\bwe\b", block, re.I):
            continue
        found.append(block.strip())
    return found


@pytest.mark.parametrize("path", DOCS, ids=[str(p.relative_to(ROOT)) for p in DOCS])
def test_every_measured_number_is_dated(path):
    undated = undated_blocks(path.read_text(encoding="utf-8"))
    assert not undated, (
        f"{path.relative_to(ROOT)}: {len(undated)} block(s) state measured numbers without the "
        f"date of their run (in the block or a heading above it); the first:\n{undated[0][:400]}"
    )


def test_the_check_sees_an_undated_number_and_accepts_a_dated_or_paper_one():
    assert undated_blocks("## Results\n\nSparsePilot covers 61.2 % in Raleigh.\n")
    assert not undated_blocks("## Results (2026-12-22)\n\nSparsePilot covers 61.2 %.\n")
    assert not undated_blocks("Run on 2026-12-22: 61.2 % [58.1, 64.3].\n")
    assert not undated_blocks("The paper's Raleigh covers 89.60 %.\n")
    assert undated_blocks("The paper's 89.60 % against our 61.2 %.\n")
    assert not undated_blocks("```\nprint('61.2 %')\n```\n")
