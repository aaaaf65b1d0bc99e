"""B-splines: de Boor and the Cox–de Boor basis sum agree with scipy.interpolate.BSpline
to 1e-12 on uniform, open-uniform and arbitrary knots (repeated ones included); knot
insertion, derivatives and the split into Bézier segments keep the curve; interpolation
matches make_interp_spline to 1e-12."""

import numpy as np
import pytest
from scipy.interpolate import BSpline, insert, make_interp_spline

from shaderlab import curves

TOL = 1e-12


def knot_vectors(count, degree, rng):
    arbitrary = np.sort(rng.uniform(0, 3, count + degree + 1))
    arbitrary[degree + 2] = arbitrary[degree + 1]  # a double interior knot
    return {
        "uniform": curves.uniform_knots(count, degree),
        "open_uniform": curves.open_uniform_knots(count, degree),
        "arbitrary": arbitrary,
    }


def parameters(knots, degree, rng, n=400):
    lo, hi = curves.domain(knots, degree)
    inner = knots[(knots > lo) & (knots < hi)]
    return np.concatenate([[lo, hi], inner, rng.uniform(lo, hi, n)])


@pytest.mark.parametrize("degree", [1, 2, 3, 5])
@pytest.mark.parametrize("kind", ["uniform", "open_uniform", "arbitrary"])
def test_de_boor_and_basis_sum_agree_with_scipy(kind, degree):
    rng = np.random.default_rng(degree)
    p = rng.standard_normal((9, 3))
    knots = knot_vectors(len(p), degree, rng)[kind]
    t = parameters(knots, degree, rng)
    reference = BSpline(knots, p, degree)(t)
    assert np.abs(curves.de_boor(p, knots, degree, t) - reference).max() < TOL
    assert np.abs(curves.bspline_basis_sum(p, knots, degree, t) - reference).max() < TOL
    basis = curves.basis_functions(knots, degree, t)
    assert (basis >= -TOL).all() and np.abs(basis.sum(axis=1) - 1).max() < TOL  # a partition of unity


def test_open_uniform_curves_start_and_end_at_their_end_points():
    p = np.random.default_rng(5).standard_normal((7, 2))
    knots = curves.open_uniform_knots(7, 3)
    ends = curves.de_boor(p, knots, 3, [0.0, 1.0])
    assert np.abs(ends - p[[0, -1]]).max() < TOL


def test_moving_one_control_point_changes_only_its_support():
    p = np.random.default_rng(6).standard_normal((10, 2))
    knots = curves.uniform_knots(10, 3)
    t = np.linspace(*curves.domain(knots, 3), 1001)
    q = p.copy()
    q[4] += (1.0, -2.0)
    changed = np.abs(curves.de_boor(q, knots, 3, t) - curves.de_boor(p, knots, 3, t)).max(axis=1) > 0
    support = (t > knots[4]) & (t < knots[4 + 3 + 1])
    assert changed[~support].sum() == 0 and changed[support].all()


@pytest.mark.parametrize("kind", ["uniform", "open_uniform", "arbitrary"])
def test_knot_insertion_keeps_the_curve_and_matches_scipy(kind):
    rng = np.random.default_rng(7)
    p = rng.standard_normal((8, 2))
    knots = knot_vectors(8, 3, rng)[kind]
    lo, hi = curves.domain(knots, 3)
    t = parameters(knots, 3, rng)
    where = lo + 0.37 * (hi - lo)
    q, k2 = curves.insert_knot(p, knots, 3, where, times=2)
    assert len(q) == len(p) + 2 and len(k2) == len(knots) + 2
    assert np.abs(curves.de_boor(q, k2, 3, t) - curves.de_boor(p, knots, 3, t)).max() < TOL
    scipy_t, scipy_c, _ = insert(where, (knots, p.T, 3), m=2)
    assert np.abs(scipy_t - k2).max() == 0
    assert np.abs(np.asarray(scipy_c).T[: len(q)] - q).max() < TOL


def test_knot_insertion_refuses_a_knot_it_cannot_hold():
    knots = curves.open_uniform_knots(6, 3)
    p = np.zeros((6, 2))
    q, k = curves.insert_knot(p, knots, 3, 0.5, times=2)
    q, k = curves.insert_knot(q, k, 3, 0.5)  # multiplicity 3 = the degree: still continuous
    with pytest.raises(ValueError, match="multiplicity 3"):
        curves.insert_knot(q, k, 3, 0.5)
    with pytest.raises(ValueError, match="outside the domain"):
        curves.insert_knot(p, knots, 3, 1.5)


@pytest.mark.parametrize("order", [1, 2])
def test_derivatives_match_scipy(order):
    rng = np.random.default_rng(8)
    p = rng.standard_normal((9, 3))
    knots = knot_vectors(9, 4, rng)["arbitrary"]
    t = parameters(knots, 4, rng)
    reference = BSpline(knots, p, 4).derivative(order)(t)
    assert np.abs(curves.bspline_derivative(p, knots, 4, t, order) - reference).max() < 1e-9 * np.abs(reference).max()


@pytest.mark.parametrize("kind", ["uniform", "open_uniform", "arbitrary"])
def test_bezier_segments_are_the_polynomial_pieces(kind):
    rng = np.random.default_rng(9)
    p = rng.standard_normal((8, 2))
    knots = knot_vectors(8, 3, rng)[kind]
    segments = curves.to_bezier(p, knots, 3)
    breaks = np.unique(knots[(knots >= curves.domain(knots, 3)[0]) & (knots <= curves.domain(knots, 3)[1])])
    assert segments.shape == (len(breaks) - 1, 4, 2)
    s = np.linspace(0, 1, 50)
    for k, segment in enumerate(segments):
        t = breaks[k] + s * (breaks[k + 1] - breaks[k])
        assert np.abs(curves.de_casteljau(segment, s) - curves.de_boor(p, knots, 3, t)).max() < 1e-11


def test_interpolation_matches_make_interp_spline():
    rng = np.random.default_rng(10)
    x = np.sort(rng.uniform(0, 5, 14))
    y = rng.standard_normal((14, 3))
    xx = np.linspace(x[0], x[-1], 700)
    control, knots = curves.interpolate(y, 3, x, knots="not-a-knot")
    scipy_spline = make_interp_spline(x, y, k=3)
    assert np.array_equal(knots, scipy_spline.t)
    assert np.abs(curves.de_boor(control, knots, 3, xx) - scipy_spline(xx)).max() < TOL
    for degree in (2, 3, 5):
        control, knots = curves.interpolate(y, degree, x)  # knots by averaging (Piegl and Tiller)
        assert np.abs(curves.de_boor(control, knots, degree, x) - y).max() < 1e-12  # through the points
        scipy_spline = make_interp_spline(x, y, k=degree, t=knots)
        assert np.abs(curves.de_boor(control, knots, degree, xx) - scipy_spline(xx)).max() < TOL


def test_bad_knots_and_parameters_are_refused():
    p = np.zeros((5, 2))
    with pytest.raises(ValueError, match="need 9 knots"):
        curves.de_boor(p, [0, 1, 2], 3, 0.5)
    with pytest.raises(ValueError, match="non-decreasing"):
        curves.de_boor(p, [0, 0, 0, 0, 1, 0.5, 1, 1, 1], 3, 0.5)
    with pytest.raises(ValueError, match="outside the B-spline's domain"):
        curves.de_boor(p, curves.open_uniform_knots(5, 3), 3, 1.01)
    with pytest.raises(ValueError, match="at least 4, got 3"):
        curves.de_boor(p[:3], [0] * 7, 3, 0.5)
