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
where the value comes from.  Keys must match both ways, so a new key needs an expected value.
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
    """The build's executed notebook of ``path`` if it is provably current, else None."""
    want = os.environ.get("ROLLINGROBOTS_LIBHASH", "")
    stamp = BUILD / ".lib-hash"
    executed = BUILD / "jupyter_execute" / path.relative_to(BOOK).with_suffix(".ipynb")
    if not want or not stamp.exists() or stamp.read_text().strip() != want or not executed.exists():
        return None
    nb = nbformat.read(executed, as_version=4)
    if _code_sources(nb) != _code_sources(jupytext.read(path)):
        return None
    errors = [o for c in nb.cells if c.cell_type == "code" for o in c.get("outputs", [])
              if o.get("output_type") == "error"]
    assert not errors, f"the build's executed {executed.name} holds an error output: {errors[0].get('ename')}"
    return nb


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


def _check(key, got, spec):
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
def test_chapter_executes_and_key_numbers_match(chapter):
    nb = _from_build(chapter) or _execute(chapter)
    numbers = _key_numbers(nb)
    expected_file = EXPECTED / f"{chapter.stem}.json"
    if not numbers:
        assert not expected_file.exists(), f"{expected_file} exists but {chapter.name} has no key-numbers cell"
        return
    expected = {k: v for k, v in json.loads(expected_file.read_text()).items() if not k.startswith("_")}
    assert set(numbers) == set(expected), f"keys differ: chapter {sorted(numbers)} vs expected {sorted(expected)}"
    for key, spec in expected.items():
        _check(key, numbers[key], spec)
