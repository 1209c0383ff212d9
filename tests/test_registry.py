"""The registry and the book agree: chapters and labels exist, errata labels exist, status page complete."""

import re
from pathlib import Path

import pytest

from rollingrobots import catalogue, registry

BOOK = Path(__file__).resolve().parents[1] / "book"


def _labels(path: Path) -> set:
    return set(re.findall(r"^\(([\w.-]+)\)=\s*$", path.read_text(), flags=re.M))


def test_every_reproduced_entry_points_at_a_real_section():
    for e in catalogue.ENTRIES:
        if e.status == "not yet":
            continue
        chapter = BOOK / f"{e.chapter}.md"
        assert chapter.is_file(), f"{e.id}: chapter {chapter} missing"
        assert e.label in _labels(chapter), f"{e.id}: label {e.label} not in {chapter}"


def test_every_errata_label_exists():
    errata = _labels(BOOK / "errata.md")
    for e in catalogue.ENTRIES:
        if e.errata:
            assert e.errata in errata, f"{e.id}: errata label {e.errata} missing from errata.md"


def test_status_page_lists_every_entry_once():
    page = catalogue.status_page_myst()
    for e in catalogue.ENTRIES:
        assert page.count(f"| `{e.id}` |") == 1


def test_the_chapter_calls_the_registry_function():
    """The book, the CLI and the tests share one implementation: the chapter reproduces through the registry."""
    text = (BOOK / "chapters/ohsawa_kinematics.md").read_text()
    assert 'catalogue.reproduce("ohsawa-kinematics")' in text


EXPECTED = Path(__file__).resolve().parent / "expected"


def test_every_status_rests_on_declared_criteria_that_resolve():
    """Each criterion names a key number with a stored bound (tests/expected/CHAPTER.json) or an existing
    unit test together with the bound it states; the chapter tests and the unit suite enforce them in CI."""
    import json

    for e in catalogue.ENTRIES:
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


def test_the_rescaled_results_say_so():
    """'reproduced' means the paper's own setup gave the paper's result; these did not (issue 10 item 6).
    fiori-sim3 is no longer among them: its Fig. 6 is an erratum (an L, not a T, under both readings)."""
    recreated = "re-created with the book's parameters"
    for rid in ("pr-disk-tracking", "pr-fig3.3"):
        e = catalogue.get(rid)
        assert e.status == recreated and e.reason
    sim3 = catalogue.get("fiori-sim3")
    assert sim3.status == "differs from paper" and sim3.errata == "errata-fiori-fig6" and not sim3.reason
    crit = (registry.Criterion("c", "fiori_equations:max_rel_error_101"),)
    no_reason = registry.Entry("x", "putkaradze-rogers", "Fig. 3.3", "t", ledger_items=registry.L("pr", "Fig. 3.3"),
                               chapter="c", label="l", run="m:f", criteria=crit)
    assert any("a reason goes with" in p for p in registry.problems(no_reason))
    book = registry.Entry("x", "fiori", "Eq. (0)", "t", ledger_items=registry.BOOK_ITEM("a task"),
                          chapter="c", label="l", run="m:f", criteria=crit)
    assert book.status == recreated
    assert any("the book's own task needs the reason" in p for p in registry.problems(book))


def test_status_page_documents_statuses_and_criteria():
    page = catalogue.status_page_myst()
    for status, meaning in registry.STATUS_MEANINGS.items():
        assert f"- *{status}*: {meaning}." in page
    for line in registry.status_rule_lines():
        assert line in page
    for e in catalogue.ENTRIES:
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


def test_reproducing_chapter_states_the_rule_and_the_json_keys():
    """The rule is stated in the chapter as the code applies it, and the public keys of list --json."""
    text = " ".join((BOOK / "chapters/reproducing.md").read_text().split())
    for line in registry.status_rule_lines():
        assert line in text, f"reproducing.md does not state the rule's step {line!r}"
    for verdict in ("reproduced", "statement reproduced, proof flawed", "printed slip, paper or extraction",
                    "re-created with the book's parameters", "erratum", "definition", "not checked"):
        assert f"`{verdict}`" in text or f"*{verdict}*" in text, verdict
    for key in ("`status`", "`ledger_items`", '`{"paper", "item", "verdict"}`', "list --json"):
        assert key in text, key


# --- the status follows from the ledger ------------------------------------------------------------

LEDGER = BOOK.parent / "data" / "ledger"


def _ledger_files() -> dict:
    """(paper, item) -> verdict, read from the JSON files themselves (not through the registry's cache)."""
    import json

    return {(paper, r["item"]): r for paper in ("ohsawa", "pr", "fiori")
            for r in json.loads((LEDGER / f"{paper}.json").read_text())["items"]}


# The rule, as reproducing.md states it, by hand: the first verdict of this list that an item has
# decides; nothing of it (no items, or definitions only) is 'not yet'.
HAND_RULE = [("not checked", "not yet"), ("erratum", "differs from paper"),
             ("re-created with the book's parameters", "re-created with the book's parameters"),
             ("statement reproduced, proof flawed", "statement reproduced, proof flawed"),
             ("printed slip, paper or extraction", "reproduced up to a printed slip"),
             ("reproduced", "reproduced")]


def _hand_status(verdicts) -> str:
    return next((s for v, s in HAND_RULE if v in verdicts), "not yet")


@pytest.mark.parametrize("verdicts, status", [
    # each kind alone
    (["reproduced"], "reproduced"),
    (["statement reproduced, proof flawed"], "statement reproduced, proof flawed"),
    (["printed slip, paper or extraction"], "reproduced up to a printed slip"),
    (["re-created with the book's parameters"], "re-created with the book's parameters"),
    (["erratum"], "differs from paper"),
    (["definition"], "not yet"),
    (["not checked"], "not yet"),
    ([], "not yet"),
    # mixtures: the item a reader must know about first decides
    (["reproduced", "definition", "reproduced"], "reproduced"),
    (["reproduced", "printed slip, paper or extraction"], "reproduced up to a printed slip"),
    (["printed slip, paper or extraction", "statement reproduced, proof flawed"], "statement reproduced, proof flawed"),
    (["statement reproduced, proof flawed", "re-created with the book's parameters"],
     "re-created with the book's parameters"),
    (["re-created with the book's parameters", "printed slip, paper or extraction", "reproduced"],
     "re-created with the book's parameters"),
    (["re-created with the book's parameters", "erratum"], "differs from paper"),
    (["statement reproduced, proof flawed", "erratum", "reproduced"], "differs from paper"),
    (["erratum", "not checked"], "not yet"),
])
def test_the_rule_on_hand_cases(verdicts, status):
    assert registry.status_from_verdicts(verdicts) == status
    assert registry.status_from_verdicts(reversed(verdicts)) == status      # the order of items does not matter


def test_the_rule_is_the_stated_one_and_names_an_unknown_verdict():
    assert list(registry.STATUS_RULE) == HAND_RULE
    with pytest.raises(ValueError, match=r"unknown verdict\(s\) \['agrees'\]; the ledger's verdicts are reproduced"):
        registry.status_from_verdicts(["reproduced", "agrees"])


def test_every_status_is_the_rule_applied_to_its_ledger_items():
    """No status is written by hand: each is the rule applied to the verdicts the ledger files give its items."""
    rows = _ledger_files()
    for e in catalogue.ENTRIES:
        verdicts = [registry.BOOK_VERDICT if paper == registry.BOOK else rows[(paper, item)]["verdict"]
                    for paper, item in e.ledger_items]
        assert e.status == _hand_status(verdicts), e.id
        assert [r["verdict"] for r in e.ledger_rows()] == verdicts, e.id


def test_every_registry_entry_covers_ledger_rows():
    """Every id covers at least one item of a paper, and every item it names has a row in data/ledger/."""
    rows = _ledger_files()
    for e in catalogue.ENTRIES:
        papers = [(p, i) for p, i in e.ledger_items if p != registry.BOOK]
        assert papers, f"{e.id}: covers no item of the papers' ledgers"
        missing = [pi for pi in papers if pi not in rows]
        assert not missing, f"{e.id}: items without a ledger row: {missing}"
    assert catalogue.check_entries() == []


def test_an_entry_whose_item_has_no_ledger_row_fails(monkeypatch):
    """A ledger without the row of a covered item: the entry's status cannot be read, the checks name the
    item, and the status page refuses to print."""
    rows = dict(registry._ledger_rows())
    del rows[("ohsawa", "Theorem 4.1")]
    e = catalogue.get("ohsawa-thm4.1")
    with pytest.raises(registry.MissingLedgerRow, match=r"ohsawa-thm4.1: item 'Theorem 4.1' has no row in "
                                                        r"data/ledger/ohsawa.json"):
        e.ledger_rows(rows)
    assert registry.problems(e, rows) == ["ohsawa-thm4.1: item 'Theorem 4.1' has no row in data/ledger/ohsawa.json"]
    monkeypatch.setattr(registry, "_ledger_rows", lambda: rows)
    with pytest.raises(registry.MissingLedgerRow):
        e.status
    with pytest.raises(RuntimeError, match=r"item 'Theorem 4.1' has no row"):
        catalogue.status_page_myst()
    with pytest.raises(ValueError, match=r"'Theorem 9.9' is not an item of ohsawa"):
        registry.L("ohsawa", "Theorem 9.9")
    with pytest.raises(ValueError, match=r"'\(99\)' is not an item of the ohsawa ledger"):
        registry.Entry("x", "ohsawa", "Eq. (99)", "t", ledger_items=(("ohsawa", "(99)"),))


def test_an_entry_that_differs_names_the_errata_of_one_of_its_items():
    rows = dict(registry._ledger_rows())
    e = catalogue.get("ohsawa-fig5")                       # Example 5.1 and Fig. 5: errata-ohsawa-ex51
    assert registry.problems(e, rows) == []
    from dataclasses import replace

    wrong = replace(e, errata="errata-fiori-31")
    assert any("names the errata label of one of its items (errata-ohsawa-ex51), got 'errata-fiori-31'" in p
               for p in registry.problems(wrong, rows))


def _page_blocks(page: str) -> dict:
    """id -> (status in the table, status in the list, {item: verdict} of its `ledger:` line), from the page text."""
    table = dict(re.findall(r"^\| `([^`]+)` \| [^|]+ \| [^|]+ \| ([^|]+) \|", page, flags=re.M))
    out = {}
    for rid, status, line in re.findall(r"^- `([^`]+)` \(([^)]+)\)[^\n]*\n  - ledger: ([^\n]*)$", page, flags=re.M):
        items = {}
        for group in line.split("; "):
            verdict, _, names = group.partition(": ")
            for name in names.split(", "):
                assert name not in items, (rid, name)
                items[name] = verdict
        out[rid] = (table[rid].strip(), status, items)
    return out


def test_status_page_and_ledger_agree_on_every_item():
    """Read from the generated page text: every id lists each of its items with the verdict the ledger file
    gives it, and the status the page shows (table and list) is the rule applied to those verdicts."""
    page = catalogue.status_page_myst()
    blocks = _page_blocks(page)
    assert set(blocks) == set(catalogue.ids())
    rows = _ledger_files()
    for e in catalogue.ENTRIES:
        table_status, list_status, items = blocks[e.id]
        expected = {}
        for paper, item in e.ledger_items:
            if paper == registry.BOOK:
                expected[f'the book\'s task "{item}"'] = "re-created with the book's parameters"
            else:
                expected[item] = rows[(paper, item)]["verdict"]
        assert items == expected, e.id
        assert table_status == list_status == _hand_status(list(items.values())), e.id
    # the four items whose statuses and verdicts disagreed before (issue 22): now one source
    for rid, item in (("ohsawa-thm4.1", "Theorem 4.1"), ("ohsawa-fig6", "Fig. 6"), ("ohsawa-ex6.3", "Example 6.3"),
                      ("fiori-lemma1", "Lemma 1")):
        paper = catalogue.get(rid).ledger_items[0][0]
        assert blocks[rid][2][item] == rows[(paper, item)]["verdict"]


def test_every_entry_is_run_in_ci():
    """A registry id is evidence in the ledger and on the status page only if CI runs it: some chapter or
    some test calls ``reproduce("ID"`` (the chapters run in full mode in the build, the tests in fast mode)."""
    texts = [p.read_text() for p in sorted((BOOK / "chapters").glob("*.md"))]
    texts += [p.read_text() for p in sorted(Path(__file__).resolve().parent.glob("test_*.py"))]
    never = [e.id for e in catalogue.ENTRIES if e.run and not any(
        re.search(r"reproduce\(\s*[\"']" + re.escape(e.id) + r"[\"']", t) for t in texts)]
    assert not never, f"registry ids that no chapter and no test reproduces: {never}"
