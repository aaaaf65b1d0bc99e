"""Lines and points on the reference side (reference/primitives.py): the diamond-exit rule
against a brute force of the specification's wording, clipping, the scene model's
primitive fields, the meshes that draw polylines, point clouds and wireframes, and the
pipeline's one draw order."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from shaderlab import conventions, reference, shapes
from shaderlab.reference import primitives, raster
from shaderlab.registry import PRIMITIVES
from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene

NO_FACES = np.zeros((0, 3), int)


# --- The diamond-exit rule, against the specification's words ------------------------------------

EPSILON = Fraction(1, 2**40)  # in subpixels: far below anything the snapped coordinates can resolve


def _brute_force(a, b, i, j) -> bool:
    """GL 4.6 §14.5.1 literally: the segment from A − (ε, ε²) to B − (ε, ε²) intersects the
    open diamond |x − x_c| + |y − y_c| < ½ of pixel (i, j), and the moved B is not in it.
    A segment and a convex polygon meet unless an edge normal of either separates them
    (the diamond's normals (1, ±1), the segment's normal); exact rationals throughout."""
    shift = (EPSILON, EPSILON * EPSILON)
    A = [Fraction(int(v)) - s for v, s in zip(a, shift)]
    B = [Fraction(int(v)) - s for v, s in zip(b, shift)]
    c = (i * conventions.SUBPIXEL, j * conventions.SUBPIXEL)
    radius = conventions.SUBPIXEL // 2
    if abs(B[0] - c[0]) + abs(B[1] - c[1]) < radius:
        return False
    for n in ((1, 1), (1, -1), (-(B[1] - A[1]), B[0] - A[0])):
        pa, pb = n[0] * A[0] + n[1] * A[1], n[0] * B[0] + n[1] * B[1]
        centre, reach = n[0] * c[0] + n[1] * c[1], radius * max(abs(n[0]), abs(n[1]))
        if max(pa, pb) <= centre - reach or min(pa, pb) >= centre + reach:
            return False
    return True


def test_diamond_exit_is_the_specification_to_the_tie():
    """300 short segments, a third with ends on the half-pixel grid (centres, corners,
    edges: ties everywhere), a third on the subpixel grid, a third anywhere: every pixel
    of each one's neighbourhood decided as the literal rule decides it."""
    rng = np.random.default_rng(4)
    size, checked = 24, 0
    for k in range(300):
        a = rng.uniform(4, 20, 2)
        b = a + rng.uniform(-6, 6, 2)
        if k % 3 == 0:
            a, b = np.round(a * 2) / 2, np.round(b * 2) / 2
        elif k % 3 == 1:
            a, b = np.round(a * 256) / 256, np.round(b * 256) / 256
        window = np.array([[[*a, 0.5], [*b, 0.5]]], np.float32)
        f = primitives.rasterize_lines(window, size, size, "diamond_exit", band=0)
        lit = set(zip(f.i.tolist(), f.j.tolist()))
        A, B = raster.snap(window[0, 0, :2]), raster.snap(window[0, 1, :2])
        lo = np.maximum(np.floor(np.minimum(a, b)).astype(int) - 1, 0)
        hi = np.minimum(np.floor(np.maximum(a, b)).astype(int) + 1, size - 1)
        for i in range(lo[0], hi[0] + 1):
            for j in range(lo[1], hi[1] + 1):
                assert ((i, j) in lit) == _brute_force(A, B, i, j), (a.tolist(), b.tolist(), i, j)
                checked += 1
    assert checked > 10_000


def test_near_marks_the_pixels_a_subpixel_could_change():
    """The ambiguity band: moving an end by one subpixel changes only pixels the band marks."""
    rng = np.random.default_rng(8)
    changed = 0
    for _ in range(300):
        a, b = rng.uniform(4, 28, (2, 2))
        window = np.array([[[*a, 0.5], [*b, 0.5]]], np.float32)
        f = primitives.rasterize_lines(window, 32, 32, "diamond_exit", band=conventions.EDGE_AMBIGUITY_SUBPIXELS)
        lit = set(zip(f.i[f.covered].tolist(), f.j[f.covered].tolist()))
        near = set(zip(f.i[f.near_edge].tolist(), f.j[f.near_edge].tolist()))
        moved = window.copy()
        moved[0, 1, :2] += rng.choice([-1, 1], 2) / conventions.SUBPIXEL
        g = primitives.rasterize_lines(moved, 32, 32, "diamond_exit", band=0)
        difference = lit ^ set(zip(g.i.tolist(), g.j.tolist()))
        assert difference <= near
        changed += len(difference)
    assert changed > 0


@pytest.mark.parametrize("rule", ["diamond_exit", "llvmpipe", "bresenham"])
def test_a_line_strip_lights_each_shared_end_once(rule):
    """Segments sharing ends at pixel centres (a strip), any rule: the shared pixel is lit
    by exactly one of the two segments, the one starting there (the end-point rule), so
    blending and counts see a strip as one line; but llvmpipe leaves out the first pixel
    of a y-major segment running downwards, so its strips have a hole there (measured,
    conventions.Profile.line_rasterization). A zero-length segment lights nothing."""
    rng = np.random.default_rng(6)
    ends = np.column_stack([rng.integers(2, 62, (40, 2)) + 0.5, np.full(40, 0.5)]).astype(np.float32)
    window = np.stack([ends[:-1], ends[1:]], axis=1)
    f = primitives.rasterize_lines(window, 64, 64, rule, band=0)
    for k in range(1, len(ends) - 1):
        pixel = tuple(np.floor(ends[k, :2]).astype(int))
        by = [s for s in (k - 1, k) if pixel in set(zip(f.i[f.t == s].tolist(), f.j[f.t == s].tolist()))]
        d = ends[k + 1, :2] - ends[k, :2]
        hole = rule == "llvmpipe" and abs(d[1]) > abs(d[0]) and d[1] < 0
        assert by == ([] if hole else [k]), (k, by)  # the segment that starts there
    same = primitives.rasterize_lines(np.stack([ends[:1], ends[:1]], axis=1), 64, 64, rule, band=0)
    assert len(same) == 0


# --- Clipping --------------------------------------------------------------------------------------


def test_clip_segments_like_mesa():
    """A segment from inside to behind the near plane ends on z = −w; one wholly outside
    a plane is dropped; one inside passes untouched; the clipped end carries weights."""
    inside = [[0.1, 0.1, 0.0, 1.0], [0.3, -0.2, 0.5, 1.0]]
    crossing = [[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -3.0, 1.0]]  # z = −w at t = 1/3
    outside = [[2.0, 0.0, 0.0, 1.0], [3.0, 0.5, 0.0, 1.0]]
    behind = [[0.0, 0.0, 0.5, -1.0], [0.1, 0.1, 0.2, -0.5]]
    c = primitives.clip_segments(np.array([inside, crossing, outside, behind], np.float32))
    assert c.source.tolist() == [0, 1]
    assert np.array_equal(c.segments[0], np.float32(inside)) and not c.made[0].any()
    end = c.segments[1, 1]
    assert end[2] == pytest.approx(-end[3]) and c.made[1].tolist() == [False, True]
    assert c.weights[1, 1] == pytest.approx([2 / 3, 1 / 3], abs=1e-6)
    assert primitives.points_inside(np.array([[0, 0, 0, 1], [0, 0, 1.5, 1], [0, 0, 0, -1]], np.float32)).tolist() == [
        True,
        False,
        False,
    ]


# --- The scene model ---------------------------------------------------------------------------------


def test_primitive_kinds_are_a_registry():
    assert PRIMITIVES.names() == ("triangles", "lines", "points")
    with pytest.raises(ValueError, match="primitive must be one of triangles, lines, points"):
        Mesh(positions=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]], primitive="strips")


def test_a_lines_mesh_draws_its_faces_edges_by_default():
    p, f = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], float), [[0, 1, 2], [1, 3, 2]]
    wire = Mesh(positions=p, faces=f, primitive="lines")
    assert wire.lines.tolist() == [[0, 1], [1, 2], [2, 0], [1, 3], [3, 2]]  # each edge once, in face order
    assert wire.primitive_count == 5 and wire.elements.shape == (5, 2)
    points = Mesh(positions=p, faces=f, primitive="points", point_size=3)
    assert points.primitive_count == 4 and PRIMITIVES["points"].corners(points)[2].tolist() == [2, 2, 2]
    scene = Scene(meshes=(Mesh(positions=p, faces=f), wire, points))
    assert scene.primitive_offsets.tolist() == [0, 2, 7] and scene.primitive_count == 11
    assert scene.triangle_count == 2


@pytest.mark.parametrize(
    "fields, message",
    [
        ({"primitive": "lines", "faces": NO_FACES}, "needs lines="),
        ({"primitive": "lines", "lines": [[0, 3]]}, "out of range"),
        ({"primitive": "lines", "lines": [[1, 1]]}, "joins a vertex to itself"),
        ({"primitive": "lines", "lines": [[0, 1, 2]]}, r"\(E, 2\)"),
        ({"lines": [[0, 1]]}, "only with primitive='lines'"),
        ({"primitive": "points", "point_size": 0}, "point_size"),
        ({"primitive": "points", "point_size": 100}, "point_size"),
        ({"depth_offset": (1.0, float("nan"))}, "depth_offset"),
        ({"shading": "cartoon"}, "shading must be one of"),
    ],
)
def test_bad_primitive_fields_are_refused_by_name(fields, message):
    base = {"positions": [[0, 0, 0], [1, 0, 0], [0, 1, 0]], "faces": [[0, 1, 2]], "name": "m"}
    with pytest.raises(ValueError, match=message):
        Mesh(**{**base, **fields})


def test_flat_shading_refuses_lines_and_points_on_both_sides():
    wire = shapes.polyline([[0, 0], [0.5, 0.5]])
    scene = Scene(meshes=(wire,))
    with pytest.raises(ValueError, match="cannot draw.*shading= one of"):
        reference.render(scene, RenderOptions(width=8, height=8, shading="flat"))
    reference.render(Scene(meshes=(wire.with_(shading="unlit"),)), RenderOptions(width=8, height=8, shading="flat"))


# --- Meshes of lines and points ----------------------------------------------------------------------


def test_polyline_and_polylines():
    closed = shapes.polyline([[0, 0], [1, 0], [1, 1], [1, 1]], closed=True)
    assert closed.lines.tolist() == [[0, 1], [1, 2], [3, 0]] and closed.positions[:, 2].tolist() == [0] * 4
    many = shapes.polylines([np.zeros((1, 2)), [[0, 0], [1, 1], [2, 0]], [[5, 5, 5], [6, 6, 6]]])
    assert many.lines.tolist() == [[1, 2], [2, 3], [4, 5]]
    with pytest.raises(ValueError, match="at least 2 points"):
        shapes.polyline([[0, 0]])
    with pytest.raises(ValueError, match=r"\(N, 2\) or \(N, 3\)"):
        shapes.polyline(np.zeros((4, 5)))


def test_point_cloud_colours_each_point_exactly():
    """Per-point colours through a nearest-sampled palette texture: in the unlit mode each
    point's pixels have its own colour, to the unit (7 points: a 3×3 palette)."""
    points = np.column_stack([np.linspace(-0.8, 0.8, 7), np.zeros(7)])
    colors = np.random.default_rng(1).random((7, 3))
    cloud = shapes.point_cloud(points, colors=colors, size=3)
    frame = reference.render(Scene(meshes=(cloud,)), RenderOptions(width=40, height=40))
    hit = frame.triangle_id >= 0
    assert len(np.unique(frame.triangle_id[hit])) == 7
    assert np.array_equal(frame.color[hit][:, :3], np.rint(colors[frame.triangle_id[hit]] * 255))
    with pytest.raises(ValueError, match=r"colors must be \(7, 3\) or \(7, 4\)"):
        shapes.point_cloud(points, colors=colors[:5])


def test_wireframe_overlay_wins_the_depth_test_on_its_own_surface():
    """Without the polygon offset a coplanar wire loses about half its pixels to the
    surface it lies on; with shapes.wireframe_overlay's, under either profile, the
    wire is seen wherever it is in front."""
    from shaderlab import shapes

    p, f = shapes.icosphere(2)
    sphere = Mesh(positions=p, faces=f, material=Material(color=(0.9, 0.5, 0.2)))
    surface, wire = shapes.wireframe_overlay(sphere, color=(1, 1, 1))
    assert surface.depth_offset == shapes.WIREFRAME_OFFSET and wire.shading == "unlit"
    camera = Camera.look_at(eye=(0, 0, 3), fov_y=40, near=1, far=5)
    lit = (PointLight(position=(2, 2, 3)),)
    for profile in ("exact", "llvmpipe"):
        options = RenderOptions(width=96, height=96, shading="phong", profile=profile)
        alone = reference.render(Scene(meshes=(wire,), camera=camera), options)
        front = alone.triangle_id >= 0
        over = reference.render(Scene(meshes=(surface, wire), lights=lit, camera=camera), options)
        plain = reference.render(Scene(meshes=(sphere, wire), lights=lit, camera=camera), options)
        seen = over.triangle_id >= len(f)
        # the wire alone lights its front and back edges; over the surface, the front ones
        assert seen.sum() > 0.4 * front.sum() and (over.color[seen][:, :3] == 255).all()
        assert (plain.triangle_id >= len(f)).sum() < 0.8 * seen.sum()


def test_polygon_offset_rules():
    """factor·max(|∂z/∂x|, |∂z/∂y|) + units·r: one depth unit per unit exactly, two on
    llvmpipe (measured), and the slope term the plane's."""
    window = np.array([[[10, 10, 0.2], [50, 12, 0.3], [20, 40, 0.25]]], np.float32)
    tris = raster.setup_triangles(window)
    exact = primitives.polygon_offset(tris, np.array([0.0]), np.array([3.0]), "exact")
    assert exact[0] * conventions.DEPTH_MAX == pytest.approx(3.0)
    llvm = primitives.polygon_offset(tris, np.array([0.0]), np.array([3.0]), "llvmpipe")
    assert llvm[0] * conventions.DEPTH_MAX == pytest.approx(6.0, rel=1e-6)
    n = np.cross(window[0, 1] - window[0, 0], window[0, 2] - window[0, 0]).astype(np.float64)
    slope = max(abs(n[0] / n[2]), abs(n[1] / n[2]))
    for rule in ("exact", "llvmpipe"):
        assert primitives.polygon_offset(tris, np.array([2.0]), np.array([0.0]), rule)[0] == pytest.approx(
            2 * slope, rel=1e-5
        )


def test_ids_count_every_kind_in_scene_order():
    """Frame.triangle_id holds scene-wide primitive ids: a mesh's are its offset plus the
    index of its face, segment or point; the z-buffer keeps the one draw order."""
    tri = Mesh(positions=[[-0.9, -0.9, 0.5], [0.9, -0.9, 0.5], [0, 0.9, 0.5]], faces=[[0, 1, 2]])
    line = shapes.polyline([[-0.8, 0.0, 0.0], [0.8, 0.05, 0.0]])
    dots = shapes.point_cloud([[0.0, -0.5, -0.5], [0.5, -0.5, 0.9]], size=5)
    frame = reference.render(Scene(meshes=(tri, line, dots)), RenderOptions(width=64, height=64))
    ids = set(np.unique(frame.triangle_id).tolist())
    assert ids == {-1, 0, 1, 2}  # the second point is behind the triangle (z = 0.9 > 0.5)
