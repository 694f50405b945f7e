"""docs/model.md is where the code's references resolve.

Every ambiguity-register tag (an "A" and a number in square brackets) used in src/, tests/,
benchmarks/ or README.md must have exactly one heading in docs/model.md, every "spec N.M"
section reference must name a numbered section there, the parameter tables must state the
values that ``model/params.py`` actually uses, and the anchor links must land on a heading.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path

import pytest

from sailnmpc.model.params import BoatParams, Limits

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "model.md"
SCANNED = ("src", "tests", "benchmarks")
SUFFIXES = {".py", ".toml", ".md"}

TAG = re.compile(r"\[A(\d+)\]")
SECTION_REF = re.compile(r"\bspec (?:sections? )?(\d+(?:\.\d+)*)")
HEADING = re.compile(r"^#{2,6}\s+(.*?)\s*$")
HEADING_NUMBER = re.compile(r"^(\d+(?:\.\d+)*)\s")
HEADING_TAG = re.compile(r"^\[A(\d+)\]\s")
TABLE_ROW = re.compile(r"^\|[^|]*\|\s*`(\w+)`\s*\|\s*([-+0-9.eE]+)\s*\|\s*([^|]*?)\s*\|")


def _sources() -> list[Path]:
    files = [ROOT / "README.md"]
    for top in SCANNED:
        files += sorted(p for p in (ROOT / top).rglob("*") if p.suffix in SUFFIXES)
    return [p for p in files if p.is_file()]


def _occurrences(pattern: re.Pattern[str]) -> dict[str, list[str]]:
    """Matched group -> ``file:line`` places, over every scanned file."""
    found: dict[str, list[str]] = {}
    for path in _sources():
        for lineno, line in enumerate(path.read_text(errors="replace").splitlines(), start=1):
            for m in pattern.finditer(line):
                found.setdefault(m.group(1), []).append(f"{path.relative_to(ROOT)}:{lineno}")
    return found


def _headings() -> list[str]:
    out = []
    in_code = False
    for line in DOC.read_text().splitlines():
        if line.startswith("```"):
            in_code = not in_code
        m = None if in_code else HEADING.match(line)
        if m:
            out.append(m.group(1))
    return out


def _heading_tags() -> list[int]:
    return [int(m.group(1)) for h in _headings() if (m := HEADING_TAG.match(h))]


def test_every_tag_used_in_the_repository_has_a_heading() -> None:
    defined = set(_heading_tags())
    used = _occurrences(TAG)
    assert used, "no register tags found: the scan is broken"
    missing = {f"A{n}": places[:3] for n, places in used.items() if int(n) not in defined}
    assert not missing, f"tags without a heading in docs/model.md: {missing}"


def test_register_headings_are_unique_and_contiguous() -> None:
    tags = _heading_tags()
    duplicates = sorted({t for t in tags if tags.count(t) > 1})
    assert not duplicates, f"tags defined more than once: {duplicates}"
    assert sorted(tags) == list(range(1, max(tags) + 1)), "register has gaps"


def test_spec_section_references_name_a_section() -> None:
    numbers = {m.group(1) for h in _headings() if (m := HEADING_NUMBER.match(h))}
    refs = _occurrences(SECTION_REF)
    assert refs, "no section references found: the scan is broken"
    missing = {ref: places[:3] for ref, places in refs.items() if ref not in numbers}
    assert not missing, f"section references without a section in docs/model.md: {missing}"


def _documented_values() -> dict[str, tuple[float, str]]:
    rows = {}
    for line in DOC.read_text().splitlines():
        m = TABLE_ROW.match(line)
        if m:
            rows[m.group(1)] = (float(m.group(2)), m.group(3))
    return rows


@pytest.mark.parametrize("cls", [BoatParams, Limits])
def test_parameter_tables_state_the_values_of_the_code(cls: type) -> None:
    """Each field appears once in a table with its default (degrees converted for Limits)."""
    rows = _documented_values()
    default = cls()
    for f in dataclasses.fields(cls):
        assert f.name in rows, f"docs/model.md has no table row for {cls.__name__}.{f.name}"
        value, unit = rows[f.name]
        if unit.startswith("deg"):
            value = math.radians(value)
        actual = getattr(default, f.name)
        assert math.isclose(value, actual, rel_tol=1e-12, abs_tol=1e-12), (
            f"{cls.__name__}.{f.name}: docs say {rows[f.name][0]} {unit}, code has {actual}"
        )


def _slug(heading: str) -> str:
    """GitHub's anchor for a heading: lower case, punctuation dropped, spaces to hyphens."""
    return re.sub(r"[^\w\- ]", "", heading.strip().lower()).replace(" ", "-")


def test_links_between_documents_resolve() -> None:
    readme = [
        m.group(1)
        for line in (ROOT / "README.md").read_text().splitlines()
        if (m := HEADING.match(line))
    ]
    anchors = {"": {_slug(h) for h in _headings()}, "../README.md": {_slug(h) for h in readme}}
    links = re.findall(r"\]\(((?:\.\./README\.md)?)#([^)]+)\)", DOC.read_text())
    assert links, "no anchor links found: the pattern is broken"
    broken = [f"{target}#{anchor}" for target, anchor in links if anchor not in anchors[target]]
    assert not broken, f"links in docs/model.md to missing headings: {broken}"
    assert "](docs/model.md)" in (ROOT / "README.md").read_text(), "README does not link the doc"
