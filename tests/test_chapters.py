"""Every chapter executes and its key numbers match stored expected values (nbval-style).

After ``make html`` the book build has just executed every chapter (full mode) and myst-nb has
written the executed notebooks to ``book/_build/jupyter_execute``; ``make unit`` passes the hash of
lib/ and data/ that the build saw (``ROLLINGROBOTS_LIBHASH``).  When that hash matches the build's
and an executed notebook's code cells are exactly the chapter's, the test checks that notebook's
outputs instead of executing the chapter a second time (this halves CI).  Otherwise (a chapter or
lib/ edited since the build, or pytest run by hand) the chapter is executed here in fast mode.

A chapter marks the cell with its key numbers with the tag ``key-numbers``; the cell
displays them with ``rollingrobots.bookutils.key_numbers`` (a table, the exact JSON beside it).  ``tests/expected/<chapter>.json``
holds for each key ``value`` with ``rtol``/``atol``, an upper bound ``max`` (on the absolute value)
and/or a lower bound ``min``, or an exact ``equals``, and says
where the value comes from; ``"full_mode_only": true`` marks a claim only the full computation can
show (what a full multistart finds), skipped in a fast-mode re-execution (CI checks full mode).  Keys must match both ways, so a new key needs an expected value.

A check of nothing passes (``np.all([])`` is True, ``assert_allclose([], 4.0)`` passes), so a key
number that is absent, None, empty (``[]``, ``{}``, ``""``, at any depth) or NaN fails, naming the key
(NaN only unless its spec says ``"allow_nan": true``).  A chapter that makes no claim says so in its
front matter, which this test reads::

    rollingrobots:
      claims: none
      why: "what the chapter shows instead, and why that is no claim"

Every chapter has exactly one of a ``key-numbers`` cell (and its expected file) or that declaration.

Which mode was checked (issue 10 item 4): each test records ``chapter_mode`` (``full`` when it checked
the build's full-mode notebook, ``fast`` when it re-executed the chapter in fast mode) and, for
``fast``, why the build's notebook could not be used; the terminal summary prints one line per
chapter (tests/conftest.py).  With ``CI=true`` (``.ci/run``) every chapter must be checked in
full mode: a chapter that would fall back to fast mode fails, naming the reason.  Fast mode is
a developer's quick loop only.
"""

import json
import os
from pathlib import Path

import jupytext
import nbformat
import numpy as np
import pytest
from nbclient import NotebookClient

BOOK = Path(__file__).resolve().parents[1] / "book"
EXPECTED = Path(__file__).resolve().parent / "expected"
CHAPTERS = sorted(p for p in (BOOK / "chapters").glob("*.md") if p.read_text().startswith("---\njupytext:"))


BUILD = BOOK / "_build"


def _code_sources(nb):
    return [c.source.strip() for c in nb.cells if c.cell_type == "code"]


def _from_build(path: Path):
    """(the build's executed notebook of ``path``, None) if it is provably current, else (None, why not)."""
    want = os.environ.get("ROLLINGROBOTS_LIBHASH", "")
    stamp = BUILD / ".lib-hash"
    executed = BUILD / "jupyter_execute" / path.relative_to(BOOK).with_suffix(".ipynb")
    if not want:
        return None, "ROLLINGROBOTS_LIBHASH is not set (pytest run outside make unit)"
    if not stamp.exists() or stamp.read_text().strip() != want:
        return None, f"lib/ or data/ changed since the build ({stamp.name} does not match {want})"
    if not executed.exists():
        return None, f"the build left no executed notebook {executed.name}"
    nb = nbformat.read(executed, as_version=4)
    if _code_sources(nb) != _code_sources(jupytext.read(path)):
        return None, f"{path.name}'s code cells changed since the build"
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors, f"the build's executed {executed.name} holds an error output: {errors[0].get('ename')}"
    return nb, None


def in_ci() -> bool:
    """Full mode is required: CI sets CI=true (the usual convention of CI services), and ``make test``
    sets ROLLINGROBOTS_REQUIRE_FULL=1 (it has just built every chapter in full mode, so a fallback
    to fast mode there is a fault, not a developer's quick loop)."""
    return any(os.environ.get(v, "").strip().lower() in {"1", "true", "yes"}
               for v in ("CI", "ROLLINGROBOTS_REQUIRE_FULL"))


def _execute(path: Path):
    nb = jupytext.read(path)
    env_ok = os.environ.get("ROLLINGROBOTS_FAST") == "1"
    assert env_ok, "chapter tests run in fast mode (conftest sets ROLLINGROBOTS_FAST=1)"
    NotebookClient(nb, timeout=600, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    return nb


def _key_numbers(nb) -> dict:
    """The exact key numbers the cell tagged ``key-numbers`` displayed (bookutils.key_numbers puts
    them in the output's metadata beside the formatted table)."""
    from rollingrobots.bookutils import KEY_NUMBERS_MIME

    out = {}
    for cell in nb.cells:
        if cell.cell_type == "code" and "key-numbers" in cell.metadata.get("tags", []):
            for o in cell.outputs:
                if KEY_NUMBERS_MIME in o.get("metadata", {}):
                    out.update(o["metadata"][KEY_NUMBERS_MIME])
    return out


ABSENT = object()          # _check's ``got`` for a key the chapter did not display


def _defect(got, allow_nan=False):
    """Why ``got`` checks nothing (None, empty at any depth, NaN), or None when it is a value."""
    if got is ABSENT:
        return "absent (the chapter did not display it)"
    if got is None:
        return "None"
    if isinstance(got, np.ndarray) and got.ndim == 0:
        got = got.item()
    if isinstance(got, (dict, list, tuple, np.ndarray)):
        items = list(got.values()) if isinstance(got, dict) else list(got)
        if not items:
            return f"empty ({got!r})"
        return next((f"{d} inside {got!r}" for d in (_defect(i, allow_nan) for i in items) if d), None)
    if isinstance(got, str) and not got:
        return "an empty string"
    if isinstance(got, (float, complex, np.inexact)) and np.isnan(got) and not allow_nan:
        return "NaN (the spec does not allow it: \"allow_nan\": true)"
    return None


def _check(key, got, spec):
    defect = _defect(got, spec.get("allow_nan", False))
    assert defect is None, f"key number {key!r} is {defect}: a check of it would check nothing"
    if "equals" in spec:
        assert got == spec["equals"], f"{key} = {got!r}, expected {spec['equals']!r} ({spec.get('why', '')})"
    elif "max" in spec or "min" in spec:
        if "max" in spec:
            assert np.all(np.abs(np.asarray(got)) <= spec["max"]), f"{key} = {got} exceeds bound {spec['max']}"
        if "min" in spec:      # a lower bound: something moved, a force stayed positive
            assert np.all(np.asarray(got) >= spec["min"]), f"{key} = {got} is below {spec['min']}"
    else:
        np.testing.assert_allclose(got, spec["value"], rtol=spec.get("rtol", 0), atol=spec.get("atol", 0),
                                   err_msg=f"{key} ({spec.get('why', '')})")


@pytest.mark.parametrize("chapter", CHAPTERS, ids=[p.stem for p in CHAPTERS])
@pytest.mark.ledger("fiori", "Fig. 2", "Fig. 4", ids="fiori_simulations")
def test_chapter_executes_and_key_numbers_match(chapter, record_property):
    nb, why = _from_build(chapter)
    if nb is None:
        if in_ci():
            record_property("chapter_mode", f"none: CI needs full mode, but {why}")
            pytest.fail(f"CI checks every chapter in full mode, but {chapter.name} would be re-executed in "
                        f"fast mode: {why}")
        record_property("chapter_mode", f"fast (re-executed here: {why})")
        nb = _execute(chapter)
        full = False
    else:
        record_property("chapter_mode", "full (the build's notebook)")
        full = True
    numbers = _key_numbers(nb)
    expected_file = EXPECTED / f"{chapter.stem}.json"
    problem = _claims_problem(jupytext.read(chapter), chapter.name)
    assert problem is None, problem
    if _no_claims(jupytext.read(chapter)) is not None:
        assert not numbers, f"{chapter.name} declares no claims but displayed key numbers {sorted(numbers)}"
        assert not expected_file.exists(), f"{expected_file} exists but {chapter.name} declares no claims"
        return
    assert numbers, f"{chapter.name}'s key-numbers cell displayed no key numbers"
    assert expected_file.exists(), f"{chapter.name} has key numbers but no {expected_file}"
    expected = {k: v for k, v in json.loads(expected_file.read_text()).items() if not k.startswith("_")}
    assert set(numbers) == set(expected), f"keys differ: chapter {sorted(numbers)} vs expected {sorted(expected)}"
    for key, spec in expected.items():
        # a claim of the full computation only (e.g. what a full multistart finds): fast mode's
        # coarse run cannot show it, and CI (always full mode, above) checks it
        if spec.get("full_mode_only") and not full:
            continue
        _check(key, numbers.get(key, ABSENT), spec)


@pytest.mark.parametrize("var", ["CI", "ROLLINGROBOTS_REQUIRE_FULL"])
def test_ci_refuses_to_fall_back_to_fast_mode(monkeypatch, var):
    """With CI=true (or make test's ROLLINGROBOTS_REQUIRE_FULL=1) a chapter whose build notebook cannot
    be used fails instead of being re-executed."""
    for v in ("CI", "ROLLINGROBOTS_REQUIRE_FULL"):
        monkeypatch.delenv(v, raising=False)
    monkeypatch.setenv(var, "true" if var == "CI" else "1")
    monkeypatch.delenv("ROLLINGROBOTS_LIBHASH", raising=False)
    recorded = []
    with pytest.raises(pytest.fail.Exception, match="CI checks every chapter in full mode.*LIBHASH is not set"):
        test_chapter_executes_and_key_numbers_match(CHAPTERS[0], lambda k, v: recorded.append((k, v)))
    assert recorded and recorded[0][1].startswith("none: CI needs full mode")


def test_make_test_requires_full_mode():
    """``make test`` runs the unit suite with REQUIRE_FULL=1, which ``make unit`` turns into the variable
    that :func:`in_ci` reads: the fresh-clone run fails on a chapter checked in fast mode even without CI=true."""
    make = (BOOK.parent / "Makefile").read_text()
    test_recipe = make.split("\ntest:", 1)[1].split("\n\n", 1)[0]
    assert "unit REQUIRE_FULL=1" in test_recipe
    unit_recipe = make.split("\nunit:", 1)[1].split("\n\n", 1)[0]
    assert "ROLLINGROBOTS_REQUIRE_FULL=$(REQUIRE_FULL)" in unit_recipe


def _threshold_comparisons(source: str) -> list[str]:
    """The ordering comparisons (<, <=, >, >=) of a cell: a key number computed by one is a threshold in
    chapter code (issue 10 item 2). Equality is allowed: an exact symbolic identity (``sp.simplify(e) == 0``)
    or a label (``side == 'right'``) is a yes-or-no claim with no tolerance in it."""
    import ast

    code = "\n".join(ln for ln in source.splitlines() if not ln.lstrip().startswith(("%", "!")))
    return [ast.unparse(node) for node in ast.walk(ast.parse(code)) if isinstance(node, ast.Compare)
            and any(isinstance(op, (ast.Lt, ast.LtE, ast.Gt, ast.GtE)) for op in node.ops)]


def test_threshold_finder_can_fail():
    assert _threshold_comparisons('key_numbers({"ok": err < 1e-8, "n": sum(1 for v in vs if v != 0)})') \
        == ["err < 1e-08"]
    assert _threshold_comparisons('%matplotlib inline\nkey_numbers({"side": s == "right"})') == []


@pytest.mark.parametrize("chapter", CHAPTERS, ids=[p.stem for p in CHAPTERS])
def test_no_threshold_in_the_key_numbers_cell(chapter):
    """No threshold lives in chapter code: the key-numbers cell reports numbers, and the bounds are in
    tests/expected/<chapter>.json (``max``/``min``), where their provenance is stated."""
    cells = [c for c in jupytext.read(chapter).cells
             if c.cell_type == "code" and "key-numbers" in c.metadata.get("tags", [])]
    found = [cmp for c in cells for cmp in _threshold_comparisons(c.source)]
    assert not found, f"{chapter.name}: key numbers computed by a comparison {found}: report the number and " \
                      f"put its bound in tests/expected/{chapter.stem}.json"


# --- a check of nothing fails: empty, None, absent or NaN key numbers; chapters that claim nothing ---


def _no_claims(nb):
    """The ``why`` of a chapter's no-claims declaration (front matter ``rollingrobots: {claims: none,
    why: ...}``), or None when it has none.  A malformed declaration fails, naming what is wrong."""
    meta = nb.metadata.get("rollingrobots")
    if meta is None:
        return None
    assert isinstance(meta, dict) and meta.get("claims") == "none", \
        f"front matter rollingrobots must be {{claims: none, why: ...}}; got {meta!r}"
    why = meta.get("why")
    assert isinstance(why, str) and why.strip(), f"a no-claims declaration needs a non-empty why; got {why!r}"
    return why


def _claims_problem(nb, name):
    """None when the chapter has exactly one of a key-numbers cell and a no-claims declaration."""
    tagged = any(c.cell_type == "code" and "key-numbers" in c.metadata.get("tags", []) for c in nb.cells)
    declared = _no_claims(nb) is not None
    if tagged and declared:
        return f"{name} has a key-numbers cell and declares that it makes no claim: keep one"
    if not tagged and not declared:
        return (f"{name} has no key-numbers cell and no declaration that it makes no claim (front matter "
                f"rollingrobots: {{claims: none, why: ...}})")
    return None


@pytest.mark.parametrize("chapter", CHAPTERS, ids=[p.stem for p in CHAPTERS])
def test_each_chapter_has_key_numbers_or_declares_none(chapter):
    """Read from the .md alone (no execution): a chapter without key numbers passed silently before."""
    nb = jupytext.read(chapter)
    problem = _claims_problem(nb, chapter.name)
    assert problem is None, problem
    assert (_no_claims(nb) is None) == (EXPECTED / f"{chapter.stem}.json").exists(), \
        f"{chapter.name}: an expected file goes with key numbers, and only with them"


def _notebook(key_numbers_cell: bool, declaration):
    nb = nbformat.v4.new_notebook()
    nb.cells = [nbformat.v4.new_markdown_cell("# A chapter"), nbformat.v4.new_code_cell("x = 1")]
    if key_numbers_cell:
        nb.cells.append(nbformat.v4.new_code_cell("key_numbers({'x': x})", metadata={"tags": ["key-numbers"]}))
    if declaration is not None:
        nb.metadata["rollingrobots"] = declaration
    return nb


def test_a_chapter_needs_key_numbers_or_a_no_claims_declaration_and_not_both():
    why = {"claims": "none", "why": "it draws the robot"}
    assert _claims_problem(_notebook(True, None), "a.md") is None
    assert _claims_problem(_notebook(False, why), "a.md") is None
    assert "no key-numbers cell and no declaration" in _claims_problem(_notebook(False, None), "a.md")
    assert "keep one" in _claims_problem(_notebook(True, why), "a.md")
    for bad, match in (({"claims": "some", "why": "x"}, "claims: none"), ("none", "claims: none"),
                       ({"claims": "none"}, "non-empty why"), ({"claims": "none", "why": " "}, "non-empty why")):
        with pytest.raises(AssertionError, match=match):
            _claims_problem(_notebook(False, bad), "a.md")


SPECS = {"equals": {"equals": 4}, "max": {"max": 4.0}, "min": {"min": 0.0}, "value": {"value": 4.0, "rtol": 1e-9},
         "max and min": {"max": 5.0, "min": 3.0}}


@pytest.mark.parametrize("kind", SPECS)
@pytest.mark.parametrize("got, defect", [([], "empty"), (None, "None"), (ABSENT, "absent"), ({}, "empty"),
                                         ("", "empty string"), ([4.0, []], "empty"), ([4.0, None], "None"),
                                         (float("nan"), "NaN"), ([4.0, float("nan")], "NaN")])
def test_an_empty_absent_or_nan_key_number_fails_for_every_kind_of_spec(kind, got, defect):
    """np.all([]) is True and assert_allclose([], 4.0) passes: without the check each of these passed
    (or failed only by accident, on a TypeError), whatever the bound."""
    with pytest.raises(AssertionError, match=rf"key number 'k' is .*{defect}"):
        _check("k", got, SPECS[kind])


@pytest.mark.parametrize("kind", SPECS)
def test_the_same_specs_pass_a_value_and_fail_a_wrong_one(kind):
    """So the failures above come from the emptiness check, not from specs that fail everything."""
    _check("k", 4, SPECS[kind])
    with pytest.raises(AssertionError):
        _check("k", -1.0 if kind == "min" else 6.5, SPECS[kind])


def test_nan_passes_only_where_the_spec_allows_it():
    with pytest.raises(AssertionError, match="NaN"):
        _check("k", float("nan"), {"value": float("nan")})          # assert_allclose's equal_nan passed it
    _check("k", float("nan"), {"value": float("nan"), "allow_nan": True})
    _check("k", [1.0, float("nan")], {"value": [1.0, float("nan")], "allow_nan": True})
