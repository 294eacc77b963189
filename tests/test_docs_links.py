"""Every relative link and #anchor in README.md and docs/**/*.md resolves, as GitHub renders them.

A link is ``[text](target)`` or ``![alt](target)`` outside code; ``http(s):`` and ``mailto:``
targets are not followed. A target names a file or folder relative to the page; its ``#anchor``
must be the GitHub slug of a heading in that page (lower case, punctuation other than ``-`` and
``_`` dropped, spaces as ``-``, ``-1``, ``-2`` ... for repeated headings).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").rglob("*.md"))]

_FENCE = re.compile(r"^\s*(```|~~~)")
_INLINE_CODE = re.compile(r"`+[^`]*`+")
_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]*)>?(?:\s+\"[^\"]*\")?\s*\)")
_HEADING = re.compile(r"^(#{1,6})\s+(.*?)\s*#*\s*$")
_HTML_ANCHOR = re.compile(r"<a\s+(?:name|id)=\"([^\"]+)\"")


def _prose_lines(text: str) -> list[str]:
    """The page's lines outside fenced code blocks (code in them is not a link)."""
    lines, fenced = [], False
    for line in text.splitlines():
        if _FENCE.match(line):
            fenced = not fenced
            continue
        if not fenced:
            lines.append(line)
    return lines


def github_slug(heading: str) -> str:
    """The anchor GitHub gives a heading's rendered text (github-slugger's rule)."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link renders as its text
    text = re.sub(r"<[^>]+>", "", text)  # inline HTML renders no text of its own
    text = text.replace("`", "").replace("**", "").replace("*", "")
    text = text.strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)  # keeps letters, digits, "_" (unicode-aware), "-", spaces
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    """Every anchor a page defines: its headings' slugs (repeats numbered) and HTML anchors."""
    found: set[str] = set()
    seen: dict[str, int] = {}
    for line in _prose_lines(page.read_text(encoding="utf-8")):
        found.update(_HTML_ANCHOR.findall(line))
        match = _HEADING.match(line)
        if not match:
            continue
        slug = github_slug(match.group(2))
        count = seen.get(slug, 0)
        seen[slug] = count + 1
        found.add(slug if count == 0 else f"{slug}-{count}")
    return found


def links(page: Path) -> list[str]:
    """The targets of every Markdown link and image on the page, outside code."""
    targets = []
    for line in _prose_lines(page.read_text(encoding="utf-8")):
        targets.extend(_LINK.findall(_INLINE_CODE.sub("", line)))
    return targets


def _shown(path: Path) -> str:
    return str(path.relative_to(ROOT)) if path.is_relative_to(ROOT) else str(path)


def broken_links(page: Path) -> list[str]:
    """The page's relative links whose file or anchor does not exist, each with the reason."""
    problems = []
    for target in links(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
            continue
        path_part, _, anchor = target.partition("#")
        dest = page if not path_part else (page.parent / path_part).resolve()
        if not dest.exists():
            problems.append(f"{target}: no file {_shown(dest)}")
            continue
        if anchor and dest.suffix == ".md" and anchor not in anchors(dest):
            problems.append(f"{target}: no heading with anchor #{anchor} in {_shown(dest)}")
    return problems


def test_github_slug_follows_githubs_rule():
    assert github_slug("Pool construction (paper Sec. 4.2, App. B)") == "pool-construction-paper-sec-42-app-b"
    assert github_slug("Beyond the paper: the belief policy (`--preset robust`)") == (
        "beyond-the-paper-the-belief-policy---preset-robust"
    )
    assert (
        github_slug("Early comparison (`--preset early_compare`)")
        == "early-comparison---preset-early_compare"
    )
    assert github_slug("[Results](docs/results.md) on ProcHouse") == "results-on-prochouse"


def test_repeated_headings_are_numbered(tmp_path):
    page = tmp_path / "page.md"
    page.write_text("# A\n## Setup\n```\n## Not a heading\n```\n## Setup\n", encoding="utf-8")
    assert anchors(page) == {"a", "setup", "setup-1"}


def test_a_missing_file_or_anchor_is_reported(tmp_path):
    (tmp_path / "other.md").write_text("# Other page\n", encoding="utf-8")
    page = tmp_path / "page.md"
    page.write_text(
        "# Here\n[ok](other.md#other-page) [self](#here) [web](https://example.org/x#y) `[code](nope.md)`\n"
        "[gone](missing.md) [bad anchor](other.md#nowhere) ![pic](pic.png)\n",
        encoding="utf-8",
    )
    problems = broken_links(page)
    assert [p.split(":")[0] for p in problems] == ["missing.md", "other.md#nowhere", "pic.png"]


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_every_relative_link_resolves(page):
    assert broken_links(page) == []
