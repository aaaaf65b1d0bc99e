"""The fractal references: float32 fused multiply-add against exact arithmetic, escape
times on points whose orbits are known, the ambiguous mask, the float32 breakdown when
zooming, Koch curves (perimeter growth 4/3 per level, end points), L-systems, the
Barnsley fern (count, bounds, determinism) and diamond-square terrain (determinism,
roughness, orientation)."""

from fractions import Fraction

import numpy as np
import pytest

from shaderlab import conventions, fractals
from shaderlab.fractals import FractalView
from shaderlab.reference import fractals as ref_fractals
from shaderlab.registry import FRACTALS, LSYSTEMS

FUSED = conventions.Profile(
    name="fused",
    vertex_transform="correctly_rounded",
    viewport_transform="exact",
    depth_interpolation="barycentric",
    texture_lod="exact",
    filter_weights="float",
    shader_arithmetic="fused",
)


# --- escape time ---------------------------------------------------------------------------------


def test_fma32_is_correctly_rounded():
    rng = np.random.default_rng(0)
    a, b, c = ((rng.standard_normal(3000) * 10.0 ** rng.integers(-3, 4, 3000)).astype(np.float32) for _ in range(3))
    c[:1000] = -(a[:1000].astype(np.float64) * b[:1000]).astype(np.float32)  # near cancellation
    got = ref_fractals.fma32(a, b, c)
    for k in range(0, 3000, 7):
        exact = Fraction(float(a[k])) * Fraction(float(b[k])) + Fraction(float(c[k]))
        candidates = [
            np.float32(got[k]),
            np.nextafter(got[k], np.float32(np.inf)),
            np.nextafter(got[k], np.float32(-np.inf)),
        ]
        errors = [abs(Fraction(float(x)) - exact) for x in candidates]
        assert errors[0] == min(errors), (a[k], b[k], c[k])
    separate = a * b + c
    assert (got != separate).mean() > 0.05  # the two arithmetics do differ


def test_pixel_points_put_the_centre_between_the_middle_pixels():
    view = FractalView(center=(0.25, -0.5), zoom=2.0, width=4, height=2)
    x, y = ref_fractals.pixel_points(view)
    step = np.float32(view.step)
    assert x.dtype == np.float32 and x.shape == (2, 4)
    assert np.array_equal(x[0], np.float32(0.25) + np.array([-1.5, -0.5, 0.5, 1.5], np.float32) * step)
    assert np.array_equal(y[:, 0], np.float32(-0.5) + np.array([-0.5, 0.5], np.float32) * step)


def test_escape_times_of_known_orbits():
    # one pixel each: its point is the centre. c = 0, −2 and i stay bounded (i: 0, i, −1 + i, −i, −1 + i, ...);
    # c = 1 gives 0, 1, 2, 5, 26, 677 > 256
    for c, n in [((0.0, 0.0), 100), ((-2.0, 0.0), 100), ((0.0, 1.0), 100), ((1.0, 0.0), 5)]:
        e = ref_fractals.escape_time(FractalView(center=c, width=1, height=1, iterations=100))
        assert int(e.iterations[0, 0]) == n, c
    # Julia at c = 0 squares: z = 2, 4, 16, 256, 65536: |z_3|² = 256² is R² itself, which does not
    # escape (so the pixel is ambiguous), and z_4 does
    e = ref_fractals.escape_time(FractalView(kind="julia", center=(2.0, 0.0), parameter=(0.0, 0.0), width=1, height=1))
    assert int(e.iterations[0, 0]) == 4 and e.magnitude2[0, 0] == np.float32(2.0**32) and e.ambiguous[0, 0]


def test_an_orbit_exactly_on_the_escape_radius_is_ambiguous():
    on = ref_fractals.escape_time(
        FractalView(kind="julia", center=(256.0, 0.0), parameter=(0.0, 0.0), width=1, height=1)
    )
    assert on.ambiguous[0, 0] and on.iterations[0, 0] == 1  # |z0|² = R² does not escape; z1 does
    off = ref_fractals.escape_time(
        FractalView(kind="julia", center=(255.0, 0.0), parameter=(0.0, 0.0), width=1, height=1)
    )
    assert not off.ambiguous[0, 0]


@pytest.mark.parametrize("kind", FRACTALS.names())
def test_smooth_iteration_lies_between_whole_counts(kind):
    view = FractalView(kind=kind, width=96, height=72, iterations=128)
    e = ref_fractals.escape_time(view)
    escaped = e.iterations < view.iterations
    nu = ref_fractals.smooth_iteration(e.iterations[escaped], e.magnitude2[escaped])
    n = e.iterations[escaped]
    # R = 256 < |z_n| <= R²: log2 log2 |z_n| in (3, 4], so ν in [n − 3, n − 2)
    assert (nu >= n - 3).all() and (nu < n - 2).all()
    image = ref_fractals.render_fractal(view)
    assert image.color.shape == (72, 96, 4) and (image.color[~escaped[::-1], :3] == 0).all()  # black inside


def test_fused_arithmetic_changes_counts_only_where_orbits_are_chaotic():
    view = FractalView(
        center=(-0.743643887037151, 0.131825904205330), zoom=2000.0, width=128, height=96, iterations=400
    )
    separate, fused = ref_fractals.escape_time(view), ref_fractals.escape_time(view.with_(profile=FUSED))
    differ = separate.iterations != fused.iterations
    print(f"\nfused vs separate float32 arithmetic at zoom 2000: {differ.mean():.2%} of pixels count differently")
    assert 0 < differ.mean() < 0.2


def test_float32_runs_out_of_distinct_points_when_zooming():
    """Pixels a step apart get the same float32 point once the step falls below the
    spacing of float32 numbers near the centre (2⁻²⁴ near 0.74: 6e-8)."""
    center = (-0.743643887037151, 0.131825904205330)

    def distinct(zoom, precision):
        x, _ = ref_fractals.pixel_points(
            FractalView(center=center, zoom=zoom, width=64, height=64, precision=precision)
        )
        return len(np.unique(x[0])) / 64

    assert distinct(1e3, "float32") == 1.0
    assert 0.6 < distinct(1e6, "float32") < 0.7  # step 4.1e-8: two pixels in three
    assert distinct(1e7, "float32") < 0.1  # step 4.1e-9: blocks of about 15 pixels
    assert distinct(1e7, "float64") == 1.0 and distinct(1e12, "float64") == 1.0


def test_views_refuse_nonsense_with_the_field_named():
    with pytest.raises(ValueError, match="FractalView.kind"):
        FractalView(kind="sierpinski")
    with pytest.raises(ValueError, match="FractalView.zoom"):
        FractalView(zoom=-1)
    with pytest.raises(ValueError, match="FractalView.center"):
        FractalView(center=(0.0, float("nan")))
    with pytest.raises(ValueError, match="FractalView.precision"):
        FractalView(precision="float16")


# --- Koch, L-systems, the fern -------------------------------------------------------------------


@pytest.mark.parametrize("level", range(0, 7))
def test_koch_snowflake_perimeter_grows_by_four_thirds(level):
    flake = fractals.koch_snowflake(level, size=2.0)
    assert len(flake) == 3 * 4**level + 1 and np.allclose(flake[0], flake[-1], atol=1e-12)
    assert abs(fractals.polyline_length(flake) - 3 * 2.0 * (4 / 3) ** level) < 1e-12 * 4**level
    x, y = flake[:-1, 0], flake[:-1, 1]
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    triangle = np.sqrt(3) / 4 * 2.0**2  # each level adds 3·4^(k−1) triangles of 1/9^k the area
    assert abs(area - triangle * (8 / 5 - 3 / 5 * (4 / 9) ** level)) < 1e-12 * triangle


def test_koch_curve_end_points_and_the_lsystem_agree():
    for level in range(5):
        direct = fractals.koch_curve(level, start=(0.0, 0.0), end=(3.0**level, 0.0))
        assert np.abs(direct[[0, -1]] - [[0, 0], [3**level, 0]]).max() < 1e-9
        (drawn,) = fractals.lsystem("koch_curve", iterations=level)
        assert drawn.shape == direct.shape and np.abs(drawn - direct).max() < 1e-9
    (flake,) = fractals.lsystem("koch_snowflake", iterations=3)
    assert abs(fractals.polyline_length(flake) - 3 * 4**3) < 1e-9 and np.abs(flake[0] - flake[-1]).max() < 1e-9


def test_lsystems_rewrite_and_draw_as_their_rules_say():
    s = LSYSTEMS["dragon"]
    assert fractals.rewrite(s.axiom, s.rules, 2) == "FX+YF++-FX-YF+"
    for n in (4, 8):
        (dragon,) = fractals.lsystem("dragon", iterations=n)
        assert len(dragon) == 2**n + 1
        assert abs(np.linalg.norm(dragon[-1] - dragon[0]) - 2 ** (n / 2)) < 1e-9  # end to end: √2 per level
    plant = fractals.lsystem("plant", iterations=3)
    assert len(plant) > 10 and all(line.shape[1] == 2 and len(line) >= 2 for line in plant)
    assert all(np.abs(line).max() < 200 for line in plant)
    with pytest.raises(ValueError, match="without a matching"):
        fractals.turtle("F]F", 90)
    with pytest.raises(ValueError, match="symbols"):
        fractals.lsystem("plant", iterations=40)


def test_the_fern_is_deterministic_and_in_its_bounds():
    fern = fractals.barnsley_fern(20000, seed=3)
    assert fern.shape == (20000, 2) and np.array_equal(fern, fractals.barnsley_fern(20000, seed=3))
    assert not np.array_equal(fern, fractals.barnsley_fern(20000, seed=4))
    assert fern[:, 0].min() > -2.19 and fern[:, 0].max() < 2.66 and fern[:, 1].min() >= 0 and fern[:, 1].max() < 10.0
    assert fern[:, 1].max() > 9.5 and fern[:, 0].min() < -2.0  # and it reaches them
    assert len(fractals.barnsley_fern(7, seed=0)) == 7
    with pytest.raises(ValueError, match="count"):
        fractals.barnsley_fern(0)


# --- terrain -------------------------------------------------------------------------------------


def test_diamond_square_is_seeded_and_rougher_with_lower_roughness():
    a = fractals.diamond_square(5, roughness=0.8, seed=1)
    assert a.shape == (33, 33) and np.array_equal(a, fractals.diamond_square(5, roughness=0.8, seed=1))
    assert not np.array_equal(a, fractals.diamond_square(5, roughness=0.8, seed=2))

    def bumpiness(h):
        return np.abs(h[1:-1, 1:-1] * 4 - h[:-2, 1:-1] - h[2:, 1:-1] - h[1:-1, :-2] - h[1:-1, 2:]).mean() / np.ptp(h)

    assert bumpiness(fractals.diamond_square(6, 0.2, seed=5)) > 2 * bumpiness(fractals.diamond_square(6, 1.2, seed=5))
    profile = fractals.midpoint_displacement(6, seed=2)
    assert profile.shape == (65,) and profile[0] == profile[-1] == 0


def test_terrain_mesh_faces_up():
    positions, faces = fractals.terrain(levels=4, seed=0, size=2.0, height=0.5)
    assert positions.shape == (17 * 17, 3) and faces.shape == (2 * 16 * 16, 3)
    assert np.isclose(np.abs(positions[:, 1]).max(), 0.5)
    a, b, c = (positions[faces[:, k]] for k in range(3))
    assert (np.cross(b - a, c - a)[:, 1] > 0).all()
