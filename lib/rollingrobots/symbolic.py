"""Symbolic helpers shared by all derivations (SymPy only; never imported by generated code).

* :func:`hat` / :func:`vee` -- the hat map (Ohsawa (2)) on SymPy matrices;
* :func:`so3_structure_constants` -- C^a_{bc} of so(3) in the basis hat(e_a);
* :func:`poisson_bracket` -- the canonical bracket {F, G} on T*Q;
* :func:`cartan_curvature` -- the local curvature of a principal connection by the
  Cartan structure equation, B^a = dA_2^a/dphi_1 - dA_1^a/dphi_2 + C^a_{bc} A_1^b A_2^c
  (Ohsawa Sec. 4.1; the plus sign is the one for a right action).

Examples
--------
>>> import sympy as sp
>>> x, y = sp.symbols("x y")
>>> poisson_bracket(x, y, [x], [y])
1
>>> C = so3_structure_constants()
>>> C[0][1][2], C[0][2][1]
(1, -1)
"""

from __future__ import annotations

from collections.abc import Sequence

import sympy as sp

__all__ = [
    "hat",
    "vee",
    "so3_structure_constants",
    "lie_bracket_from_structure",
    "poisson_bracket",
    "cartan_curvature",
    "is_zero",
]


def hat(a) -> sp.Matrix:
    """Symbolic hat map: ``hat(a) * b == a.cross(b)``.

    >>> import sympy as sp
    >>> a = sp.Matrix(sp.symbols("a1:4")); b = sp.Matrix(sp.symbols("b1:4"))
    >>> sp.simplify(hat(a) * b - a.cross(b))
    Matrix([
    [0],
    [0],
    [0]])
    """
    a = sp.Matrix(a)
    if a.shape != (3, 1):
        raise ValueError(f"hat needs a 3-vector, got shape {a.shape}")
    return sp.Matrix([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])


def vee(A) -> sp.Matrix:
    """Inverse of :func:`hat`; raises if ``A`` is not (symbolically) skew-symmetric.

    >>> import sympy as sp
    >>> vee(hat(sp.Matrix([1, 2, 3]))).T
    Matrix([[1, 2, 3]])
    """
    A = sp.Matrix(A)
    if A.shape != (3, 3):
        raise ValueError(f"vee needs a 3x3 matrix, got shape {A.shape}")
    if not is_zero(A + A.T):
        raise ValueError("vee: matrix is not skew-symmetric")
    return sp.Matrix([A[2, 1], A[0, 2], A[1, 0]])


def so3_structure_constants() -> list[list[list[int]]]:
    """C[a][b][c] with [hat(e_b), hat(e_c)] = C^a_{bc} hat(e_a); it equals the Levi-Civita symbol.

    Computed from matrix commutators (not typed in), so the test that it equals
    epsilon_{abc} is a real check of the hat-map convention.
    """
    E = [hat(sp.Matrix([int(i == k) for i in range(3)])) for k in range(3)]
    C = [[[0] * 3 for _ in range(3)] for _ in range(3)]
    for b in range(3):
        for c in range(3):
            comm = vee(E[b] * E[c] - E[c] * E[b])
            for a in range(3):
                C[a][b][c] = int(comm[a])
    return C


def lie_bracket_from_structure(X: Sequence, Y: Sequence, C) -> sp.Matrix:
    """Components of [X, Y] = C^a_{bc} X^b Y^c for a Lie algebra with structure constants C."""
    n = len(C)
    return sp.Matrix([sum(C[a][b][c] * X[b] * Y[c] for b in range(n) for c in range(n)) for a in range(n)])


def poisson_bracket(F, G, q: Sequence, p: Sequence):
    """Canonical Poisson bracket {F, G} = sum_i dF/dq_i dG/dp_i - dF/dp_i dG/dq_i.

    >>> import sympy as sp
    >>> q1, p1 = sp.symbols("q1 p1")
    >>> sp.expand(poisson_bracket(q1**2, p1**2, [q1], [p1]))
    4*p1*q1
    """
    if len(q) != len(p):
        raise ValueError(f"q and p must have equal length, got {len(q)} and {len(p)}")
    return sum(sp.diff(F, qi) * sp.diff(G, pi) - sp.diff(F, pi) * sp.diff(G, qi) for qi, pi in zip(q, p))


def cartan_curvature(A1: Sequence, A2: Sequence, phi1, phi2, C=None) -> sp.Matrix:
    """Local curvature B(phi) of A = A_i(phi) dphi_i by the Cartan structure equation.

    ``B^a = dA_2^a/dphi_1 - dA_1^a/dphi_2 + C^a_{bc} A_1^b A_2^c`` (Ohsawa Sec. 4.1, the
    sign for a right action).  ``C=None`` means an abelian algebra (C = 0), e.g. R^2.

    >>> import sympy as sp
    >>> f1, f2 = sp.symbols("phi1 phi2")
    >>> cartan_curvature([0, 0], [f1, 0], f1, f2).T       # abelian: B = dA
    Matrix([[1, 0]])
    """
    A1 = sp.Matrix(A1)
    A2 = sp.Matrix(A2)
    if A1.shape != A2.shape:
        raise ValueError(f"A1 and A2 must have the same shape, got {A1.shape} and {A2.shape}")
    B = A2.diff(phi1) - A1.diff(phi2)
    if C is not None:
        if len(C) != A1.rows:
            raise ValueError(f"structure constants are for dim {len(C)}, connection has dim {A1.rows}")
        B = B + lie_bracket_from_structure(A1, A2, C)
    return B


def is_zero(expr) -> bool:
    """True if ``expr`` (scalar or matrix) simplifies to zero, entry by entry.

    Used only on small expressions (constraint residuals, brackets), never on whole
    Hamiltonians; those are checked numerically instead.
    """
    if isinstance(expr, sp.MatrixBase):
        return all(sp.simplify(e) == 0 for e in expr)
    return sp.simplify(expr) == 0
