"""Bézier patches tessellated on the GPU against the float32 reference (the twin of
shaders/bezier_patch.glsl), and patch meshes and terrain rendered at parity.

Where the driver has a tessellation stage (llvmpipe: GL 4.5) the GPU's positions, normals
and uvs are bit-equal to reference.curves.patches.tessellate (measured: every component of
every vertex, the teapot at levels 1 to 16 and random patches); where it has none
(softpipe: GL 3.3) the probe says so and the CPU's vertices are drawn. Either way frames
pass the usual parity: ids and depth exact, colour within the mode's bound."""

import numpy as np
import pytest

from shaderlab import curves, fractals, reference
from shaderlab.curves import patches
from shaderlab.gl.render import Renderer
from shaderlab.gl.tessellation import TessellationSupport, gpu_tessellation
from shaderlab.registry import SHADING_MODES
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene

from ..conftest import assert_parity

DEPTH_TOLERANCE = {"llvmpipe": 0, "exact": 24}
"""24-bit depth units. Under its own profile llvmpipe's depth is bit-equal. A driver under
the `exact` profile evaluates its depth plane its own way, and the difference grows with
the depth slope (README: up to 3 units on the demo, hundreds on the steepest random
triangles); measured on softpipe here: at most 17, at silhouette triangles of the teapot
and the B-spline surface. compare has no slope-aware bound yet, so the bound is stated here."""


def modes(renderer):
    """Every shading mode. (Softpipe once drew nothing from a fragment shader that reads
    gl_PrimitiveID without a geometry shader; the renderer's probes now switch on a
    pass-through geometry stage there, or refuse the driver, so every mode must draw, and
    a mode that stops drawing fails here instead of being skipped.)"""
    return SHADING_MODES.names()


def parity(renderer, scene, options, name):
    tolerance = DEPTH_TOLERANCE[renderer.profile.name if renderer.profile.name in DEPTH_TOLERANCE else "exact"]
    gpu = renderer.render(scene, options)
    report = assert_parity(
        gpu,
        reference.render(scene, options),
        name,
        depth_tolerance=tolerance,
        color_tolerance=SHADING_MODES[options.shading].color_bound,
    )
    assert report.coverage_mismatch == report.id_mismatch == 0
    assert report.depth_max_diff <= tolerance
    return gpu, report


def teapot(level=8, **material):
    return curves.PatchMesh(
        patches=curves.teapot_patches(),
        level=level,
        material=Material(color=(0.85, 0.45, 0.25), ks=0.5, shininess=48, **material),
        name="teapot",
    )


def scene_of(*meshes, aspect=4 / 3):
    """The meshes seen from above and in front, filling the view."""
    bounds = np.stack([m.bounds for m in meshes])
    lo, hi = bounds[:, 0].min(axis=0), bounds[:, 1].max(axis=0)
    centre, radius = (lo + hi) / 2, np.linalg.norm(hi - lo) / 2
    eye = centre + np.array([0.45, 0.55, 1.0]) / np.linalg.norm([0.45, 0.55, 1.0]) * radius * 1.7
    return Scene(
        meshes=meshes,
        camera=Camera.look_at(eye=eye, target=centre, fov_y=36.0, near=radius * 0.3, far=radius * 5, aspect=aspect),
        lights=(
            PointLight(position=(5, 8, 9), intensity=0.9),
            DirectionalLight(direction=(-1, -0.4, -0.6), color=(0.4, 0.5, 0.9), intensity=0.5),
        ),
    )


def test_the_probe_decides_by_running_the_stage(renderer):
    support = renderer.tessellation
    print(f"\n{renderer.info.renderer}, GL {renderer.info.version}: patches tessellated on the {support.describe()}")
    major, minor = (int(x) for x in renderer.info.version.split()[0].split(".")[:2])
    assert support.available == ((major, minor) >= (4, 3))  # the stage and SSBOs are GL 4.3; llvmpipe has 4.5
    if not support.available:
        assert "GLSL 4.30 is not supported" in support.reason or "tessellation" in support.reason


@pytest.mark.parametrize("level", [1, 3, 7, 16])
def test_gpu_vertices_are_bit_equal_to_the_reference(renderer, level):
    if not renderer.tessellation.available:
        pytest.skip(f"no tessellation stage: {renderer.tessellation.reason}")
    for name, control in (
        ("teapot", curves.teapot_patches()),
        ("random", np.random.default_rng(level).uniform(-2, 2, (12, 4, 4, 3))),
    ):
        mesh = curves.PatchMesh(patches=control, level=level)
        positions, normals, uvs = gpu_tessellation(renderer, mesh)
        for what, gpu, ref in (
            ("positions", positions, mesh.positions),
            ("normals", normals, mesh.normals),
            ("uvs", uvs, mesh.uvs),
        ):
            ulps = np.abs(gpu.view(np.int32).astype(np.int64) - ref.view(np.int32))
            print(f"{name} level {level} {what}: {np.mean(ulps == 0):.4%} bit-equal, max {ulps.max()} ulp")
            assert np.array_equal(gpu, ref), f"{name} level {level}: {what} differ by up to {ulps.max()} ulp"


def test_another_summation_order_is_not_bit_equal(renderer):
    """The bit equality above means something: the same points summed in the other nesting,
    Σ_i B_i(u) (Σ_j B_j(v) P_ij), already differ in the last bits."""
    if not renderer.tessellation.available:
        pytest.skip(f"no tessellation stage: {renderer.tessellation.reason}")
    control, level = curves.teapot_patches(), 7
    gpu, _, _ = gpu_tessellation(renderer, curves.PatchMesh(patches=control, level=level))
    t, side = patches.grid_parameters(level), level + 1
    u, v = np.tile(t, 32 * side), np.tile(np.repeat(t, side), 32)
    per_vertex = np.repeat(control, side * side, axis=0)
    rows = patches.patch_columns(np.ascontiguousarray(per_vertex.transpose(0, 2, 1, 3)), patches.bernstein3(v))
    other = patches.patch_point(rows, patches.bernstein3(u))
    differ = (other != gpu).any(axis=1).mean()
    print(f"\nthe other summation order: {differ:.1%} of the teapot's vertices differ from the GPU's")
    assert np.allclose(other, gpu, atol=1e-5) and differ > 0.1


@pytest.mark.parametrize("level", [3, 10])
def test_the_teapot_renders_at_parity(renderer, level):
    scene = scene_of(teapot(level))
    for mode in modes(renderer):
        options = RenderOptions(width=240, height=180, shading=mode, profile=renderer.profile)
        gpu, report = parity(renderer, scene, options, f"teapot_{level}_{mode}")
        print(
            f"teapot level {level} {mode:>8} ({renderer.tessellation.describe()}): {report.coverage_mismatch} "
            f"coverage and {report.id_mismatch} id mismatches, depth max {report.depth_max_diff}, colour max "
            f"{report.color_max_diff}, {report.color_exact_fraction:.3%} equal, ambiguous {report.ambiguous_fraction:.2%}"
        )
        assert report.color_exact_fraction > 0.999
        assert 0.3 < gpu.covered.mean() < 0.7 and len(np.unique(gpu.triangle_id)) > 64 * level


def test_gpu_and_cpu_tessellation_give_the_same_frame(renderer, monkeypatch):
    """The fallback is the same picture: a second renderer told its driver has no
    tessellation stage draws the CPU's vertices, and every pixel, depth and id agree."""
    if not renderer.tessellation.available:
        pytest.skip("no tessellation stage here: every frame is CPU-tessellated already")
    scene = scene_of(teapot(6))
    options = RenderOptions(width=160, height=120, shading="phong", profile=renderer.profile)
    gpu = renderer.render(scene, options)
    with Renderer(backend=renderer.info.backend) as cpu_renderer:
        cpu_renderer.meshes.tessellator._support = TessellationSupport(False, "told so by the test")
        cpu = cpu_renderer.render(scene, options)
        assert cpu_renderer.tessellation.describe() == "CPU (told so by the test)"
    assert np.array_equal(gpu.color, cpu.color) and np.array_equal(gpu.depth, cpu.depth)
    assert np.array_equal(gpu.triangle_id, cpu.triangle_id)


def test_bspline_surfaces_and_single_patches_render_at_parity(renderer):
    rng = np.random.default_rng(3)
    x, z = np.meshgrid(np.linspace(-1.5, 1.5, 6), np.linspace(-1.5, 1.5, 5), indexing="ij")
    net = np.stack([x, rng.uniform(-0.3, 0.3, x.shape), z], axis=-1)
    pieces = curves.to_bezier_patches(net, curves.uniform_knots(6, 3), curves.open_uniform_knots(5, 3), 3, 3)
    surface = curves.PatchMesh(patches=pieces, level=8, material=Material(color=(0.3, 0.7, 0.5)), name="bspline")
    patch = curves.PatchMesh(
        patches=patches.bicubic_patch(),
        level=12,
        material=Material(color=(0.9, 0.8, 0.3)),
        model=np.array([[1, 0, 0, 0], [0, 1, 0, 0.8], [0, 0, 1, 0], [0, 0, 0, 1.0]]),
    )
    scene = scene_of(surface, patch)
    for mode in modes(renderer):
        options = RenderOptions(width=200, height=150, shading=mode, profile=renderer.profile)
        parity(renderer, scene, options, f"bspline_surface_{mode}")


def test_terrain_renders_at_parity(renderer):
    positions, faces = fractals.terrain(levels=6, roughness=0.6, seed=11, size=3.0, height=0.5)
    ground = Mesh(positions=positions, faces=faces, material=Material(color=(0.45, 0.6, 0.35), ks=0.1), name="terrain")
    scene = scene_of(ground)
    for mode in modes(renderer):
        options = RenderOptions(width=240, height=160, shading=mode, profile=renderer.profile)
        _, report = parity(renderer, scene, options, f"terrain_{mode}")
        print(
            f"terrain {mode:>8}: depth max {report.depth_max_diff}, colour max {report.color_max_diff}, "
            f"{report.color_exact_fraction:.3%} equal, "
            f"ambiguous {report.ambiguous_fraction:.2%}"
        )


def test_a_teapot_on_terrain_casts_its_shadow_at_parity(renderer):
    """The shadow pass draws the patch mesh through the same cache: GPU-tessellated too."""
    positions, faces = fractals.terrain(levels=5, roughness=0.7, seed=2, size=8.0, height=0.25)
    ground = Mesh(
        positions=positions,
        faces=faces,
        material=Material(color=(0.6, 0.6, 0.55)),
        model=np.array([[1, 0, 0, 0], [0, 1, 0, -0.3], [0, 0, 1, 0], [0, 0, 0, 1.0]]),
    )
    scene = Scene(
        meshes=(teapot(6), ground),
        lights=(DirectionalLight(direction=(-0.4, -1.0, -0.3)),),
        camera=Camera.look_at(eye=(4.0, 5.0, 8.0), target=(0.0, 1.0, 0.0), aspect=4 / 3),
    )
    options = RenderOptions(
        width=200, height=150, shading="phong", shadows=True, shadow_resolution=512, profile=renderer.profile
    )
    gpu = renderer.render(scene, options)
    maps = renderer.shadow_maps(scene, options)
    from shaderlab.reference.shadow import render_shadow_map

    assert np.array_equal(maps[0][0], render_shadow_map(scene, scene.lights[0], options).depth[0])
    report = reference.compare(
        gpu, reference.render(scene, options), color_tolerance=SHADING_MODES["phong"].color_bound
    )
    assert report.coverage_mismatch == report.id_mismatch == report.depth_max_diff == 0
    print(f"teapot shadow on terrain: colour max {report.color_max_diff}, {report.color_over_tolerance} over")
