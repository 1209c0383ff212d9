"""The ledger rendered: the counts, ``ledger --json``, the plain table and the book's ledger page.

The data and its checks are :mod:`rollingrobots.ledger`'s; this module only presents them.
"""

from __future__ import annotations

import re
from pathlib import Path

from rollingrobots import paths
from rollingrobots.ledger import PAPER_TITLES, PAPERS, VERDICT_MEANINGS, VERDICTS, load_all

__all__ = ["counts", "to_json", "table", "errata_labels", "myst_page"]


def counts(ledgers: list[dict]) -> dict:
    """paper -> {verdict: number of rows} (every verdict present, zeros included)."""
    return {lg["paper"]: {v: sum(r["verdict"] == v for r in lg["items"]) for v in VERDICTS} for lg in ledgers}


def to_json(ledgers: list[dict]) -> dict:
    """What ``ledger --json`` prints: ``{"papers": [{"paper": ..., "items": [...]}]}``."""
    return {"papers": [{"paper": lg["paper"], "items": lg["items"]} for lg in ledgers]}


def table(ledgers: list[dict]) -> str:
    """A plain-text table per paper and the counts (``ledger`` without ``--json``)."""
    lines = []
    for lg in ledgers:
        rows = [(r["item"], r["verdict"], r["errata"] or "--", ", ".join(r["evidence"]) or "--",
                 r["note"] or "") for r in lg["items"]]
        head = ("item", "verdict", "errata", "evidence", "note")
        widths = [max(len(x[i]) for x in rows + [head]) for i in range(4)]
        fmt = "  ".join(f"{{:<{w}}}" for w in widths) + "  {}"
        lines += [f"{lg['paper']}: {len(rows)} items", fmt.format(*head),
                  fmt.format(*("-" * w for w in widths), "----")]
        lines += [fmt.format(*r).rstrip() for r in rows]
        lines.append("")
    for paper, c in counts(ledgers).items():
        lines.append(f"{paper}: " + ", ".join(f"{n} {v}" for v, n in c.items()))
    return "\n".join(lines)


def errata_labels(path: Path | None = None) -> set[str]:
    """The labels ``(label)=`` of ``book/errata.md``."""
    path = Path(path) if path is not None else paths.REPO_ROOT / "book" / "errata.md"
    return set(re.findall(r"^\(([^)\s]+)\)=\s*$", path.read_text(), flags=re.M))


def _cell(text: str) -> str:
    return text.replace("|", r"\|").replace("\n", " ")


def _evidence(e: str) -> str:
    """A node id as its test name and file (``test_x[p]`` in ``test_file.py``), a registry id as is.

    >>> _evidence("tests/test_so3.py::test_hat[a]"), _evidence("pr-fig3.3")
    ('`test_hat[a]` (test_so3)', '`pr-fig3.3`')
    """
    if "::" in e:
        path, name = e.split("::", 1)
        return f"`{name}` ({Path(path).stem})"
    return f"`{e}`"


def _evidence_list(evidence: list[str]) -> str:
    """A row's evidence for its table cell: one entry alone inline, several one to a line.

    The line breaks are HTML (``<br>``), which the PDF drops; the spaces and the ``;`` between the
    entries stay in both.  A long list then reads as a column of test names instead of a paragraph of them.

    >>> _evidence_list(["ohsawa-fig5"])
    'Evidence: `ohsawa-fig5`.'
    >>> _evidence_list(["ohsawa-fig5", "tests/test_so3.py::test_hat"])
    'Evidence: <br>`ohsawa-fig5`; <br>`test_hat` (test_so3).'
    >>> _evidence_list([])
    ''
    """
    if not evidence:
        return ""
    if len(evidence) == 1:
        return f"Evidence: {_evidence(evidence[0])}."
    return "Evidence: <br>" + "; <br>".join(_evidence(e) for e in evidence) + "."


def myst_page(*, root: Path | None = None) -> str:
    """The book's ledger page (MyST Markdown), generated at every build (``make ledger-page``)."""
    ledgers = load_all(root=root, allow_missing=True)
    present = {lg["paper"] for lg in ledgers}
    c = counts(ledgers)
    lines = [
        "(ledger)=",
        "# Ledger: a verdict for every numbered item",
        "",
        "Come here with an equation, theorem, example or figure of one of the three papers in mind:",
        "its row says what the book found and how to check it yourself. Every numbered equation of",
        "each paper has a row, every theorem, lemma, example and figure too, and each printed proof a",
        "row of its own, in the paper's order under the paper's title.",
        "",
        "1. Find the row: the item as the paper numbers it, e.g. (3.28), Theorem 6.1, Fig. 3.3.",
        "2. Read the verdict (the list below). An *erratum* (or a slip) links to the",
        "   {ref}`errata <errata>` entry that gives the printed and the derived form.",
        "3. Run the evidence. A test name (with its file) runs with",
        "   `pytest tests/FILE.py -k NAME`; a registry id with `python -m rollingrobots reproduce ID`",
        "   ({ref}`sec-reproducing`), whose status on {doc}`the status page <status>` follows from the",
        "   verdicts of the items it covers (the rule is in {ref}`sec-reproducing-statuses`).",
        "",
        "The verdicts:",
        "",
        *[f"- *{v}*: {m}{'.' if v == VERDICTS[-1] else ';'}" for v, m in VERDICT_MEANINGS.items()],
        "",
        "How the page is kept true: it is generated from `data/ledger/*.json`",
        "(`python -m rollingrobots ledger`) at every build. Every test named here declares the item it",
        "checks (`@pytest.mark.ledger(paper, item)`), every test that declares an item is named in its",
        "row, and every verdict but *definition* and *not checked* names a test: `make test` fails",
        "where the tests' declarations and this page disagree. The counts per paper:",
        "",
        "| paper | " + " | ".join(VERDICTS) + " | items |",
        "|---|" + "---|" * (len(VERDICTS) + 1),
    ]
    for paper in PAPERS:
        if paper in present:
            lines.append(f"| {paper} | " + " | ".join(str(c[paper][v]) for v in VERDICTS)
                         + f" | {sum(c[paper].values())} |")
        else:
            lines.append(f"| {paper} | " + " | ".join("--" for _ in VERDICTS) + " | no ledger file yet |")
    lines.append("")
    for paper in PAPERS:
        lines += [f"## {PAPER_TITLES[paper]}", ""]
        lg = next((x for x in ledgers if x["paper"] == paper), None)
        if lg is None:
            lines += [f"There is no ledger file for this paper yet (`data/ledger/{paper}.json`).", ""]
            continue
        # three columns so the table fits the text column: the erratum goes with the verdict, the
        # evidence (test names, their files, registry ids) with the note
        lines += ["| item | verdict | note and evidence |", "|---|---|---|"]
        for r in lg["items"]:
            verdict = r["verdict"] + (f" ({{ref}}`erratum <{r['errata']}>`)" if r["errata"] else "")
            note = _cell(r["note"]).strip()
            if note and note[-1] not in ".;:!?)":
                note += "."
            ev = _evidence_list(r["evidence"])
            # several entries start on a line of their own, below the note
            sep = " <br>" if note and len(r["evidence"]) > 1 else " "
            both = sep.join(x for x in (note, ev) if x) or "--"
            lines.append(f"| {r['item']} | {verdict} | {both} |")
        lines.append("")
    return "\n".join(lines)
