"""The registry and the book agree: chapters and labels exist, errata labels exist, status page complete."""

import re
from pathlib import Path

import pytest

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
        assert page.count(f"| `{e.id}` |") == 1


def test_the_chapter_calls_the_registry_function():
    """The book, the CLI and the tests share one implementation: the chapter reproduces through the registry."""
    text = (BOOK / "chapters/ohsawa_kinematics.md").read_text()
    assert 'registry.reproduce("ohsawa-kinematics")' in text


EXPECTED = Path(__file__).resolve().parent / "expected"


def test_every_status_rests_on_declared_criteria_that_resolve():
    """Each criterion names a key number with a stored bound (tests/expected/CHAPTER.json) or an existing
    unit test together with the bound it states; the chapter tests and the unit suite enforce them in CI."""
    import json

    for e in registry.ENTRIES:
        if e.status == "not yet":
            continue
        assert e.criteria, f"{e.id}: no criteria"
        for c in e.criteria:
            if c.is_key_number:
                chapter, key = c.check.split(":", 1)
                spec = json.loads((EXPECTED / f"{chapter}.json").read_text()).get(key)
                assert spec is not None, f"{e.id}: {c.check} is not a stored key number"
                assert {"max", "min", "equals", "value"} & set(spec), f"{e.id}: {c.check} lacks a bound"
                assert c.bound is None, f"{e.id}: the bound of {c.check} is stored in the expected file, not here"
            else:
                path, test = c.check.split("::")
                src = (BOOK.parent / path).read_text()
                assert re.search(rf"^def {re.escape(test)}\(", src, flags=re.M), f"{e.id}: {c.check} not found"
                assert c.bound, f"{e.id}: a unit-test criterion states its bound"


def test_the_three_rescaled_results_say_so():
    """'reproduced' means the paper's own setup gave the paper's result; these did not (issue 10 item 6)."""
    recreated = "re-created with the book's parameters"
    for rid in ("pr-disk-tracking", "pr-fig3.3", "fiori-sim3"):
        e = registry.get(rid)
        assert e.status == recreated and e.reason
    with pytest.raises(ValueError, match="a reason goes with"):
        registry.Entry("x", "fiori", "Eq. (0)", "t", recreated, chapter="c", label="l", run="m:f",
                       criteria=(registry.Criterion("c", "fiori_equations:max_rel_error_101"),))


def test_status_page_documents_statuses_and_criteria():
    page = registry.status_page_myst()
    for status, meaning in registry.STATUS_MEANINGS.items():
        assert f"- *{status}*: {meaning}." in page
    for e in registry.ENTRIES:
        for c in e.criteria:
            assert f"  - {c.claim}: {c.describe()}" in page
        if e.reason:
            assert e.reason in page
    # the bounds come from the expected files, e.g. the ground contact's 1e-12
    assert "|max_ground_contact_velocity| <= 1e-12 (`ohsawa_kinematics:max_ground_contact_velocity`)" in page


def test_reproducing_chapter_documents_the_statuses():
    text = (BOOK / "chapters/reproducing.md").read_text()
    for status in registry.STATUSES:
        assert f"*{status}*" in text, f"status {status!r} not documented in reproducing.md"


def test_every_entry_is_run_in_ci():
    """A registry id is evidence in the ledger and on the status page only if CI runs it: some chapter or
    some test calls ``reproduce("ID"`` (the chapters run in full mode in the build, the tests in fast mode)."""
    texts = [p.read_text() for p in sorted((BOOK / "chapters").glob("*.md"))]
    texts += [p.read_text() for p in sorted(Path(__file__).resolve().parent.glob("test_*.py"))]
    never = [e.id for e in registry.ENTRIES if e.run and not any(
        re.search(r"reproduce\(\s*[\"']" + re.escape(e.id) + r"[\"']", t) for t in texts)]
    assert not never, f"registry ids that no chapter and no test reproduces: {never}"
