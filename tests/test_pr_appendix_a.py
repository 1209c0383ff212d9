"""Putkaradze & Rogers Appendix A.1 (seed 000): the printed hand formulas for the disk's H_x.

Tolerance 1e-6 relative for comparisons against central differences (h = 1e-6 resolves ~1e-9);
the assembled H_x blocks against the generated TPBVP are held to 1e-12.
"""

import numpy as np
import pytest

from rollingrobots.ball.appendix_a import audit as AU, display as AD, table as AT
from rollingrobots.ball.appendix_a import disk as A1       # A.1: the disk's formulas
from rollingrobots.ball.parameters import BallParameters

DISK = BallParameters.from_json("pr_disk_two_rails.json")


@pytest.fixture(scope="module")
def audit():
    return {row["eq"]: row for row in AU.audit_disk(DISK, n_points=8, seed=3)}


def test_every_formula_is_audited(audit):
    assert set(AT.FORMULAS) | {"A.15 (read against A.8)"} == set(audit)


@pytest.mark.parametrize("eq", ["A.10", "A.13", "A.18", "A.20", "A.24", "A.5", "A.6", "A.7", "A.8", "A.9"])
def test_hand_formulas_equal_the_derivation(audit, eq):
    """(A.5)-(A.9) and the assembled H_x blocks: rounding-level agreement with SymPy / generated code."""
    assert audit[eq]["max_rel_error"] < 1e-12


@pytest.mark.parametrize("eq", ["A.14", "A.15 (read against A.8)", "A.16", "A.19", "A.21", "A.22", "A.23", "A.25"])
def test_derivative_formulas_by_central_differences(audit, eq):
    assert audit[eq]["max_rel_error"] < 1e-6
    assert audit[eq]["status"] == "agrees"


def test_A15_as_extracted_is_wrong(audit):
    """errata-pr-a15: the extracted primes give an O(1) error; the check can fail, and does here."""
    assert audit["A.15"]["status"] == "typo"
    assert audit["A.15"]["max_rel_error"] > 1e-2


def test_A15_read_form_is_the_theta_derivative_of_A8(rng):
    """A second, separate check: d/dtheta of (A.8) along a rail, at one state, by a 5-point stencil."""
    s = A1.DiskState(DISK, rng.uniform(0, 6, 2), rng.normal(size=2), 0.4, -0.3, rng.normal(size=2))
    h = 1e-3
    for i in range(2):
        def K_at(dt):
            th = s.theta.copy()
            th[i] += dt
            return A1.K(s.moved(theta=th))[i + 1]
        fd = (-K_at(2 * h) + 8 * K_at(h) - 8 * K_at(-h) + K_at(-2 * h)) / (12 * h)
        assert A1.K_theta_read(s)[i + 1] == pytest.approx(fd, rel=1e-9)


def test_audit_rejects_other_n():
    with pytest.raises(ValueError, match="n = 3"):
        AU.audit_disk(BallParameters.from_json("pr_ball_three_rails.json"))


@pytest.fixture(scope="module")
def audit_ball():
    return {row["eq"]: row for row in AU.audit_ball(BallParameters.from_json("pr_ball_three_rails.json"), n_points=4,
                                                   seed=5)}


def test_every_ball_formula_is_audited(audit_ball):
    assert set(AT.FORMULAS_BALL) | {"A.64 (read)"} == set(audit_ball)


@pytest.mark.parametrize("eq", ["A.30", "A.32", "A.33", "A.34", "A.38", "A.39", "A.40", "A.45", "A.47", "A.52",
                                "A.57", "A.59", "A.61", "A.65"])
def test_ball_formulas_equal_independent_references(audit_ball, eq):
    """Rotation, quaternion product, (2.3) and the generated H_x: rounding-level agreement."""
    assert audit_ball[eq]["max_rel_error"] < 1e-12


@pytest.mark.parametrize("eq", ["A.50", "A.51", "A.55", "A.56", "A.62", "A.63", "A.64 (read)", "A.67", "A.68",
                                "A.69", "A.70", "A.71"])
def test_ball_derivative_formulas_by_central_differences(audit_ball, eq):
    assert audit_ball[eq]["max_rel_error"] < 1e-6


def test_A64_as_extracted_is_wrong(audit_ball):
    assert audit_ball["A.64"]["status"] == "typo" and audit_ball["A.64"]["max_rel_error"] > 1e-2


def test_every_audited_formula_has_its_printed_latex_and_the_wrong_ones_a_derived_form():
    """The chapter's side-by-side display: each audited row finds its printed LaTeX (copied from
    the extraction, data/pr_appendix_a_printed.json) and each formula the audit finds wrong as
    extracted has a derived form read against its neighbours."""
    from rollingrobots.paths import load_json

    printed = load_json("pr_appendix_a_printed.json")
    rows = [{"eq": eq, "max_rel_error": 0.0, "status": "agrees", "reference": "ref"}
            for eq in AT.FORMULAS + AT.FORMULAS_BALL]
    for r in rows:
        assert printed.get(r["eq"]), f"no printed LaTeX for ({r['eq']})"
    assert {"A.15 (read against A.8)", "A.64 (read)"} <= set(AT.DERIVED_LATEX)
    md = AD.side_by_side_markdown(rows)
    assert md.count(r"\tag{") == len({r["eq"] for r in rows})
    assert AD._break_latex("a + " * 40 + "b", width=20)[1:]      # long lines are broken
