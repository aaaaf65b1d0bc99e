import numpy as np

from shaderlab import reference
from shaderlab.reference import raster
from shaderlab.reference.render import vertex_stage
from shaderlab.reference.state import RasterState
from shaderlab.scene import Mesh, RenderOptions, Scene

from .parity.random_triangles import SIZE, families


def _fragment_set(f: raster.Fragments):
    keep = f.covered
    return set(zip(f.t[keep].tolist(), f.i[keep].tolist(), f.j[keep].tolist()))


def _setups():
    """The random-triangle set, one Triangles per camera, for raster-level checks."""
    groups = {}
    for _family, camera, p in families():
        groups.setdefault(id(camera), (camera, []))[1].append(p)
    state = RasterState.of(RenderOptions(width=SIZE, height=SIZE))
    for camera, tris in groups.values():
        positions = np.concatenate(tris)
        faces = np.arange(len(positions)).reshape(-1, 3)
        g = vertex_stage(Scene(meshes=(Mesh(positions=positions, faces=faces),), camera=camera), state)
        yield raster.setup_triangles(g.window)


def test_three_traversals_give_identical_fragments():
    total = 0
    for tris in _setups():
        bbox = _fragment_set(raster.traverse_bounding_box(tris, SIZE, SIZE))
        assert _fragment_set(raster.traverse_scanline(tris, SIZE, SIZE)) == bbox
        assert _fragment_set(raster.traverse_quadtree(tris, SIZE, SIZE)) == bbox
        total += len(bbox)
    assert total > 100_000


def test_traversals_on_large_triangles_and_tiles():
    p = np.array([[-0.99, -0.97, 0], [0.98, -0.5, 0], [-0.3, 0.99, 0]])
    scene = Scene(meshes=(Mesh(positions=p, faces=[[0, 1, 2]]),))
    g = vertex_stage(scene, RasterState.of(RenderOptions(width=300, height=200)))
    tris = raster.setup_triangles(g.window)
    bbox = _fragment_set(raster.traverse_bounding_box(tris, 300, 200))
    assert len(bbox) > 20_000
    assert _fragment_set(raster.traverse_scanline(tris, 300, 200)) == bbox
    assert _fragment_set(raster.traverse_quadtree(tris, 300, 200)) == bbox


def _coverage(xy, w=8, h=8):
    """Rasterize one triangle given in window coordinates; the set of covered (i, j)."""
    window = np.column_stack([np.asarray(xy, np.float32), np.zeros(3, np.float32)])[None]
    tris = raster.setup_triangles(window)
    f = raster.traverse_bounding_box(tris, w, h)
    return set(zip(f.i[f.covered].tolist(), f.j[f.covered].tolist()))


def test_fill_rule_left_and_bottom_edges_own_their_centres():
    # A square split along its diagonal, edges through pixel centres (x = 1.5, 4.5; y = 1.5, 4.5).
    lower = _coverage([(1.5, 1.5), (4.5, 1.5), (4.5, 4.5)])
    upper = _coverage([(1.5, 1.5), (4.5, 4.5), (1.5, 4.5)])
    assert not lower & upper  # the shared diagonal goes to one side
    assert lower | upper == {(i, j) for i in range(1, 4) for j in range(1, 4)}
    assert (1, 1) in lower  # bottom edge (y = 1.5) owned
    assert (4, 2) not in lower  # right edge (x = 4.5) not owned
    assert (1, 2) in upper and (2, 4) not in upper  # left edge owned, top edge not
    # orientation does not change coverage
    assert _coverage([(1.5, 1.5), (4.5, 4.5), (4.5, 1.5)]) == lower


def test_snapping_rounds_to_the_nearest_256th():
    v = np.array([0.5, 0.5 + 1 / 512, 0.5 + 1 / 511, 1.0, 0.5 - 1 / 512], np.float32)
    assert raster.snap(v).tolist() == [0, 0, 1, 128, 0]  # ties to even


def test_zero_area_triangles_produce_nothing():
    assert _coverage([(1, 1), (5, 5), (3, 3)]) == set()


def test_depth_test_keeps_the_earlier_triangle_on_ties_and_never_passes_at_far():
    flat = np.array([[-1, -1, 0.25], [3, -1, 0.25], [-1, 3, 0.25]])
    far = np.array([[-1, -1, 1.0], [3, -1, 1.0], [-1, 3, 1.0]])
    meshes = (
        Mesh(positions=far, faces=[[0, 1, 2]]),
        Mesh(positions=flat, faces=[[0, 1, 2]]),
        Mesh(positions=flat, faces=[[0, 1, 2]]),
    )
    frame = reference.render(Scene(meshes=meshes), RenderOptions(width=4, height=4))
    assert (frame.triangle_id == 1).all()  # the far one fails GL_LESS against 1.0; of the ties the first stays
    assert (frame.depth_units == round(0.625 * (2**24 - 1))).all()


def test_perspective_correct_barycentrics_follow_the_3d_point():
    """The perspective-correct weights at a pixel are the barycentrics of the 3D point
    that the pixel's ray hits."""
    from shaderlab import transforms as T

    proj = T.perspective(60, 1, 0.1, 10)
    tri = np.array([[-1.0, -1.0, -2.0], [1.5, -0.5, -6.0], [-0.5, 1.0, -3.0]])
    clip_v = (T.point(tri) @ proj.T).astype(np.float32)
    window = raster.window_coordinates(clip_v, 64, 64)
    tris = raster.setup_triangles(window[None])
    f = raster.traverse_bounding_box(tris, 64, 64)
    screen = raster.barycentrics(tris, f)
    w = clip_v[tris.slots[0], 3]
    b = raster.perspective_correct(screen, w)
    corners = tri[tris.slots[0]]
    points = b @ corners
    # the point lies on the ray through the pixel centre: its projection is the centre
    ndc = T.transform_points(proj, points)[:, :2]
    centre = np.column_stack([(f.i + 0.5) / 32 - 1, (f.j + 0.5) / 32 - 1])
    assert np.abs(ndc - centre).max() < 1e-4
    assert np.allclose(b.sum(axis=1), 1)
