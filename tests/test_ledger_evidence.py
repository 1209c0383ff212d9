"""The ledger's evidence is about its item: every test a row names declares the item with
``@pytest.mark.ledger(paper, item)``, every declaration is named by its row, and the notes cite
key numbers, registry ids and errata that exist.

The markers are read from pytest's own collection (``pytest --collect-only`` in a subprocess, with
tests/conftest.py's ``pytest_collection_finish`` writing each collected test's ``ledger`` markers,
callspec id and slow mark), not from the source text, so that module, class and ``pytest.param``
marks count as pytest counts them.  The comparison is ``ledger_evidence.evidence_disagreements``; the
planted cases below show it fails both ways.
"""

import copy
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from rollingrobots import catalogue, ledger, ledger_evidence, ledger_page
from rollingrobots.paths import REPO_ROOT


def _collect(root: Path, tmp: Path, *args) -> dict:
    out = tmp / "declared.json"
    env = dict(os.environ, ROLLINGROBOTS_FAST="1", MPLBACKEND="Agg", ROLLINGROBOTS_LEDGER_DECLARED=str(out))
    res = subprocess.run([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:cacheprovider", *args],
                         capture_output=True, text=True, cwd=root, env=env)
    assert res.returncode == 0, res.stdout[-2000:] + res.stderr[-2000:]
    return json.loads(out.read_text())


# ``collection`` (tests/conftest.py): node id -> {"markers", "param", "slow"} for every collected test


def test_ledger_and_markers_agree(collection):
    problems = ledger_evidence.evidence_disagreements(ledger.load_all(), collection)
    assert not problems, f"{len(problems)} disagreement(s):\n  " + "\n  ".join(problems)


def test_every_declaring_test_declares_an_item_of_a_real_row(collection):
    """Not vacuous: the markers are there (one per test the ledger names, at least), and pytest saw them."""
    declared = {n: ledger_evidence.declared_items(r["markers"], r["param"], where=n) for n, r in collection.items()}
    named = {e for lg in ledger.load_all() for r in lg["items"] for e in r["evidence"] if "::" in e}
    assert named and named <= {n for n, d in declared.items() if d}


# --- the comparison fails on planted disagreements ----------------------------------------------


def _ledgers():
    return [ledger.load(p) for p in ledger.PAPERS]


def _row(lgs, paper, item):
    return next(r for lg in lgs if lg["paper"] == paper for r in lg["items"] if r["item"] == item)


def _node(paper, *items, param=None, slow=False, **kwargs):
    return {"markers": [{"args": [paper, *items], "kwargs": kwargs}], "param": param, "slow": slow}


T = "tests/test_planted.py::test_a"


def _planted(verdict="reproduced", evidence=(T,), node=None):
    lgs = copy.deepcopy(_ledgers())
    row = _row(lgs, "pr", "(A.12)")
    row.update(verdict=verdict, evidence=list(evidence))
    return lgs, {T: node if node is not None else _node("pr", "(A.12)")}


def test_planted_agreement_has_no_problem():
    lgs, coll = _planted()
    assert [p for p in ledger_evidence.evidence_disagreements(lgs, coll) if T in p or "(A.12)" in p] == []


@pytest.mark.parametrize("case, message", [
    ("evidence does not declare", r"item '\(A.12\)' \(reproduced\): evidence tests/test_planted.py::test_a does not "
                                  r"declare the item"),
    ("declared, not named", r"tests/test_planted.py::test_b declares pr \(A.12\) but that row's evidence does not"),
    ("declared, not checked", r"item '\(A.12\)' \(not checked\): a verdict of 'not checked' takes no test evidence"),
    ("declared on a not-checked row", r"test_b declares pr \(A.12\), whose verdict 'not checked' takes no test"),
    ("reproduced without a test", r"item '\(A.12\)' \(reproduced\): names no test as evidence"),
    ("slow evidence", r"evidence tests/test_planted.py::test_a is a slow test"),
    ("not collected", r"evidence tests/test_planted.py::test_a is not a collected test"),
    ("ids exclude the instance", r"evidence tests/test_planted.py::test_a does not declare the item"),
    ("unknown item", r"test_a: ledger marker item\(s\) \['\(A.72\)'\] are not items of pr"),
    ("unknown paper", r"test_a: ledger marker paper 'ball' is not one of ohsawa, pr, fiori"),
    ("ids on a plain test", r"test_a: ledger marker ids=\('x',\) on a test that is not parametrized"),
    ("unknown keyword", r"test_a: ledger marker keyword\(s\) \['only'\] unknown"),
])
def test_planted_disagreement_is_reported(case, message):
    lgs, coll = _planted()
    if case == "evidence does not declare":
        coll[T] = _node("pr", "(A.13)")
    elif case == "declared, not named":
        coll["tests/test_planted.py::test_b"] = _node("pr", "(A.12)")
    elif case == "declared, not checked":
        _row(lgs, "pr", "(A.12)").update(verdict="not checked")
    elif case == "declared on a not-checked row":
        _row(lgs, "pr", "(A.12)").update(verdict="not checked", evidence=[])
        coll["tests/test_planted.py::test_b"] = _node("pr", "(A.12)")
    elif case == "reproduced without a test":
        _row(lgs, "pr", "(A.12)").update(evidence=["pr-appendixA"])
    elif case == "slow evidence":
        coll[T]["slow"] = True
    elif case == "not collected":
        del coll[T]
    elif case == "ids exclude the instance":
        coll[T] = _node("pr", "(A.12)", param="relu4", ids=("tanh",))
    elif case == "unknown item":
        coll[T] = _node("pr", "(A.72)")
    elif case == "unknown paper":
        coll[T] = _node("ball", "(A.12)")
    elif case == "ids on a plain test":
        coll[T] = _node("pr", "(A.12)", ids="x")
    elif case == "unknown keyword":
        coll[T] = _node("pr", "(A.12)", only="x")
    problems = ledger_evidence.evidence_disagreements(lgs, coll)
    assert any(re.search(message, p) for p in problems), problems


def test_declared_items_reads_ids_and_several_markers():
    marks = [{"args": ["pr", "(A.12)", "(A.13)"], "kwargs": {}},
             {"args": ["ohsawa", "(16)"], "kwargs": {"ids": ["a", "b"]}}]
    assert ledger_evidence.declared_items(marks, "a") == [("pr", "(A.12)"), ("pr", "(A.13)"), ("ohsawa", "(16)")]
    assert ledger_evidence.declared_items(marks, "c") == [("pr", "(A.12)"), ("pr", "(A.13)")]
    with pytest.raises(ledger.LedgerError, match=r"ledger\(paper, item, \.\.\.\) with strings, got \['pr'\]"):
        ledger_evidence.declared_items([{"args": ["pr"], "kwargs": {}}])


PLANTED = '''
import pytest

pytestmark = pytest.mark.ledger("fiori", "Lemma 1")


@pytest.mark.ledger("pr", "(A.12)", "(A.13)")
def test_a():
    pass


@pytest.mark.ledger("pr", "(A.17)", ids="two")
@pytest.mark.parametrize("k", [pytest.param(1, id="one", marks=pytest.mark.ledger("pr", "(A.18)")),
                               pytest.param(2, id="two")])
def test_p(k):
    pass
'''


def test_the_conftest_hook_records_markers_as_pytest_collects_them(tmp_path):
    """End to end on a planted test file, collected with the repository's conftest: module, function,
    ``pytest.param`` and ``ids=`` marks; then a planted ledger that disagrees fails both ways."""
    (tmp_path / "tests").mkdir()
    shutil.copy(REPO_ROOT / "tests" / "conftest.py", tmp_path / "tests" / "conftest.py")
    (tmp_path / "tests" / "test_planted.py").write_text(PLANTED)
    (tmp_path / "pytest.ini").write_text("[pytest]\naddopts = --strict-markers\nmarkers =\n    ledger: items\n")
    rec = _collect(tmp_path, tmp_path)
    got = {n: ledger_evidence.declared_items(r["markers"], r["param"], where=n) for n, r in rec.items()}
    assert got == {
        "tests/test_planted.py::test_a": [("pr", "(A.12)"), ("pr", "(A.13)"), ("fiori", "Lemma 1")],
        "tests/test_planted.py::test_p[one]": [("pr", "(A.18)"), ("fiori", "Lemma 1")],
        "tests/test_planted.py::test_p[two]": [("pr", "(A.17)"), ("fiori", "Lemma 1")],
    }
    lgs = copy.deepcopy(_ledgers())
    _row(lgs, "pr", "(A.12)")["evidence"] = ["tests/test_planted.py::test_a"]
    _row(lgs, "pr", "(A.13)")["evidence"] = ["tests/test_planted.py::test_p[one]"]     # declares (A.18)
    problems = ledger_evidence.evidence_disagreements(lgs, rec)
    assert "data/ledger/pr.json: item '(A.13)' (reproduced): evidence tests/test_planted.py::test_p[one] does " \
           "not declare the item (@pytest.mark.ledger('pr', '(A.13)') on the test, or other evidence)" in problems
    assert "tests/test_planted.py::test_a declares pr (A.13) but that row's evidence does not name it" in problems
    assert "tests/test_planted.py::test_p[two] declares pr (A.17) but that row's evidence does not name it" in problems
    assert not any("(A.12)" in p for p in problems)


# --- notes cite key numbers, registry ids and errata that exist -------------------------------------
# A note names a key number as "key number(s) a_b, c_d" and, anywhere, as a word of three or more
# snake_case parts of which two have three letters or more (sim1_max_abs_x; not the symbols l_bar_c,
# dl_c); such a word must be a key number of tests/expected/, a chapter, a test module or a data file.
# A registry id (ohsawa-..., pr-..., fiori-...) must be one, an errata label errata-... must resolve.

NAME = re.compile(r"\b[a-z][a-z0-9]*(?:_[a-z0-9]+){2,}\b")
KEY_PHRASE = re.compile(r"\bkey numbers? ((?:[a-z][a-z0-9_]*)(?:(?:, | and |, and )[a-z][a-z0-9_]*)*)")
REG_ID = re.compile(r"(?<![A-Za-z0-9-])(?:ohsawa|pr|fiori)-[A-Za-z0-9.-]*[A-Za-z0-9]")
ERRATA = re.compile(r"\berrata-[a-z0-9.-]*[a-z0-9]")


def _key_numbers() -> set:
    return {k for f in (REPO_ROOT / "tests" / "expected").glob("*.json") for k in json.loads(f.read_text())
            if not k.startswith("_")}


def _known_names() -> set:
    stems = {p.stem for d in ("book/chapters", "tests", "data") for p in (REPO_ROOT / d).rglob("*")
             if p.suffix in (".md", ".py", ".json", ".npz")}
    return _key_numbers() | stems


def reference_problems(rows, *, keys, names, ids, labels) -> list[str]:
    """Each reference of a note (see above) to a key number, registry id or errata label that does not exist."""
    out = []
    for paper, r in rows:
        where = f"data/ledger/{paper}.json: item {r['item']!r}"
        note = r["note"]
        for m in KEY_PHRASE.finditer(note):
            for k in re.split(r", and |, | and ", m.group(1)):
                if k not in keys:
                    out.append(f"{where}: the note cites key number {k!r}, which no tests/expected/*.json has")
        for w in NAME.findall(note):
            if sum(len(p) >= 3 for p in w.split("_")) >= 2 and w not in names:
                out.append(f"{where}: the note names {w!r}: no key number, chapter, test module or data file")
        for rid in REG_ID.findall(ERRATA.sub("", note)):
            if rid not in ids:
                out.append(f"{where}: the note cites registry id {rid!r}, which the registry does not have")
        for lab in ERRATA.findall(note):
            if lab not in labels:
                out.append(f"{where}: the note cites {lab!r}, which is no label of book/errata.md")
    return out


def _all_rows():
    return [(lg["paper"], r) for lg in ledger.load_all() for r in lg["items"]]


def test_notes_cite_key_numbers_registry_ids_and_errata_that_exist():
    rows = _all_rows()
    problems = reference_problems(rows, keys=_key_numbers(), names=_known_names(), ids=set(catalogue.ids()),
                                  labels=ledger_page.errata_labels())
    assert not problems, "\n".join(problems)
    # the check reads what the notes cite: key numbers, registry ids and errata labels are there to read
    notes = " ".join(r["note"] for _, r in rows)
    assert KEY_PHRASE.search(notes) and REG_ID.search(ERRATA.sub("", notes)) and ERRATA.search(notes)


@pytest.mark.parametrize("note, message", [
    ("no motion (key numbers sim1_max_abs_y, sim1_moves_along_x_cm)", "key number 'sim1_moves_along_x_cm'"),
    ("no motion (key number sim1_gone)", "key number 'sim1_gone'"),
    ("as the stored sim1_no_motion_along_y shows", "names 'sim1_no_motion_along_y': no key number"),
    ("see pr-fig9.9 for the run", "registry id 'pr-fig9.9'"),
    ("the entry (errata-pr-nothing)", "'errata-pr-nothing', which is no label"),
])
def test_a_stale_reference_in_a_note_is_reported(note, message):
    row = {"item": "Fig. 2", "note": note}
    problems = reference_problems([("fiori", row)], keys=_key_numbers(), names=_known_names(),
                                  ids=set(catalogue.ids()), labels=ledger_page.errata_labels())
    assert any(message in p for p in problems), problems


def test_symbols_and_existing_names_are_not_references():
    row = {"item": "(116)", "note": "l_bar_c(..., Omega_P) and dl_c; data/pr_ball_three_rails.json; "
                                     "key numbers sim1_max_abs_y and sim1_max_abs_x; fiori-sim1 (errata-fiori-appc)"}
    assert reference_problems([("fiori", row)], keys=_key_numbers(), names=_known_names(), ids=set(catalogue.ids()),
                              labels=ledger_page.errata_labels()) == []
