"""Command line: ``python -m rollingrobots list | reproduce ID | status``.

Exit status: 0 success; 2 unknown id or invalid parameter (the message names it
and the valid values); 3 an id that is registered but not reproduced yet.
Only the JSON object goes to stdout with ``--json``; progress goes to stderr.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

from rollingrobots import registry


def _parse_set(items: list[str]) -> dict:
    out = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--set {item!r}: expected NAME=VALUE")
        k, v = item.split("=", 1)
        try:
            out[k.strip()] = float(v)
        except ValueError:
            raise ValueError(f"--set {k}={v!r}: value must be a number") from None
    return out


def _cmd_list(args) -> int:
    rows = [(e.id, e.paper, e.item, e.chapter or "--", e.status) for e in registry.ENTRIES]
    head = ("id", "paper", "equation/figure", "chapter", "status")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    print(fmt.format(*head))
    print(fmt.format(*("-" * w for w in widths)))
    for r in rows:
        print(fmt.format(*r))
    return 0


def _cmd_reproduce(args) -> int:
    try:
        entry = registry.get(args.id)
    except registry.UnknownResult as exc:
        print(f"error: {exc}. Valid ids:\n  " + "\n  ".join(registry.ids()), file=sys.stderr)
        return 2
    try:
        params = _parse_set(args.set)
        import matplotlib

        matplotlib.use("Agg")  # the CLI only writes files; never needs a display
        print(f"reproducing {entry.id} ({entry.item}) ...", file=sys.stderr)
        t0 = time.perf_counter()
        rep = registry.reproduce(entry.id, fast=args.fast or None, **params)
    except registry.NotReproducedYet as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except (ValueError, TypeError) as exc:
        print(f"error: invalid parameter: {exc}", file=sys.stderr)
        return 2
    dt = time.perf_counter() - t0
    out = Path(args.out) / entry.id
    out.mkdir(parents=True, exist_ok=True)
    for name, fig in rep.figures.items():
        for ext in ("png", "svg"):
            fig.savefig(out / f"{entry.id}-{name}.{ext}", dpi=150)
    if rep.data:
        np.savez_compressed(out / "data.npz", **rep.data)
    (out / "numbers.json").write_text(json.dumps(rep.numbers, indent=2) + "\n")
    if args.export:
        if not rep.export:
            print(f"error: {entry.id} has no --export data", file=sys.stderr)
            return 2
        np.savez_compressed(args.export, **{k: (np.asarray(v) if not isinstance(v, str) else np.array(v))
                                          for k, v in rep.export.items()})
        print(f"exported {', '.join(rep.export)} to {args.export}", file=sys.stderr)
    print(f"done in {dt:.1f} s; figures and data in {out}", file=sys.stderr)
    if args.json:
        print(json.dumps(rep.numbers))
    return 0


def _cmd_status(args) -> int:
    text = registry.status_page_myst()
    if args.output:
        out = Path(args.output)
        # rewrite only on change, so Sphinx does not re-read an unchanged page
        if not out.exists() or out.read_text() != text + "\n":
            out.write_text(text + "\n")
    else:
        print(text)
    return 0


def _cmd_ledger(args) -> int:
    """The ledger of verdicts (data/ledger/*.json): a table, ``--json``, or the book page ``--myst``."""
    from rollingrobots import ledger

    if args.paper is not None and args.paper not in ledger.PAPERS:
        print(f"error: unknown paper {args.paper!r}; valid papers: {', '.join(ledger.PAPERS)}", file=sys.stderr)
        return 2
    try:
        if args.myst:
            text = ledger.myst_page() + "\n"
            if args.output:
                out = Path(args.output)
                if not out.exists() or out.read_text() != text:   # unchanged page: Sphinx need not re-read it
                    out.write_text(text)
            else:
                print(text, end="")
            return 0
        ledgers = ledger.load_all([args.paper] if args.paper else None)
    except ledger.LedgerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(ledger.to_json(ledgers)) if args.json else ledger.table(ledgers))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rollingrobots",
                                 description="Reproducible results of the rolling-robot book.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    sub.add_parser("list", help="list every registered result: id, paper, item, chapter, status")
    rp = sub.add_parser("reproduce", help="recompute one result")
    rp.add_argument("id")
    rp.add_argument("--json", action="store_true", help="print the key numbers as one JSON object on stdout")
    rp.add_argument("--out", default="out", help="folder for figures (PNG, SVG) and data (default: out/)")
    rp.add_argument("--export", metavar="FILE.npz", help="write the result's arrays to FILE.npz")
    rp.add_argument("--fast", action="store_true", help="coarse grids (as ROLLINGROBOTS_FAST=1)")
    rp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override a model parameter, e.g. --set rho=0.25")
    st = sub.add_parser("status", help="print the reproduction-status page (MyST Markdown)")
    st.add_argument("--output", help="write to this file instead of stdout")
    lg = sub.add_parser("ledger", help="the verdict for every numbered item of the papers (data/ledger/)")
    lg.add_argument("--paper", help="only this paper: ohsawa, pr or fiori")
    lg.add_argument("--json", action="store_true", help='print {"papers": [{"paper": ..., "items": [...]}]} on stdout')
    lg.add_argument("--myst", action="store_true", help="print the book's ledger page (MyST Markdown)")
    lg.add_argument("--output", help="with --myst: write the page to this file instead of stdout")
    args = ap.parse_args(argv)
    return {"list": _cmd_list, "reproduce": _cmd_reproduce, "status": _cmd_status,
            "ledger": _cmd_ledger}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
