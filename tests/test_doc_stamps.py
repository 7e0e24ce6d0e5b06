"""Every generated docs page, and every section another script writes into one, carries a stamp
(tools/docs/stamp.py) naming a command of tools/ and a commit; hand-written pages carry none.

Which pages are generated is read from tools/README.md's table of the docs scripts: a script that
"generates docs/PAGE.md" or "writes docs/PAGE.md" owns the page, one that "writes the ... section
of docs/PAGE.md" (or a page's tables) a part of it.
"""

from __future__ import annotations

import re
import shlex
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools" / "docs"))

import stamp  # noqa: E402  (tools/docs/stamp.py)

README = ROOT / "tools" / "README.md"


def _rows() -> list[tuple[str, str]]:
    """(script, what it does) of each row of tools/README.md's docs/ table."""
    text = README.read_text()
    table = text.split("## docs/", 1)[1].split("\n## ", 1)[0]
    rows = []
    for line in table.splitlines():
        m = re.match(r"\| `([\w.]+\.py)` \| (.+?) \| `", line)
        if m:
            rows.append((m.group(1), m.group(2)))
    return rows


def _owners() -> tuple[dict[str, str], dict[str, list[str]]]:
    """The pages a script writes whole (page -> script), the parts of pages (page -> scripts)."""
    pages, parts = {}, {}
    for script, what in _rows():
        for page in re.findall(r"(?:generates|writes) docs/([\w-]+\.md)(?!')", what):
            pages[page] = script
        for page in re.findall(r"section of docs/([\w-]+\.md)|docs/([\w-]+\.md)'s", what):
            parts.setdefault(page[0] or page[1], []).append(script)
    return pages, parts


PAGES, PARTS = _owners()
GENERATED = sorted(set(PAGES) | set(PARTS))


def _script(command: str) -> Path:
    """The script a stamp's command runs (``python tools/...py ARGS``)."""
    words = shlex.split(command)
    assert words[0] == "python" and words[1].startswith("tools/"), command
    return ROOT / words[1]


def test_the_readme_names_the_generated_pages():
    # the README's wording is what the other tests read: a change to it must not empty them
    assert {"models.md", "estimation.md", "evaluation.md", "control.md", "procedures.md"} <= set(PAGES)
    assert "cg_method_report.py" in PARTS["estimation.md"]
    assert "sensor_set_report.py" in PARTS["evaluation.md"]
    assert "architecture_table.py" in PARTS["architecture.md"]


@pytest.mark.parametrize("page", sorted(PAGES))
def test_a_generated_page_opens_with_its_stamp(page):
    text = (ROOT / "docs" / page).read_text()
    lines = text.splitlines()
    assert lines[0].startswith("# "), page
    head = "\n".join(lines[:4])
    found = stamp.stamps(head)
    assert found, f"docs/{page} has no stamp under its title (tools/docs/stamp.py)"
    command = found[0]["command"]
    assert _script(command).is_file(), f"docs/{page}: the stamp's command {command!r} is not in tools/"
    assert _script(command).name == PAGES[page], (page, command)


@pytest.mark.parametrize("page", sorted(PARTS))
def test_a_generated_section_carries_its_own_stamp(page):
    text = (ROOT / "docs" / page).read_text()
    named = {_script(s["command"]).name for s in stamp.stamps(text)}
    for script in PARTS[page]:
        assert script in named, f"docs/{page}: no stamp of {script}'s section"


def test_every_layer_table_is_stamped():
    text = (ROOT / "docs" / "architecture.md").read_text()
    blocks = re.findall(r"<!-- layers:([\w.]+):begin -->(.*?)<!-- layers:\1:end -->", text, re.S)
    assert blocks
    for container, block in blocks:
        found = stamp.stamps(block)
        assert len(found) == 1 and _script(found[0]["command"]).name == "architecture_table.py", container


@pytest.mark.parametrize("page", GENERATED)
def test_every_stamp_names_a_tool_and_shows_a_visible_line(page):
    text = (ROOT / "docs" / page).read_text()
    lines = text.splitlines()
    for i, line in enumerate(lines):
        m = stamp.STAMP_RE.match(line)
        if not m:
            continue
        assert _script(m["command"]).is_file(), (page, m["command"])
        # a committed page names a commit anyone can check out, not a tree with edits in it
        assert "+dirty" not in line, (page, "generated from uncommitted sources: regenerate at a commit")
        visible = stamp.VISIBLE_RE.match(lines[i + 1])
        assert visible and visible.groupdict() == m.groupdict(), (page, line)


def test_hand_written_pages_carry_no_stamp():
    hand = [p for p in sorted((ROOT / "docs").glob("*.md")) if p.name not in GENERATED]
    assert any(p.name == "errata.md" for p in hand)
    for path in hand:
        assert not stamp.stamps(path.read_text()), f"docs/{path.name} is hand-written: no stamp"
