"""The ledger (issue 10, item 5): every file valid and complete, every evidence id real, every
errata label resolving; the validator and the command line tested on bad input.

The per-paper checks are parametrized by paper, so a missing or broken file fails only its own
cases.  Node ids are checked against the collection of ``make test``'s pytest run
(``pytest --collect-only``, run once per session by tests/conftest.py's ``collection``, less the tests
marked slow): a slow test is not evidence.
"""

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

from rollingrobots import catalogue, ledger, ledger_page
from rollingrobots.paths import REPO_ROOT

# The seed texts sit next to the repository (shared/seeds beside main/, or two levels up from a work tree).
SEEDS = next((p for p in (REPO_ROOT.parent / "shared" / "seeds", REPO_ROOT.parent.parent / "shared" / "seeds")
              if p.is_dir()), REPO_ROOT / "seeds-not-found")


def run(*args):
    return subprocess.run([sys.executable, "-m", "rollingrobots", *args], capture_output=True, text=True,
                          cwd=REPO_ROOT)


@pytest.fixture(scope="module")
def collected(collection) -> set[str]:
    """Node ids that ``make test`` runs (``-m "not slow"``): pytest's own collection (tests/conftest.py's
    ``collection``, shared with tests/test_ledger_evidence.py), not a guess from the file names."""
    ids = {n for n, rec in collection.items() if not rec["slow"]}
    assert any(i.startswith("tests/test_ledger.py::") for i in ids)   # the collection did see this file
    return ids


@pytest.fixture(scope="module")
def labels() -> set[str]:
    return ledger_page.errata_labels()


# --- each paper's file ------------------------------------------------------------------


@pytest.mark.parametrize("paper", ledger.PAPERS)
def test_file_is_valid_and_covers_exactly_the_required_items(paper):
    lg = ledger.load(paper)                      # raises LedgerError listing every problem
    assert [r["item"] for r in lg["items"]] == ledger.required_items(paper)


@pytest.mark.parametrize("paper", ledger.PAPERS)
def test_evidence_node_ids_are_collected_by_make_test(paper, collected):
    rows = ledger.load(paper)["items"]
    missing = [(r["item"], e) for r in rows for e in r["evidence"] if "::" in e and e not in collected]
    assert not missing, f"data/ledger/{paper}.json: evidence not collected by `pytest -m 'not slow'`: {missing}"


@pytest.mark.parametrize("paper", ledger.PAPERS)
def test_evidence_registry_ids_exist(paper):
    rows = ledger.load(paper)["items"]
    unknown = [(r["item"], e) for r in rows for e in r["evidence"] if "::" not in e and e not in catalogue.ids()]
    assert not unknown, f"data/ledger/{paper}.json: unknown registry ids {unknown}"


@pytest.mark.parametrize("paper", ledger.PAPERS)
def test_errata_labels_resolve(paper, labels):
    rows = ledger.load(paper)["items"]
    bad = [(r["item"], r["errata"]) for r in rows if r["errata"] and r["errata"] not in labels]
    assert not bad, f"data/ledger/{paper}.json: errata labels without a `(label)=` in book/errata.md: {bad}"


@pytest.mark.parametrize("paper", ledger.PAPERS)
def test_verdict_rules(paper):
    """The rules again, on the loaded rows (load() enforces them; this names the row that breaks one)."""
    for r in ledger.load(paper)["items"]:
        assert r["verdict"] in ledger.VERDICTS, r
        if r["verdict"] in ("reproduced", "statement reproduced, proof flawed", "printed slip, paper or extraction",
                            "re-created with the book's parameters"):
            assert r["evidence"], r
        if r["verdict"] in ("erratum", "statement reproduced, proof flawed", "printed slip, paper or extraction"):
            assert r["errata"], r
        if r["verdict"] == "re-created with the book's parameters":
            assert r["note"].strip(), r
        if r["verdict"] in ("definition", "not checked"):
            assert r["note"].strip(), r


# --- the required items -----------------------------------------------------------------


def test_required_items_spelling():
    oh = ledger.required_items("ohsawa")
    assert {"(9a)", "(9b)", "(9c)", "(27a)", "(27b)", "(29a)", "(29b)"} <= set(oh)
    assert not {"(9)", "(27)", "(29)", "(32)"} & set(oh)
    assert {"Theorem 4.1 (proof)", "Example 6.3", "Fig. 7"} <= set(oh)
    pr = ledger.required_items("pr")
    assert pr[0] == "(2.1)" and "(3.65)" in pr and "(A.71)" in pr and "(B.16)" in pr and "(B.17)" not in pr
    fi = ledger.required_items("fiori")
    assert "(134)" in fi and "(135)" not in fi and "Lemma 1 (proof)" in fi
    for items in (oh, pr, fi):
        assert len(items) == len(set(items))
    with pytest.raises(ledger.LedgerError, match=r"unknown paper 'ball'; valid papers: ohsawa, pr, fiori"):
        ledger.required_items("ball")


# --- the rows against the papers' own numbering ---------------------------------------------
# data/ledger/seed_numbers.json holds what each seed text numbers (read from the text by
# ledger.numbers_in_seed_text, independently of the hand-made list of required items); the first
# tests run everywhere (CI has no seed texts), the last checks the file against the texts where
# they are present.


@pytest.mark.parametrize("paper", ledger.PAPERS)
def test_equation_rows_are_the_numbers_the_seed_text_prints(paper):
    """Ohsawa: the tags (\\tag{n} or a trailing (n) after a display); Fiori: the display tags; Putkaradze
    & Rogers: every number of Secs. 2-3 and Appendices A-B the text prints (a tag, at the end of a display,
    or cited), plus the two whose labels the extraction lost between printed neighbours: (A.38) between
    (A.37) and (A.39), (A.69) between (A.68) and (A.70)."""
    printed = set(ledger.seed_numbers()[paper]["equations"])
    lost = set(ledger.LOST_LABELS.get(paper, ()))
    assert not lost & printed                                # lost indeed (else the list is stale)
    if paper == "pr":
        assert {"(A.37)", "(A.39)", "(A.68)", "(A.70)"} <= printed
    eqs = [i for i in ledger.required_items(paper) if i.startswith("(")]
    assert printed | lost == set(eqs)


@pytest.mark.parametrize("paper", ledger.PAPERS)
def test_figure_theorem_lemma_example_rows_are_those_of_the_seed_text(paper):
    """Every figure, theorem, lemma, proposition and example the extraction numbers is a row, and no row names
    one it does not, minus those that cite other works (ledger.CITED: Ohsawa's "Proposition 4" of Kelly and
    Murray, "Proposition 1.6", "Proposition 2.9.12" and "Theorem 2.1.9" of the cited books; P&R's
    "Example 6.12" of a cited book)."""
    found = set(ledger.seed_numbers()[paper]["named"])
    rows = {i for i in ledger.required_items(paper) if i.split()[0] in
            ("Fig.", "Theorem", "Lemma", "Proposition", "Corollary", "Example") and not i.endswith("(proof)")}
    assert found - set(ledger.CITED) == rows


@pytest.mark.parametrize("paper", ledger.PAPERS)
def test_stored_seed_numbers_are_what_the_seed_text_prints(paper):
    """The stored numbers are those of the seed text itself, of the same SHA-256 (skipped where the seed
    texts are not next to the repository: then the two tests above rest on the stored file)."""
    import hashlib

    stored = ledger.seed_numbers()[paper]
    assert stored["seed"] == ledger.SEED_FILES[paper]
    f = SEEDS / stored["seed"]
    if not f.is_file():
        pytest.skip("seed texts not next to the repo")
    data = f.read_bytes()
    assert hashlib.sha256(data).hexdigest() == stored["sha256"]
    assert {k: stored[k] for k in ("equations", "named")} == ledger.numbers_in_seed_text(paper, data.decode())


# --- the validator can fail ---------------------------------------------------------------


def _good(paper="ohsawa"):
    return {"paper": paper, "items": [{"item": i, "verdict": "definition", "errata": None, "evidence": [],
                                       "note": "test"} for i in ledger.required_items(paper)]}


def test_validator_accepts_a_good_file():
    assert ledger.check_data(_good(), "ohsawa", source="x.json") == []


@pytest.mark.parametrize("mutate, message", [
    (lambda d: d["items"].pop(3), r"x.json: 1 required item\(s\) missing: \(4\)"),
    (lambda d: d["items"].append(dict(d["items"][0])), r"x.json: item '\(1\)': listed 2 times"),
    (lambda d: d["items"][0].update(item="(32)"), r"x.json: item '\(32\)': not an item of ohsawa"),
    (lambda d: d["items"][0].update(item="(9)"), r"x.json: item '\(9\)': not an item of ohsawa"),
    (lambda d: d["items"][1].update(verdict="maybe"), r"item '\(2\)': verdict 'maybe' is not one of"),
    (lambda d: d["items"][1].update(verdict="reproduced"), r"item '\(2\)': 'reproduced' needs evidence"),
    (lambda d: d["items"][1].update(verdict="erratum"), r"item '\(2\)': 'erratum' needs an errata label"),
    # the three kinds between reproduced and erratum: evidence, and the errata entry or the book's parameters
    (lambda d: d["items"][1].update(verdict="statement reproduced, proof flawed", evidence=["ohsawa-thm4.1"]),
     r"item '\(2\)': 'statement reproduced, proof flawed' needs an errata label"),
    (lambda d: d["items"][1].update(verdict="statement reproduced, proof flawed", errata="errata-ohsawa-thm41"),
     r"item '\(2\)': 'statement reproduced, proof flawed' needs evidence"),
    (lambda d: d["items"][1].update(verdict="printed slip, paper or extraction", evidence=["ohsawa-fig5"]),
     r"item '\(2\)': 'printed slip, paper or extraction' needs an errata label"),
    (lambda d: d["items"][1].update(verdict="printed slip, paper or extraction", errata="errata-ohsawa-eq24"),
     r"item '\(2\)': 'printed slip, paper or extraction' needs evidence"),
    (lambda d: d["items"][1].update(verdict="re-created with the book's parameters", note=""),
     r"item '\(2\)': \"re-created with the book's parameters\" needs evidence"),
    (lambda d: d["items"][1].update(verdict="re-created with the book's parameters", note="",
                                    evidence=["pr-fig3.3"]),
     r"item '\(2\)': \"re-created with the book's parameters\" needs a note naming the book's parameters"),
    (lambda d: d["items"][1].update(note=" "), r"item '\(2\)': 'definition' needs a note"),
    (lambda d: d["items"][1].update(verdict="not checked", note=""), r"item '\(2\)': 'not checked' needs a reason"),
    (lambda d: d["items"][1].update(evidence=["tests/test_x.py:test_y"]), r"is not a pytest node id"),
    (lambda d: d["items"][1].update(evidence=["no-such-id"]), r"'no-such-id' is neither a pytest node id nor"),
    (lambda d: d["items"][1].update(evidence="ohsawa-fig5"), r"\"evidence\" must be a list of strings"),
    (lambda d: d["items"][1].update(errata=["a", "b"]), r"\"errata\" must be null or one errata label"),
    (lambda d: d["items"][1].update(extra=1), r"item '\(2\)': keys must be exactly .*unknown \['extra'\]"),
    (lambda d: d["items"][1].pop("note"), r"item '\(2\)': keys must be exactly .*missing \['note'\]"),
    (lambda d: d.update(paper="pr"), r"x.json: \"paper\" is 'pr', expected 'ohsawa'"),
    (lambda d: d.update(version=2), r"unknown top-level keys \['version'\]"),
])
def test_validator_rejects_a_bad_row(mutate, message):
    data = _good()
    mutate(data)
    problems = ledger.check_data(data, "ohsawa", source="x.json")
    assert any(re.search(message, p) for p in problems), problems


def test_load_names_the_file_and_every_problem(tmp_path):
    data = _good()
    data["items"][1]["verdict"] = "reproduced"
    data["items"].pop(0)
    (tmp_path / "ohsawa.json").write_text(json.dumps(data))
    with pytest.raises(ledger.LedgerError) as exc:
        ledger.load("ohsawa", root=tmp_path)
    msg = str(exc.value)
    assert msg.startswith("2 problem(s) in the ledger:")
    assert f"{tmp_path / 'ohsawa.json'}: item '(2)': 'reproduced' needs evidence" in msg
    assert "missing: (1)" in msg
    (tmp_path / "pr.json").write_text("{not json")
    with pytest.raises(ledger.LedgerError, match=r"pr.json: not valid JSON"):
        ledger.load("pr", root=tmp_path)
    with pytest.raises(ledger.LedgerError, match=r"fiori.json: ledger file of 'fiori' not found"):
        ledger.load("fiori", root=tmp_path)


def test_rows_come_back_in_the_papers_order(tmp_path):
    data = _good()
    data["items"].reverse()
    (tmp_path / "ohsawa.json").write_text(json.dumps(data))
    assert [r["item"] for r in ledger.load("ohsawa", root=tmp_path)["items"]] == ledger.required_items("ohsawa")


def test_errata_labels_are_read_from_the_label_lines(tmp_path):
    f = tmp_path / "errata.md"
    f.write_text("(errata)=\n# E\n(errata-a)=\n### A\nsee (errata-b)= inline, not a label\n")
    assert ledger_page.errata_labels(f) == {"errata", "errata-a"}
    assert "errata-ohsawa-eq24" in ledger_page.errata_labels()


def test_page_marks_missing_files_and_counts(tmp_path):
    data = _good()
    data["items"][0].update(verdict="erratum", errata="errata-ohsawa-eq24")
    (tmp_path / "ohsawa.json").write_text(json.dumps(data))
    page = ledger_page.myst_page(root=tmp_path)
    # columns: reproduced, statement reproduced proof flawed, printed slip, re-created, erratum,
    # definition, not checked, items
    assert "| ohsawa | 0 | 0 | 0 | 0 | 1 | 47 | 0 | 48 |" in page
    assert "| pr | -- | -- | -- | -- | -- | -- | -- | no ledger file yet |" in page
    assert "| (1) | erratum ({ref}`erratum <errata-ohsawa-eq24>`) | test. |" in page
    data["items"][0]["errata"] = None
    (tmp_path / "ohsawa.json").write_text(json.dumps(data))
    with pytest.raises(ledger.LedgerError, match="'erratum' needs an errata label"):
        ledger_page.myst_page(root=tmp_path)


# --- the command line -------------------------------------------------------------------


def test_cli_json_is_exactly_the_documented_object():
    res = run("ledger", "--paper", "ohsawa", "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert list(out) == ["papers"] and len(out["papers"]) == 1
    (p,) = out["papers"]
    assert list(p) == ["paper", "items"] and p["paper"] == "ohsawa"
    assert [r["item"] for r in p["items"]] == ledger.required_items("ohsawa")
    assert all(list(r) == list(ledger.ROW_KEYS) for r in p["items"])
    assert p == ledger.load("ohsawa")


def test_cli_table_lists_rows_and_counts():
    res = run("ledger", "--paper", "ohsawa")
    assert res.returncode == 0, res.stderr
    c = ledger_page.counts([ledger.load("ohsawa")])["ohsawa"]
    assert "ohsawa: " + ", ".join(f"{n} {v}" for v, n in c.items()) in res.stdout
    assert re.search(r"^\(24\)\s+printed slip, paper or extraction\s+errata-ohsawa-eq24", res.stdout,
                     flags=re.M)


def test_cli_rejects_an_unknown_paper_with_exit_2():
    res = run("ledger", "--paper", "ball")
    assert res.returncode == 2
    assert "unknown paper 'ball'; valid papers: ohsawa, pr, fiori" in res.stderr
    assert res.stdout == ""


def test_cli_myst_writes_the_page(tmp_path):
    out = tmp_path / "ledger.md"
    res = run("ledger", "--myst", "--output", str(out))
    assert res.returncode == 0, res.stderr
    page = out.read_text()
    assert page.startswith("(ledger)=\n# Ledger")
    assert "{ref}`erratum <errata-ohsawa-eq24>`" in page
