"""Rails of any shape (issue 4 item 1): ellipses, figure-eights, SymPy expressions; their derivatives,
JSON forms and validation, and the dynamics and controlled equations with non-circular rails.

Tolerances: 1e-7 for central differences (h = 1e-5, fourth-order stencil), 1e-10 relative for the
dynamics against the independent Newton-Euler derivation.
"""

import numpy as np
import pytest

from rollingrobots import so3
from rollingrobots.ball import dynamics, newton_euler
from rollingrobots.ball.ball_tpbvp import BallProblem
from rollingrobots.ball.disk_tpbvp import DiskProblem
from rollingrobots.ball.parameters import BallParameters
from rollingrobots.ball.rails import CircularRail, CurveRail, ellipse, figure_eight, rail_from_dict

RAILS = [ellipse([0.1, 0.0, -0.1], 0.6, 0.3, [1, 0, 0], [0, 0, 1]),
         figure_eight([0.0, 0.05, 0.0], 0.5, 0.4, [0, 1, 0], [0, 0, 1]),
         rail_from_dict({"type": "expression", "zeta": ["0.3*cos(theta) + 0.1*cos(2*theta)", "0.3*sin(theta)",
                                                        "0.2*sin(3*theta)"]})]


@pytest.mark.parametrize("rail", RAILS, ids=["ellipse", "figure_eight", "expression"])
def test_derivatives_by_central_differences(rail, rng):
    th = rng.uniform(0, 2 * np.pi, 7)
    h = 1e-3
    for k in range(4):
        fd = (-rail.derivative(th + 2 * h, k) + 8 * rail.derivative(th + h, k) - 8 * rail.derivative(th - h, k)
              + rail.derivative(th - 2 * h, k)) / (12 * h)
        np.testing.assert_allclose(rail.derivative(th, k + 1), fd, atol=1e-9)


def test_figure_eight_is_the_lemniscate_of_its_docstring():
    """zeta = c + a sin(theta) u + b sin(theta) cos(theta) v, written out by hand at the four points
    theta = pi/4 + k pi/2 where its lobes are widest, c + (+-a/sqrt 2) u + (+-b/2) v: the first lobe is
    on the side of +v (mutation testing, issue 10 item 7: the mirror image in v went unseen, since the
    derivative and round-trip tests hold for it as well)."""
    c, u, v = np.array([0.0, 0.05, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    rail = figure_eight(c, 0.5, 0.4, u, v)
    for k, (su, sv) in enumerate([(1, 1), (1, -1), (-1, 1), (-1, -1)]):
        th = np.pi / 4 + k * np.pi / 2
        np.testing.assert_allclose(rail.zeta(th), c + su * 0.5 / np.sqrt(2) * u + sv * 0.4 / 2 * v, atol=1e-15)


@pytest.mark.parametrize("rail", RAILS + [CircularRail(center=[0.05, -0.1, 0.2], radius=0.5, u=[1, 0, 0],
                                                      v=[0, 0.6, 0.8])],
                         ids=["ellipse", "figure_eight", "expression", "circle"])
def test_derivative_with_given_trig_functions_by_central_differences(rail, rng):
    """derivative_with (the form CasADi's symbolic theta uses), given NumPy's cos and sin: order 0 is the
    rail zeta itself, and each order is the central difference of the one below (mutation testing,
    issue 10 item 7: a wrong phase shift of the circle's derivatives went unseen)."""
    th = rng.uniform(0, 2 * np.pi, 7)
    h = 1e-3

    def d(t, k):
        # a constant entry comes back as a scalar
        return np.stack(np.broadcast_arrays(*rail.derivative_with(t, k, np.cos, np.sin)), axis=-1)

    np.testing.assert_allclose(d(th, 0), rail.zeta(th), atol=1e-14)
    for k in range(3):
        fd = (-d(th + 2 * h, k) + 8 * d(th + h, k) - 8 * d(th - h, k) + d(th - 2 * h, k)) / (12 * h)
        np.testing.assert_allclose(d(th, k + 1), fd, atol=1e-9)


@pytest.mark.parametrize("rail", RAILS, ids=["ellipse", "figure_eight", "expression"])
def test_json_round_trip(rail):
    back = rail_from_dict(rail.to_dict())
    assert back == rail
    np.testing.assert_allclose(back.zeta(0.7), rail.zeta(0.7))


def test_rails_are_equal_exactly_when_their_descriptions_are():
    """Equality (used when parameter files are compared and rails are cached) is that of the describing data:
    a round trip is equal, a rail with another semi-axis or of another kind is not, nor is a non-rail."""
    a = ellipse([0, 0, 0], 0.6, 0.3, [1, 0, 0], [0, 1, 0])
    assert a == ellipse([0, 0, 0], 0.6, 0.3, [1, 0, 0], [0, 1, 0]) and hash(a) == hash(rail_from_dict(a.to_dict()))
    assert a != ellipse([0, 0, 0], 0.6, 0.4, [1, 0, 0], [0, 1, 0])
    assert a != figure_eight([0, 0, 0], 0.6, 0.3, [1, 0, 0], [0, 1, 0])
    assert a != "ellipse" and not (a == 0.6)


def test_ellipse_reach_is_its_semi_major_axis_from_the_centre():
    rail = ellipse([0, 0, 0], 0.6, 0.3, [1, 0, 0], [0, 1, 0])
    assert rail.max_distance_from_center() == pytest.approx(0.6, abs=1e-10)


def test_bad_rails_are_rejected():
    with pytest.raises(ValueError, match="semi-axes"):
        ellipse([0, 0, 0], -0.1, 0.3, [1, 0, 0], [0, 1, 0])
    with pytest.raises(ValueError, match="orthonormal"):
        figure_eight([0, 0, 0], 0.2, 0.3, [1, 0, 0], [1, 1, 0])
    # the circle's error names the offending vectors (the book's rule: an error names the value)
    with pytest.raises(ValueError, match=r"u = \[1\.0, 0\.0, 0\.0\], v = \[0\.6, 0\.8, 0\.0\] must be orthonormal"):
        CircularRail(center=(0.0, 0.0, 0.0), radius=0.5, u=(1.0, 0.0, 0.0), v=(0.6, 0.8, 0.0))
    # a circle's radius is refused with its value and the range, as every other setting is
    for radius in (0.0, -0.5, float("nan")):
        with pytest.raises(ValueError, match=rf"rail radius = {radius} is out of range \(valid range: radius > 0\)"):
            CircularRail(center=(0.0, 0.0, 0.0), radius=radius, u=(1.0, 0.0, 0.0), v=(0.0, 1.0, 0.0))
    with pytest.raises(ValueError, match="other than theta"):
        CurveRail(["cos(theta)", "sin(phi)", "0"], description={})
    with pytest.raises(ValueError, match="unknown"):
        rail_from_dict({"type": "spiral"})
    raw = BallParameters.from_json("pr_ball_three_rails.json").to_dict()
    raw["rails"][0] = {"type": "ellipse", "center": [0, 0, 0], "a": 1.2, "b": 0.3, "u": [1, 0, 0], "v": [0, 1, 0]}
    with pytest.raises(ValueError, match="rail 0 reaches 1.2"):
        BallParameters.from_dict(raw)


def _ball_with_curved_rails():
    raw = BallParameters.from_json("pr_ball_three_rails.json").to_dict()
    raw["rails"] = [r.to_dict() for r in RAILS]
    return BallParameters.from_dict(raw)


def test_ball_dynamics_with_curved_rails_match_newton_euler(rng):
    p = _ball_with_curved_rails()
    for _ in range(3):
        L = so3.expm_so3(rng.normal(size=3))
        W, th, thd, thdd = rng.normal(size=3), rng.uniform(0, 6, 3), rng.normal(size=3), rng.normal(size=3)
        a = dynamics.omega_dot(p, L[2], W, th, thd, thdd)
        b = newton_euler.omega_dot_newton_euler(p, L, W, th, thd, thdd, np.zeros(3))
        np.testing.assert_allclose(a, np.asarray(b, float).ravel(), rtol=1e-10, atol=1e-12)


def test_ball_controlled_equations_with_curved_rails(rng):
    """The generated TPBVP takes any rails: Omega' at u = pi is (2.3) with the curved rails."""
    p = _ball_with_curved_rails()
    prob = BallProblem(p, gamma=(1.0, 0.5, 2.0), alpha=1.0)
    q = rng.normal(size=(4, 3))
    q /= np.linalg.norm(q, axis=0)
    y = np.vstack([rng.uniform(0, 6, (3, 3)), rng.normal(size=(3, 3)), q, rng.normal(size=(3, 3)),
                   rng.normal(size=(2, 3)), rng.normal(size=(15, 3))])
    rhs, u = prob.rhs(y), prob.control(y)
    R = so3.quat_to_rot(q.T)
    Wd = dynamics.omega_dot(p, R[:, 2, :], y[10:13].T, y[:3].T, y[3:6].T, u.T)
    np.testing.assert_allclose(rhs[10:13].T, Wd, rtol=1e-10, atol=1e-12)


def test_disk_controlled_equations_with_elliptic_rails(rng):
    raw = BallParameters.from_json("pr_disk_two_rails.json").to_dict()
    raw["rails"] = [ellipse([0.2, 0, 0], 0.5, 0.3, [1, 0, 0], [0, 0, 1]).to_dict(),
                    ellipse([-0.2, 0, 0.1], 0.4, 0.2, [0, 0, 1], [1, 0, 0]).to_dict()]
    p = BallParameters.from_dict(raw)
    prob = DiskProblem(p, gamma=(0.5, 0.5), alpha=1.0)
    y = np.vstack([rng.uniform(0, 6, (2, 4)), rng.normal(size=(2, 4)), rng.uniform(-1, 1, (1, 4)),
                   rng.normal(size=(1, 4)), rng.normal(size=(6, 4))])
    rhs, u = prob.rhs(y), prob.control(y)
    kappa = dynamics.disk_phi_ddot(p, y[4], y[5], y[:2].T, y[2:4].T, u.T)
    np.testing.assert_allclose(rhs[5], kappa, rtol=1e-11, atol=1e-13)
    with pytest.raises(ValueError, match="leaves the body e1-e3 plane"):
        raw["rails"][0] = figure_eight([0, 0, 0], 0.3, 0.3, [1, 0, 0], [0, 1, 0]).to_dict()
        DiskProblem(BallParameters.from_dict(raw), gamma=(1, 1))


def test_circle_derivatives_by_central_differences_and_its_farthest_point_by_sampling():
    # a tilted circle off the body's centre, its centre with components along u and v
    u = np.array([1.0, 2.0, 2.0]) / 3.0
    v = np.array([2.0, 1.0, -2.0]) / 3.0
    rail = CircularRail(center=(0.2, 0.1, 0.15), radius=0.45, u=tuple(u), v=tuple(v))
    th, h = np.linspace(0.0, 2 * np.pi, 9), 1e-3
    for k in (1, 2, 3, 4):
        # d^k zeta by a central difference of d^(k-1) zeta: O(h^2) = 1e-7 relative
        fd = (rail.derivative(th + h, k - 1) - rail.derivative(th - h, k - 1)) / (2 * h)
        np.testing.assert_allclose(rail.derivative(th, k), fd, rtol=0, atol=1e-7)
    grid = np.linspace(0.0, 2 * np.pi, 200001)
    brute = np.max(np.linalg.norm(rail.zeta(grid), axis=-1))
    assert rail.max_distance_from_center() == pytest.approx(brute, abs=1e-9)
    assert brute > np.linalg.norm(rail.center) + 0.3               # the offset matters here
