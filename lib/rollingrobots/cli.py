"""Command line: ``python -m rollingrobots list [--json] | reproduce ID | sweep ID | status | ledger``.

``list --json`` prints ``{"status_rule": [{"verdict", "status"}, ...], "status_without_verdicts",
"results": [{"id", "paper", "item", "title", "chapter", "label", "errata", "reason", "status",
"ledger_items": [{"paper", "item", "verdict"}, ...]}]}``: each ``status`` is the rule applied to its
``ledger_items`` (:func:`rollingrobots.registry.status_from_verdicts`; the entries are :mod:`rollingrobots.catalogue`'s).

Exit status: 0 success; 2 unknown id, unknown or invalid ``--set`` name (the message names
it and lists the valid names with their ranges and defaults), or an ``--out``/``--export``
path that cannot be written; 3 an id that is registered but not reproduced yet; 4 a solver that found no
solution (e.g. ``fiori-optimal`` with a target out of reach in T): the message gives its status and residual.
``reproduce ID --help`` lists the names ``--set`` accepts for ID (:mod:`rollingrobots.settable`).
Only the JSON object goes to stdout with ``--json``; progress goes to stderr.
``sweep ID --set NAME=START:STOP:N ...`` runs ``reproduce`` at every point of a grid on Dask
(:mod:`rollingrobots.sweep`); it exits 2 for an axis it cannot read or a name ID does not take,
0 otherwise, even when some points failed (each is recorded with its error).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from rollingrobots import catalogue, registry


def _parse_set(items: list[str]) -> dict:
    out = {}
    for item in items:
        if "=" not in item:
            raise ValueError(f"--set {item!r}: expected NAME=VALUE")
        k, v = item.split("=", 1)
        try:
            out[k.strip()] = float(v)
        except ValueError:
            out[k.strip()] = v.strip()   # a choice (e.g. pairing=trace); settable.validate checks it
    return out


def list_json() -> dict:
    """What ``list --json`` prints: the rule, then per id its fields, ``status`` and ``ledger_items``
    (``[{"paper", "item", "verdict"}]``), from which ``status`` follows by the rule."""
    return {
        "status_rule": [{"verdict": v, "status": s} for v, s in registry.STATUS_RULE],
        "status_without_verdicts": registry.STATUS_WITHOUT_VERDICTS,
        "results": [{"id": e.id, "paper": e.paper, "item": e.item, "title": e.title, "chapter": e.chapter,
                     "label": e.label, "errata": e.errata, "reason": e.reason, "status": e.status,
                     "ledger_items": e.ledger_rows()} for e in catalogue.ENTRIES],
    }


def _cmd_list(args) -> int:
    if args.json:
        print(json.dumps(list_json()))
        return 0
    rows = [(e.id, e.paper, e.item, e.chapter or "--", e.status) for e in catalogue.ENTRIES]
    head = ("id", "paper", "equation/figure", "chapter", "status")
    widths = [max(len(str(r[i])) for r in rows + [head]) for i in range(len(head))]
    fmt = "  ".join(f"{{:<{w}}}" for w in widths)
    print(fmt.format(*head))
    print(fmt.format(*("-" * w for w in widths)))
    for r in rows:
        print(fmt.format(*r))
    return 0


def _writable_folder(folder: Path) -> str | None:
    """None if ``folder`` exists or can be made and a file can be written in it, else the reason."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        probe = folder / ".rollingrobots-write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        return exc.strerror or str(exc)
    return None


def _writable_file(path: Path) -> str | None:
    """None if ``path`` can be written (its folder exists and takes a file), else the reason."""
    if path.is_dir():
        return "it is a folder"
    if not path.parent.is_dir():
        return f"folder {path.parent} does not exist"
    existed = path.exists()
    try:
        with open(path, "ab"):
            pass
    except OSError as exc:
        return exc.strerror or str(exc)
    if not existed:
        path.unlink()
    return None


def _cmd_reproduce(args) -> int:
    from rollingrobots import settable
    from rollingrobots.direct import DirectTranscriptionError

    try:
        entry = catalogue.get(args.id)
    except registry.UnknownResult as exc:
        print(f"error: {exc}. Valid ids:\n  " + "\n  ".join(catalogue.ids()), file=sys.stderr)
        return 2
    if args.quiet:
        from rollingrobots.progress import QUIET_ENV

        os.environ[QUIET_ENV] = "1"   # read by rollingrobots.progress in every driver
    out = Path(args.out) / entry.id
    export = Path(args.export) if args.export else None
    if export is not None and export.suffix != ".npz":
        export = export.with_name(export.name + ".npz")    # what numpy would write
    try:
        params = _parse_set(args.set)
        if entry.run is None:
            catalogue.reproduce(entry.id)                   # raises NotReproducedYet, the registry's message
        catalogue.validate(entry.id, params)                # bad settings fail before anything is written
        # bad paths are refused before the (possibly long) computation
        for what, path, why in (("--out", out, _writable_folder(out)),
                                ("--export", export, _writable_file(export) if export else None)):
            if why:
                print(f"error: {what} {path} cannot be written: {why}", file=sys.stderr)
                return 2
        import matplotlib

        matplotlib.use("Agg")  # the CLI only writes files; never needs a display
        print(f"reproducing {entry.id} ({entry.item}) ...", file=sys.stderr)
        t0 = time.perf_counter()
        rep = catalogue.reproduce(entry.id, fast=args.fast or None, **params)
    except registry.NotReproducedYet as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except settable.UnknownSetting as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except ValueError as exc:
        print(f"error: invalid parameter: {exc}", file=sys.stderr)
        return 2
    except DirectTranscriptionError as exc:
        print(f"error: the solver found no solution: {exc}", file=sys.stderr)
        return 4
    dt = time.perf_counter() - t0
    try:
        for name, fig in rep.figures.items():
            for ext in ("png", "svg"):
                fig.savefig(out / f"{entry.id}-{name}.{ext}", dpi=150)
        if rep.data:
            np.savez_compressed(out / "data.npz", **rep.data)
        (out / "numbers.json").write_text(json.dumps(rep.numbers, indent=2) + "\n")
    except OSError as exc:
        print(f"error: --out {out} cannot be written: {exc.strerror or exc}", file=sys.stderr)
        return 2
    if export is not None:
        if not rep.export:
            print(f"error: {entry.id} has no --export data", file=sys.stderr)
            return 2
        try:
            np.savez_compressed(export, **{k: (np.asarray(v) if not isinstance(v, str) else np.array(v))
                                           for k, v in rep.export.items()})
        except OSError as exc:
            print(f"error: --export {export} cannot be written: {exc.strerror or exc}", file=sys.stderr)
            return 2
        print(f"exported {', '.join(rep.export)} to {export}", file=sys.stderr)
    print(f"done in {dt:.1f} s; figures and data in {out}", file=sys.stderr)
    if args.json:
        print(json.dumps(rep.numbers))
    return 0


class _ReproduceHelp(argparse.Action):
    """``reproduce ID --help``: the usual help, then the settable names of ID (range, default)."""

    def __init__(self, option_strings, dest=argparse.SUPPRESS, default=argparse.SUPPRESS, help=None):
        super().__init__(option_strings, dest=dest, default=default, nargs=0, help=help)

    def __call__(self, parser, namespace, values, option_string=None):
        from rollingrobots import settable

        parser.print_help()
        result_id = getattr(namespace, "id", None)
        if result_id in catalogue.ids():
            print("\n" + catalogue.describe(result_id))
        else:
            print("\nreproduce ID --help lists the names --set accepts for ID.")
        parser.exit()


def _add_reproduce_parser(sub) -> None:
    rp = sub.add_parser("reproduce", help="recompute one result", add_help=False)
    rp.add_argument("-h", "--help", action=_ReproduceHelp,
                    help="show this help and the names --set accepts for ID, with ranges and defaults")
    rp.add_argument("id")
    rp.add_argument("--json", action="store_true", help="print the key numbers as one JSON object on stdout")
    rp.add_argument("--out", default="out", help="folder for figures (PNG, SVG) and data (default: out/)")
    rp.add_argument("--export", metavar="FILE.npz", help="write the result's arrays to FILE.npz")
    rp.add_argument("--fast", action="store_true", help="coarse grids (as ROLLINGROBOTS_FAST=1)")
    rp.add_argument("--quiet", action="store_true",
                    help="no progress bars on stderr (they are also silent when stderr is not a terminal)")
    rp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE",
                    help="override a setting of ID (reproduce ID --help lists them), e.g. --set rho=0.25")


def _cmd_sweep(args) -> int:
    from rollingrobots import settable, sweep

    try:
        entry = catalogue.get(args.id)
    except registry.UnknownResult as exc:
        print(f"error: {exc}. Valid ids:\n  " + "\n  ".join(catalogue.ids()), file=sys.stderr)
        return 2
    if entry.run is None:
        print(f"error: {entry.id} ({entry.item}) is not reproduced yet (status: {entry.status})", file=sys.stderr)
        return 3
    if args.quiet:
        from rollingrobots.progress import QUIET_ENV

        os.environ[QUIET_ENV] = "1"
    if args.workers is not None and args.scheduler:
        print("error: --workers sets the size of the local cluster; with --scheduler the cluster is "
              "the existing one (give one of the two)", file=sys.stderr)
        return 2
    if args.workers is not None and args.workers < 1:
        print(f"error: --workers {args.workers}: must be an integer >= 1", file=sys.stderr)
        return 2
    try:
        axes = sweep.parse_axes(entry.id, args.set)
    except (sweep.AxisError, settable.UnknownSetting) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    out = Path(args.out)
    why = _writable_folder(out)
    if why:
        print(f"error: --out {out} cannot be written: {why}", file=sys.stderr)
        return 2
    n_points = len(sweep.grid(axes))
    where = args.scheduler or f"a local cluster of {args.workers or 2} worker(s)"
    print(f"sweeping {entry.id} over {n_points} point(s) on {where} ...", file=sys.stderr)
    try:
        result, info = sweep.run_sweep(entry.id, axes, scheduler=args.scheduler, workers=args.workers,
                                       fast=args.fast or None)
    except OSError as exc:          # the scheduler cannot be reached
        print(f"error: --scheduler {args.scheduler}: {exc}", file=sys.stderr)
        return 2
    text = json.dumps(result)
    try:
        (out / f"{entry.id}-sweep.json").write_text(text + "\n")
        (out / f"{entry.id}-sweep.csv").write_text(sweep.to_csv(result))
    except OSError as exc:
        print(f"error: --out {out} cannot be written: {exc.strerror or exc}", file=sys.stderr)
        return 2
    failed = [p for p in result["points"] if not p["ok"]]
    for p in failed:
        print(f"point {p['set']} failed: {p['error']}", file=sys.stderr)
    print(f"done in {info['seconds']:.1f} s on {info['workers']} worker(s): {n_points - len(failed)} point(s) "
          f"ok, {len(failed)} failed; results in {out / (entry.id + '-sweep.json')} and .csv", file=sys.stderr)
    if args.json:
        print(text)
    return 0


def _add_sweep_parser(sub) -> None:
    sw = sub.add_parser("sweep", help="reproduce ID at every point of a grid of settings, on Dask distributed",
                        description="Run `reproduce ID --set ...` at every point of the grid of the --set axes "
                                    "(their product) as Dask tasks: on a LocalCluster on this machine, or on an "
                                    "existing cluster with --scheduler.")
    sw.add_argument("id")
    sw.add_argument("--set", action="append", default=[], metavar="NAME=START:STOP:N|NAME=V1,V2,...",
                    help="an axis: N values from START to STOP inclusive (numpy.linspace), or the values listed; "
                         "NAME is a setting of ID (reproduce ID --help lists them); repeat for more axes")
    sw.add_argument("--scheduler", metavar="ADDRESS",
                    help="an existing Dask scheduler, e.g. tcp://127.0.0.1:8786 (default: a local cluster)")
    sw.add_argument("--workers", type=int, metavar="N",
                    help="worker processes of the local cluster, one thread each (default 2)")
    sw.add_argument("--json", action="store_true", help="print the sweep's JSON object on stdout")
    sw.add_argument("--out", default="out", metavar="DIR",
                    help="folder for ID-sweep.json and ID-sweep.csv (default: out/)")
    sw.add_argument("--fast", action="store_true", help="coarse grids at every point (as ROLLINGROBOTS_FAST=1)")
    sw.add_argument("--quiet", action="store_true", help="no progress bar on stderr")


def _cmd_status(args) -> int:
    text = catalogue.status_page_myst()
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
    from rollingrobots import ledger, ledger_page

    if args.paper is not None and args.paper not in ledger.PAPERS:
        print(f"error: unknown paper {args.paper!r}; valid papers: {', '.join(ledger.PAPERS)}", file=sys.stderr)
        return 2
    try:
        if args.myst:
            text = ledger_page.myst_page() + "\n"
            if args.output:
                out = Path(args.output)
                if not out.exists() or out.read_text() != text:   # unchanged page: Sphinx need not re-read it
                    out.write_text(text)
            else:
                print(text, end="")
            return 0
        ledgers = ledger.load_all([args.paper] if args.paper else None, registry_ids=set(catalogue.ids()))
    except ledger.LedgerError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 1
    print(json.dumps(ledger_page.to_json(ledgers)) if args.json else ledger_page.table(ledgers))
    return 0


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m rollingrobots",
                                 description="Reproducible results of the rolling-robot book.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    ls = sub.add_parser("list", help="list every registered result: id, paper, item, chapter, status")
    ls.add_argument("--json", action="store_true",
                    help="print every id with its status and ledger_items ({paper, item, verdict}) as one "
                         "JSON object on stdout, with the rule that gives the status")
    _add_reproduce_parser(sub)
    _add_sweep_parser(sub)
    st = sub.add_parser("status", help="print the reproduction-status page (MyST Markdown)")
    st.add_argument("--output", help="write to this file instead of stdout")
    lg = sub.add_parser("ledger", help="the verdict for every numbered item of the papers (data/ledger/)")
    lg.add_argument("--paper", help="only this paper: ohsawa, pr or fiori")
    lg.add_argument("--json", action="store_true", help='print {"papers": [{"paper": ..., "items": [...]}]} on stdout')
    lg.add_argument("--myst", action="store_true", help="print the book's ledger page (MyST Markdown)")
    lg.add_argument("--output", help="with --myst: write the page to this file instead of stdout")
    args = ap.parse_args(argv)
    return {"list": _cmd_list, "reproduce": _cmd_reproduce, "sweep": _cmd_sweep, "status": _cmd_status,
            "ledger": _cmd_ledger}[args.cmd](args)


if __name__ == "__main__":
    sys.exit(main())
