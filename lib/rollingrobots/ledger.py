"""The ledger: a verdict for every numbered item of the three papers.

One JSON file per paper, ``data/ledger/<paper>.json``::

    {"paper": "ohsawa",
     "items": [{"item": "(16)", "verdict": "reproduced", "errata": null,
                "evidence": ["tests/test_ohsawa_geometry.py::test_...", "ohsawa-curvature"],
                "note": ""}]}

* ``paper``: ``ohsawa``, ``pr`` or ``fiori`` (the file's stem);
* ``item``: spelled as the paper numbers it -- ``"(55)"``, ``"(A.15)"``, ``"(9b)"``,
  ``"Theorem 4.1"``, ``"Theorem 4.1 (proof)"``, ``"Lemma 1"``, ``"Lemma 1 (proof)"``,
  ``"Example 6.3"``, ``"Fig. 5"``; every item of :func:`required_items` exactly once;
* ``verdict``, one of :data:`VERDICTS`:

  - ``reproduced``: ``evidence`` is not empty (tests that run in CI, registry ids);
  - ``statement reproduced, proof flawed``: ``evidence`` reproduces the statement, and
    ``errata`` names the entry that says where the printed proof (or the argument the item
    rests on) fails;
  - ``printed slip, paper or extraction``: ``evidence`` reproduces the item once its slips
    of single marks (dots, primes, signs, letters, rows) are corrected, and ``errata`` names
    the entry that says the text cannot tell the paper's slip from the extraction's;
  - ``re-created with the book's parameters``: the item cannot be run as printed (its
    parameters are not given, or its task is judged out of the model's reach); ``evidence``
    recomputes it with the book's own, and ``note`` says which;
  - ``erratum``: ``errata`` is a label ``(label)=`` of ``book/errata.md``;
  - ``definition``: notation, a definition or a restatement; ``note`` names what;
  - ``not checked``: ``note`` gives the reason;

  :data:`VERDICT_MEANINGS` says what each means to a reader (the ledger page prints it);

* ``errata``: ``null`` or one errata label (allowed with any verdict, required for
  ``erratum``, ``statement reproduced, proof flawed`` and ``printed slip, paper or extraction``);
* ``evidence``: pytest node ids (``tests/FILE.py::test_name`` or
  ``tests/FILE.py::test_name[param]``) and/or registry ids; each test named declares the item
  with ``@pytest.mark.ledger(paper, item)``, and a verdict other than those of
  :data:`rollingrobots.ledger_evidence.NO_TEST_NEEDED` names at least one test
  (:func:`rollingrobots.ledger_evidence.evidence_disagreements`);
* ``note``: a string (may be empty for ``reproduced`` and ``erratum``).

No other keys, at the top or in a row.  The rows are kept in the order of
:func:`required_items` (the paper's order) when loaded, whatever the file's order.
This module is the format and its checks; :mod:`rollingrobots.ledger_page` renders the
ledger (the table, ``--json``, the book's page) and :mod:`rollingrobots.ledger_evidence`
compares it with the tests' ``ledger`` markers.

The required items are derived from the seed texts (``shared/seeds``), read by hand:

* Ohsawa: the equations (1)-(31) with the lettered parts the paper prints, (9a)-(9c),
  (27a)-(27b), (29a)-(29b) (there is no unlettered (9), (27) or (29)); Theorems 4.1 and
  6.1, each with its proof (Theorem 4.1 prints "Proof."; the proof of Theorem 6.1 is the
  derivation of Secs. 6.3-6.4 that the theorem "summarizes"); Examples 5.1 and 6.3;
  Figs. 1-7.  The paper has no lemma, proposition or corollary ("Proposition 4" is Kelly
  and Murray's); Remarks 2.1 and 6.2 are not numbered items of the issue's list.
* Putkaradze & Rogers: (2.1)-(2.8), (3.1)-(3.65), (A.1)-(A.71), (B.1)-(B.16), none
  lettered; Figs. 1.1-1.3, 2.1-2.2, 3.1-3.3.  The paper has no theorem, lemma,
  proposition or numbered example ("Example numerical solution" is a paragraph title,
  Remark 3.2.1 a remark).
* Fiori: (1)-(134), none lettered; Lemma 1 and its proof; Figs. 1-7; Tables 1-2 and
  Appendix C's (unnumbered) linear system.  No theorem,
  proposition or example.

>>> required_items("ohsawa")[:12]
['(1)', '(2)', '(3)', '(4)', '(5)', '(6)', '(7)', '(8)', '(9a)', '(9b)', '(9c)', '(10)']
>>> tuple(len(required_items(paper)) for paper in ("ohsawa", "pr", "fiori"))
(48, 168, 146)
"""

from __future__ import annotations

import json
import re
from pathlib import Path

from rollingrobots import paths

__all__ = ["PAPERS", "PAPER_TITLES", "VERDICTS", "VERDICT_MEANINGS", "NEEDS_ERRATA", "NEEDS_EVIDENCE",
           "ROW_KEYS", "LedgerError", "required_items",
           "ledger_path", "check_data", "load", "load_all", "SEED_FILES", "numbers_in_seed_text",
           "seed_numbers"]

PAPERS = ("ohsawa", "pr", "fiori")
PAPER_TITLES = {
    "ohsawa": "Ohsawa, *Geometric kinematic control of a spherical rolling robot*",
    "pr": "Putkaradze & Rogers, *On the optimal control of a rolling ball robot actuated by internal "
          "point masses*",
    "fiori": "Fiori, *Lie-group modeling and simulation of a spherical robot ... rolling over a flat "
             "surface without slipping*",
}
VERDICTS = ("reproduced", "statement reproduced, proof flawed", "printed slip, paper or extraction",
            "re-created with the book's parameters", "erratum", "definition", "not checked")
#: What each verdict tells a reader (the ledger page and the Reproducing chapter print these).
#: The three between "reproduced" and "erratum" say what a bare "erratum" or "reproduced" hid: a
#: true statement proved wrongly, a slip that may be the text extraction's rather than the
#: paper's, a result that could only be run with the book's own parameters.
VERDICT_MEANINGS = {
    "reproduced": "the evidence (tests that run in CI, registry ids) recomputes the item as printed",
    "statement reproduced, proof flawed": "the statement holds (the evidence recomputes it), but the printed "
                                          "proof, or the argument the item rests on, does not establish it; "
                                          "the errata entry says where it fails",
    "printed slip, paper or extraction": "the item as printed is wrong by slips of single marks (a lost "
                                         "dot, a prime, a sign, a letter, a row) and right once they are "
                                         "corrected, which the "
                                         "evidence checks; the errata entry says where, and that the text "
                                         "cannot tell the paper's slip from the text extraction's",
    "re-created with the book's parameters": "the item cannot be run as printed (its parameters are not "
                                             "given, or its task is judged out of the model's reach, by the argument "
                                             "the note gives); the evidence recomputes it with the book's own, "
                                             "which the note names",
    "erratum": "the derivation disagrees with the printed item; the errata entry says how, and why the "
               "disagreement is not (or not only) a slip the text extraction could have made",
    "definition": "notation, a definition or a restatement (the note names which)",
    "not checked": "the note gives the reason",
}
#: Verdicts that need an errata label, and verdicts that need evidence.
NEEDS_ERRATA = ("statement reproduced, proof flawed", "printed slip, paper or extraction", "erratum")
NEEDS_EVIDENCE = ("reproduced", "statement reproduced, proof flawed", "printed slip, paper or extraction",
                  "re-created with the book's parameters")
ROW_KEYS = ("item", "verdict", "errata", "evidence", "note")

_NODE_ID = re.compile(r"^tests/[A-Za-z0-9_/]+\.py::[A-Za-z_][A-Za-z0-9_]*(\[.+\])?$")
_LABEL = re.compile(r"^[A-Za-z0-9_.:-]+$")


class LedgerError(ValueError):
    """A ledger file is missing, malformed, or breaks a rule; the message names file, item and problem."""


def _eqs(prefix: str, first: int, last: int) -> list[str]:
    return [f"({prefix}{k})" for k in range(first, last + 1)]


def _ohsawa() -> list[str]:
    eqs = []
    lettered = {9: "abc", 27: "ab", 29: "ab"}
    for k in range(1, 32):
        eqs += [f"({k}{s})" for s in lettered[k]] if k in lettered else [f"({k})"]
    return eqs + ["Theorem 4.1", "Theorem 4.1 (proof)", "Theorem 6.1", "Theorem 6.1 (proof)",
                  "Example 5.1", "Example 6.3"] + [f"Fig. {k}" for k in range(1, 8)]


def _pr() -> list[str]:
    return (_eqs("2.", 1, 8) + _eqs("3.", 1, 65) + _eqs("A.", 1, 71) + _eqs("B.", 1, 16)
            + ["Fig. 1.1", "Fig. 1.2", "Fig. 1.3", "Fig. 2.1", "Fig. 2.2", "Fig. 3.1", "Fig. 3.2", "Fig. 3.3"])


def _fiori() -> list[str]:
    # Tables 1-2 make claims (which terms vanish where) and Appendix C's unnumbered linear system
    # is the inversion the paper relies on: numbered items of their own
    return (_eqs("", 1, 134) + ["Lemma 1", "Lemma 1 (proof)"] + [f"Fig. {k}" for k in range(1, 8)]
            + ["Table 1", "Table 2", "Appendix C"])


_REQUIRED = {"ohsawa": _ohsawa(), "pr": _pr(), "fiori": _fiori()}


def _check_paper(paper: str) -> str:
    if paper not in PAPERS:
        raise LedgerError(f"unknown paper {paper!r}; valid papers: {', '.join(PAPERS)}")
    return paper


# The seed texts the required items were read from (shared/seeds/README.md), and what the extraction numbers
# in each: data/ledger/seed_numbers.json stores it with each text's SHA-256 (``python tools/seed_numbers.py``),
# so that CI, which has no seed texts, still checks the rows against the papers' own numbering
SEED_FILES = {"ohsawa": "001_d2b232ec5325cebf.txt", "pr": "000_6da31587c16a6a24.txt",
              "fiori": "002_d4a82f518efe5628.txt"}
# numbered items of cited works the texts mention: Ohsawa's "Proposition 4" (Kelly and Murray),
# "Proposition 1.6", "Proposition 2.9.12" and "Theorem 2.1.9" of cited books; P&R's "Example 6.12"
CITED = ("Proposition 4", "Proposition 1.6", "Proposition 2.9.12", "Theorem 2.1.9", "Example 6.12")
# P&R equations whose labels the extraction lost between printed neighbours
LOST_LABELS = {"pr": ("(A.38)", "(A.69)")}


def numbers_in_seed_text(paper: str, text: str) -> dict:
    """The equation numbers and the named items (figures, theorems, lemmas, propositions, corollaries,
    examples) that one paper's extracted text prints, read from the text alone, sorted:
    ``{"equations": ["(1)", ...], "named": ["Fig. 1", "Theorem 4.1", ...]}``.

    Equations: Ohsawa's tags (``\\tag{n}`` or a trailing ``(n)`` after a display), Fiori's display
    tags (``\\quad (n) $$``), every P&R number of Secs. 2-3 and Appendices A-B (a tag, at the end of
    a display, or cited in the text).  Named items: ``Fig. n``/``Figure n.m``, ``Theorem n.m`` ...

    >>> numbers_in_seed_text("fiori", r"$$ a = b \\quad (7) $$ as Fig. 2 and Lemma 1 show")
    {'equations': ['(7)'], 'named': ['Fig. 2', 'Lemma 1']}
    """
    _check_paper(paper)
    if paper == "ohsawa":
        tags = set(re.findall(r"\\tag\{(\d+[a-z]?)\}", text))
        tags |= set(re.findall(r"^\s*\$*\s*\((\d+[a-z]?)\)\.?\s*$", text, flags=re.M))
        tags |= set(re.findall(r"\$\s*\((\d+[a-z]?)\)\.?\s*$", text, flags=re.M))   # "... $$ (23)." on one line
    elif paper == "fiori":
        tags = set(re.findall(r"\\quad\s*\((\d+[a-z]?)\)\s*\$\$", text))
    else:
        tags = set(re.findall(r"\(([23AB]\.\d+)\)", text)) | set(re.findall(r"\\tag\{([23AB]\.\d+)\}", text))
    named = {f"Fig. {n}" for n in re.findall(r"\b(?:Fig\.|Figure)\s*(\d+(?:\.\d+)?)(?<!\.)", text)}
    named |= {f"{kind} {n.rstrip('.')}" for kind, n in
              re.findall(r"\b(Theorem|Lemma|Proposition|Corollary|Example)\s+(\d+(?:\.\d+)*)", text)}
    return {"equations": sorted(f"({t})" for t in tags), "named": sorted(named)}


def seed_numbers(root: Path | None = None) -> dict:
    """data/ledger/seed_numbers.json: per paper, its seed file, the file's SHA-256, and
    :func:`numbers_in_seed_text` of it (written by ``python tools/seed_numbers.py SEEDS_DIR``)."""
    path = Path(root if root is not None else paths.data_dir() / "ledger") / "seed_numbers.json"
    if not path.is_file():
        raise LedgerError(f"{path} is missing: write it with python tools/seed_numbers.py SEEDS_DIR")
    return json.loads(path.read_text())


def required_items(paper: str) -> list[str]:
    """Every item the ledger of ``paper`` must have, in the paper's order."""
    return list(_REQUIRED[_check_paper(paper)])


def ledger_path(paper: str, root: Path | None = None) -> Path:
    """``data/ledger/<paper>.json`` (``root`` replaces ``data/ledger``)."""
    return Path(root if root is not None else paths.data_dir() / "ledger") / f"{_check_paper(paper)}.json"


#: How a registry id is spelled (``ohsawa-fig5``, ``pr-appendixA``, ``fiori-sim1``): what an evidence
#: string that is not a node id must look like when the caller gives no list of ids.
_REGISTRY_ID = re.compile(r"^(ohsawa|pr|fiori)-[A-Za-z0-9.-]+$")


def check_data(data, paper: str, *, source: str = "<data>", registry_ids: set[str] | None = None) -> list[str]:
    """Every problem of one paper's ledger data (parsed JSON), each naming ``source``, the item and the rule.

    Checks the shape, the verdict rules, the spelling of evidence (node ids must look like
    ``tests/FILE.py::name[...]``; anything else must be a registry id: one of ``registry_ids``
    when given, else spelled like one -- the ledger sits below the registry, so the catalogue's
    callers pass its ids, :func:`rollingrobots.catalogue.ids`) and the coverage:
    every required item exactly once, nothing else.  Does not check that node ids are
    collected or that errata labels resolve (``tests/test_ledger.py`` does).
    """
    _check_paper(paper)
    is_id = _REGISTRY_ID.match if registry_ids is None else registry_ids.__contains__
    out = []
    if not isinstance(data, dict):
        return [f"{source}: the top level must be an object {{\"paper\": ..., \"items\": [...]}}"]
    extra = set(data) - {"paper", "items"}
    if extra:
        out.append(f"{source}: unknown top-level keys {sorted(extra)} (allowed: paper, items)")
    if data.get("paper") != paper:
        out.append(f"{source}: \"paper\" is {data.get('paper')!r}, expected {paper!r}")
    rows = data.get("items")
    if not isinstance(rows, list):
        return out + [f"{source}: \"items\" must be a list of rows"]
    required = _REQUIRED[paper]
    seen: dict[str, int] = {}
    for k, row in enumerate(rows):
        where = f"{source}: row {k}"
        if not isinstance(row, dict):
            out.append(f"{where}: a row must be an object with keys {', '.join(ROW_KEYS)}")
            continue
        item = row.get("item")
        if isinstance(item, str):
            where = f"{source}: item {item!r}"
        keys = set(row)
        if keys != set(ROW_KEYS):
            missing, unknown = set(ROW_KEYS) - keys, keys - set(ROW_KEYS)
            out.append(f"{where}: keys must be exactly {', '.join(ROW_KEYS)}"
                       + (f"; missing {sorted(missing)}" if missing else "")
                       + (f"; unknown {sorted(unknown)}" if unknown else ""))
        if not isinstance(item, str):
            out.append(f"{where}: \"item\" must be a string, got {item!r}")
            continue
        seen[item] = seen.get(item, 0) + 1
        if item not in required:
            out.append(f"{where}: not an item of {paper} (spell it as the paper numbers it, e.g. "
                       f"{required[0]!r}, {required[-1]!r})")
        verdict, errata = row.get("verdict"), row.get("errata")
        evidence, note = row.get("evidence", []), row.get("note", "")
        if verdict not in VERDICTS:
            out.append(f"{where}: verdict {verdict!r} is not one of {', '.join(VERDICTS)}")
        if errata is not None and not (isinstance(errata, str) and _LABEL.match(errata)):
            out.append(f"{where}: \"errata\" must be null or one errata label, got {errata!r}")
        if not isinstance(note, str):
            out.append(f"{where}: \"note\" must be a string, got {note!r}")
            note = ""
        if not (isinstance(evidence, list) and all(isinstance(e, str) for e in evidence)):
            out.append(f"{where}: \"evidence\" must be a list of strings, got {evidence!r}")
            evidence = []
        for e in evidence:
            if "::" in e or e.startswith("tests/"):
                if not _NODE_ID.match(e):
                    out.append(f"{where}: evidence {e!r} is not a pytest node id tests/FILE.py::test[...]")
            elif not is_id(e):
                out.append(f"{where}: evidence {e!r} is neither a pytest node id nor a registry id")
        if len(set(evidence)) != len(evidence):
            out.append(f"{where}: evidence lists an id twice")
        if verdict in NEEDS_EVIDENCE and not evidence:
            out.append(f"{where}: {verdict!r} needs evidence (pytest node ids or registry ids)")
        if verdict in NEEDS_ERRATA and not errata:
            out.append(f"{where}: {verdict!r} needs an errata label of book/errata.md")
        if verdict == "re-created with the book's parameters" and not note.strip():
            out.append(f"{where}: {verdict!r} needs a note naming the book's parameters")
        if verdict == "definition" and not note.strip():
            out.append(f"{where}: 'definition' needs a note naming what it defines or restates")
        if verdict == "not checked" and not note.strip():
            out.append(f"{where}: 'not checked' needs a reason in the note")
    for item, n in seen.items():
        if n > 1:
            out.append(f"{source}: item {item!r}: listed {n} times")
    missing = [i for i in required if i not in seen]
    if missing:
        out.append(f"{source}: {len(missing)} required item(s) missing: {', '.join(missing)}")
    return out


def load(paper: str, *, root: Path | None = None, registry_ids: set[str] | None = None) -> dict:
    """The validated ledger of ``paper``, rows in the paper's order; :class:`LedgerError` lists every problem
    (``registry_ids``: the ids evidence may name, :func:`check_data`)."""
    path = ledger_path(paper, root)
    if not path.is_file():
        raise LedgerError(f"{path}: ledger file of {paper!r} not found")
    try:
        data = json.loads(path.read_text())
    except json.JSONDecodeError as exc:
        raise LedgerError(f"{path}: not valid JSON: {exc}") from None
    problems = check_data(data, paper, source=str(path), registry_ids=registry_ids)
    if problems:
        raise LedgerError(f"{len(problems)} problem(s) in the ledger:\n  " + "\n  ".join(problems))
    order = {item: k for k, item in enumerate(_REQUIRED[paper])}
    rows = sorted(data["items"], key=lambda r: order[r["item"]])
    return {"paper": paper, "items": [{k: row[k] for k in ROW_KEYS} for row in rows]}


def load_all(papers=None, *, root: Path | None = None, allow_missing: bool = False,
             registry_ids: set[str] | None = None) -> list[dict]:
    """The ledgers of ``papers`` (default: all three).  ``allow_missing`` skips absent files
    (they are reported by the page); a present but invalid file always raises."""
    out = []
    for paper in papers or PAPERS:
        if allow_missing and not ledger_path(paper, root).is_file():
            continue
        out.append(load(paper, root=root, registry_ids=registry_ids))
    return out
