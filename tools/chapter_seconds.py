"""Record a build's kernel seconds per chapter under a label (``make bench-chapters``).

    .venv/bin/python tools/chapter_seconds.py --label after [--build book/_build] [--commit REV]

Reads ``BUILD/.execution-seconds.json`` (what ``tools/execute_book.py`` wrote: each chapter's
wall seconds in its own kernel, the build running ``JOBS`` kernels at once) and writes it to
``data/benchmarks/chapter_seconds.json`` under ``--label`` (``before`` / ``after`` a change to
the numerics), with the commit the build was made from, the number of workers and a note on
how it was made.  The benchmarks chapter sets the labels side by side, with the
profile's main items of ``make profile`` beside them.  Record a build of a fresh clone on an
otherwise idle machine: a chapter's seconds are wall time, and other work on the machine
lengthens them.  Nothing is asserted.
"""

from __future__ import annotations

import argparse
import datetime as dt
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "data" / "benchmarks" / "chapter_seconds.json"

#: The book's build-speed targets on an idle 2-core machine: the kernel seconds of all chapters
#: together, and of any one chapter (the chapters keep computing their claims from nothing).
TARGET_TOTAL_SECONDS = 300.0
TARGET_CHAPTER_SECONDS = 60.0


def over_target(rec: dict) -> dict:
    """The total of a record's chapters and those over :data:`TARGET_CHAPTER_SECONDS`.

    >>> over_target({"seconds": {"a": 70.0, "b": 20.0}})
    {'total': 90.0, 'total_over': False, 'chapters_over': ['a']}
    """
    sec = rec["seconds"]
    total = round(sum(sec.values()), 1)
    return {"total": total, "total_over": total > TARGET_TOTAL_SECONDS,
            "chapters_over": sorted(k for k, v in sec.items() if v > TARGET_CHAPTER_SECONDS)}


def record(build: Path, label: str, commit: str | None, jobs: int, note: str, out: Path = OUT) -> dict:
    src = build / ".execution-seconds.json"
    if not src.is_file():
        raise SystemExit(f"{src} does not exist: build the book first (make html)")
    seconds = json.loads(src.read_text())
    if not seconds:
        raise SystemExit(f"{src} lists no chapter")
    if commit is None:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=build.parent.parent,
                                capture_output=True, text=True).stdout.strip() or None
    rec = {"commit": commit, "jobs": jobs,
           "date": dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds"), "note": note,
           "seconds": {k.split("/")[-1]: round(float(v), 1) for k, v in sorted(seconds.items())}}
    data = json.loads(out.read_text()) if out.exists() else {}
    data[label] = rec
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(data, indent=1, sort_keys=True) + "\n")
    return rec


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--label", required=True, help="the record's name (before, after, ...)")
    ap.add_argument("--build", type=Path, default=ROOT / "book" / "_build",
                    help="the build directory holding .execution-seconds.json (default: book/_build)")
    ap.add_argument("--commit", default=None, help="the commit the build was made from (default: HEAD "
                    "of the repository the build directory is in)")
    ap.add_argument("--jobs", type=int, default=os.cpu_count(), help="kernels the build ran at once")
    ap.add_argument("--note", default="", help="how the build was made (fresh clone, load, ...)")
    args = ap.parse_args(argv)
    rec = record(args.build.resolve(), args.label, args.commit, args.jobs, args.note)
    total = sum(rec["seconds"].values())
    print(f"{args.label}: {len(rec['seconds'])} chapters, {total:.0f} s of kernel time "
          f"(longest {max(rec['seconds'].values()):.0f} s) -> {OUT.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
