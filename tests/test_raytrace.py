"""The Whitted ray tracer: its BVH finds what brute force finds, its first hits are the
rasterizer's triangles outside the ambiguous band, and trimesh's ray caster (an
independent implementation) agrees on primary and secondary hits."""

import numpy as np
import pytest

from shaderlab import reference, shapes
from shaderlab.reference import raytrace, shading
from shaderlab.reference.environment import reflect
from shaderlab.scene import Camera, CubeMap, Material, Mesh, PointLight, RenderOptions, Scene

trimesh = pytest.importorskip("trimesh")

EDGE_MARGIN = 1e-6
"""Barycentric distance from an edge below which two implementations may pick either
triangle (float64 rounding in different orders: ~1e-15 relative, with room to spare)."""


def spheres_scene(environment=True):
    p, f = shapes.icosphere(2)
    mirror = Mesh(positions=p * 0.8 + [-0.9, 0, 0], faces=f, material=Material(reflectivity=0.9), name="mirror")
    glass = Mesh(positions=p * 0.8 + [0.9, 0, 0], faces=f, material=Material(transmission=0.95), name="glass")
    floor = Mesh(
        positions=[[-3, -0.8, -3], [3, -0.8, -3], [3, -0.8, 3], [-3, -0.8, 3]],
        faces=[[0, 2, 1], [0, 3, 2]],
        material=Material(color=(0.6, 0.6, 0.5)),
        name="floor",
    )
    faces = (np.zeros((6, 8, 8, 3)) + np.arange(6)[:, None, None, None] * 40).astype(np.uint8)
    return Scene(
        meshes=(mirror, glass, floor),
        lights=(PointLight(position=(2, 3, 4)),),
        camera=Camera.look_at(eye=(0, 0.8, 4), target=(0, 0, 0), fov_y=45, aspect=4 / 3),
        environment=CubeMap(faces=faces, filter="nearest") if environment else None,
    )


OPTIONS = RenderOptions(width=96, height=72, shading="phong", profile="exact")


def test_the_bvh_finds_the_nearest_triangle_brute_force_finds():
    rng = np.random.default_rng(3)
    triangles = rng.normal(size=(300, 3, 3))
    origins = rng.normal(size=(500, 3)) * 3
    directions = shading.normalize(rng.normal(size=(500, 3)))
    found, t, _, _ = raytrace.intersect(raytrace.build_bvh(triangles), origins, directions)
    t_all, _, _ = raytrace.ray_triangles(origins, directions, triangles, 0.0)
    nearest = np.where(np.isfinite(t_all.min(axis=1)), np.argmin(t_all, axis=1), -1)
    assert (found >= 0).sum() > 50  # the rays do hit things (98 of 500 with this seed)
    assert np.array_equal(found, nearest)
    assert np.allclose(t[found >= 0], t_all.min(axis=1)[found >= 0])


def test_first_hits_are_the_rasterizers_triangles_outside_the_ambiguous_band():
    scene = spheres_scene()
    raster = reference.render(scene, OPTIONS)
    traced = reference.render(scene, OPTIONS.with_(illumination="global", max_depth=1))
    differ = traced.triangle_id != raster.triangle_id
    assert (raster.triangle_id >= 0).mean() > 0.4
    assert not (differ & ~raster.ambiguous).any()
    assert differ.sum() <= raster.ambiguous.sum()
    # depth of the same hit, within the 24-bit buffer's rounding plus the rasterizer's bound
    same = ~differ & (raster.triangle_id >= 0)
    assert np.abs(traced.depth_units[same].astype(np.int64) - raster.depth_units[same]).max() <= 64


def world_trimesh(scene):
    world = raytrace.TracedScene.of(scene).world
    return trimesh.Trimesh(vertices=world.positions, faces=world.faces, process=False)


class BoxTree:
    """The broad phase trimesh's ray caster asks an rtree for (not installed here): every
    triangle whose bounding box meets the query box, by brute force. trimesh's own narrow
    phase (plane intersection, barycentric containment) stays the oracle."""

    def __init__(self, triangles):
        self.lo, self.hi = triangles.min(axis=1), triangles.max(axis=1)
        self.bounds = np.concatenate([self.lo.min(axis=0), self.hi.max(axis=0)])

    def intersection(self, box):
        box = np.asarray(box)
        return np.flatnonzero(((self.lo <= box[3:]) & (self.hi >= box[:3])).all(axis=1))


def trimesh_first_hits(mesh, origins, directions):
    """trimesh's nearest hit of each ray (−1 for none), from trimesh.ray.ray_triangle."""
    from trimesh.ray.ray_triangle import ray_triangle_id

    tri, ray, location = ray_triangle_id(
        mesh.triangles, origins, directions, triangles_normal=mesh.face_normals, tree=BoxTree(mesh.triangles)
    )
    distance = ((location - origins[ray]) * directions[ray]).sum(axis=1)
    first = np.full(len(origins), -1)
    for k in np.argsort(-distance):  # nearest last, so it stays
        first[ray[k]] = tri[k]
    return first


def away_from_edges(scene, triangle, points):
    """Hits whose barycentrics are at least EDGE_MARGIN inside their triangle."""
    world = raytrace.TracedScene.of(scene).world
    a, b, c = (world.positions[world.faces[triangle, k]] for k in range(3))
    v0, v1, v2 = b - a, c - a, points - a
    d00, d01, d11 = (v0 * v0).sum(1), (v0 * v1).sum(1), (v1 * v1).sum(1)
    d20, d21 = (v2 * v0).sum(1), (v2 * v1).sum(1)
    den = d00 * d11 - d01 * d01
    v, w = (d11 * d20 - d01 * d21) / den, (d00 * d21 - d01 * d20) / den
    return np.minimum.reduce([1 - v - w, v, w]) > EDGE_MARGIN


def test_trimesh_agrees_on_primary_and_secondary_hits():
    scene = spheres_scene()
    mesh = world_trimesh(scene)
    origins, directions = raytrace.primary_rays(scene, OPTIONS)
    ts = raytrace.TracedScene.of(scene)
    ours, t, _, _ = raytrace.intersect(ts.bvh, origins, directions)
    theirs = trimesh_first_hits(mesh, origins, directions)
    hit = ours >= 0
    points = origins[hit] + t[hit, None] * directions[hit]
    clear = np.zeros(len(ours), bool)
    clear[hit] = away_from_edges(scene, ours[hit], points)
    assert hit.mean() > 0.4 and clear.sum() > 0.9 * hit.sum()
    assert np.array_equal(ours[clear], theirs[clear])
    assert np.array_equal(theirs[~hit] >= 0, np.zeros((~hit).sum(), bool))  # misses are misses
    # secondary: the mirror directions from the clear hits, from just off the surface
    normal = shading.normalize(
        np.cross(*(np.diff(ts.world.positions[ts.world.faces[ours[clear]]], axis=1).transpose(1, 0, 2)))
    )
    start = origins[clear] + t[clear, None] * directions[clear]
    r = reflect(directions[clear], normal)
    ours2 = raytrace.secondary_hits(scene, start, r)
    theirs2 = trimesh_first_hits(mesh, start + r * ts.offset * 10, r)
    assert (ours2 >= 0).sum() > 200  # the spheres and the floor see each other
    both = (ours2 >= 0) | (theirs2 >= 0)
    agree = (ours2 == theirs2)[both].mean()
    assert agree > 0.99  # the rest graze an edge (within EDGE_MARGIN of two triangles)


def test_depth_reaches_through_the_glass_and_shadows_fall():
    scene = spheres_scene()
    one = reference.render(scene, OPTIONS.with_(illumination="global", max_depth=1)).color.astype(int)
    three = reference.render(scene, OPTIONS.with_(illumination="global", max_depth=3)).color.astype(int)
    changed = np.abs(one - three).max(axis=-1) > 8
    assert changed.sum() > 50  # the glass sphere's inside needs two refractions and more
    lit = reference.render(
        scene.__class__(meshes=scene.meshes[2:], lights=scene.lights, camera=scene.camera),
        OPTIONS.with_(illumination="global"),
    )
    shadowed = three[..., :3].sum(-1) < lit.color[..., :3].astype(int).sum(-1) - 30
    assert shadowed[40:, :].sum() > 50  # the spheres' shadows on the floor, below the horizon


COMPONENTS = ("direct", "reflected", "transmitted")


def test_the_three_components_sum_to_the_image_and_each_is_its_own_term():
    scene = spheres_scene()
    options = OPTIONS.with_(illumination="global", max_depth=2, outputs=("color", "triangle_id") + COMPONENTS)
    frame = reference.render(scene, options)
    direct, reflected, transmitted = (getattr(frame, n).astype(np.float64) for n in COMPONENTS)
    hit = frame.triangle_id >= 0
    assert all(getattr(frame, n).dtype == np.float32 for n in COMPONENTS)
    assert np.isnan(direct[~hit]).all() and not np.isnan(direct[hit]).any()
    # color rounds the float64 sum to nearest, so it lies within 0.5 unit of it; the float32
    # components each add at most 2⁻²⁴ relative: 3 · 2⁻²⁴ · (their largest, < 4) · 255 < 1e-4 units
    total = np.clip(direct + reflected + transmitted, 0, 1)[hit] * 255
    assert np.abs(total - frame.color[hit][:, :3]).max() <= 0.5 + 1e-4
    assert np.array_equal(reference.render(scene, options.with_(outputs=("color",))).color, frame.color)
    mesh = np.searchsorted(scene.primitive_offsets, frame.triangle_id, side="right") - 1
    mirror, glass, floor = (hit & (mesh == k) for k in range(3))
    assert mirror.sum() > 200 and glass.sum() > 200 and floor.sum() > 200
    # each term where its material has it, and nowhere else: a swapped or merged term fails
    assert (reflected[mirror].sum(-1) > 0.05).mean() > 0.9 and (transmitted[mirror] == 0).all()
    assert (transmitted[glass].sum(-1) > 0.05).mean() > 0.9 and (
        reflected[glass].sum(-1) > 0
    ).mean() > 0.5  # Fresnel: F >= F0
    assert (reflected[floor] == 0).all() and (transmitted[floor] == 0).all()
    # the mirror's k_r = 0.9 leaves a tenth of the local model: direct is that, not the sum
    assert direct[mirror].sum(-1).mean() < 0.3 * reflected[mirror].sum(-1).mean()
    with pytest.raises(ValueError, match="not reflected; ask for it with illumination='global'"):
        RenderOptions(outputs=("color", "reflected"))


def test_the_tracer_refuses_what_it_does_not_make():
    scene = spheres_scene()
    with pytest.raises(ValueError, match="not normal"):
        reference.render(scene, OPTIONS.with_(illumination="global", outputs=("color", "normal")))
    lines = Mesh(positions=[[0, 0, 0], [1, 0, 0], [0, 1, 0]], faces=[[0, 1, 2]], primitive="lines")
    with pytest.raises(ValueError, match="intersects triangles only"):
        reference.render(Scene(meshes=(lines,)), OPTIONS.with_(illumination="global"))
    with pytest.raises(ValueError, match="max_depth must be"):
        RenderOptions(max_depth=0)
    with pytest.raises(ValueError, match="illumination must be one of"):
        RenderOptions(illumination="radiosity")
    for sampling in ({"ssaa": 2}, {"msaa": 4}):  # one ray per pixel, refused by the options both twins take
        with pytest.raises(ValueError, match="one ray per pixel"):
            OPTIONS.with_(illumination="global", **sampling)


SCENE_FILE = """
[camera]
eye = [0.0, 0.5, 4.0]
target = [0.0, 0.0, 0.0]

[render]
width = 48
height = 36
shading = "phong"
max_depth = 2

[environment]
faces = ["f.png", "f.png", "f.png", "f.png", "f.png", "f.png"]
filter = "nearest"

[[mesh]]
shape = "icosphere"
material = { reflectivity = 0.5, transmission = 0.5, ior = 1.33 }

[[light]]
position = [2.0, 3.0, 4.0]
"""


def test_the_command_line_and_scene_files_render_the_global_model(tmp_path):
    import subprocess
    import sys

    from PIL import Image

    from shaderlab.io.scenefile import SceneFileError, load_scene

    Image.fromarray(np.full((8, 8, 3), 200, np.uint8)).save(tmp_path / "f.png")
    path = tmp_path / "scene.toml"
    path.write_text(SCENE_FILE)
    scene, options = load_scene(path)
    assert scene.environment.size == 8 and options.max_depth == 2 and scene.meshes[0].material.ior == 1.33
    shaderlab = [sys.executable, "-m", "shaderlab.cli.main"]
    run = subprocess.run(
        [
            *shaderlab,
            "render",
            str(path),
            "--illumination",
            "global",
            "--backend",
            "reference",
            "-o",
            str(tmp_path / "g.png"),
        ],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    assert "reference" in run.stdout and (tmp_path / "g.png").exists()
    # the three components beside it: a PNG each to look at, exact in the NPZ
    run = subprocess.run(
        [*shaderlab, "render", str(path), "--illumination", "global", "--backend", "reference"]
        + ["-o", str(tmp_path / "c.png"), "--npz"]
        + ["--outputs", ",".join(COMPONENTS)],
        capture_output=True,
        text=True,
    )
    assert run.returncode == 0, run.stderr
    expected = reference.render(scene, options.with_(illumination="global", outputs=("color",) + COMPONENTS))
    with np.load(tmp_path / "c.npz") as npz:
        assert set(npz) == {"color", *COMPONENTS}
        for name in COMPONENTS:
            assert np.array_equal(npz[name], getattr(expected, name), equal_nan=True), name
            png = np.asarray(Image.open(tmp_path / f"c.{name}.png"))
            linear = np.nan_to_num(getattr(expected, name).astype(np.float64))
            assert png.shape == linear.shape and np.abs(png - np.clip(linear, 0, 1) * 255).max() <= 0.5 + 1e-3
    assert np.asarray(Image.open(tmp_path / "c.reflected.png")).max() > 20  # the sphere does reflect
    refused = subprocess.run(  # the GPU tracer does not texture, nor make the components
        [*shaderlab, "render", str(path), "--illumination", "global", "--backend", "gpu"]
        + ["-o", str(tmp_path / "x.png"), "--outputs", "direct"],
        capture_output=True,
        text=True,
    )
    assert refused.returncode != 0 and "GPU's ray tracer makes" in refused.stderr + refused.stdout
    assert not (tmp_path / "x.png").exists()
    path.write_text(SCENE_FILE.replace('faces = ["f.png"', 'size = 4\nfaces = ["f.png"'))
    with pytest.raises(SceneFileError, match="'size' goes with 'equirectangular'"):
        load_scene(path)
    path.write_text(SCENE_FILE.replace("ior = 1.33", "ior = 9.0"))
    with pytest.raises(SceneFileError, match=r"scene.toml: Material.ior must be a number in"):
        load_scene(path)
