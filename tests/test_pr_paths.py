"""Putkaradze & Rogers (3.12)-(3.17), (3.42)-(3.47): desired paths and obstacles."""

import numpy as np
import pytest

from rollingrobots.ball import paths


@pytest.mark.parametrize("a_e, b_e", [(0.0, 2.0), (0.0, 0.5), (1.0, 3.5)])
def test_corrected_cubic_has_the_claimed_end_properties(a_e, b_e):
    t = np.array([a_e, b_e])
    _, zt = paths.desired_path(t, 0.3, 7.0, a_e, b_e)
    np.testing.assert_allclose(zt, [0.3, 7.0], atol=1e-12)
    h = 1e-6
    _, zp = paths.desired_path(t + h, 0.3, 7.0, a_e, b_e)
    _, zm = paths.desired_path(t - h, 0.3, 7.0, a_e, b_e)
    np.testing.assert_allclose((zp - zm) / (2 * h), 0.0, atol=1e-6)


@pytest.mark.parametrize("a_e, b_e", [(0.0, 2.0), (1.0, 3.5), (-0.5, 0.25)])
def test_corrected_cubic_derivative_is_its_derivative(a_e, b_e):
    """The corrected cubic's derivative (derivative=True) against central differences of the cubic, and
    zero at both ends a_e and b_e (mutation testing, issue 10 item 7: with a_e = 0, the only start the
    tests used, a_e b_e = a_e / b_e = 0, so a wrong product term went unseen)."""
    t = np.linspace(a_e - 1.0, b_e + 1.0, 9)
    h = 1e-6
    num = (paths.cubic(t + h, a_e, b_e, printed=False) - paths.cubic(t - h, a_e, b_e, printed=False)) / (2 * h)
    np.testing.assert_allclose(paths.cubic(t, a_e, b_e, printed=False, derivative=True), num, atol=1e-8)
    np.testing.assert_allclose(paths.cubic(np.array([a_e, b_e]), a_e, b_e, printed=False, derivative=True), 0.0,
                               atol=1e-15)


def test_printed_cubic_derivative_is_the_printed_formula():
    t = np.linspace(-1, 3, 9)
    h = 1e-6
    num = (paths.cubic(t + h, 0.0, 2.0, printed=True) - paths.cubic(t - h, 0.0, 2.0, printed=True)) / (2 * h)
    np.testing.assert_allclose(paths.cubic(t, 0.0, 2.0, printed=True, derivative=True), num, atol=1e-8)
    assert paths.cubic(0.0, 0.0, 2.0, printed=True, derivative=True) == pytest.approx(1.0)


def test_desired_path_holds_steady_outside_the_window():
    z, _ = paths.desired_path(np.array([-1.0, 3.0]), np.zeros(2), np.ones(2), 0.0, 2.0)
    np.testing.assert_allclose(z, [[0, 0], [1, 1]], atol=1e-12)


def test_zero_displacement_component_uses_k2_zero():
    z, zt = paths.desired_path(np.linspace(0, 1, 5), np.array([0.0, 2.0]), np.array([1.0, 2.0]), 0.0, 1.0)
    np.testing.assert_allclose(zt[:, 1], 0.0)       # k1 = 0 and then k2 = 0, as the paper prescribes


def test_obstacle_functions():
    c = np.array([0.5, 0.5])
    assert paths.obstacle_potential(c, c, 0.3, 2.0, kind="tanh") == pytest.approx(2.0)
    assert paths.obstacle_potential(c, c, 0.3, 2.0, kind="relu4") == pytest.approx(2.0 * 0.3**4)
    far = c + [1.0, 0.0]
    assert paths.obstacle_potential(far, c, 0.3, 2.0, kind="relu4") == 0.0
    assert paths.obstacle_potential(far, c, 0.3, 2.0, kind="tanh") < 1e-10
    with pytest.raises(ValueError, match="kind = 'cubic'"):
        paths.obstacle_potential(c, c, 0.3, 1.0, kind="cubic")
    with pytest.raises(ValueError, match="eps = 0 is out of range"):
        paths.sigmoid(0.0, 0)
    # a radius that is not positive is refused with its value and the range, as eps is
    for radius in (0.0, -0.3, float("nan")):
        with pytest.raises(ValueError, match=rf"obstacle radius = {radius} is out of range \(valid range: > 0\)"):
            paths.obstacle_potential(c, c, radius, 1.0)
