"""Status labels decided in library code: each takes its tolerance from a named constant.

For every label the tests check (a) that the decision flips at the constant (a value just below
and one at or just past it), and (b) that the library's own results read the constant: set to an
extreme, every label of a real audit flips, which a hard-coded threshold would not do.  The
measured errors are also held well away from the constant on both sides, the margin the
constants' comments claim.  These checks share the decision functions with the code they check
(that is the point: the label's rule, not its inputs, is under test).
"""

import numpy as np
import pytest

from rollingrobots.ball.appendix_a import audit as A
from rollingrobots.ball import cost_order as CO
from rollingrobots.ball import results as BR
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.yoke import euler_poincare as EP
from rollingrobots.yoke import results as YR
from rollingrobots.yoke.parameters import sec52_parameters

BELOW = 1 - 1e-9        # a relative step far above rounding, far below any margin


@pytest.mark.parametrize("decide, tol, yes, no", [
    (YR.lagrangian_status, YR.LAGRANGIAN_AGREES_RTOL, "agrees", "differs"),
    (EP.status, EP.AGREES_RTOL, "agrees", "differs"),
    (A.status, A.STATUS_RTOL, "agrees", "typo"),
])
def test_agreement_label_flips_at_its_constant(decide, tol, yes, no):
    assert decide(tol * BELOW) == yes
    assert decide(tol) == no
    assert decide(tol / BELOW) == no
    assert decide(0.0) == yes
    assert decide(np.inf) == no


def test_appendix_a_status_takes_an_explicit_tolerance():
    assert A.status(0.5, tol=1.0) == "agrees"
    assert A.status(0.5, tol=0.5) == "typo"


def test_lagrangian_audit_reads_its_constant(monkeypatch):
    rep = YR.fiori_lagrangian(fast=True)
    err, st = rep.numbers["max_rel_error"], rep.numbers["status"]
    # the margin of the constant's comment: agreeing rows 60x below it, slips far above
    assert max(e for k, e in err.items() if st[k] == "agrees") < YR.LAGRANGIAN_AGREES_RTOL / 20
    assert min(e for k, e in err.items() if st[k] == "differs") > 1e6 * YR.LAGRANGIAN_AGREES_RTOL
    assert {k for k, v in st.items() if v == "differs"} == {"(31) as printed", "(34) as printed",
                                                           "(37) as printed"}
    monkeypatch.setattr(YR, "LAGRANGIAN_AGREES_RTOL", 0.0)
    assert set(YR.fiori_lagrangian(fast=True).numbers["status"].values()) == {"differs"}
    monkeypatch.setattr(YR, "LAGRANGIAN_AGREES_RTOL", np.inf)
    assert set(YR.fiori_lagrangian(fast=True).numbers["status"].values()) == {"agrees"}


def test_euler_poincare_audit_reads_its_constant(monkeypatch):
    p = sec52_parameters({})
    rows = EP.audit(p, np.random.default_rng(5), 3)
    agree = [r["max_rel_error"] for r in rows if r["status"] == "agrees"]
    differ = [r["max_rel_error"] for r in rows if r["status"] == "differs"]
    assert [r["eq"] for r in rows if r["status"] == "differs"] == ["(94)"]
    assert max(agree) < EP.AGREES_RTOL / 100 and min(differ) > 1e6 * EP.AGREES_RTOL
    monkeypatch.setattr(EP, "AGREES_RTOL", 0.0)
    assert {r["status"] for r in EP.audit(p, np.random.default_rng(5), 3)} == {"differs"}


def test_appendix_a_audit_reads_its_constant(monkeypatch):
    disk = BallParameters.from_json("pr_disk_two_rails.json")
    rows = A.audit_disk(disk, n_points=2, seed=1)
    agree = [r["max_rel_error"] for r in rows if r["status"] == "agrees"]
    assert [r["eq"] for r in rows if r["status"] == "typo"] == ["A.15"]
    assert max(agree) < A.STATUS_RTOL / 10
    # the explicit tolerance and the module constant each decide the label
    # at a tolerance equal to the worst agreeing error, that row (and only it) joins (A.15)
    worst = max(agree)
    at_worst = A.audit_disk(disk, n_points=2, seed=1, tol=worst)
    assert sorted(r["eq"] for r in at_worst if r["status"] == "typo") == sorted(
        ["A.15", next(r["eq"] for r in rows if r["max_rel_error"] == worst)])
    monkeypatch.setattr(A, "STATUS_RTOL", 0.0)
    assert {r["status"] for r in A.audit_disk(disk, n_points=2, seed=1)} == {"typo"}


def test_positive_definite_flips_at_its_constant():
    tol = YR.POSITIVE_DEFINITE_RTOL
    assert YR.positive_definite(np.diag([1.0, 0.5, tol * 2]))
    assert not YR.positive_definite(np.diag([1.0, 0.5, tol / 2]))
    assert not YR.positive_definite(np.diag([2.0, 1.0, 0.0]))
    assert not YR.positive_definite(np.diag([1.0, -1e-3]))
    # the symmetric part decides: an antisymmetric part adds nothing to x^T Q x
    assert YR.positive_definite(np.array([[1.0, 5.0], [-5.0, 1.0]]))
    # scale-free: the same form in other units
    assert YR.positive_definite(1e-20 * np.diag([1.0, 0.5, tol * 2]))


def test_lemma1_label_reads_its_constant(monkeypatch):
    assert YR.fiori_lemma1(fast=True).numbers["lemma1_positive_definite_at_all_samples"]
    # the smallest eigenvalue ratio over the samples is 5.4e-3: a constant above it flips the label
    monkeypatch.setattr(YR, "POSITIVE_DEFINITE_RTOL", 1e-2)
    assert not YR.fiori_lemma1(fast=True).numbers["lemma1_positive_definite_at_all_samples"]


def test_lower_local_optimum_orders_costs_beyond_their_accuracy():
    tol = CO.COST_ORDER_RTOL
    assert CO.lower_local_optimum(5.443, 8.096) == "cold start"
    assert CO.lower_local_optimum(10.7, 9.68) == "continuation"
    assert CO.lower_local_optimum(1.0, 1.0) == "tie"
    assert CO.lower_local_optimum(1.0 - tol * BELOW, 1.0) == "tie"
    assert CO.lower_local_optimum(1.0 - 2 * tol, 1.0) == "cold start"
    assert CO.lower_local_optimum(1.0, 1.0 - 2 * tol) == "continuation"


def test_lower_local_optimum_reads_its_constant(monkeypatch):
    monkeypatch.setattr(CO, "COST_ORDER_RTOL", 0.5)
    assert CO.lower_local_optimum(5.443, 8.096) == "tie"


def test_cheapest_start_keeps_the_earlier_within_the_costs_accuracy(monkeypatch):
    tol = CO.COST_ORDER_RTOL
    # the second kind's starts at the branches' switch: right 13.10 / 14.08, left 18.41 / 17.00
    assert CO.cheapest_start([13.10, 14.08]) == 0
    assert CO.cheapest_start([18.41, 17.00]) == 1
    assert CO.cheapest_start([1.0, 1.0 - tol * BELOW]) == 0          # within: the first stays
    assert CO.cheapest_start([1.0, 1.0 - 2 * tol]) == 1
    # each later start is compared with the one kept so far, not with the first
    assert CO.cheapest_start([3.0, 2.0, 2.0 - tol * BELOW, 1.5]) == 3
    assert CO.cheapest_start([2.0]) == 0
    with pytest.raises(ValueError, match="at least one cost"):
        CO.cheapest_start([])
    monkeypatch.setattr(CO, "COST_ORDER_RTOL", 0.5)
    assert CO.cheapest_start([18.41, 17.00]) == 0                    # read at call time


def test_path_claims_flip_at_their_constant(monkeypatch):
    """Fig. 3.2's printed cubic: both end values hold, the velocity at a_e misses (3 per unit time)."""
    claims = BR._path_claims(np.zeros(2), np.ones(2), 0.0, 0.5)
    assert claims == {"z_tilde(a_e) = z_a": True, "z_tilde'(a_e) = 0": False,
                      "z_tilde(b_e) = z_b": True, "z_tilde'(b_e) = 0": True}
    monkeypatch.setattr(BR, "PATH_CLAIM_TOL", 3.0 / BELOW)
    assert all(BR._path_claims(np.zeros(2), np.ones(2), 0.0, 0.5).values())
    monkeypatch.setattr(BR, "PATH_CLAIM_TOL", 3.0 * BELOW)
    assert not BR._path_claims(np.zeros(2), np.ones(2), 0.0, 0.5)["z_tilde'(a_e) = 0"]


def test_distinct_extremals_merge_below_their_constant(monkeypatch):
    """The gait search's count of distinct extremals: costates closer than the constant merge."""
    from rollingrobots.sphero import gait_results as GR

    z = np.array([1.0, 2.0, -3.0, 0.5, 0.0, 4.0, -1.0])
    step = np.zeros(7)
    step[2] = 4.0 * GR.DISTINCT_COSTATE_RTOL          # relative to max |z| = 4
    near = [{"z": z, "cost": 1.0, "source": "cold"},
            {"z": z + step * BELOW, "cost": 1.0 + 1e-12, "source": "cache"}]
    out = GR._distinct(near)
    assert len(out) == 1 and out[0]["source"] == "cold+cache"
    far = [{"z": z, "cost": 1.0, "source": "cold"}, {"z": z + step / BELOW, "cost": 2.0, "source": "cache"}]
    assert [s["source"] for s in GR._distinct(far)] == ["cold", "cache"]
    monkeypatch.setattr(GR, "DISTINCT_COSTATE_RTOL", 0.0)
    assert len(GR._distinct(near)) == 2


def test_side_of_point_on_the_line_within_its_constant(monkeypatch):
    from rollingrobots.ball.obstacle import sides as OS

    tol = OS.ON_LINE_ATOL
    za, zb = (0.0, 0.0), (1.0, 1.0)            # the sweeps' diagonal: the unit normal is (-1, 1)/sqrt 2
    off = lambda t: (0.5 - t / np.sqrt(2), 0.5 + t / np.sqrt(2))   # noqa: E731  distance t, left side
    assert OS.side_of_point((0.55, 0.55), za, zb) == "on the line"
    assert OS.side_of_point(off(tol * 0.5), za, zb) == "on the line"
    assert OS.side_of_point(off(tol * 2), za, zb) == "left"
    assert OS.side_of_point(off(-tol * 2), za, zb) == "right"
    assert OS.side_of_point(off(0.035), za, zb) == "left"
    monkeypatch.setattr(OS, "ON_LINE_ATOL", 0.1)
    assert OS.side_of_point(off(0.035), za, zb) == "on the line"


def test_cheaper_kind_needs_a_margin_beyond_the_cost_accuracy(monkeypatch):
    from rollingrobots.ball.obstacle import cold_start as OC

    tol = CO.COST_ORDER_RTOL
    assert OC.cheaper_kind(16.50, 13.10) == "other kind"      # the right side at the switch pair
    assert OC.cheaper_kind(16.50, 16.99) == "traced"          # the left side
    assert OC.cheaper_kind(1.0, 1.0 - tol * BELOW) == "traced"
    assert OC.cheaper_kind(1.0, 1.0 - 2 * tol) == "other kind"
    monkeypatch.setattr(CO, "COST_ORDER_RTOL", 0.5)
    assert OC.cheaper_kind(16.50, 13.10) == "traced"
