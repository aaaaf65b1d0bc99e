import numpy as np

from shaderlab.reference import clip

RECT = (0, 0, 10, 10)


def test_cohen_sutherland_accepts_rejects_and_clips():
    assert clip.cohen_sutherland((1, 1), (9, 9), RECT) == ((1, 1), (9, 9))  # both 0000: accept
    assert clip.cohen_sutherland((-5, -1), (-1, 20), RECT) is None  # both LEFT: reject
    assert clip.cohen_sutherland((-5, 5), (15, 5), RECT) == ((0, 5), (10, 5))
    assert clip.cohen_sutherland((-2, -2), (12, 12), RECT) == ((0, 0), (10, 10))
    assert clip.cohen_sutherland((-5, 8), (8, -5), RECT) == ((0, 3), (3, 0))  # cuts the corner
    assert clip.cohen_sutherland((-5, 12), (12, 20), RECT) is None  # codes differ but miss
    assert clip.cohen_sutherland((5, 5), (5, 5), RECT) == ((5, 5), (5, 5))


def test_cohen_sutherland_outcodes():
    assert clip.outcode(5, 5, RECT) == clip.INSIDE
    assert clip.outcode(-1, 11, RECT) == clip.LEFT | clip.TOP
    assert clip.outcode(11, -1, RECT) == clip.RIGHT | clip.BOTTOM


def test_cohen_sutherland_agrees_with_dense_sampling():
    rng = np.random.default_rng(3)
    for _ in range(300):
        p0, p1 = rng.uniform(-8, 18, 2), rng.uniform(-8, 18, 2)
        result = clip.cohen_sutherland(p0, p1, RECT)
        t = np.linspace(0, 1, 4001)[:, None]
        pts = p0 + t * (p1 - p0)
        inside = np.all((pts >= 0) & (pts <= 10), axis=1)
        if result is None:
            assert inside.sum() <= 1
        else:
            q0, q1 = np.array(result)
            assert np.all((np.array(result) >= -1e-9) & (np.array(result) <= 10 + 1e-9))
            span = np.linalg.norm(q1 - q0)
            assert abs(span - inside.mean() * np.linalg.norm(p1 - p0)) < 0.02


def test_sutherland_hodgman_keeps_inside_and_cuts_each_plane():
    tri = np.array([[0, 0, 0, 1], [0.5, 0, 0, 1], [0, 0.5, 0, 1]], np.float32)
    poly, w, made = clip.clip_polygon(tri, np.eye(3))
    assert np.array_equal(poly, tri) and not made.any()
    big = np.array([[-3, -3, 0, 1], [3, -3, 0, 1], [0, 3, 0, 1]], np.float32)
    poly, w, made = clip.clip_polygon(big, np.eye(3))
    assert made.sum() >= 3  # every vertex of the clipped polygon here was made by clipping
    assert np.all(np.abs(poly[:, :2]) <= 1 + 1e-6)
    # the weights reproduce the clipped vertices from the original ones
    assert np.allclose(w @ big, poly, atol=1e-5)


def test_near_plane_clipping_handles_vertices_behind_the_eye():
    tri = np.array([[0, 0, -0.5, 1.0], [0.2, 0, 2.0, -1.0], [0, 0.2, 2.0, -1.0]], np.float32)
    tris, source, weights, made = clip.clip_triangles(tri[None])
    assert len(tris) >= 1 and np.all(source == 0)
    assert np.all(tris[..., 3] > 0)
    d = clip.plane_distances(tris)
    assert np.all(d >= -1e-6)


def test_clip_triangles_drops_outside_and_keeps_order():
    inside = [[0, 0, 0, 1], [0.5, 0, 0, 1], [0, 0.5, 0, 1]]
    outside = [[2, 2, 0, 1], [3, 2, 0, 1], [2, 3, 0, 1]]
    straddle = [[0, 0, 0, 1], [3, 0, 0, 1], [0, 3, 0, 1]]
    tris, source, _, _ = clip.clip_triangles(np.array([straddle, outside, inside], np.float32))
    assert list(source) == sorted(source) and 1 not in source and {0, 2} <= set(source)


def test_a_vertex_exactly_on_a_plane_is_kept_as_it_is():
    """x = w exactly is inside (distance 0 >= 0): the vertex stays, unmade (the edge from
    the outside vertex meets the plane there too, which makes a copy of it)."""
    tri = np.array([[1, 0, 0, 1], [0, 0.5, 0, 1], [1.5, -0.5, 0, 1]], np.float32)
    poly, _, made = clip.clip_polygon(tri, np.eye(3))
    on_plane = np.all(poly == tri[0], axis=1)
    assert (on_plane & ~made).sum() == 1
    assert np.all(poly[:, 0] <= poly[:, 3])


def test_clipped_fans_keep_the_orientation_of_their_triangle():
    """Every triangle of a clipped polygon's fan winds the way its source did, so back-face
    culling treats the pieces as it would the whole."""
    rng = np.random.default_rng(5)
    for _ in range(50):
        tri = np.column_stack([rng.uniform(-3, 3, (3, 2)), np.zeros(3), np.ones(3)]).astype(np.float32)
        tris, source, _, _ = clip.clip_triangles(tri[None])

        def area(t):
            return (t[1, 0] - t[0, 0]) * (t[2, 1] - t[0, 1]) - (t[2, 0] - t[0, 0]) * (t[1, 1] - t[0, 1])

        for piece in tris:
            if abs(area(piece)) > 1e-6:
                assert np.sign(area(piece)) == np.sign(area(tri))
