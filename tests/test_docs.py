"""README.md and docs/*.md: every relative link and image resolves, anchors included; the reference pages name every scenario and study."""

import pathlib
import re
import unicodedata

import pytest

from drake_hfp.common.resources import DIAGRAMS_DIR, STUDIES_DIR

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
    text = (
        'See [a](a.md#x) and ![b](fig/b.png "title") and [c [d]](c.md).\n'
        "`[not](code.md)`\n```\n[nor](fence.md)\n```\n[ref]: ref.md\n"
    )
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
    page.write_text(
        "# Top\n[ok](other.md#here-1) [self](#top) [gone](missing.md) [bad](other.md#nowhere) "
        "[csv](data.csv#x) [web](https://drake.mit.edu)\n"
    )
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


# The thesis's equation numbers (3.4.5, B.6) where the text cites them: "eq. 3.4.5", "eqs. 3.3.4–3.3.6",
# "eqs. 3.2.1, 3.3.4 and 3.4.5", "(B.5)".
EQUATION = r"(?:[0-9]\.[0-9]\.[0-9]+|[AB]\.[0-9]+)"
CITATION = re.compile(
    r"(?:\b(?:eqs?|Eqs?)\.|\bequations?\b|\()\s*(" + EQUATION + r"(?:\s*(?:[–-]|,|and|/)\s*" + EQUATION + r")*)"
)
THESIS_TABLE = ROOT / "docs" / "thesis_in_code.md"
TABLE_LINK = re.compile(r"\[`[^`]+`\]\(([^)]+)\)")


def cited_equations(text: str) -> set[str]:
    """Every equation number a text cites, ranges such as 3.3.4–3.3.6 expanded."""
    cited = set()
    for match in CITATION.finditer(text):
        for part in re.split(r"\s*(?:,|and|/)\s*", match.group(1)):
            ends = re.split(r"\s*[–-]\s*", part)
            first, last = ends[0], ends[-1]
            stem, start = first.rsplit(".", 1)
            if stem != last.rsplit(".", 1)[0]:
                cited |= {first, last}
                continue
            cited |= {f"{stem}.{i}" for i in range(int(start), int(last.rsplit(".", 1)[1]) + 1)}
    return cited


def thesis_table_rows() -> list[tuple[str, list[tuple[pathlib.Path, list[str]]]]]:
    """(thesis cell, [(linked file, the names in backticks after its link)]) per row of the table."""
    rows = []
    for line in THESIS_TABLE.read_text().splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")]
        if len(cells) != 2 or cells[0] in ("thesis", "---"):
            continue
        pieces = TABLE_LINK.split(cells[1])  # [text, target, text, target, text, ...]
        files = [
            ((THESIS_TABLE.parent / target).resolve(), re.findall(r"`([A-Za-z_][\w.]*)`", after))
            for target, after in zip(pieces[1::2], pieces[2::2])
        ]
        rows.append((cells[0], files))
    return rows


def python_files(path: pathlib.Path) -> list[pathlib.Path]:
    """The .py files a table link stands for (a package's __init__.py stands for its folder)."""
    if path.suffix == ".py" and path.name != "__init__.py":
        return [path]
    folder = path.parent if path.is_file() else path
    return sorted(folder.glob("*.py"))


def defines(files: list[pathlib.Path], name: str) -> bool:
    """Whether a class, function or module-level name (or Class.method) is defined in one of the files."""
    *owner, leaf = name.split(".")
    pattern = re.compile(rf"^\s*(?:class|def)\s+{leaf}\b|^{leaf}\s*[:=]", re.MULTILINE)
    return any(
        pattern.search(f.read_text()) and (not owner or re.search(rf"^class {owner[0]}\b", f.read_text(), re.MULTILINE))
        for f in files
    )


def test_citation_parser():
    """Single equations, ranges, lists and appendix equations are read; section numbers are not."""
    assert cited_equations("eq. 3.1.1; eqs. 3.3.4–3.3.6 and (B.5); §5.1.5; Eqs. 4.2.1, 4.2.7 and 4.3.5") == {
        "3.1.1",
        "3.3.4",
        "3.3.5",
        "3.3.6",
        "B.5",
        "4.2.1",
        "4.2.7",
        "4.3.5",
    }


def test_thesis_table_names_exist():
    """Every name in parentheses in the thesis table is defined in the file linked before it."""
    missing = [
        f"{path.name}: {name}"
        for _, files in thesis_table_rows()
        for path, names in files
        for name in names
        if not name.endswith(".py") and not defines(python_files(path), name)
    ]
    assert missing == []


def test_thesis_table_equations_are_cited_where_it_says():
    """Each row's equations are cited in the docstrings or comments of the row's files."""
    uncited = []
    for thesis, files in thesis_table_rows():
        cited = set().union(*(cited_equations(f.read_text()) for path, _ in files for f in python_files(path)))
        uncited += [f"{eq} ({thesis[:40]})" for eq in sorted(cited_equations(thesis) - cited)]
    assert uncited == []


def test_every_cited_equation_has_a_row():
    """Every equation the package cites is in the thesis table."""
    in_table = set().union(*(cited_equations(thesis) for thesis, _ in thesis_table_rows()))
    in_code = {eq: path for path in (ROOT / "drake_hfp").rglob("*.py") for eq in cited_equations(path.read_text())}
    assert {eq: str(path.relative_to(ROOT)) for eq, path in in_code.items() if eq not in in_table} == {}
