"""NURBS (an exact circle, and the homogeneous B-spline they are), Hermite splines against
scipy.interpolate.CubicHermiteSpline, Catmull-Rom against its Barry–Goldman definition,
and the curve registry's polylines."""

import numpy as np
import pytest
from scipy.interpolate import BSpline, CubicHermiteSpline

from shaderlab import curves
from shaderlab.registry import CURVES

TOL = 1e-12


@pytest.mark.parametrize("radius, center", [(1.0, (0.0, 0.0)), (2.5, (1.0, -3.0)), (1e-3, (10.0, 10.0))])
def test_the_nurbs_circle_is_exact(radius, center):
    control, weights, knots, degree = curves.circle(radius, center)
    t = np.linspace(0, 1, 10001)
    points = curves.nurbs(control, weights, knots, degree, t)
    distance = np.linalg.norm(points - center, axis=1)
    assert np.abs(distance - radius).max() < TOL * max(1.0, radius + np.abs(center).max())
    # quarter by quarter: t = 1/4 is the top, 1/2 the left, 3/4 the bottom
    quarters = curves.nurbs(control, weights, knots, degree, [0.0, 0.25, 0.5, 0.75, 1.0]) - center
    assert np.abs(quarters - radius * np.array([[1, 0], [0, 1], [-1, 0], [0, -1], [1, 0]])).max() < TOL
    # and it goes round once, counter-clockwise: the angle only increases
    angle = np.unwrap(np.arctan2(points[:, 1] - center[1], points[:, 0] - center[0]))
    assert (np.diff(angle) > 0).all() and abs(angle[-1] - angle[0] - 2 * np.pi) < 1e-9


def test_nurbs_is_a_homogeneous_bspline_and_unit_weights_are_a_bspline():
    rng = np.random.default_rng(0)
    p, w = rng.standard_normal((8, 3)), rng.uniform(0.2, 3.0, 8)
    knots = curves.open_uniform_knots(8, 3)
    t = np.linspace(0, 1, 501)
    h = BSpline(knots, np.column_stack([p * w[:, None], w]), 3)(t)
    assert np.abs(curves.nurbs(p, w, knots, 3, t) - h[:, :3] / h[:, 3:]).max() < TOL
    assert np.abs(curves.nurbs(p, np.ones(8), knots, 3, t) - BSpline(knots, p, 3)(t)).max() < TOL
    with pytest.raises(ValueError, match="positive"):
        curves.nurbs(p, -w, knots, 3, t)


def test_hermite_splines_match_scipy():
    rng = np.random.default_rng(1)
    x = np.sort(rng.uniform(0, 4, 10))
    y, m = rng.standard_normal((10, 2)), rng.standard_normal((10, 2))
    t = np.concatenate([x, np.linspace(x[0], x[-1], 700)])
    assert np.abs(curves.hermite_spline(y, m, t, x) - CubicHermiteSpline(x, y, m)(t)).max() < TOL
    s = np.linspace(0, 1, 11)
    one = curves.hermite(y[0], m[0], y[1], m[1], s)
    assert np.abs(one - CubicHermiteSpline([0, 1], y[:2], m[:2])(s)).max() < TOL


@pytest.mark.parametrize("alpha", [0.0, 0.5, 1.0])
def test_catmull_rom_is_its_barry_goldman_definition_through_the_points(alpha):
    rng = np.random.default_rng(2)
    p = rng.standard_normal((7, 2))
    u = curves.catmull_rom_knots(p, alpha)
    assert np.abs(curves.catmull_rom(p, u, alpha) - p).max() < TOL  # through every point
    for i in range(1, len(p) - 2):  # interior segments
        t = np.linspace(u[i], u[i + 1], 64)
        pyramid = curves.barry_goldman(p[i - 1], p[i], p[i + 1], p[i + 2], u[i - 1 : i + 3], t)
        assert np.abs(curves.catmull_rom(p, t, alpha) - pyramid).max() < 1e-11
    if alpha == 0.0:
        m = curves.catmull_rom_tangents(p, u)
        assert np.abs(m[1:-1] - (p[2:] - p[:-2]) / 2).max() < TOL


def test_catmull_rom_is_c1_across_the_points():
    p = np.random.default_rng(3).standard_normal((6, 3))
    u = curves.catmull_rom_knots(p, 0.5)
    h = 1e-7
    for k in range(1, len(p) - 1):
        left = (curves.catmull_rom(p, u[k], 0.5) - curves.catmull_rom(p, u[k] - h, 0.5)) / h
        right = (curves.catmull_rom(p, u[k] + h, 0.5) - curves.catmull_rom(p, u[k], 0.5)) / h
        assert np.abs(left - right).max() < 1e-5


@pytest.mark.parametrize("kind", CURVES.names())
def test_every_curve_kind_samples_to_a_polyline(kind):
    rng = np.random.default_rng(4)
    p = rng.standard_normal((6, 2))
    params = {"nurbs": {"weights": rng.uniform(0.5, 2, 6)}, "hermite": {"tangents": rng.standard_normal((6, 2))}}
    line = curves.polyline(kind, p, samples=33, **params.get(kind, {}))
    assert line.shape == (33, 2) and np.all(np.isfinite(line))
    assert np.abs(line[0] - p[0]).max() < TOL  # each kind starts at its first point (bspline: clamped knots)
    with pytest.raises(ValueError, match="takes"):
        curves.polyline(kind, p, samples=8, colour=1)
    with pytest.raises(ValueError, match="samples"):
        curves.polyline(kind, p, samples=1, **params.get(kind, {}))
