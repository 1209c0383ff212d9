"""The stamp of an executed book (``book/_build/.lib-hash``) is one hash with two implementations: the
Makefile's ``LIBHASH`` and ``tools/execute_chapter.py``'s ``lib_hash()`` (which ``tools/bench.py``
uses too).  They must agree, and both must see environment.lock: notebooks executed in an older
environment must not pass for current ones."""

from __future__ import annotations

import importlib.util
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _make_libhash(tree: Path) -> str:
    """The Makefile's LIBHASH, evaluated by make itself in ``tree``."""
    res = subprocess.run(["make", "-s", "--no-print-directory", "-f", str(tree / "Makefile"),
                          "--eval", "print-libhash: ; @echo $(LIBHASH)", "print-libhash"],
                         cwd=tree, capture_output=True, text=True, check=True)
    return res.stdout.strip()


def _python_libhash(tree: Path, monkeypatch) -> str:
    spec = importlib.util.spec_from_file_location("execute_chapter_for_test", ROOT / "tools" / "execute_chapter.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    monkeypatch.setattr(mod, "ROOT", tree)
    return mod.lib_hash()


@pytest.fixture
def tree(tmp_path):
    """A small tree laid out as the repository: lib/ and data/ with files the hash takes and files it
    skips, environment.lock, and the real Makefile."""
    (tmp_path / "lib" / "pkg" / "__pycache__").mkdir(parents=True)
    (tmp_path / "lib" / "pkg" / "a.py").write_text("A = 1\n")
    (tmp_path / "lib" / "pkg" / "B.py").write_text("B = 2\n")        # C sort order: 'B' before 'a'
    (tmp_path / "lib" / "pkg" / "__pycache__" / "a.cpython-311.py").write_text("skipped\n")
    (tmp_path / "lib" / "pkg" / "notes.txt").write_text("skipped\n")
    (tmp_path / "data").mkdir()
    (tmp_path / "data" / "x.json").write_text('{"x": 1}\n')
    (tmp_path / "data" / "y.npz").write_bytes(b"\x00\x01binary")
    (tmp_path / "environment.lock").write_text("numpy==2.0 --hash=sha256:00\n")
    shutil.copy2(ROOT / "Makefile", tmp_path / "Makefile")
    return tmp_path


def test_makefile_and_python_hash_agree_on_the_repository(monkeypatch):
    """On the repository itself (its real file names, links and suffixes). A checkout being edited
    while the test runs changes the hash: the Python hash is taken between two equal make hashes."""
    for _ in range(5):
        before = _make_libhash(ROOT)
        python = _python_libhash(ROOT, monkeypatch)
        if _make_libhash(ROOT) == before:
            break
    else:
        pytest.skip("lib/ or data/ changed during every one of 5 tries (files being written)")
    assert python == before


def test_both_hashes_see_lib_data_and_the_lock_and_skip_the_rest(tree, monkeypatch):
    base = _make_libhash(tree)
    assert len(base) == 16 and base == _python_libhash(tree, monkeypatch)
    # a change of the lock alone changes both, to the same new value
    (tree / "environment.lock").write_text("numpy==2.1 --hash=sha256:11\n")
    lock_changed = _make_libhash(tree)
    assert lock_changed != base and lock_changed == _python_libhash(tree, monkeypatch)
    # so does a change in data/ ...
    (tree / "data" / "x.json").write_text('{"x": 2}\n')
    data_changed = _make_libhash(tree)
    assert data_changed != lock_changed and data_changed == _python_libhash(tree, monkeypatch)
    # ... but not a file the hash skips (bytecode caches, other suffixes)
    (tree / "lib" / "pkg" / "notes.txt").write_text("edited\n")
    (tree / "lib" / "pkg" / "__pycache__" / "a.cpython-311.py").write_text("edited\n")
    assert _make_libhash(tree) == data_changed == _python_libhash(tree, monkeypatch)
