"""The documents: the README a user's guide of at most 400 lines, every relative link of the README and
of docs/*.md to a file that exists (an anchor to a heading that exists), code blocks closed, tables
as wide as their header."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
README_MAX_LINES = 400

FENCE = re.compile(r"^ {0,3}(```|~~~)")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
CODE_SPAN = re.compile(r"`+[^`]*`+")
HEADING = re.compile(r"^ {0,3}(#{1,6})\s+(.*?)\s*#*\s*$")
TABLE_RULE = re.compile(r"^\|(\s*:?-{3,}:?\s*\|)+\s*$")


def documents() -> list[Path]:
    return [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))


def prose_lines(text: str, blank_code: bool = True) -> list[tuple[int, str]]:
    """(line number, line) outside fenced code blocks, inline code spans blanked unless told (a
    heading's anchor keeps its code's text)."""
    kept, inside = [], False
    for number, line in enumerate(text.splitlines(), start=1):
        if FENCE.match(line):
            inside = not inside
        elif not inside:
            kept.append((number, CODE_SPAN.sub("", line) if blank_code else line))
    return kept


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, code marks and punctuation dropped, spaces to hyphens."""
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading).lower()
    return re.sub(r"[^\w\- ]", "", text).replace(" ", "-")


def anchors(text: str) -> set[str]:
    """Every heading's anchor, the second of a name suffixed -1 and so on, as GitHub does."""
    seen: dict[str, int] = {}
    found = set()
    for _, line in prose_lines(text, blank_code=False):
        match = HEADING.match(line)
        if match:
            base = slug(match.group(2))
            count = seen.get(base, 0)
            seen[base] = count + 1
            found.add(base if count == 0 else f"{base}-{count}")
    return found


def broken_links(path: Path, text: str, read=lambda p: p.read_text(encoding="utf-8")) -> list[str]:
    """Each relative link of ``text`` (the file ``path``) whose file or anchor does not exist."""
    problems = []
    for number, line in prose_lines(text):
        for target in LINK.findall(line):
            if re.match(r"^[a-z][a-z0-9+.-]*:", target):
                continue  # http:, https:, mailto:
            file_part, _, anchor = target.partition("#")
            where = (path.parent / file_part).resolve() if file_part else path
            if file_part and not where.exists():
                problems.append(f"{path.name}:{number}: {target}: no such file")
            elif anchor and where.suffix == ".md" and anchor not in anchors(read(where) if file_part else text):
                problems.append(f"{path.name}:{number}: {target}: no heading #{anchor} in {where.name}")
    return problems


def unclosed_fences(text: str) -> int:
    return sum(1 for line in text.splitlines() if FENCE.match(line)) % 2


def ragged_tables(text: str) -> list[str]:
    """Rows of a table whose number of cells differs from its header's (pipes in code spans count, as
    GitHub counts them)."""
    problems = []
    lines = text.splitlines()
    for index in range(1, len(lines)):
        if TABLE_RULE.match(lines[index].strip()) and lines[index - 1].lstrip().startswith("|"):
            width = cells(lines[index - 1])
            row = index + 1
            while row < len(lines) and lines[row].lstrip().startswith("|"):
                if cells(lines[row]) != width:
                    problems.append(f"line {row + 1}: {cells(lines[row])} cells, the header has {width}")
                row += 1
    return problems


def cells(row: str) -> int:
    return len(re.findall(r"(?<!\\)\|", row.strip().strip("|"))) + 1


def test_the_readme_is_at_most_400_lines():
    lines = len((ROOT / "README.md").read_text(encoding="utf-8").splitlines())
    assert lines <= README_MAX_LINES, f"README.md has {lines} lines (at most {README_MAX_LINES}: move detail to docs/)"


def test_the_readme_names_the_test_command():
    # .ci/run runs the README's test command; the README must still say it.
    assert "make test" in (ROOT / "README.md").read_text(encoding="utf-8")
    assert "make test" in (ROOT / ".ci" / "run").read_text(encoding="utf-8")


def test_every_relative_link_points_to_something_that_exists():
    problems = []
    for path in documents():
        problems += broken_links(path, path.read_text(encoding="utf-8"))
    assert problems == []


def test_every_docs_page_is_linked_from_the_readme():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    linked = {Path(t.partition("#")[0]).name for _, line in prose_lines(readme) for t in LINK.findall(line)}
    assert {p.name for p in (ROOT / "docs").glob("*.md")} <= linked


def test_code_blocks_are_closed_and_tables_are_even():
    for path in documents():
        text = path.read_text(encoding="utf-8")
        assert unclosed_fences(text) == 0, f"{path.name}: a code block is not closed"
        assert ragged_tables(text) == [], f"{path.name}: {ragged_tables(text)}"


def test_the_checks_see_what_they_check(tmp_path):
    (tmp_path / "other.md").write_text("# A page\n\n## Its part: `one`\n", encoding="utf-8")
    page = tmp_path / "page.md"
    text = ("# Title\n\n[fine](other.md) [fine](other.md#its-part-one) [fine](#title) [web](https://example.org)\n"
            "`[in code](missing.md)`\n```\n[in a block](missing.md)\n```\n"
            "[gone](missing.md) [no part](other.md#elsewhere) [no here](#nowhere)\n")
    assert broken_links(page, text) == [
        "page.md:8: missing.md: no such file",
        "page.md:8: other.md#elsewhere: no heading #elsewhere in other.md",
        "page.md:8: #nowhere: no heading #nowhere in page.md",
    ]
    assert anchors("# Same\n## Same\n") == {"same", "same-1"}
    assert unclosed_fences("```sh\nmake test\n") == 1 and unclosed_fences("```\nx\n```\n") == 0
    assert ragged_tables("| a | b |\n|---|---|\n| 1 | 2 |\n| 1 | 2 | 3 |\n") == ["line 4: 3 cells, the header has 2"]
    assert ragged_tables("| a | `b|c` |\n|---|---|\n| 1 | 2 |\n") == ["line 3: 2 cells, the header has 3"]
