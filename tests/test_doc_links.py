"""The README is one page; every relative link of the README, data card and docs/ resolves."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", ROOT / "wind_data" / "README.md", *sorted(ROOT.glob("docs/*.md"))]
# [text](target) and ![alt](target); the target ends at whitespace or ')'
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)\)")
FENCE = re.compile(r"^```.*?^```", re.M | re.S)
README_MAX_WORDS = 800


def _links(page: Path) -> list[str]:
    text = FENCE.sub("", page.read_text())
    return [t for t in LINK.findall(text) if not re.match(r"^[a-z]+:", t) and not t.startswith("#")]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_relative_link_resolves(page):
    missing = [t for t in _links(page) if not (page.parent / t.split("#")[0]).exists()]
    assert not missing, f"{page.relative_to(ROOT)}: links to missing files {missing}"


def test_the_links_test_sees_links():
    # guards the pattern: the README links the docs index and the headline figure
    assert any(t.startswith("docs/") for t in _links(ROOT / "README.md"))


def test_readme_is_one_page():
    words = len(FENCE.sub("", (ROOT / "README.md").read_text()).split())
    assert words <= README_MAX_WORDS, (
        f"README.md: {words} words outside code (> {README_MAX_WORDS})"
    )
