"""README.md and docs/*.md: every relative link and image resolves, anchors included; the reference pages name every scenario and study."""

import pathlib
import re
import unicodedata

import pytest

from drake_hfp.resources import DIAGRAMS_DIR, STUDIES_DIR

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]

FENCE = re.compile(r"^(```|~~~).*?^\1[^\n]*$", re.MULTILINE | re.DOTALL)
CODE_SPAN = re.compile(r"(`+)(?:(?!\1).)+?\1", re.DOTALL)
# [text](target) and ![alt](target); the text may hold one level of brackets, the target a "title".
INLINE_LINK = re.compile(r"!?\[(?:[^\[\]]|\[[^\[\]]*\])*\]\(\s*<?([^)\s>]*)>?(?:\s+\"[^\"]*\")?\s*\)")
REFERENCE_DEFINITION = re.compile(r"^ {0,3}\[[^\]]+\]:\s*<?(\S+?)>?(?:\s.*)?$", re.MULTILINE)
HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$", re.MULTILINE)


def prose(text: str) -> str:
    """The Markdown without fenced code blocks and code spans (links there are not links)."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def link_targets(text: str) -> list[str]:
    """Every inline and reference-definition link target of a Markdown text."""
    body = prose(text)
    return INLINE_LINK.findall(body) + REFERENCE_DEFINITION.findall(body)


def github_anchor(heading: str) -> str:
    """The anchor GitHub gives a heading: lower case, markup and punctuation dropped, spaces to hyphens."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text stays
    text = text.replace("`", "").replace("*", "").lower()
    kept = "".join(c for c in text if c in " -_" or unicodedata.category(c)[0] in "LNM")
    return kept.replace(" ", "-")


def anchors(path: pathlib.Path) -> set[str]:
    """The anchors of a Markdown file's headings, with GitHub's -1, -2 suffixes for repeats."""
    seen: dict[str, int] = {}
    result = set()
    for _, heading in HEADING.findall(FENCE.sub("", path.read_text())):
        anchor = github_anchor(heading)
        result.add(f"{anchor}-{seen[anchor]}" if anchor in seen else anchor)
        seen[anchor] = seen.get(anchor, 0) + 1
    return result


def broken_links(page: pathlib.Path) -> list[str]:
    """The relative links of a page whose file or anchor does not exist, each with the reason."""
    broken = []
    for target in link_targets(page.read_text()):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.IGNORECASE):
            continue  # https:, mailto:, ...
        file_part, _, anchor = target.partition("#")
        path = (page.parent / file_part).resolve() if file_part else page
        if not path.exists():
            broken.append(f"{target}: {path} does not exist")
        elif anchor and path.suffix == ".md" and anchor not in anchors(path):
            broken.append(f"{target}: no heading #{anchor} in {path.name}")
        elif anchor and path.suffix != ".md":
            broken.append(f"{target}: an anchor into a file that is not Markdown")
    return broken


def test_link_parser_finds_links_and_skips_code():
    """The parser sees inline links, images and reference definitions, and nothing inside code."""
    text = ("See [a](a.md#x) and ![b](fig/b.png \"title\") and [c [d]](c.md).\n"
            "`[not](code.md)`\n```\n[nor](fence.md)\n```\n[ref]: ref.md\n")
    assert link_targets(text) == ["a.md#x", "fig/b.png", "c.md", "ref.md"]


def test_github_anchors():
    """Headings become GitHub's anchors (punctuation and code marks dropped, repeats numbered)."""
    assert github_anchor("3. Measured") == "3-measured"
    assert github_anchor("The run's log: `log.npz`") == "the-runs-log-lognpz"
    assert github_anchor("Ball vs. point tool") == "ball-vs-point-tool"


def test_broken_links_are_found(tmp_path):
    """A missing file, a missing anchor and an anchor into a non-Markdown file are each reported."""
    (tmp_path / "other.md").write_text("# Here\n\n## Here\n")
    (tmp_path / "data.csv").write_text("")
    page = tmp_path / "page.md"
    page.write_text("# Top\n[ok](other.md#here-1) [self](#top) [gone](missing.md) [bad](other.md#nowhere) "
                    "[csv](data.csv#x) [web](https://drake.mit.edu)\n")
    assert [b.split(":")[0] for b in broken_links(page)] == ["missing.md", "other.md#nowhere", "data.csv#x"]


@pytest.mark.parametrize("page", PAGES, ids=[str(p.relative_to(ROOT)) for p in PAGES])
def test_every_relative_link_resolves(page):
    """Every relative link and image of the page names a file that exists, and an anchor that exists."""
    assert broken_links(page) == []


def test_readme_is_a_front_page():
    """The README stays a front page: at most 200 lines, the two set-up commands first."""
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 200
    first_code = FENCE.search(text).group(0)
    assert "pip install -e ." in first_code and "drake-hfp run parabola" in first_code


def test_docs_name_every_scenario_and_study():
    """docs/scenarios.md names every scenario of diagrams/, docs/sweeps.md every study of diagrams/studies/."""
    scenarios = (ROOT / "docs" / "scenarios.md").read_text()
    studies = (ROOT / "docs" / "sweeps.md").read_text()
    assert [p.stem for p in DIAGRAMS_DIR.glob("*.yaml") if f"| `{p.stem}` |" not in scenarios] == []
    assert [p.stem for p in STUDIES_DIR.glob("*.yaml") if f"| `{p.stem}` |" not in studies] == []
