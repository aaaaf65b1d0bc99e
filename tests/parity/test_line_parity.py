"""Lines and points, GPU against the reference, stage by stage: the pixels each primitive
lights (its id) first, then the depth it stores, then colour. On llvmpipe and softpipe,
under the driver's own profile (conventions.Profile .line_rasterization,
.point_rasterization, .polygon_offset), the reference is expected to be exact at every
pixel, ambiguous ones included (measured: so on both, but for the two softpipe pixels in
test_points_of_each_size); a driver without a profile of its own is held to no difference
outside the ambiguous mask."""

from __future__ import annotations

import numpy as np
import pytest

from shaderlab import conventions, reference, shapes
from shaderlab.comparison import color_bound
from shaderlab.data import BUNNY
from shaderlab.geometry import sample_points
from shaderlab.reference import clip, lines, primitives
from shaderlab.registry import PRIMITIVES
from shaderlab.scene import Camera, Material, Mesh, PointLight, RenderOptions, Scene

from ..conftest import ARTIFACTS, assert_parity
from .random_segments import SHARES, SIZE, families

NO_FACES = np.zeros((0, 3), int)


@pytest.fixture(scope="module")
def options(renderer):
    return RenderOptions(width=SIZE, height=SIZE, profile=renderer.profile)


def modelled(renderer) -> bool:
    """The driver has a profile of its own, which models its line, point and offset rules."""
    return bool(renderer.profile.matches)


POINTS_INSIDE_AMBIGUOUS = {("softpipe", 1): 2}
"""Point pixels that differ inside the ambiguous mask, measured per (driver profile, size):
softpipe's squares are two of its triangles, and a pixel centre exactly on their edge goes
either way."""


def segment(positions) -> Mesh:
    return Mesh(positions=positions, faces=NO_FACES, primitive="lines", lines=[[0, 1]], name="segment")


def test_random_segments_light_the_same_pixels_and_store_the_same_depth(renderer, options):
    """2,000 segments, each alone in a frame (families in random_segments.py: every
    octant, ties, sub-pixel, outside the viewport, across the near plane): ids equal at
    every pixel outside the reference's ambiguous mask, depth equal where both drew; on
    llvmpipe, with its profile, both at every pixel, ambiguous ones included
    (measured: 0 differing pixels, 0 depth units)."""
    exact = modelled(renderer)
    stats, failures = {}, []
    for k, (family, camera, p) in enumerate(families(2000)):
        scene = Scene(meshes=(segment(p),), camera=camera)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        differ = gpu.triangle_id != ref.triangle_id
        both = (gpu.triangle_id >= 0) & (ref.triangle_id >= 0)
        depth = np.abs(gpu.depth_units.astype(np.int64) - ref.depth_units.astype(np.int64))[both]
        s = stats.setdefault(family, [0, 0, 0, 0, 0])
        s[0] += 1
        s[1] += int(both.sum())
        s[2] += int(ref.ambiguous.sum())
        s[3] += int(differ.sum())
        s[4] = max(s[4], int(depth.max(initial=0)))
        bad = (differ & ~ref.ambiguous).any() or (exact and (differ.any() or depth.max(initial=0) > 0))
        if bad and len(failures) < 5:
            failures.append((k, family, int(differ.sum()), int(depth.max(initial=0))))
            reference.compare(gpu, ref).write_images(ARTIFACTS, f"random_segment_{k}")
    for family, (n, drawn, ambiguous, differing, depth) in stats.items():
        print(
            f"{family:>10}: {n} segments, {drawn} pixels, {ambiguous} ambiguous, {differing} differing, "
            f"max depth diff {depth}"
        )
    assert {f: s[0] for f, s in stats.items()} == {f: round(share * 2000) for f, share in SHARES.items()}
    assert sum(s[1] for s in stats.values()) > 30_000  # the set draws: 35,046 pixels on llvmpipe
    assert not failures, f"differs (index, family, pixels, max depth diff): {failures}"


def test_course_segments_on_the_gpu_follow_the_diamond_rule_but_for_two_measured_cases(renderer, options):
    """Where llvmpipe parts from the specification's rule, on 600 segments between pixel
    centres: at ties (the line half-way between two pixels) and, always, the first
    pixel of a y-major line running downwards, which llvmpipe leaves out (its float test
    of the start, lp_setup_line.c). Nowhere else (benchmarks/lines.py prints the table)."""
    if renderer.profile.name != "llvmpipe":
        pytest.skip("the measured relationship is llvmpipe's")
    rng = np.random.default_rng(3)
    missing_first, downward_y_major, elsewhere = 0, 0, []
    for k in range(600):
        x0, y0 = rng.integers(6, SIZE - 6, 2)
        x1, y1 = np.clip([x0, y0] + rng.integers(-30, 31, 2), 0, SIZE - 1)
        if (x0, y0) == (x1, y1):
            continue
        ends = np.array([[x0, y0], [x1, y1]], float) + 0.5
        p = np.column_stack([ends * (2.0 / SIZE) - 1.0, np.zeros(2)])
        rows, cols = np.nonzero(renderer.render(Scene(meshes=(segment(p),)), options).triangle_id[::-1] >= 0)
        gpu = set(zip(cols.tolist(), rows.tolist()))
        window = np.array([[[*ends[0], 0.5], [*ends[1], 0.5]]], np.float32)
        f = primitives.rasterize_lines(window, SIZE, SIZE, "diamond_exit", band=0)
        spec = set(zip(f.i.tolist(), f.j.tolist()))
        down = abs(y1 - y0) > abs(x1 - x0) and y1 < y0
        downward_y_major += down
        missing_first += (int(x0), int(y0)) not in gpu
        rest = (gpu ^ spec) - {(int(x0), int(y0))} if down else gpu ^ spec
        if rest - lines.ties(x0, y0, x1, y1):
            elsewhere.append((k, sorted(rest)))
    assert missing_first == downward_y_major == 144  # measured: all 144 of the 600
    assert not elsewhere, elsewhere[:5]


def _point_grid(rng, size: float, spacing: int, frame: int):
    """Points on a grid `spacing` pixels apart (so that their squares never meet), at
    random positions in their cells: on the 1/1024 grid, with pixel centres, pixel edges
    and half-integers among them."""
    cells = np.arange(spacing, frame - spacing + 1, spacing)
    xy = np.stack(np.meshgrid(cells, cells), axis=-1).reshape(-1, 2).astype(float)
    jitter = rng.uniform(-1.0, 1.0, xy.shape)
    kind = rng.integers(0, 4, len(xy))
    jitter[kind == 1] = np.round(jitter[kind == 1]) + 0.5  # a pixel centre
    jitter[kind == 2] = np.round(jitter[kind == 2])  # a pixel corner
    jitter[kind == 3] = np.round(jitter[kind == 3] * 2) / 2
    xy = np.round((xy + jitter) * 1024) / 1024
    return np.column_stack([xy * (2.0 / frame) - 1.0, rng.uniform(-0.95, 0.95, len(xy))])


@pytest.mark.parametrize("size", [1, 2, 3, 8, 2.5])
def test_points_of_each_size(renderer, size):
    """A grid of points of each size, one frame: ids and depth equal at every pixel
    (points on pixel centres, corners and half-integers among them), and the points
    whose squares overhang the viewport's edges, whose vertex is just outside it, drawn
    or discarded alike."""
    rng = np.random.default_rng(int(size * 10))
    frame = 128
    p = _point_grid(rng, size, int(np.ceil(size)) + 4, frame)
    edge = rng.uniform(-1.02, 1.02, (40, 3))
    edge[:20, 0] = rng.choice([-1.0, 1.0], 20) * rng.uniform(0.97, 1.02, 20)  # near the left and right edges
    edge[20:, 1] = rng.choice([-1.0, 1.0], 20) * rng.uniform(0.97, 1.02, 20)
    mesh = Mesh(positions=np.concatenate([p, edge]), faces=NO_FACES, primitive="points", point_size=size)
    options = RenderOptions(width=frame, height=frame, profile=renderer.profile)
    scene = Scene(meshes=(mesh,))
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    exact = modelled(renderer)
    c = assert_parity(gpu, ref, f"points_{size}", depth_tolerance=0 if exact else 1)
    assert c.coverage_mismatch == c.id_mismatch == 0 and c.depth_max_diff <= (0 if exact else 1)
    if exact:  # the target: none inside the ambiguous mask either, but where measured
        inside = POINTS_INSIDE_AMBIGUOUS.get((renderer.profile.name, size), 0)
        assert c.coverage_mismatch_ambiguous + c.id_mismatch_ambiguous <= inside
    drawn = set(np.unique(ref.triangle_id).tolist()) - {-1}
    assert set(range(len(p))) <= drawn  # every point of the grid shows, whole:
    side = ref.triangle_id[ref.triangle_id >= 0]
    per_point = np.bincount(side[side < len(p)], minlength=len(p))
    assert per_point.min() >= int(size) ** 2 and per_point.max() <= int(np.ceil(size)) ** 2
    assert 0 < len(drawn - set(range(len(p)))) < 40  # some of the edge points are discarded


def test_ten_thousand_point_cloud_with_colours(renderer):
    """10,000 points sampled on the bunny (reference.geometry.sample_points) with a colour
    each, size 2, z-buffered: ids, depth and colour equal at every pixel (the colours
    come through a nearest-sampled palette texture at texel centres: exact)."""
    bunny = Mesh.load(BUNNY)
    cloud = sample_points(bunny.positions, bunny.faces, 10_000, seed=4)
    colors = np.random.default_rng(5).random((10_000, 3))
    mesh = shapes.point_cloud(cloud, colors=colors, size=2)
    scene = Scene(meshes=(mesh,), camera=Camera.framing(mesh.bounds))
    options = RenderOptions(width=200, height=200, profile=renderer.profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    c = assert_parity(gpu, ref, "point_cloud_10k", depth_tolerance=0, color_tolerance=0)
    assert c.id_mismatch == c.coverage_mismatch == c.depth_max_diff == c.color_max_diff == 0
    assert c.id_mismatch_ambiguous == c.coverage_mismatch_ambiguous == 0
    assert len(np.unique(ref.triangle_id)) - 1 > 3_500  # thousands of the points show (measured: 4,152)
    visible = ref.triangle_id >= 0
    expected = np.rint(colors[ref.triangle_id[visible]] * 255)
    assert np.array_equal(ref.color[visible][:, :3], expected)  # each pixel has its point's own colour


def test_wireframe_over_phong_bunny(renderer):
    """The bunny shaded with Phong, its 5,000-odd edges drawn over it unlit in black,
    the surface pushed back by glPolygonOffset(1, 1) (shapes.wireframe_overlay; the
    llvmpipe profile models the offset, Profile.polygon_offset): ids and depth equal at
    every pixel, colour within the Phong bound of 2 (measured: equal everywhere)."""
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.72, 0.6)))
    surface, wire = shapes.wireframe_overlay(bunny)
    camera = Camera.framing(bunny.bounds)
    scene = Scene(meshes=(surface, wire), lights=(PointLight(position=(0.3, 0.6, 0.8)),), camera=camera)
    options = RenderOptions(width=256, height=256, shading="phong", profile=renderer.profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    bound = color_bound(scene, options)
    assert bound == 2
    c = assert_parity(gpu, ref, "wireframe_over_phong", color_tolerance=bound)
    assert c.id_mismatch == c.coverage_mismatch == 0 and c.color_max_diff <= bound
    if modelled(renderer):
        assert c.id_mismatch_ambiguous == c.coverage_mismatch_ambiguous == 0
        assert c.depth_max_diff == 0 and c.color_max_diff == 0
    lines = ref.triangle_id >= len(bunny.faces)
    assert lines.sum() > 0.15 * (ref.triangle_id >= 0).sum()  # the wire shows
    assert (ref.color[lines][:, :3] == 0).all()
    # without the offset the surface hides much of its own wireframe (measured: 42% of it)
    plain = Scene(meshes=(bunny, wire), lights=scene.lights, camera=camera)
    assert (reference.render(plain, options).triangle_id >= len(bunny.faces)).sum() < 0.6 * lines.sum()


def test_mixed_primitives_in_one_frame(renderer):
    """Triangles, lines and points in one scene and one draw order: primitive ids (each
    kind numbered after the meshes before it), depth and colour equal."""
    ico_p, ico_f = _icosahedron()
    solid = Mesh(positions=ico_p, faces=ico_f, material=Material(color=(0.3, 0.6, 0.9)), name="solid")
    wire = Mesh(positions=ico_p * 1.02, faces=ico_f, primitive="lines", material=Material(color=(1, 1, 0)))
    dots = Mesh(
        positions=ico_p * 1.1, faces=ico_f, primitive="points", point_size=4, material=Material(color=(1, 0.2, 0.2))
    )
    axes = shapes.polyline([[-1.5, -1.5, -0.5], [1.5, 1.4, 0.7], [1.5, -1.3, 0.2]], closed=True)
    scene = Scene(
        meshes=(solid, wire, dots, axes),
        lights=(PointLight(position=(2, 3, 4)),),
        camera=Camera.look_at(eye=(0.4, 0.6, 3.2), target=(0, 0, 0), fov_y=50, near=0.5, far=10),
    )
    for shading in ("unlit", "gouraud", "phong"):
        options = RenderOptions(width=96, height=96, shading=shading, profile=renderer.profile)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        c = assert_parity(gpu, ref, f"mixed_{shading}", color_tolerance=color_bound(scene, options))
        assert c.id_mismatch == c.coverage_mismatch == 0
        if modelled(renderer):
            assert c.id_mismatch_ambiguous == c.coverage_mismatch_ambiguous == c.depth_max_diff == 0
        offsets = scene.primitive_offsets
        kinds = np.searchsorted(offsets, ref.triangle_id[ref.triangle_id >= 0], side="right") - 1
        assert set(kinds.tolist()) == {0, 1, 2, 3}  # every mesh shows


def test_each_mesh_with_its_own_shading_mode(renderer):
    """Mesh.shading: a flat-shaded sphere (its geometry stage changes llvmpipe's viewport
    arithmetic for its vertices only), a Gouraud one, an unlit wire, in a Phong frame:
    ids and depth exact, colour within the loosest of their bounds."""
    from shaderlab import shapes

    p, f = shapes.icosphere(2)
    left = Mesh(
        positions=p,
        faces=f,
        model=np.diag([0.6, 0.6, 0.6, 1.0]) @ _shift(-0.7),
        shading="flat",
        material=Material(color=(0.9, 0.4, 0.3)),
    )
    right = Mesh(positions=p, faces=f, model=np.diag([0.6, 0.6, 0.6, 1.0]) @ _shift(0.7), shading="gouraud")
    surface, wire = shapes.wireframe_overlay(right, color=(0.1, 0.9, 0.2))
    middle = Mesh(positions=p * 0.3, faces=f)
    scene = Scene(
        meshes=(left, surface, wire, middle),
        lights=(PointLight(position=(1, 2, 3)),),
        camera=Camera.look_at(eye=(0, 0, 3.2), fov_y=45, near=1, far=6),
    )
    options = RenderOptions(width=128, height=96, shading="phong", profile=renderer.profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    bound = color_bound(scene, options)
    assert bound == 2
    c = assert_parity(gpu, ref, "own_shading_modes", color_tolerance=bound)
    assert c.id_mismatch == c.coverage_mismatch == 0 and c.color_max_diff <= bound
    if modelled(renderer):
        assert c.id_mismatch_ambiguous == c.coverage_mismatch_ambiguous == c.depth_max_diff == 0
    drawn = np.searchsorted(scene.primitive_offsets, ref.triangle_id[ref.triangle_id >= 0], side="right") - 1
    assert set(drawn.tolist()) == {0, 1, 2, 3}


def _shift(x: float) -> np.ndarray:
    m = np.eye(4)
    m[0, 3] = x / 0.6
    return m


@pytest.mark.parametrize("kind", PRIMITIVES.names())
@pytest.mark.parametrize("shading", ["unlit", "phong"])
def test_a_mesh_drawn_as_each_primitive_kind(renderer, kind, shading):
    """The bunny as its faces, its edges or its vertices (registry.PRIMITIVES), unlit and
    lit per pixel: ids, depth and colour at parity."""
    bunny = Mesh.load(BUNNY, material=Material(color=(0.8, 0.7, 0.6))).with_(primitive=kind, point_size=2)
    scene = Scene(meshes=(bunny,), lights=(PointLight(position=(0.3, 0.6, 0.8)),), camera=Camera.framing(bunny.bounds))
    options = RenderOptions(width=120, height=120, shading=shading, profile=renderer.profile)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    bound = color_bound(scene, options)
    c = assert_parity(gpu, ref, f"bunny_as_{kind}_{shading}", color_tolerance=bound)
    assert c.id_mismatch == c.coverage_mismatch == 0 and c.color_max_diff <= bound
    if modelled(renderer):
        assert c.id_mismatch_ambiguous == c.coverage_mismatch_ambiguous == c.depth_max_diff == 0
    assert set(np.unique(ref.triangle_id)) - {-1} <= set(range(bunny.primitive_count))
    assert c.drawn > 1000


def test_coverage_counts_of_lines_and_points(renderer):
    """Fragments per pixel with no depth test, under the driver's profile: a line strip
    lights each shared end once, and counts agree with the GPU's."""
    t = np.linspace(0, 2 * np.pi, 41)
    strip = shapes.polyline(np.column_stack([0.8 * np.cos(t), 0.6 * np.sin(3 * t)]))
    dots = shapes.point_cloud(np.random.default_rng(2).uniform(-0.9, 0.9, (300, 2)), size=3)
    options = RenderOptions(width=80, height=80, profile=renderer.profile)
    for mesh in (strip, dots):
        scene = Scene(meshes=(mesh,))
        gpu, ref = renderer.coverage_count(scene, options), reference.coverage_count(scene, options)
        assert np.array_equal(gpu, ref), f"{mesh.name}: counts differ at {int((gpu != ref).sum())} pixels"
    assert reference.coverage_count(Scene(meshes=(strip,)), options).max() <= 2


def test_cohen_sutherland_and_clip_space_clipping_light_the_same_pixels(renderer):
    """Segments from inside the viewport across each of its four edges and four corners,
    and across it whole: clipped in window space by the course's Cohen-Sutherland and
    rasterized by GL's rule, or clipped in clip space against the view volume as the GPU
    does (the reference's pipeline, exact profile): the same pixels (measured: all 400
    segments identical). Against the unclipped segment cut to the viewport they differ
    where snapping the new end point moves the line by a subpixel: only in the ambiguity
    band of the unclipped segment (measured: 20 pixels, all of them in it). The GPU
    lights what its profile says, clipped in clip space."""
    rng = np.random.default_rng(11)
    size = SIZE
    options = RenderOptions(width=size, height=size, profile="exact")
    targets = [(-20, 32), (84, 32), (32, -20), (32, 84), (-20, -20), (84, -20), (-20, 84), (84, 84)]
    differing = {"window vs clip space": 0, "clipped vs whole": 0, "outside the band": 0, "gpu": 0}
    total = 0
    for k in range(400):
        a = rng.uniform(2, size - 2, 2) if k < 320 else np.array(targets[k % 8]) + rng.uniform(-6, 6, 2)
        target = np.array(targets[k % 8], float) + rng.uniform(-15, 15, 2)
        a, b = np.round(a * 1024) / 1024, np.round(target * 1024) / 1024
        whole, near = _diamond(np.stack([a, b]), crop=size, band=conventions.EDGE_AMBIGUITY_SUBPIXELS)
        clipped = clip.cohen_sutherland(a, b, (0.0, 0.0, size, size))
        cs = set() if clipped is None else _diamond(np.array(clipped), crop=size)[0]
        scene = Scene(meshes=(segment(np.column_stack([np.stack([a, b]) * (2.0 / size) - 1.0, np.zeros(2)])),))
        pipeline = _lit(reference.render(scene, options))
        driver = options.with_(profile=renderer.profile)
        total += len(whole)
        differing["window vs clip space"] += len(cs ^ pipeline)
        differing["clipped vs whole"] += len(cs ^ whole)
        differing["outside the band"] += len((cs ^ whole) - near)
        differing["gpu"] += len(_lit(renderer.render(scene, driver)) ^ _lit(reference.render(scene, driver)))
    assert total > 8000
    assert differing == {"window vs clip space": 0, "clipped vs whole": 20, "outside the band": 0, "gpu": 0}


def _diamond(ends: np.ndarray, crop: int, band: float = 0.0):
    """GL's rule on a window-space segment, cut to a crop × crop viewport: (lit pixels,
    pixels within `band` of changing)."""
    window = np.array([[[*ends[0], 0.5], [*ends[1], 0.5]]], np.float32)
    f = primitives.rasterize_lines(window, crop, crop, "diamond_exit", band=band)
    return (
        set(zip(f.i[f.covered].tolist(), f.j[f.covered].tolist())),
        set(zip(f.i[f.near_edge].tolist(), f.j[f.near_edge].tolist())),
    )


def _lit(frame) -> set:
    rows, cols = np.nonzero(frame.triangle_id[::-1] >= 0)
    return set(zip(cols.tolist(), rows.tolist()))


def _icosahedron():
    from shaderlab import shapes

    return shapes.icosphere(0)


def test_pass_through_geometry_stage_takes_each_primitive_kind(renderer):
    """Where a probe finds that the fragment stage has no gl_PrimitiveID of its own
    (softpipe), programs get a pass-through geometry stage, whose input must be what the
    draw call draws: forced on here, a frame of triangles, lines and points is the same
    as without it, ids, depth and colour (gl/programs.passthrough_geometry_stage)."""
    from shaderlab import gl

    p, f = _icosahedron()
    scene = Scene(
        meshes=(
            Mesh(positions=p, faces=f),
            Mesh(positions=p * 1.05, faces=f, primitive="lines"),
            Mesh(positions=p * 1.2, faces=f, primitive="points", point_size=3),
        ),
        lights=(PointLight(position=(2, 3, 4)),),
        camera=Camera.look_at(eye=(0.4, 0.6, 3.2), target=(0, 0, 0), fov_y=50, near=0.5, far=10),
    )
    options = RenderOptions(width=64, height=64, shading="phong", profile=renderer.profile)
    with gl.Renderer(backend=renderer.info.backend) as forced:
        forced.programs.geometry_passthrough = True
        with_stage = forced.render(scene, options)
        assert any(program.geometry_vertices for program in forced.programs.programs.values())
    plain = renderer.render(scene, options)
    for stage in ("triangle_id", "depth", "color"):
        assert np.array_equal(getattr(with_stage, stage), getattr(plain, stage)), stage
    kinds = np.searchsorted(scene.primitive_offsets, plain.triangle_id[plain.triangle_id >= 0], side="right") - 1
    assert set(kinds.tolist()) == {0, 1, 2}
