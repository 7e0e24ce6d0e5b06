"""docs/index.md lists every docs page once, every link on it resolves, and README.md links it."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def _links() -> list[str]:
    return re.findall(r"\]\(([^)#]+)\)", (DOCS / "index.md").read_text())


def test_every_docs_page_is_listed_once():
    pages = sorted(str(p.relative_to(DOCS)) for p in DOCS.rglob("*.md") if p.name != "index.md")
    listed = [link for link in _links() if link.endswith(".md") and not link.startswith("..")]
    assert sorted(listed) == pages


def test_every_link_resolves_and_the_readme_links_the_index():
    for link in _links():
        assert (DOCS / link).exists(), link
    assert "(docs/index.md)" in (ROOT / "README.md").read_text()
