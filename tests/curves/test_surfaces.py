"""Tensor-product surfaces against scipy.interpolate.NdBSpline to 1e-12 (values and
partial derivatives), the exact conversions (B-spline to Bézier patches, degree
elevation), the float32 patch tessellation (the GPU's twin) against the float64
evaluators, PatchMesh, and the teapot's data."""

import numpy as np
import pytest
from scipy.interpolate import NdBSpline

from shaderlab import curves
from shaderlab.curves import patches
from shaderlab.scene import Material

TOL = 1e-12


def random_uv(rng, n=300):
    u, v = rng.uniform(0, 1, n), rng.uniform(0, 1, n)
    u[:4], v[:4] = [0, 1, 0, 1], [0, 0, 1, 1]
    return u, v


@pytest.mark.parametrize("degrees", [(3, 3), (2, 3), (1, 2), (3, 0)])
def test_bezier_patches_are_clamped_bspline_patches(degrees):
    m, n = degrees
    rng = np.random.default_rng(m * 4 + n)
    p = rng.standard_normal((m + 1, n + 1, 3))
    u, v = random_uv(rng)
    knots = (np.r_[[0.0] * (m + 1), [1.0] * (m + 1)], np.r_[[0.0] * (n + 1), [1.0] * (n + 1)])
    scipy_surface = NdBSpline(knots, p, (m, n))
    xi = np.stack([u, v], axis=1)
    assert np.abs(curves.bezier_surface(p, u, v) - scipy_surface(xi)).max() < TOL
    su, sv = curves.bezier_surface_derivatives(p, u, v)
    assert np.abs(su - scipy_surface(xi, nu=(1, 0))).max() < 1e-11
    assert np.abs(sv - scipy_surface(xi, nu=(0, 1))).max() < 1e-11


def test_bspline_surfaces_match_scipy():
    rng = np.random.default_rng(1)
    p = rng.standard_normal((7, 6, 3))
    ku, kv = curves.open_uniform_knots(7, 3), np.sort(rng.uniform(0, 1, 6 + 2 + 1))
    kv[:3], kv[-3:] = 0.0, 1.0
    u, v = random_uv(rng)
    scipy_surface = NdBSpline((ku, kv), p, (3, 2))
    xi = np.stack([u, v], axis=1)
    assert np.abs(curves.bspline_surface(p, ku, kv, 3, 2, u, v) - scipy_surface(xi)).max() < TOL
    su, sv = curves.bspline_surface_derivatives(p, ku, kv, 3, 2, u, v)
    assert np.abs(su - scipy_surface(xi, nu=(1, 0))).max() < 1e-10
    assert np.abs(sv - scipy_surface(xi, nu=(0, 1))).max() < 1e-10


def test_a_bspline_surface_is_its_bezier_patches():
    rng = np.random.default_rng(2)
    p = rng.standard_normal((6, 5, 3))
    ku, kv = curves.uniform_knots(6, 3), curves.open_uniform_knots(5, 3)
    pieces = curves.to_bezier_patches(p, ku, kv, 3, 3)
    su_breaks, sv_breaks = np.linspace(0, 1, 4), np.linspace(0, 1, 3)
    assert pieces.shape == (3 * 2, 4, 4, 3)
    s, t = random_uv(rng, 50)
    for a in range(3):
        for b in range(2):
            u = su_breaks[a] + s * (su_breaks[a + 1] - su_breaks[a])
            v = sv_breaks[b] + t * (sv_breaks[b + 1] - sv_breaks[b])
            assert (
                np.abs(
                    curves.bezier_surface(pieces[a * 2 + b], s, t) - curves.bspline_surface(p, ku, kv, 3, 3, u, v)
                ).max()
                < 1e-11
            )


def test_degree_elevation_to_bicubic_keeps_the_patch():
    rng = np.random.default_rng(3)
    p = rng.standard_normal((2, 3, 3))
    u, v = random_uv(rng)
    assert np.abs(curves.bezier_surface(curves.to_bicubic(p), u, v) - curves.bezier_surface(p, u, v)).max() < TOL
    with pytest.raises(ValueError, match="degree 3 at most"):
        curves.to_bicubic(np.zeros((5, 4, 3)))


def test_normals_of_a_plane_and_of_a_bump():
    x, y = np.meshgrid(np.linspace(0, 3, 4), np.linspace(0, 2, 4), indexing="ij")
    plane = np.stack([x, y, np.zeros_like(x)], axis=-1)
    u, v = random_uv(np.random.default_rng(4))
    assert np.abs(curves.bezier_surface_normals(plane, u, v) - (0, 0, 1)).max() < TOL
    bump = plane.copy()
    bump[1:3, 1:3, 2] = 1.0
    n = curves.bezier_surface_normals(bump, np.array([0.25]), np.array([0.5]))[0]
    assert n[0] < 0 and n[2] > 0 and abs(np.linalg.norm(n) - 1) < TOL  # the left flank leans to −x


def test_the_float32_tessellation_is_the_surface_to_float32_rounding():
    control = curves.teapot_patches()
    t = curves.tessellate(control, 9)
    side = 10
    grid = patches.grid_parameters(9).astype(np.float64)
    u, v = np.tile(grid, side), np.repeat(grid, side)
    exact = np.concatenate([curves.bezier_surface(c.astype(np.float64), u, v) for c in control])
    scale = np.abs(exact).max()
    assert np.abs(t.positions - exact).max() < 3 * np.finfo(np.float32).eps * scale  # measured: 2.1
    normals = np.concatenate([curves.bezier_surface_normals(c.astype(np.float64), u, v) for c in control])
    regular = np.isfinite(normals).all(axis=1)
    # the float64 normal is undefined at the poles of the lid and the bottom (4 + 4 patches,
    # a row of 10 grid points each), where the twin takes the nudged one
    assert (~regular).sum() == 80
    assert np.abs(np.linalg.norm(t.normals, axis=1) - 1).max() < 1e-6
    angle = np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", t.normals[regular], normals[regular]), -1, 1)))
    assert angle.max() < 0.05  # measured: 0.026°
    assert (t.normals[~regular, 1] > 0.99).sum() == 40 and (t.normals[~regular, 1] < -0.99).sum() == 40


def test_the_teapot_data():
    control = curves.teapot_patches()
    assert control.shape == (32, 4, 4, 3) and control.dtype == np.float32
    lines = patches.TEAPOT.read_text().split()
    assert lines[0] == "32" and lines[33] == "306" and len(lines) == 1 + 32 + 1 + 306
    used = {int(i) for line in lines[1:33] for i in line.split(",")}
    assert len(used) == 302 and max(used) == 306  # four vertices no patch uses
    lo, hi = control.reshape(-1, 3).min(axis=0), control.reshape(-1, 3).max(axis=0)
    assert np.allclose(lo, [-3.0, 0.0, -2.0]) and np.allclose(hi, [3.525, 3.15, 2.0])
    t = curves.tessellate(control, 6)
    n, p = t.normals.reshape(32, -1, 3), t.positions.reshape(32, -1, 3)
    axis = np.zeros_like(p)
    axis[..., 1] = p[..., 1]
    outward = np.einsum("pij,pij->pi", n, p - axis) > 0
    assert outward[4:12].all()  # the body faces out
    assert (n[24:28, :, 1] >= 0).all() and n[24:28, :, 1].mean() > 0.7  # the lid faces up
    assert (n[28:32, :, 1] <= 0).all() and n[28:32, :, 1].mean() < -0.7  # the bottom down


def test_grid_faces_are_counter_clockwise_about_the_normal():
    t = curves.tessellate(patches.bicubic_patch(), 4)
    a, b, c = (t.positions[t.faces[:, k]].astype(np.float64) for k in range(3))
    face = np.cross(b - a, c - a)
    vertex = t.normals[t.faces].mean(axis=1)
    assert (np.einsum("ij,ij->i", face, vertex) > 0).all()
    assert t.faces.shape == (2 * 16, 3) and t.positions.shape == (25, 3)


def test_patch_mesh_follows_its_patches():
    mesh = curves.PatchMesh(patches=curves.teapot_patches(), level=4, material=Material(color=(1, 0, 0)))
    assert mesh.positions.shape == (32 * 25, 3) and mesh.faces.shape == (32 * 32, 3)
    assert not mesh.patches.flags.writeable
    moved = mesh.with_(model=np.diag([2.0, 2.0, 2.0, 1.0]))
    assert isinstance(moved, curves.PatchMesh) and np.array_equal(moved.positions, mesh.positions)
    finer = mesh.with_(level=5, positions=None, faces=None, normals=None, uvs=None)
    assert finer.positions.shape == (32 * 36, 3)
    with pytest.raises(ValueError, match="come from its patches"):
        mesh.with_(positions=mesh.positions + 1)
    with pytest.raises(ValueError, match="level must be an integer in 1..64"):
        curves.PatchMesh(patches=curves.teapot_patches(), level=65)
    with pytest.raises(ValueError, match=r"\(P, 4, 4, 3\)"):
        curves.PatchMesh(patches=np.zeros((2, 3, 4, 3)))
    plain = mesh.as_mesh()
    assert type(plain).__name__ == "Mesh" and np.array_equal(plain.faces, mesh.faces)


def test_degenerate_points_get_the_nudged_normal():
    # a patch whose first row collapses to a point: S_u vanishes along v = 0
    x, y = np.meshgrid(np.linspace(-1, 1, 4), np.linspace(0, 1, 4), indexing="ij")
    cone = np.stack([x * y, np.ones_like(x) - y, y], axis=-1).astype(np.float32)
    t = curves.tessellate(cone, 4)
    pole = t.normals[:5]  # the five vertices of row v = 0
    assert np.isfinite(pole).all() and np.abs(np.linalg.norm(pole, axis=1) - 1).max() < 1e-6
    interior = t.normals[5:10]  # the next row, not nudged
    assert np.degrees(np.arccos(np.clip(np.einsum("ij,ij->i", pole, interior), -1, 1))).max() < 30
    point = curves.tessellate(np.ones((4, 4, 3), np.float32), 2)  # a patch that is a single point
    assert np.array_equal(point.normals, np.tile([0, 0, 1], (9, 1)).astype(np.float32))
