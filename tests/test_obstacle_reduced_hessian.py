"""The obstacle certificate's direct check, computed fast (lib/rollingrobots/ball/obstacle/second_order.py):
the node-by-node assembly of the transcription's Hessian and Jacobian against CasADi's exact
derivatives of the whole NLP graph, and the null space by eliminating the states against the
dense SVD of ``reduced_hessian.inertia``, on a 20-interval direct solution of Fig. 3.3's
sigmoid problem (a few seconds)."""

import numpy as np
import pytest

from rollingrobots.ball import ball_maneuver as bm
from rollingrobots.ball.obstacle import second_order as bso
from rollingrobots.reduced_hessian import inertia


@pytest.fixture(scope="module")
def transcription():
    man = bm.BallManeuver.from_json(kind="tanh")
    warm = bm.load_warm("tanh")
    assert warm is not None, "the stored warm start is missing: run `make reproduce-slow`"
    res = man.indirect(1.0, warm["t"], warm["y"], warm["nu"])
    res.mu = 1.0
    d = bso.direct_solutions(man, res, intervals=(20,))[0]
    return bso._transcription_hessian_graph(man, d), bso._transcription_sparse(man, d)


def test_node_by_node_assembly_is_the_graphs_exact_derivatives(transcription):
    """H_L, J_g and the least-squares multipliers of the two constructions agree to rounding
    (relative to each one's largest entry: 1e-10, far above the ~1e-13 measured, far below any
    modelling difference, which would be O(1)), and both are KKT points to IPOPT's tolerance."""
    ref, new = transcription
    for key in ("H_L", "J_g"):
        got = new[key].toarray()
        assert got.shape == ref[key].shape
        assert np.max(np.abs(got - ref[key])) <= 1e-10 * np.max(np.abs(ref[key]))
    assert np.max(np.abs(new["multipliers"] - ref["multipliers"])) <= 1e-8 * np.max(np.abs(ref["multipliers"]))
    assert ref["kkt_residual"] < 1e-6 and new["kkt_residual"] < 1e-6


@pytest.mark.parametrize("shift", [0.0, 0.3, 0.7])
def test_elimination_counts_are_the_svd_counts(transcription, shift):
    """_inertia_eliminated (states eliminated through the defects, then QR) against inertia's
    dense SVD basis, on H_L and on H_L shifted by a multiple of the identity chosen to put about
    30 % and 70 % of the reduced eigenvalues below zero (so the negative count is exercised);
    the shift is placed midway between two eigenvalues, so no count sits on the zero tolerance."""
    ref, new = transcription
    H = ref["H_L"]
    J = ref["J_g"]
    _, s, Vt = np.linalg.svd(J)
    Z = Vt[int(np.sum(s > max(J.shape) * np.finfo(float).eps * s[0])):].T
    lam = np.linalg.eigvalsh(Z.T @ H @ Z)
    k = int(shift * lam.size)
    c = 0.0 if shift == 0 else 0.5 * (lam[k - 1] + lam[k])
    Hs = H - c * np.eye(H.shape[0])
    want = inertia(Hs, J)
    got = bso._inertia_eliminated(Hs, new["J_g"], new["state_rows"], new["state_columns"])
    assert got == want
    assert want[0] == k
