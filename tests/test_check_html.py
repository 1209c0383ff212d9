"""tools/check_html.py (``make check-html``) on a small site of broken pages: each kind of problem it
exists to catch is reported and fails the check, and checking pages side by side (``--jobs``) gives
the report of checking them one at a time.

Needs Debian's chromium (``make chromium``); skipped without it.  One browser per run, pages without
MathJax (the book's MathJax is checked on the built book by ``make check-html`` itself).
"""

from __future__ import annotations

import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

TOOL = Path(__file__).resolve().parents[1] / "tools" / "check_html.py"
GIF = "data:image/gif;base64,R0lGODlhAQABAIAAAAAAAP///yH5BAEAAAAALAAAAAABAAEAAAIBRAA7"
PAGES = {
    "index.html": "<p>home</p>",
    "good.html": f'<p>fine</p><img src="{GIF}">',
    "badimg.html": '<img src="missing.png">',
    "console.html": '<script>console.error("boom")</script>',
    "external.html": '<img src="http://example.invalid/x.png">',
    "nomathjax.html": r'<span class="math">\(x^2\)</span>',
    "thrown.html": "<script>throw new Error('thrown here')</script>",
}

pytestmark = pytest.mark.skipif(not (shutil.which("chromium") or shutil.which("chromium-browser")),
                                reason="no chromium (make chromium)")


def _run(site: Path, shots: Path, jobs: int) -> tuple[int, str]:
    proc = subprocess.run([sys.executable, str(TOOL), "--jobs", str(jobs), "--screenshots", str(shots), str(site)],
                          capture_output=True, text=True, timeout=600)
    # the loopback server's port differs between runs
    return proc.returncode, re.sub(r"127\.0\.0\.1:\d+", "127.0.0.1:PORT", proc.stdout)


def test_every_kind_of_problem_fails_and_jobs_do_not_change_the_report(tmp_path):
    site = tmp_path / "html"
    site.mkdir()
    for name, body in PAGES.items():
        (site / name).write_text(f"<!doctype html><html><body>{body}</body></html>")
    code3, report3 = _run(site, tmp_path / "shots", jobs=3)
    assert code3 == 1, report3
    lines = report3.splitlines()
    status = {m.group(2): m.group(1) for m in (re.match(r"(ok|FAIL)\s+(\S+)", s) for s in lines) if m}
    assert status == {"badimg.html": "FAIL", "console.html": "FAIL", "external.html": "FAIL", "good.html": "ok",
                      "index.html": "ok", "nomathjax.html": "FAIL", "thrown.html": "FAIL"}, report3
    assert [m.group(2) for m in (re.match(r"(ok|FAIL)\s+(\S+)", s) for s in lines) if m] == sorted(PAGES)
    for expected in ("image failed to load: http://127.0.0.1:PORT/missing.png", "console error: boom",
                     "external request: http://example.invalid/x.png (host example.invalid)",
                     "math present but MathJax not loaded", "page error: "):
        assert expected in report3, (expected, report3)
    assert lines[-1].startswith(f"check-html: {len(PAGES)} pages, 0 math elements"), lines[-1]
    shots = sorted((tmp_path / "shots").glob("*.jpg"))
    assert len(shots) == len(PAGES) and all(p.read_bytes()[:3] == b"\xff\xd8\xff" for p in shots), shots
    code1, report1 = _run(site, tmp_path / "shots", jobs=1)
    # the same lines (within a page, the browser's events may come in another order)
    assert code1 == code3 and sorted(report1.splitlines()) == sorted(report3.splitlines()), (report1, report3)
