"""Evidence that is about its item: the ledger's rows against the tests' ``ledger`` markers.

A row of ``data/ledger/<paper>.json`` (:mod:`rollingrobots.ledger`) names tests as evidence; each
test named declares the item it checks with ``@pytest.mark.ledger(paper, item)``.  This module
reads the declarations and compares them with the ledgers, both ways.
"""

from __future__ import annotations

from rollingrobots.ledger import PAPERS, LedgerError, required_items

__all__ = ["NO_TEST_EVIDENCE", "NO_TEST_NEEDED", "takes_test_evidence", "declared_items",
           "evidence_disagreements"]


# --- evidence that is about its item: the ``ledger`` test marker ---------------------------------
#
# A test declares the items it checks with ``@pytest.mark.ledger(paper, item, ...)`` (several markers
# for several papers); ``ids=`` (one callspec id or a tuple of them) restricts a declaration to some
# instances of a parametrized test, so that a decorator line suffices where the parameter list is
# not the test author's to change.  tests/conftest.py records every collected test's markers
# (:func:`declared_items` reads them) and tests/test_ledger_evidence.py compares them with the
# ledgers by :func:`evidence_disagreements`, both ways.

#: Verdicts whose evidence may not be a test: a test that checks an item makes it checked.
NO_TEST_EVIDENCE = ("not checked",)
#: Verdicts that may go without a test: a definition restates, "not checked" says why not.  Every
#: other verdict (``reproduced``, ``erratum`` and any kind added later) is a claim about a computation
#: and names at least one test that declares the item.
NO_TEST_NEEDED = ("definition", "not checked")


def takes_test_evidence(verdict: str) -> bool:
    """Whether a row of this verdict may name tests as evidence (and so be declared by a test).

    >>> takes_test_evidence("reproduced"), takes_test_evidence("not checked")
    (True, False)
    """
    return verdict not in NO_TEST_EVIDENCE


def declared_items(markers, param_id: str | None = None, *, where: str = "<test>") -> list[tuple[str, str]]:
    """The ``(paper, item)`` pairs a test declares, from its ``ledger`` markers.

    ``markers``: ``[{"args": [paper, item, ...], "kwargs": {...}}, ...]`` as recorded at collection;
    ``param_id``: the test's callspec id (``None`` if not parametrized).  A marker with ``ids=``
    applies only to the instances whose id is listed.  Bad markers raise :class:`rollingrobots.ledger.LedgerError`
    naming ``where`` and the value.

    >>> declared_items([{"args": ["pr", "(A.12)", "(A.13)"], "kwargs": {}}])
    [('pr', '(A.12)'), ('pr', '(A.13)')]
    >>> declared_items([{"args": ["pr", "Fig. 3.3"], "kwargs": {"ids": "tanh"}}], "relu4")
    []
    """
    out = []
    for m in markers:
        args, kwargs = list(m.get("args", ())), dict(m.get("kwargs", {}))
        unknown = set(kwargs) - {"ids"}
        if unknown:
            raise LedgerError(f"{where}: ledger marker keyword(s) {sorted(unknown)} unknown (allowed: ids)")
        if len(args) < 2 or not all(isinstance(a, str) for a in args):
            raise LedgerError(f"{where}: a ledger marker is ledger(paper, item, ...) with strings, got {args!r}")
        paper, items = args[0], args[1:]
        if paper not in PAPERS:
            raise LedgerError(f"{where}: ledger marker paper {paper!r} is not one of {', '.join(PAPERS)}")
        required = required_items(paper)
        bad = [i for i in items if i not in required]
        if bad:
            raise LedgerError(f"{where}: ledger marker item(s) {bad} are not items of {paper} (spell them as "
                              f"the ledger does, e.g. {required[0]!r})")
        if "ids" in kwargs:
            ids = kwargs["ids"]
            ids = (ids,) if isinstance(ids, str) else tuple(ids)
            if param_id is None:
                raise LedgerError(f"{where}: ledger marker ids={ids!r} on a test that is not parametrized")
            if param_id not in ids:
                continue
        out += [(paper, i) for i in items if (paper, i) not in out]
    return out


def evidence_disagreements(ledgers: list[dict], collected: dict) -> list[str]:
    """Where the ledgers' test evidence and the tests' declared items disagree, both ways.

    ``collected``: node id -> ``{"markers": [...], "param": callspec id or None, "slow": bool}`` for
    every collected test (what tests/conftest.py records).  A problem is

    * a row's evidence naming a test that is not collected, is slow, or does not declare the item;
    * a test declaring an item whose row does not name it, or whose verdict takes no test evidence;
    * a marker that is malformed or names no item of the paper;
    * a row whose verdict needs a test (any but :data:`NO_TEST_NEEDED`) without one in its evidence.
    """
    rows = {(lg["paper"], r["item"]): r for lg in ledgers for r in lg["items"]}
    papers = {lg["paper"] for lg in ledgers}
    out, declared = [], {}
    for node, rec in collected.items():
        try:
            declared[node] = declared_items(rec.get("markers", ()), rec.get("param"), where=node)
        except LedgerError as exc:
            out.append(str(exc))
            declared[node] = []
    for (paper, item), r in rows.items():
        tests = [e for e in r["evidence"] if "::" in e]
        where = f"data/ledger/{paper}.json: item {item!r} ({r['verdict']})"
        if tests and not takes_test_evidence(r["verdict"]):
            out.append(f"{where}: a verdict of {r['verdict']!r} takes no test evidence, got {tests}")
        if r["verdict"] not in NO_TEST_NEEDED and not tests:
            out.append(f"{where}: names no test as evidence (a test that declares the item)")
        for e in tests:
            if e not in collected:
                out.append(f"{where}: evidence {e} is not a collected test")
            elif collected[e].get("slow"):
                out.append(f"{where}: evidence {e} is a slow test (make test does not run it)")
            elif (paper, item) not in declared[e]:
                out.append(f"{where}: evidence {e} does not declare the item "
                           f"(@pytest.mark.ledger({paper!r}, {item!r}) on the test, or other evidence)")
    for node, pairs in declared.items():
        for paper, item in pairs:
            if paper not in papers:
                continue
            r = rows[(paper, item)]
            if not takes_test_evidence(r["verdict"]):
                out.append(f"{node} declares {paper} {item}, whose verdict {r['verdict']!r} takes no test evidence")
            elif node not in r["evidence"]:
                out.append(f"{node} declares {paper} {item} but that row's evidence does not name it")
    return out
