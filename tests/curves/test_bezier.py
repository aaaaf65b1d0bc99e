"""Bézier curves: de Casteljau and the Bernstein sum agree with each other and with
scipy.interpolate.BPoly to 1e-12; subdivision, degree elevation and derivatives keep the
curve; endpoint interpolation and the convex hull hold."""

import numpy as np
import pytest
from scipy.interpolate import BPoly
from scipy.spatial import Delaunay

from shaderlab import curves

TOL = 1e-12


def random_curve(rng, degree, dim=3):
    return rng.standard_normal((degree + 1, dim))


@pytest.mark.parametrize("degree", [1, 2, 3, 5, 8])
def test_de_casteljau_bernstein_and_scipy_agree(degree):
    rng = np.random.default_rng(degree)
    p = random_curve(rng, degree)
    t = np.concatenate([[0.0, 1.0], rng.uniform(0, 1, 500)])
    reference = BPoly(p[:, None, :], [0.0, 1.0])(t)
    casteljau, bernstein = curves.de_casteljau(p, t), curves.bezier_bernstein(p, t)
    assert np.abs(casteljau - reference).max() < TOL
    assert np.abs(bernstein - reference).max() < TOL
    assert np.array_equal(casteljau[0], p[0]) and np.array_equal(casteljau[1], p[-1])  # endpoints, exactly


def test_vectorised_over_any_shape_of_parameters():
    p = random_curve(np.random.default_rng(0), 3, dim=2)
    t = np.linspace(0, 1, 12).reshape(3, 4)
    out = curves.de_casteljau(p, t)
    assert out.shape == (3, 4, 2)
    assert np.allclose(out[1, 2], curves.de_casteljau(p, t[1, 2]), atol=0)
    assert curves.de_casteljau(p, 0.5).shape == (2,)


def test_the_curve_stays_in_the_convex_hull_of_its_control_points():
    rng = np.random.default_rng(1)
    for _ in range(20):
        p = rng.uniform(-1, 1, (6, 2))
        hull = Delaunay(p)
        inside = hull.find_simplex(curves.de_casteljau(p, np.linspace(0, 1, 400)), tol=1e-12) >= 0
        assert inside.all()
    weights = curves.bernstein_basis(6, np.linspace(0, 1, 101))
    assert (weights >= 0).all() and np.abs(weights.sum(axis=1) - 1).max() < TOL


@pytest.mark.parametrize("split", [0.5, 0.2, 0.9])
def test_subdivision_gives_the_two_halves(split):
    p = random_curve(np.random.default_rng(2), 4)
    left, right = curves.subdivide(p, split)
    s = np.linspace(0, 1, 200)
    assert np.abs(curves.de_casteljau(left, s) - curves.de_casteljau(p, split * s)).max() < TOL
    assert np.abs(curves.de_casteljau(right, s) - curves.de_casteljau(p, split + (1 - split) * s)).max() < TOL
    assert np.array_equal(left[-1], right[0])


def test_degree_elevation_keeps_the_curve():
    p = random_curve(np.random.default_rng(3), 3)
    t = np.linspace(0, 1, 300)
    for times in (1, 2, 5):
        q = curves.elevate_degree(p, times)
        assert len(q) == len(p) + times
        assert np.abs(curves.de_casteljau(q, t) - curves.de_casteljau(p, t)).max() < TOL
        assert np.array_equal(q[0], p[0]) and np.array_equal(q[-1], p[-1])
    # a line elevated is still the same line, its control points evenly spaced
    line = curves.elevate_degree([[0.0, 0.0], [3.0, 6.0]], 2)
    assert np.allclose(line, [[0, 0], [1, 2], [2, 4], [3, 6]], atol=TOL)


@pytest.mark.parametrize("order", [1, 2, 3])
def test_derivatives_match_scipy(order):
    p = random_curve(np.random.default_rng(4), 5)
    t = np.linspace(0, 1, 257)
    reference = BPoly(p[:, None, :], [0.0, 1.0]).derivative(order)(t)
    assert np.abs(curves.bezier_derivative(p, t, order) - reference).max() < 1e-10 * 10**order
    assert np.allclose(curves.bezier_derivative(p, 0.0), 5 * (p[1] - p[0]), atol=TOL)  # end tangents


def test_bad_input_is_refused_with_a_reason():
    with pytest.raises(ValueError, match="finite"):
        curves.de_casteljau([[0, 0], [np.nan, 1]], 0.5)
    with pytest.raises(ValueError, match="shape"):
        curves.de_casteljau(np.zeros((2, 2, 2)), 0.5)
    with pytest.raises(ValueError, match="t must be finite"):
        curves.de_casteljau([[0, 0], [1, 1]], [0.1, np.inf])
