"""The Morse index along the traced families of the obstacle's offset
(:mod:`rollingrobots.ball.obstacle.branches`): read once per fold-delimited family by the reduced
Hessian at the extremal itself (no IPOPT solve, which from a saddle slides to a nearby minimum),
on two meshes, with the Jacobi-field count beside it; carried along the family; checked to change
by exactly one at each fold, where the collocation Jacobian's determinant changes sign.
"""

from __future__ import annotations

import time

import numpy as np

from rollingrobots.ball.obstacle.branches import OffsetFamily


__all__ = ["INDEX_FOLD_DISTANCE", "TRACE_MATCH_RTOL", "FoldIndexError", "stored_positions",
            "index_points", "fold_index_changes", "FAMILY_MATCH_RTOL", "place_member", "split_landings",
            "direct_index",
            "family_indices", "branch_second_order"]

#: The index of a family is read at one point of it at least this many traced points from the
#: fold(s) that end it (or, on a family the trace stops sooner, at its point farthest from the
#: fold).  At the fold itself the second variation is singular (a zero eigenvalue of the reduced
#: Hessian).  On the stored traces six points lie 0.016 to 0.1 in s from a fold (the two stubs
#: traced past a turn reach 0.03 and 0.003 only).  The distance is a choice, not a label's
#: tolerance: what certifies a reading is the reduced Hessian itself, the same count on both
#: meshes and no eigenvalue within ``EIG_RTOL`` of zero (:func:`family_indices` raises otherwise).
INDEX_FOLD_DISTANCE = 6

#: A solution re-solved at a traced point's s (at the maneuver's tolerance 1e-6, from the last one)
#: is that point's when the costs agree to this.  The traces are at tolerance 1e-4
#: (``TRACE_TOL``), yet a re-solved traced point costs what the trace recorded to 8e-10 to
#: 1.3e-9 relative (measured along the walks of :func:`family_indices` on the stored traces),
#: while the other family of a fold at the same s differs by 0.2 % or more a few points from
#: it: 1e-3 lies far from both.
TRACE_MATCH_RTOL = 1e-3


class FoldIndexError(RuntimeError):
    """The Morse indices of the two families a fold joins do not differ by exactly one."""


def stored_positions(cache) -> dict:
    """Key -> (trace index, s) of the stored solutions the index may be read from that lie on a
    traced point: beside each fold (``fold{k}_0``, ``fold{k}_2``: the points before and after the
    turning point i of fold k), three points before it (``prefold{k}``) and the middle member
    (``middle``: the trace point halfway between the first two folds), as
    :func:`~rollingrobots.ball.obstacle.branches_cache.first_traces_cache` and ``add_near`` store
    them.  A stored s that is not the traced point's raises ``ValueError``."""
    S = np.asarray(cache["trace_s"], float)
    folds = [int(i) for i in cache["fold_index"]]
    out = {}
    for k, i in enumerate(folds):
        for key, j in ((f"fold{k}_0", i - 1), (f"fold{k}_2", i + 1), (f"prefold{k}", i - 3)):
            if f"{key}_t" in cache:
                out[key] = j
    if "middle_t" in cache:
        out["middle"] = (folds[0] + folds[1]) // 2
    for key, j in out.items():
        s_key = float(cache[f"{key}_s"]) if f"{key}_s" in cache else None
        if s_key is not None and abs(s_key - S[j]) > 1e-12:
            raise ValueError(f"stored member {key} has s = {s_key!r}, trace point {j} has s = {S[j]!r}")
    return {key: (j, float(S[j])) for key, j in out.items()}


def _fold_ends(family, folds) -> list[int]:
    return [i for i in (family["index"][0], family["index"][-1]) if i in folds]


def index_points(families, folds, positions: dict, extra: dict | None = None,
                 distance: int = INDEX_FOLD_DISTANCE) -> list[dict]:
    """Where each family's index is read (no solving: the plan).  ``families`` as
    :func:`~rollingrobots.ball.obstacle.results.branch_lists` (each with its trace indices
    ``index``), ``folds`` the folds' trace indices, ``positions`` key -> (trace index, s) of the
    stored members on traced points (:func:`stored_positions`), ``extra`` family number -> (key,
    fractional trace index) of members between traced points to prefer (the switch pair).

    For each family: the member on it farthest from its fold(s), in traced points; when that is
    fewer than ``distance`` (or the family's own farthest point, when it is shorter), the
    ``walk``: the traced points from the member outwards to that distance, each to be re-solved
    from the last (:func:`family_indices`).  ``extra`` members are taken when far enough.

    >>> fams = [{"index": [0, 1, 2, 3, 4, 5, 6, 7, 8]}, {"index": [8, 9, 10, 11]}]
    >>> pts = index_points(fams, [8], {"fold0_0": (7, 0.7), "fold0_2": (9, 0.9)})
    >>> [(p["key"], p["walk"]) for p in pts]
    [('fold0_0', [6, 5, 4, 3, 2]), ('fold0_2', [10, 11])]
    """
    extra = extra or {}
    out = []
    for j, br in enumerate(families):
        if "lands_on" in br:          # another family's extremals: read there, not here
            continue
        idx = list(br["index"])
        ends = _fold_ends(br, folds)

        def dist(p, ends=ends):
            return min((abs(p - f) for f in ends), default=np.inf)

        need = min(distance, max(dist(p) for p in idx))
        on = [(key, p) for key, (p, _) in positions.items() if idx[0] <= p <= idx[-1]]
        if j in extra and dist(extra[j][1]) >= need:
            key, p = extra[j]
            out.append({"family": j, "key": key, "position": float(p), "walk": []})
            continue
        if not on:
            raise LookupError(f"no stored member lies on family {j} (trace points {idx[0]} to {idx[-1]})")
        key, p = max(on, key=lambda kp: dist(kp[1]))
        walk = []
        if dist(p) < need:
            # away from a single fold end; between two, towards the family's middle
            if len(ends) == 1:
                step = 1 if ends[0] == idx[0] else -1
            else:
                step = 1 if p < (idx[0] + idx[-1]) / 2 else -1
            q = p
            while dist(q) < need:
                q += step
                walk.append(q)
        out.append({"family": j, "key": key, "position": float(p), "walk": walk})
    return out


def fold_index_changes(families, folds, indices) -> list[dict]:
    """Each fold (trace index in ``folds``) with the two families it joins (the one ending there,
    the one beginning there, numbers into ``families``) and their indices ``indices[j]``; raises
    :class:`FoldIndexError` unless they differ by exactly one (a simple fold of a one-parameter
    family of extremals: one eigenvalue of the second variation crosses zero there).

    >>> fams = [{"index": [0, 1, 2]}, {"index": [2, 3, 4]}, {"index": [4, 5]}]
    >>> [f["change"] for f in fold_index_changes(fams, [2, 4], [0, 1, 2])]
    [1, 1]
    >>> try:
    ...     fold_index_changes(fams, [2, 4], [0, 1, 3])
    ... except FoldIndexError as exc:
    ...     print(exc)
    fold at trace point 4: index 1 before, 3 after (a fold changes it by one)
    """
    out = []
    for i in folds:
        before = [j for j, br in enumerate(families) if br["index"][-1] == i]
        after = [j for j, br in enumerate(families) if br["index"][0] == i]
        if len(before) != 1 or len(after) != 1:
            raise LookupError(f"fold at trace point {i}: {len(before)} families end and {len(after)} begin there")
        a, b = before[0], after[0]
        change = int(indices[b]) - int(indices[a])
        if abs(change) != 1:
            raise FoldIndexError(f"fold at trace point {i}: index {indices[a]} before, {indices[b]} after "
                                 f"(a fold changes it by one)")
        out.append({"trace_point": int(i), "families": [a, b], "morse_index": [int(indices[a]), int(indices[b])],
                    "change": change})
    return out


#: a solution between traced points is placed on the traced family whose cost, interpolated
#: linearly in s between the two trace points around it, is closest to its own; the family's
#: pieces are monotone in s between folds, and the linear interpolation's error on the trace's
#: spacing is below 2 % of the cost (measured on the stored traces: neighbouring points differ by
#: < 8 % and the cost is smooth), while distinct families at one s differ by 10 % or more (the
#: cheapest pair: 5.22 and 5.88 at s = 0.4)
FAMILY_MATCH_RTOL = 0.02


def _matches(families, side: str, s: float, cost: float) -> tuple[list, list]:
    """The families of ``side`` (not a piece that lands on another, ``lands_on``) whose cost,
    interpolated linearly in s between two traced points around s, agrees with ``cost`` to
    ``FAMILY_MATCH_RTOL``: (family number, fractional trace index) each, and the costs seen."""
    found, seen = [], []
    for j, br in enumerate(families):
        ss, cc = np.asarray(br["s"], float), np.asarray(br["cost"], float)
        if br["side"] != side or "lands_on" in br or not (ss.min() <= s <= ss.max()):
            continue
        for k in range(ss.size - 1):
            lo, hi = sorted((ss[k], ss[k + 1]))
            if lo <= s <= hi and hi > lo:
                w = (s - ss[k]) / (ss[k + 1] - ss[k])
                c = cc[k] + w * (cc[k + 1] - cc[k])
                seen.append(f"family {j}: {c:.6g}")
                if abs(c - cost) <= FAMILY_MATCH_RTOL * cost:
                    found.append((j, float(br["index"][k] + w)))
    return found, seen


def place_member(families, side: str, s: float, cost: float) -> tuple[int, float]:
    """(family number, fractional trace index) of a solution at (s, cost) that passes on ``side``
    and lies between traced points (e.g. the switch pair): the family of that side whose cost,
    interpolated linearly in s between its two traced points around s, agrees to
    ``FAMILY_MATCH_RTOL`` (2 %: the interpolation's error on the traces' spacing against the 10 %
    between distinct families of one side away from the folds; the switch pair's is 0.2 %).  Raises LookupError naming the
    interpolated costs unless exactly one family does.

    >>> fams = [{"side": "left", "index": [0, 1, 2], "s": [0.0, 0.1, 0.2],
    ...          "cost": [1.0, 2.0, 3.0]}]
    >>> place_member(fams, "left", 0.15, 2.5)
    (0, 1.5)
    """
    found, seen = _matches(families, side, s, cost)
    if len(found) != 1:
        raise LookupError(f"{len(found)} traced {side} families pass (s, cost) = ({s:.6g}, {cost:.6g}) to "
                          f"{FAMILY_MATCH_RTOL:g}; interpolated costs there: {', '.join(seen) or 'none'}")
    return found[0]


def split_landings(families) -> list[dict]:
    """``families`` (each with its ``trace``, ``side``, ``s``, ``cost``, ``index``) with every
    piece of a later trace cut where it lands on a family an earlier trace traced: from its first
    point that lies on such a family (same side, cost within ``FAMILY_MATCH_RTOL`` of that
    family's, interpolated in s, as :func:`place_member` places a solution) to the piece's end,
    the points are a piece of their own with ``lands_on`` (the number, in the returned list, of
    the family they lie on).  A continuation step from a point of a family stays on it, so the
    rest of the piece continues the family it landed on, also beyond that family's traced range.
    Such a piece carries no index reading of its own: its extremals are that family's.  Raises
    LookupError when a point lies on two earlier families at once (near their fold: no cost
    tells them apart).

    Why: a pseudo-arclength step can be long enough to leave one family for another (the near
    right family's trace steps from s = 0.1755 to 0.2516 onto the family past fold 3); an index
    read on the first must not be carried to the second's extremals.

    >>> fams = [{"trace": 0, "side": "right", "index": [0, 1, 2], "s": [0.2, 0.3, 0.4],
    ...          "cost": [7.0, 6.0, 5.9]},
    ...         {"trace": 1, "side": "right", "index": [3, 4, 5], "s": [0.1, 0.25, 0.35],
    ...          "cost": [8.0, 6.5, 5.95]}]
    >>> [(f["index"], f.get("lands_on")) for f in split_landings(fams)]
    [([0, 1, 2], None), ([3], None), ([4, 5], 0)]
    """
    out = []
    for br in families:
        earlier = [(j, f) for j, f in enumerate(out) if f["trace"] < br["trace"] and "lands_on" not in f]
        cut = None
        for k, (s, c) in enumerate(zip(br["s"], br["cost"])):
            found, _ = _matches([f for _, f in earlier], br["side"], float(s), float(c))
            if len(found) > 1:
                raise LookupError(f"trace point {br['index'][k]} (s = {s:.6g}, cost {c:.6g}) lies on "
                                  f"{len(found)} earlier families at once")
            if found:
                cut = (k, earlier[found[0][0]][0])
                break
        if cut is None:
            out.append(br)
            continue
        k, onto = cut
        if k > 0:
            out.append({key: (v[:k] if isinstance(v, list) else v) for key, v in br.items()})
        out.append({**{key: (v[k:] if isinstance(v, list) else v) for key, v in br.items()}, "lands_on": onto})
    return out


def direct_index(man, res, mu: float = 1.0) -> dict:
    """The second-order counts of the extremal ``res`` of ``man`` in the form of
    :func:`rollingrobots.ball.obstacle.second_order.certificate` (``cost``, ``second_order``,
    ``reduced_hessian`` per mesh, ``sigma_min_past_t_min``), with the reduced Hessian's inertia
    by the certificate's own elimination of the states
    (:func:`rollingrobots.ball.obstacle.second_order.reduced_hessian_inertia`'s null space of the
    constraint Jacobian: the eigenvalues of Z^T H_L Z for an orthonormal basis Z; the KKT
    matrix's inertia, :func:`rollingrobots.reduced_hessian.inertia_kkt`, gives the same counts by
    Sylvester's law, measured (0, 0, 218) and (0, 0, 443) at Fig. 3.3's sigmoid on 75 and 150
    intervals, 0.06 s and 0.29 s against 0.66 s and 2.4 s of CPU) of the trapezoidal
    transcription at ``res`` itself sampled on the meshes ``REDUCED_HESSIAN_INTERVALS`` (75, 150)
    (multipliers by least squares; ``kkt_residual`` is the O(h^2) left over), and the
    Jacobi-field focal search beside it.  Unlike the certificate it starts no IPOPT solve,
    which from a saddle would slide to a nearby minimum.

    The Jacobi count (``second_order``'s ``morse_index``, ``conjugate_times``) is the Maslov
    count of the same fields (:func:`rollingrobots.ball.obstacle.maslov_fields.maslov_fields`:
    orthonormal frames stepped backward, eigenvalue -1 crossings of W, scale-free); the rank
    test's count of :func:`rollingrobots.ball.obstacle.second_order.jacobi_certificate` is kept
    beside it (``rank_test``), since on the families it over-counts multiplicity: its fields
    Phi(t) Phi(b)^-1 B are nearly parallel (cond Phi(b) up to 3e13), so at a simple focal time
    singular values of 6e-8 to 1e-6 lie below MULTIPLICITY_TOL (measured on the two stubs past
    a turn: 4 + 2 and 3 where each time is simple)."""
    from rollingrobots import second_order as so
    from rollingrobots.ball.obstacle import maslov_fields as omf
    from rollingrobots.ball.obstacle import second_order as bso

    flow, search, _ = bso.jacobi_certificate(man, res, mu=mu)
    index = sum(m for t, m in zip(search.times, search.multiplicities) if t < flow.T * (1.0 - so.END_RTOL))
    past = search.t <= flow.T - search.t_min
    mas = omf.maslov_fields(man, res, mu=mu, flow=flow.embedded)
    meshes = []
    for N in bso.REDUCED_HESSIAN_INTERVALS:
        # the extremal itself sampled on the mesh, not IPOPT's solution started from it: IPOPT
        # minimises, and from a saddle (index >= 1) it slides to a nearby minimum (measured: on
        # the family through the obstacle its KKT point had index 0 where the Jacobi fields count 1)
        t = np.linspace(man.a, man.b, int(N) + 1)
        Y = res.sol(t)
        d = {"t": t, "x": Y[:bso.NX].T, "u": man.problem(mu).control(Y, man.z_d(t)).T}
        meshes.append(bso.reduced_hessian_inertia(man, d, mu))
    return {"cost": float(man.cost(res)), "reduced_hessian": meshes,
            "sigma_min_past_t_min": float(np.min(search.sigma_min[past])),
            "second_order": {"morse_index": mas["morse_index"], "conjugate_times": mas["focal_times"],
                             "legendre_min_eig": float(np.min(man.gamma))},
            "maslov": {k: mas[k] for k in ("focal_times", "multiplicities", "directions", "start",
                                           "sigma_min_past_start", "isotropy")},
            "rank_test": {"morse_index": int(index), "focal_times": [float(t + man.a) for t in search.times],
                          "multiplicities": [int(m) for m in search.multiplicities],
                          "t_min": float(search.t_min)}}


def _jacobi_part(cert, index: int) -> dict:
    """The Jacobi count of a reading (:func:`direct_index`'s ``cert``) beside the reduced
    Hessian's ``index``: the Maslov count and, for the record, the rank test's."""
    so, mas, rank = cert["second_order"], cert.get("maslov"), cert.get("rank_test")
    out = {"jacobi_index": int(so["morse_index"]), "jacobi_focal_times": so["conjugate_times"],
           "jacobi_agrees": bool(so["morse_index"] == index),
           "jacobi_sigma_min_past_t_min": cert["sigma_min_past_t_min"],
           "legendre_min_eig": so["legendre_min_eig"]}
    if mas is not None:
        out.update({"jacobi_method": "Maslov count", "jacobi_multiplicities": mas["multiplicities"],
                    "jacobi_directions": mas["directions"], "jacobi_start": mas["start"],
                    "jacobi_sigma_min_past_start": mas["sigma_min_past_start"],
                    "jacobi_isotropy": mas["isotropy"]})
    if rank is not None:
        out.update({"rank_test_index": rank["morse_index"], "rank_test_focal_times": rank["focal_times"],
                    "rank_test_multiplicities": rank["multiplicities"]})
    return out


def family_indices(fam: OffsetFamily, cache, families, *, members: dict | None = None, certify=None,
                   say=None) -> dict:
    """The Morse index of every traced family (``families`` as
    :func:`~rollingrobots.ball.obstacle.results.branch_lists`, cut at the folds), read at one
    point of each and propagated along it (the index of a one-parameter family of extremals is
    constant between folds), with the check that it changes by exactly one at each fold
    (:func:`fold_index_changes`, which raises :class:`FoldIndexError` otherwise).

    Where (:func:`index_points`): a ``members`` solution (name -> (side, s, solve_bvp result),
    e.g. the switch pair) when it lies far enough from the folds, else the stored member of the
    family farthest from them, re-solved at the maneuver's tolerance from the cache and carried
    along the traced points (``walk``) to :data:`INDEX_FOLD_DISTANCE` of them, each re-solved
    point's cost checked against the traced one to :data:`TRACE_MATCH_RTOL`.  How: ``certify(man,
    res)`` (default :func:`direct_index`: the reduced Hessian of the direct transcription on two
    meshes, which must count the same negative eigenvalues and no zero one, else RuntimeError;
    beside it the Jacobi-field count, reported with whether it agrees).

    Returns ``families`` ({"name", "s", "cost", "morse_index"}, the arrays aligned with the traced
    points), ``index_points`` (per family: where and what was counted), ``folds`` (the fold check)
    and ``cpu_seconds``.
    """
    say = say or (lambda *_: None)
    certify = certify or direct_index
    t_all = time.process_time()
    S, C = np.asarray(cache["trace_s"], float), np.asarray(cache["trace_cost"], float)
    folds = [int(i) for i in cache["fold_index"]]
    positions = stored_positions(cache)
    extra, given = {}, {}
    for name, (side, s, res) in (members or {}).items():
        res.mu = 1.0
        j, p = place_member(families, side, float(s), fam.at(s).cost(res))
        extra[j] = (name, p)
        given[name] = (float(s), res)
    plan = index_points(families, folds, positions, extra)
    points = []
    for pt in plan:
        t0 = time.process_time()
        key, j = pt["key"], pt["family"]
        walked = []
        if key in given:
            s, res = given[key]
        else:
            s = positions[key][1]
            res = fam.solve_at(s, cache[f"{key}_t"], cache[f"{key}_y"], cache[f"{key}_nu"])
            p = positions[key][0]
            for q in [p] + pt["walk"]:
                if q != p:
                    s = float(S[q])
                    res = fam.solve_at(s, res.x, res.y, res.p)
                res.mu = 1.0
                cost = fam.at(s).cost(res)
                mismatch = abs(cost - C[q]) / C[q]
                walked.append({"trace_point": int(q), "s": s, "cost": cost, "cost_traced": float(C[q]),
                               "mismatch": float(mismatch)})
                if mismatch > TRACE_MATCH_RTOL:
                    raise RuntimeError(f"family {j}: the solution re-solved at trace point {q} (s = {s:.6g}) "
                                       f"costs {cost:.8g}, the traced point {C[q]:.8g} (relative "
                                       f"{mismatch:.2g} > TRACE_MATCH_RTOL = {TRACE_MATCH_RTOL:g}): "
                                       f"another family")
        res.mu = 1.0
        man = fam.at(s)
        cert = certify(man, res)
        rh = cert["reduced_hessian"]
        counts = [int(m["negative"]) for m in rh]
        if len(set(counts)) != 1 or any(m["zero"] for m in rh):
            raise RuntimeError(f"family {j} at s = {s:.6g}: the reduced Hessian's negative eigenvalues "
                               f"{counts} on {[m['intervals'] for m in rh]} intervals, zero ones "
                               f"{[m['zero'] for m in rh]}: no index can be read here")
        so = cert["second_order"]
        points.append({"family": j, "member": key, "s": float(s), "cost": float(cert["cost"]),
                       "trace_position": pt["position"] if not walked else float(walked[-1]["trace_point"]),
                       "walk": walked, "morse_index": counts[0],
                       "reduced_hessian": [{k: m[k] for k in ("intervals", "negative", "zero", "positive",
                                                              "kkt_residual")} for m in rh],
                       **_jacobi_part(cert, counts[0]), "cpu_seconds": time.process_time() - t0})
        say(f"family {j} ({families[j]['side']}): index {counts[0]} at s = {s:.4f} (reduced Hessian "
            f"{counts}, Jacobi {so['morse_index']}), {points[-1]['cpu_seconds']:.0f} s CPU")
    read = {pt["family"]: pt["morse_index"] for pt in points}
    indices = [read[br.get("lands_on", j)] for j, br in enumerate(families)]
    checks = fold_index_changes(families, folds, indices)
    out = [{"name": f"{br['side']} (trace {int(br['trace']) + 1}, points {br['index'][0]}-{br['index'][-1]}"
                    + (f", on family {br['lands_on'] + 1}'s extremals)" if "lands_on" in br else ")"),
            "s": list(br["s"]), "cost": list(br["cost"]), "morse_index": [indices[j]] * len(br["s"]),
            **({"lands_on": br["lands_on"]} if "lands_on" in br else {})}
           for j, br in enumerate(families)]
    return {"families": out, "index_points": points, "folds": checks,
            "cpu_seconds": time.process_time() - t_all}


def branch_second_order(fam, cache, brs, s_at, pair, other, other_results, at_switch=True) -> dict:
    """``pr-obstacle-branches``' ``second_order``: the Morse index along every traced family
    (:func:`family_indices`: read at one point of each by the
    reduced Hessian on two meshes, the Jacobi count beside it, propagated between the folds and
    checked to change by one at each), then the second kind's two extremals at the pair's offset
    ``s_at`` (``other_results``; certified likewise), each as a family over the offsets its sides
    were carried to (``other["switch"]``'s steps, which start at ``s_at``), and ``maxwell``: the
    pair ``pair`` (the switch when ``at_switch``), its cost difference and both indices.
    ``families`` lists the traced ones, then the second kind's."""
    name = "switch" if at_switch else "pair"
    got = family_indices(fam, cache, brs, members={f"{name}_{side}": (side, s_at, pair[side])
                                                       for side in ("left", "right")})
    t0 = time.process_time()
    at = fam.at(s_at)
    second, points = [], []
    for side in ("left", "right"):
        cert = direct_index(at, other_results[side])
        rh = cert["reduced_hessian"]
        counts = [int(m["negative"]) for m in rh]
        if len(set(counts)) != 1 or any(m["zero"] for m in rh):
            raise RuntimeError(f"the second kind's {side} extremal at s = {s_at:.6g}: the reduced "
                               f"Hessian's negative eigenvalues {counts}, zero ones "
                               f"{[m['zero'] for m in rh]}: no index can be read")
        sw = other["switch"]
        second.append({"name": f"second kind, passes {side}", "s": list(sw["steps_s"]),
                       "cost": list(sw[f"steps_cost_{side}"]), "morse_index": [counts[0]] * len(sw["steps_s"])})
        points.append({"family": len(brs) + len(points), "member": f"second kind, {side}", "s": float(s_at),
                       "cost": float(cert["cost"]), "morse_index": counts[0],
                       "reduced_hessian": [{k: m[k] for k in ("intervals", "negative", "zero", "positive",
                                                              "kkt_residual")} for m in rh],
                       **_jacobi_part(cert, counts[0]), "walk": []})
    pts = {p["member"]: p for p in got["index_points"]}
    idx = {side: pts[f"{name}_{side}"]["morse_index"] if f"{name}_{side}" in pts else
           got["families"][place_member(brs, side, s_at, at.cost(pair[side]))[0]]["morse_index"][0]
           for side in ("left", "right")}
    cost = {side: float(at.cost(pair[side])) for side in ("left", "right")}
    maxwell = {"s": float(s_at), "at_switch": bool(at_switch), "cost_left": cost["left"], "cost_right": cost["right"],
               "cost_difference": cost["left"] - cost["right"],
               "morse_index_left": int(idx["left"]), "morse_index_right": int(idx["right"]),
               "two_local_minima": bool(idx["left"] == 0 and idx["right"] == 0)}
    return {"families": got["families"] + second, "index_points": got["index_points"] + points,
            "folds": got["folds"], "maxwell": maxwell,
            "certificates": len(got["index_points"]) + len(points),
            "cpu_seconds": got["cpu_seconds"] + time.process_time() - t0}
