"""README.md fits on a page, its links resolve, and every Python example runs as written, so none can go stale."""

import re
from pathlib import Path

import pytest

from quadlearn.provenance import ROOT

README = (ROOT / "README.md").read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", README, flags=re.DOTALL)
MAX_LINES, MAX_WIDTH, MAX_COLUMNS = 300, 160, 8


def prose_lines(text: str) -> list[str]:
    """Return the lines of Markdown text outside its fenced code blocks."""
    lines, fenced = [], False
    for line in text.splitlines():
        if line.startswith("```"):
            fenced = not fenced
        elif not fenced:
            lines.append(line)
    return lines


def page_problems(text: str) -> list[str]:
    """Return what keeps Markdown text from fitting on a page: too many lines, a line outside code too wide, a table
    with too many columns."""
    problems = [f"{len(text.splitlines())} lines (at most {MAX_LINES})"] if len(text.splitlines()) > MAX_LINES else []
    for line in prose_lines(text):
        if len(line) > MAX_WIDTH:
            problems.append(f"a line of {len(line)} characters (at most {MAX_WIDTH}): {line[:60]}")
        if line.startswith("|") and line.count(" | ") + 1 > MAX_COLUMNS:
            problems.append(f"a table row of {line.count(' | ') + 1} columns (at most {MAX_COLUMNS}): {line[:60]}")
    return problems


def broken_links(text: str, folder: Path) -> list[str]:
    """Return the relative links and images of Markdown text (in a file in `folder`) whose target does not exist."""
    targets = re.findall(r"\]\(([^)#\s]+)[^)]*\)", text) + re.findall(r'<img src="([^"]+)"', text)
    return [t for t in targets if not re.match(r"\w+://", t) and not (folder / t).exists()]


def test_the_readme_fits_on_a_page():
    assert page_problems(README) == []


def test_the_page_check_finds_a_long_readme_a_wide_line_and_a_wide_table():
    wide_table = "| " + " | ".join("abcdefghi") + " |"
    assert len(page_problems("x\n" * 301)) == 1
    assert len(page_problems("y" * 161)) == 1 and page_problems("```\n" + "y" * 161 + "\n```") == []
    assert len(page_problems(wide_table)) == 1 and page_problems("| a | b |") == []


def test_every_link_of_the_readme_resolves():
    assert len(re.findall(r"\]\(", README)) > 20
    assert broken_links(README, ROOT) == []
    assert broken_links("[gone](figures/nothing.md) [web](https://example.org)", ROOT) == ["figures/nothing.md"]


def test_the_readme_has_its_examples():
    assert len(BLOCKS) >= 3


@pytest.mark.slow
@pytest.mark.parametrize("block", BLOCKS, ids=[f"block{k}" for k in range(len(BLOCKS))])
def test_each_python_block_of_the_readme_runs(block, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(block, "README.md", "exec"), {"__name__": "readme"})  # noqa: S102 - the README is ours
