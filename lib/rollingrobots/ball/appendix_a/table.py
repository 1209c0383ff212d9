"""The audit table of Putkaradze & Rogers' Appendix A, as data: which printed formulas are audited,
against which independent reference, and the derived form of those the audit finds wrong.

Data only: the transcriptions are :mod:`rollingrobots.ball.appendix_a.disk` (A.1) and
:mod:`rollingrobots.ball.appendix_a.ball` (A.2), the comparison is
:mod:`rollingrobots.ball.appendix_a.audit`, the chapter's side-by-side display
:mod:`rollingrobots.ball.appendix_a.display`.  What the paper prints, as the text extraction gives
it, is ``data/pr_appendix_a_printed.json`` (copied verbatim from the extraction, which its
``_about`` names); this module is the book's reading of it, so it is Python, next to the code that
reads it: the LaTeX stays in raw strings, and the lists' comments say what is not audited and why.

The keys are the audit's rows (``"eq"`` of ``reproduce pr-appendixA --json``): the paper's number,
and for a formula audited twice (as extracted and as read against its neighbours) the read form as
``"A.15 (read against A.8)"``, ``"A.64 (read)"``.
"""

from __future__ import annotations

__all__ = ["FORMULAS", "FORMULAS_BALL", "REFERENCES_DISK", "REFERENCES_BALL", "DERIVED_LATEX"]

#: The audited formulas of Appendix A.1 in the paper's order.  Row forms such as (A.12), (A.17) are
#: the transposes of the audited column forms (A.13), (A.18).
FORMULAS = ["A.5", "A.6", "A.7", "A.8", "A.9", "A.10", "A.13", "A.14", "A.15", "A.16", "A.18", "A.19", "A.20", "A.21",
            "A.22", "A.23", "A.24", "A.25"]

#: Row forms (A.44), (A.46), (A.49), (A.54), (A.58), (A.60) are the transposes of the audited column
#: forms; (A.35)-(A.37), (A.48), (A.53) restate (3.45)-(3.47) (checked in tests/test_pr_paths.py);
#: (A.41), (A.42) enter through (A.39), (A.40); (A.66) is a definition.
FORMULAS_BALL = ["A.30", "A.32", "A.33", "A.34", "A.38", "A.39", "A.40", "A.45", "A.47", "A.50", "A.51", "A.52",
                 "A.55", "A.56", "A.57", "A.59", "A.61", "A.62", "A.63", "A.64", "A.65", "A.67", "A.68", "A.69",
                 "A.70", "A.71"]

_CD = "central differences of the transcribed parent formula"
_LAMBDA = "generated -lambda'"

#: A.1, the disk: each audited row's reference, in the audit's order.  The state formulas against
#: the SymPy derivation and the geometry, the derivatives against central differences of their
#: parent (rails re-evaluated at theta +- h), the assembled H_x blocks against -lambda' of the
#: generated TPBVP (3.28) at u = pi.
REFERENCES_DISK = {
    "A.5": "SymPy kappa",
    "A.6": "SymPy kappa times the inertia about the contact point",
    "A.7": "inertia about the contact point from the rotated rails",
    "A.8": "SymPy kappa at three mass vectors (linear solve)",
    "A.9": "squared distance from the contact point, rotated rails",
    "A.10": "generated H at u = pi",
    "A.13": _LAMBDA,
    "A.14": _CD,
    "A.15": _CD,
    "A.15 (read against A.8)": _CD,
    "A.16": _CD,
    "A.18": _LAMBDA,
    "A.19": _CD,
    "A.20": _LAMBDA,
    "A.21": _CD,
    "A.22": _CD,
    "A.23": _CD,
    "A.24": _LAMBDA,
    "A.25": _CD,
}

#: A.2, the ball: each audited row's reference, in the audit's order.  Rodrigues' formula (so3.expm_so3,
#: no quaternion code) for the rotations, the quaternion product, the hand-written (2.3) and central
#: differences of it for kappa and its derivatives, the generated H and -lambda' of the TPBVP (3.65).
REFERENCES_BALL = {
    "A.30": "Rodrigues' formula for the same rotation",
    "A.32": "the hand-written (2.3) (dynamics.omega_dot)",
    "A.33": "Rodrigues' rotation, transposed, applied to e3",
    "A.34": "Rodrigues' rotation, transposed, applied to F_e",
    "A.38": "generated H at u = pi",
    "A.39": "quaternion product q Omega# / 2",
    "A.40": "(Lambda Omega x r e3)_12",
    "A.45": _LAMBDA,
    "A.47": _LAMBDA,
    "A.50": "central differences of V_j (3.45)",
    "A.51": "central differences of S (3.46)",
    "A.52": "generated -lambda' (tanh obstacle)",
    "A.55": "central differences of V_j (3.45) with (3.47)",
    "A.56": "central differences of S (3.47)",
    "A.57": "generated -lambda' (ReLU^4 obstacle)",
    "A.59": _LAMBDA,
    "A.61": "generated -lambda' (kappa_q of the reconstructed A.69)",
    "A.62": "central differences of Q Omega (A.39)",
    "A.63": "central differences of Q~ Omega (A.40)",
    "A.64": "central differences of (2.3)",
    "A.64 (read)": "central differences of (2.3)",
    "A.65": "the identity at random vectors",
    "A.67": "central differences of (2.3)",
    "A.68": "central differences of (2.3)",
    "A.69": "central differences of (2.3); formula reconstructed from its last line",
    "A.70": "central differences of (A.33)",
    "A.71": "central differences of (A.34)",
}

#: The derived form of the formulas the audit finds wrong as extracted (errata-pr-a15, errata-pr-a64),
#: written out by hand from their parents ((A.8) and (3.36)); each list is one display line.
DERIVED_LATEX = {
    "A.15 (read against A.8)": [
        r"\frac{\partial K_i}{\partial\theta_i} = (g + r\dot\phi^2)(\zeta'_{i,3}\sin\phi - \zeta'_{i,1}\cos\phi)"
        r" + \zeta'_{i,3}(-2\dot\phi\dot\theta_i\zeta'_{i,3} + \dot\theta_i^2\zeta''_{i,1} + \ddot\theta_i\zeta'_{i,1})",
        r"+ (r\cos\phi + \zeta_{i,3})(-2\dot\phi\dot\theta_i\zeta''_{i,3} + \dot\theta_i^2\zeta'''_{i,1}"
        r" + \ddot\theta_i\zeta''_{i,1})",
        r"- \zeta'_{i,1}(2\dot\phi\dot\theta_i\zeta'_{i,1} + \dot\theta_i^2\zeta''_{i,3} + \ddot\theta_i\zeta'_{i,3})",
        r"- (r\sin\phi + \zeta_{i,1})(2\dot\phi\dot\theta_i\zeta''_{i,1} + \dot\theta_i^2\zeta'''_{i,3}"
        r" + \ddot\theta_i\zeta''_{i,3})",
    ],
    "A.64 (read)": [
        r"\frac{\partial\boldsymbol\kappa}{\partial\theta_j} = \Big[\sum_{i=0}^n m_i\hat{\mathbf s}_i^2"
        r" - \mathbb I\Big]^{-1} m_j\Big[\boldsymbol\zeta_j'\times\{g\boldsymbol\Gamma"
        r" + \boldsymbol\Omega\times(\boldsymbol\Omega\times\boldsymbol\zeta_j + 2\dot\theta_j\boldsymbol\zeta_j')"
        r" + \dot\theta_j^2\boldsymbol\zeta_j'' + \ddot\theta_j\boldsymbol\zeta_j'\}",
        r"+ \mathbf s_j\times\{\boldsymbol\Omega\times(\boldsymbol\Omega\times\boldsymbol\zeta_j'"
        r" + 2\dot\theta_j\boldsymbol\zeta_j'') + \dot\theta_j^2\boldsymbol\zeta_j'''"
        r" + \ddot\theta_j\boldsymbol\zeta_j''\} - 2\,\mathbf{Sym}(\hat{\mathbf s}_j\hat{\boldsymbol\zeta}_j')"
        r"\boldsymbol\kappa\Big]",
    ],
}
