"""Parameter sweeps on Dask distributed: ``python -m rollingrobots sweep ID --set NAME=START:STOP:N ...``.

A sweep is the grid of every combination of its axes (the product of the ``--set`` axes, the
first axis varying slowest).  Each grid point is one call of :func:`rollingrobots.catalogue.reproduce`
with that point's settings -- exactly what ``reproduce ID --set NAME=VALUE ...`` computes -- run as
one task on a Dask cluster: a ``distributed.LocalCluster`` on this machine by default (embedded,
nothing to start), or an existing cluster at ``--scheduler tcp://host:port``.  The scheduling,
the retries of a lost worker and the transport are Dask's; this module only builds the grid,
submits one task per point and collects the results.

An axis is ``NAME=START:STOP:N`` (``N`` values from ``START`` to ``STOP`` inclusive, as
``numpy.linspace``) or ``NAME=V1,V2,...`` (the values listed; a word such as ``left`` is kept as a
string, for a ``choice`` setting).  A point that fails (a value out of its range, a solver that does
not converge, a lost worker) is recorded with its error; the other points are kept.

>>> parse_axis("alpha=0:1:3")
('alpha', [0.0, 0.5, 1.0])
>>> parse_axis("side=left,right")
('side', ['left', 'right'])
>>> grid({"a": [1.0, 2.0], "b": ["x", "y"]})
[{'a': 1.0, 'b': 'x'}, {'a': 1.0, 'b': 'y'}, {'a': 2.0, 'b': 'x'}, {'a': 2.0, 'b': 'y'}]
>>> parse_axis("alpha=0:1:zero")  # doctest: +ELLIPSIS
Traceback (most recent call last):
...
rollingrobots.sweep.AxisError: --set alpha=0:1:zero: N = 'zero' must be an integer ...
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import time
import traceback

import numpy as np

__all__ = ["AxisError", "parse_axis", "parse_axes", "grid", "run_point", "run_sweep", "to_csv"]


class AxisError(ValueError):
    """A ``--set`` axis that cannot be read (syntax, an unknown name, a repeated name)."""


def _number_or_word(text: str):
    text = text.strip()
    try:
        return float(text)
    except ValueError:
        return text        # a choice (side=left); settable.validate checks it at the point


def parse_axis(item: str) -> tuple[str, list]:
    """``NAME=START:STOP:N`` (``numpy.linspace``) or ``NAME=V1,V2,...`` -> ``(NAME, values)``."""
    if "=" not in item:
        raise AxisError(f"--set {item!r}: expected NAME=START:STOP:N or NAME=V1,V2,...")
    name, spec = (s.strip() for s in item.split("=", 1))
    if not name or not spec:
        raise AxisError(f"--set {item!r}: expected NAME=START:STOP:N or NAME=V1,V2,...")
    if ":" in spec:
        parts = spec.split(":")
        if len(parts) != 3:
            raise AxisError(f"--set {item}: a range is START:STOP:N (three fields), got {len(parts)}")
        try:
            start, stop = float(parts[0]), float(parts[1])
        except ValueError:
            raise AxisError(f"--set {item}: START and STOP must be numbers, got {parts[0]!r}, {parts[1]!r}") from None
        if not (math.isfinite(start) and math.isfinite(stop)):
            raise AxisError(f"--set {item}: START and STOP must be finite")
        try:
            n = int(parts[2])
        except ValueError:
            n = 0
        if n < 1 or str(n) != parts[2].strip():
            raise AxisError(f"--set {item}: N = {parts[2]!r} must be an integer >= 1 "
                            "(START:STOP:N is N values from START to STOP inclusive)")
        if n == 1 and start != stop:
            raise AxisError(f"--set {item}: N = 1 needs START = STOP (one value); use NAME=V for one value")
        return name, [float(v) for v in np.linspace(start, stop, n)]
    values = [v for v in spec.split(",")]
    if any(not v.strip() for v in values):
        raise AxisError(f"--set {item}: an empty value in the list V1,V2,...")
    return name, [_number_or_word(v) for v in values]


def parse_axes(result_id: str, items: list[str]) -> dict:
    """Every ``--set`` axis of a sweep of ``result_id``, each name checked against the id's settings
    (:mod:`rollingrobots.settable`): an unknown or repeated name raises :class:`AxisError`."""
    from rollingrobots import catalogue, settable

    if not items:
        raise AxisError("a sweep needs at least one --set NAME=START:STOP:N or NAME=V1,V2,... axis")
    axes: dict = {}
    for item in items:
        name, values = parse_axis(item)
        if name in axes:
            raise AxisError(f"--set {name} is given twice; give each axis once")
        axes[name] = values
    known = {s.name for s in catalogue.settings_for(result_id)}
    unknown = sorted(set(axes) - known)
    if unknown:
        try:
            catalogue.validate(result_id, {k: axes[k][0] for k in unknown})
        except settable.UnknownSetting as exc:
            raise AxisError(str(exc)) from None
    return axes


def grid(axes: dict) -> list[dict]:
    """The points of the sweep: every combination of the axes' values, the first axis slowest."""
    names = list(axes)
    return [dict(zip(names, combo)) for combo in itertools.product(*(axes[n] for n in names))]


def run_point(result_id: str, settings: dict, fast: bool) -> dict:
    """One grid point, as a Dask task: ``catalogue.reproduce(result_id, fast=fast, **settings)``.

    Returns ``{"set": settings, "ok": True, "numbers": ...}`` or, if anything raised,
    ``{"set": settings, "ok": False, "error": "Type: message"}``.  The numbers go through JSON
    (as ``reproduce --json`` prints them), so the sweep holds exactly what that command prints.
    """
    import os

    import matplotlib

    matplotlib.use("Agg")            # figures are built but never shown
    os.environ.setdefault("ROLLINGROBOTS_QUIET", "1")   # no bars from inside a worker
    from rollingrobots import catalogue

    try:
        rep = catalogue.reproduce(result_id, fast=fast, **settings)
        return {"set": settings, "ok": True, "numbers": json.loads(json.dumps(rep.numbers))}
    except Exception as exc:   # noqa: BLE001 -- one bad point never loses the sweep: its error is recorded
        return {"set": settings, "ok": False, "error": _error_text(exc)}


def _error_text(exc: BaseException) -> str:
    text = f"{type(exc).__name__}: {exc}"
    if not str(exc):
        text += " (" + traceback.format_exception_only(type(exc), exc)[-1].strip() + ")"
    return text


def run_sweep(result_id: str, axes: dict, *, scheduler: str | None = None, workers: int | None = None,
              fast: bool | None = None, progress_desc: str | None = None) -> tuple[dict, dict]:
    """Every point of ``grid(axes)`` through Dask; returns the sweep's JSON object.

    ``scheduler`` ``None``: a ``LocalCluster`` of ``workers`` processes (one thread each), started
    here and closed at the end; ``tcp://host:port``: an existing cluster (``workers`` must then be
    ``None``).  ``fast`` ``None`` follows ``ROLLINGROBOTS_FAST`` on this (the client's) side, and
    the value is passed to every task, so a remote worker's environment does not change the result.
    Returns ``(sweep, info)``: the sweep's JSON object ``{"id", "axes", "points"}`` and
    ``info = {"seconds": wall-clock of the whole sweep, "workers": workers the cluster had}``.
    """
    from distributed import Client, LocalCluster, as_completed

    from rollingrobots import paths
    from rollingrobots.progress import progress

    fast = paths.fast_mode() if fast is None else bool(fast)
    points = grid(axes)
    cluster = None
    t0 = time.perf_counter()
    if scheduler is None:
        n = workers or 2
        cluster = LocalCluster(n_workers=n, threads_per_worker=1, processes=True, dashboard_address=None,
                               silence_logs=50)
        client = Client(cluster)
    else:
        client = Client(scheduler, timeout="20s")
    try:
        n_workers = len(client.scheduler_info()["workers"])
        # pure=False: a point is recomputed on request, never served from a previous sweep's memory
        futures = {client.submit(run_point, result_id, p, fast, pure=False, key=f"point-{i}"): i
                   for i, p in enumerate(points)}
        results: list = [None] * len(points)
        bar = progress(total=len(points), desc=progress_desc or f"sweep {result_id}", unit="point")
        failed = 0
        for fut in as_completed(futures):
            i = futures[fut]
            try:
                results[i] = fut.result()
            except Exception as exc:   # noqa: BLE001 -- a lost worker (KilledWorker), a task that could not run
                results[i] = {"set": points[i], "ok": False, "error": _error_text(exc)}
            failed += not results[i]["ok"]
            bar.update(1)
            bar.set_postfix(failed=failed)
        bar.close()
    finally:
        client.close()
        if cluster is not None:
            cluster.close()
    return ({"id": result_id, "axes": axes, "points": results},
            {"seconds": time.perf_counter() - t0, "workers": n_workers})


def _flat(prefix: str, value, out: dict) -> None:
    if isinstance(value, dict):
        for k, v in value.items():
            _flat(f"{prefix}.{k}" if prefix else str(k), v, out)
    elif isinstance(value, (list, tuple)):
        out[prefix] = json.dumps(value)
    else:
        out[prefix] = value


def to_csv(sweep: dict) -> str:
    """The sweep as CSV: one row per point; the axes, ``ok``, ``error``, then every number
    (nested keys joined by ``.``, lists as JSON text)."""
    rows = []
    for p in sweep["points"]:
        row = dict(p["set"])
        row["ok"] = p["ok"]
        row["error"] = p.get("error", "")
        if p["ok"]:
            nums: dict = {}
            _flat("", p["numbers"], nums)
            row.update({k: v for k, v in nums.items() if k not in row})
        rows.append(row)
    columns = list(sweep["axes"]) + ["ok", "error"]
    for row in rows:
        columns += [k for k in row if k not in columns]
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow(row)
    return buf.getvalue()
