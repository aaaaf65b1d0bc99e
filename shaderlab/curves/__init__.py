"""Curves and surfaces, vectorised over parameter values (numpy only).

    from shaderlab import curves
    points = curves.de_casteljau(control, t)                 # Bézier (also curves.bezier_bernstein)
    points = curves.de_boor(control, knots, 3, t)            # B-spline (also curves.bspline_basis_sum)
    points = curves.nurbs(*curves.circle(radius=2.0), t)     # an exact circle
    line = curves.polyline("catmull_rom", points, samples=200)
    mesh = curves.PatchMesh(patches=curves.teapot_patches(), level=12)

Modules: bezier (de Casteljau, Bernstein, subdivision, degree elevation, derivatives),
bspline (knot vectors, Cox–de Boor, de Boor, knot insertion, derivatives, Bézier
segments, interpolation), nurbs (rational curves, the circle), hermite (Hermite,
Catmull-Rom), surfaces (tensor-product Bézier and B-spline patches, normals) and patches
(bicubic patches tessellated in float32: the twin of the GPU's tessellation shaders).
"""

from __future__ import annotations

import numpy as np

from shaderlab.curves.bezier import (
    bernstein,
    bernstein_basis,
    bezier_bernstein,
    bezier_derivative,
    de_casteljau,
    de_casteljau_triangle,
    derivative_control_points,
    elevate_degree,
    subdivide,
)
from shaderlab.curves.bspline import (
    averaged_knots,
    basis_functions,
    bspline_basis_sum,
    bspline_derivative,
    check_knots,
    chord_parameters,
    de_boor,
    derivative,
    domain,
    find_span,
    insert_knot,
    interpolate,
    not_a_knot_knots,
    open_uniform_knots,
    to_bezier,
    uniform_knots,
)
from shaderlab.curves.hermite import (
    barry_goldman,
    catmull_rom,
    catmull_rom_knots,
    catmull_rom_tangents,
    hermite,
    hermite_basis,
    hermite_spline,
)
from shaderlab.curves.nurbs import circle, nurbs
from shaderlab.curves.patches import PatchMesh, Tessellation, bicubic_patch, example_patch, teapot_patches, tessellate
from shaderlab.curves.surfaces import (
    bezier_surface,
    bezier_surface_derivatives,
    bezier_surface_normals,
    bspline_surface,
    bspline_surface_derivatives,
    bspline_surface_normals,
    to_bezier_patches,
    to_bicubic,
)
from shaderlab.registry import CURVES, CurveKind


def _bspline_knots(control, knots=None, degree=3):
    return open_uniform_knots(len(np.atleast_1d(np.asarray(control))), degree) if knots is None else knots


def _eval_bspline(control, t, knots=None, degree=3):
    return de_boor(control, _bspline_knots(control, knots, degree), degree, t)


def _domain_bspline(control, knots=None, degree=3):
    return domain(_bspline_knots(control, knots, degree), degree)


def _eval_nurbs(control, t, weights, knots=None, degree=3):
    return nurbs(control, weights, _bspline_knots(control, knots, degree), degree, t)


def _domain_nurbs(control, weights=None, knots=None, degree=3):
    return _domain_bspline(control, knots, degree)


def _eval_hermite(control, t, tangents, knots=None):
    return hermite_spline(control, tangents, t, knots)


def _domain_hermite(control, tangents=None, knots=None):
    return (0.0, float(len(control) - 1)) if knots is None else (float(knots[0]), float(knots[-1]))


def _domain_catmull_rom(control, alpha=0.0):
    return 0.0, float(catmull_rom_knots(control, alpha)[-1])


CURVES.register(
    CurveKind(
        "bezier",
        evaluate=de_casteljau,
        domain=lambda control: (0.0, 1.0),
        description="Bézier curve of degree n through n + 1 control points (de Casteljau)",
    )
)
CURVES.register(
    CurveKind(
        "bspline",
        evaluate=_eval_bspline,
        domain=_domain_bspline,
        params=("knots", "degree"),
        description="B-spline (de Boor); knots default to open-uniform, degree to 3",
    )
)
CURVES.register(
    CurveKind(
        "nurbs",
        evaluate=_eval_nurbs,
        domain=_domain_nurbs,
        params=("weights", "knots", "degree"),
        description="rational B-spline with a weight per control point",
    )
)
CURVES.register(
    CurveKind(
        "catmull_rom",
        evaluate=lambda control, t, alpha=0.0: catmull_rom(control, t, alpha),
        domain=_domain_catmull_rom,
        params=("alpha",),
        description="interpolating spline through the points (alpha 0 uniform, 0.5 centripetal)",
    )
)
CURVES.register(
    CurveKind(
        "hermite",
        evaluate=_eval_hermite,
        domain=_domain_hermite,
        params=("tangents", "knots"),
        description="piecewise cubic Hermite through the points with the given tangents",
    )
)


MAX_SAMPLES = 1_000_000
"""The most points polyline samples a curve at."""


def polyline(kind: str, control, samples: int = 64, **params) -> np.ndarray:
    """The curve of kind `kind` (a name in registry.CURVES) sampled at `samples` equally
    spaced parameter values over its domain, ends included: an (samples, d) array of
    vertices, ready to be drawn as a line strip."""
    curve = CURVES[kind]
    unknown = sorted(set(params) - set(curve.params))
    if unknown:
        raise ValueError(f"curve {kind!r} takes {', '.join(curve.params) or 'no parameters'}; got {', '.join(unknown)}")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)) or not 2 <= samples <= MAX_SAMPLES:
        raise ValueError(f"polyline: samples must be an integer in 2..{MAX_SAMPLES:,} (MAX_SAMPLES), got {samples!r}")
    t0, t1 = curve.domain(control, **params)
    return curve.evaluate(control, np.linspace(t0, t1, samples), **params)


__all__ = [name for name in dir() if not name.startswith("_") and name not in ("annotations", "np")]
