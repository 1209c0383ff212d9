"""The environment `make env` builds: what it adds beside the lock (tools/no_rfc3987_syntax.pth)."""

import json
import subprocess
import sys
import sysconfig
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PTH = ROOT / "tools" / "no_rfc3987_syntax.pth"
INSTALLED = Path(sysconfig.get_paths()["purelib"]) / PTH.name

# in a fresh interpreter of this environment (as a chapter's kernel starts): nbformat imported, is
# the IRI validator loaded, and does jsonschema's format checker still check what it can?
PROBE = """
import json, sys
import nbformat
from jsonschema import Draft7Validator
checker = Draft7Validator.FORMAT_CHECKER
v = Draft7Validator({"format": "ipv4"}, format_checker=checker)
print(json.dumps({"loaded": sys.modules.get("rfc3987_syntax") is not None,
                  "iri_checked": "iri" in checker.checkers,
                  "ipv4_rejects": len(list(v.iter_errors("300.1.2.3")))}))
"""


def _probe():
    out = subprocess.run([sys.executable, "-c", PROBE], capture_output=True, text=True, check=True)
    return json.loads(out.stdout)


@pytest.mark.skipif(not INSTALLED.exists(), reason="not the venv of `make env` (no .pth installed)")
def test_the_installed_pth_is_the_repositorys_and_marks_the_iri_validator_absent():
    """`make env` copies the file as it is; with it, importing nbformat (and so jsonschema) leaves
    rfc3987-syntax unloaded and the "iri" format unchecked, as if the package were not installed,
    while the format checker still rejects a bad IPv4 address."""
    assert INSTALLED.read_bytes() == PTH.read_bytes()
    got = _probe()
    assert got["loaded"] is False and got["iri_checked"] is False, got
    assert got["ipv4_rejects"] == 1, got


def test_without_the_pth_the_validator_loads():
    """The same probe with site-packages' .pth files skipped (-S, then site-packages added back
    by hand) loads the validator and checks "iri": the .pth is what removes it, and the probe can
    tell the difference."""
    purelib = sysconfig.get_paths()["purelib"]
    probe = f"import sys; sys.path.append({purelib!r})\n" + PROBE
    out = subprocess.run([sys.executable, "-S", "-c", probe], capture_output=True, text=True, check=True)
    got = json.loads(out.stdout)
    assert got["loaded"] is True and got["iri_checked"] is True, got
    assert got["ipv4_rejects"] == 1, got
