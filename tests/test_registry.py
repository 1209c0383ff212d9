"""The registry and the book agree: chapters and labels exist, errata labels exist, status page complete."""

import re
from pathlib import Path

from rollingrobots import registry

BOOK = Path(__file__).resolve().parents[1] / "book"


def _labels(path: Path) -> set:
    return set(re.findall(r"^\(([\w.-]+)\)=\s*$", path.read_text(), flags=re.M))


def test_every_reproduced_entry_points_at_a_real_section():
    for e in registry.ENTRIES:
        if e.status == "not yet":
            continue
        chapter = BOOK / f"{e.chapter}.md"
        assert chapter.is_file(), f"{e.id}: chapter {chapter} missing"
        assert e.label in _labels(chapter), f"{e.id}: label {e.label} not in {chapter}"


def test_every_errata_label_exists():
    errata = _labels(BOOK / "errata.md")
    for e in registry.ENTRIES:
        if e.errata:
            assert e.errata in errata, f"{e.id}: errata label {e.errata} missing from errata.md"


def test_status_page_lists_every_entry_once():
    page = registry.status_page_myst()
    for e in registry.ENTRIES:
        assert page.count(f"`{e.id}`") == 1


def test_the_chapter_calls_the_registry_function():
    """The book, the CLI and the tests share one implementation: the chapter reproduces through the registry."""
    text = (BOOK / "chapters/ohsawa_kinematics.md").read_text()
    assert 'registry.reproduce("ohsawa-kinematics")' in text
