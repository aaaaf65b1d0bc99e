"""Then as a picture: the student's functions draw a small scene, beside the reference's
picture of it, the GPU's where the GPU draws the same thing, and the differences.

A Picture names one of the exercise's functions, the calls that draw its scene (sent to
the contained child like any case), how to turn the answers into an image, and, where a
GPU twin exists, the scene as shaderlab.gl renders it. The pictures are feedback, not
points: the function-by-function cases are the score.

    edges       coverage: a fan of eight triangles whose shared edges pass through pixel
                centres; each pixel must be drawn by exactly one (the GPU's triangle ids too)
    zbuffer     zbuffer_gl: two overlapping triangles' fragments, the nearer kept (GPU: the
                same triangles through the depth test)
    lines       bresenham: a fan of segments in all eight octants
    mandelbrot  escape_time: the largest public view of the set
    clipping    clip_triangle: a triangle across the near plane with a vertex behind the eye,
                the student's polygon filled (the GPU clips and fills the triangle itself)
    shading     phong_shading: a sphere, every pixel lit from its face and barycentric weights
    loop        subdivide: a bumpy icosphere subdivided once, flat-shaded (the student's mesh
                drawn by the reference renderer; the GPU draws the reference's mesh)

Images are [j, i] with row 0 at the bottom, as the exercises index them; the PNGs are
flipped so that y points up on screen.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from shaderlab.conventions import DEPTH_MAX
from shaderlab.lab.course.model import COURSE

PALETTE = np.array(
    [[230, 159, 0], [86, 180, 233], [0, 158, 115], [240, 228, 66], [0, 114, 178], [213, 94, 0], [204, 121, 167]]
    + [[150, 150, 150]],
    np.uint8,
)
OVERLAP, EMPTY = -2, -1
"""Ids in a picture's id image: a pixel drawn more than once, a pixel drawn by none."""
COLOR_TOLERANCE = 2
"""Colour pictures (H, W, 3): a pixel differs when a channel differs by more than this
(unorm8 units; the twins' flat-shading bound is 1, and the student's arithmetic may round
the last bit of a position the other way)."""


def _differing(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    if a.ndim == 3:
        return np.abs(a.astype(int) - b.astype(int)).max(axis=2) > COLOR_TOLERANCE
    return a != b


@dataclass(frozen=True)
class Picture:
    exercise: str
    function: str
    title: str
    calls: Callable  # () -> [args tuple, ...]
    reference: Callable  # () -> [answer, ...], the reference's answers to the calls
    image: Callable  # [answer, ...] -> an id image (H, W) int ([j, i], row 0 at the bottom)
    gpu: Callable | None = None  # (backend) -> the GPU's id image of the same scene, the ambiguous pixels


@dataclass
class PictureResult:
    title: str
    student: np.ndarray | None  # id images
    reference: np.ndarray
    gpu: np.ndarray | None = None
    ambiguous: np.ndarray | None = None  # where the GPU may legally differ from the course's rules
    message: str = ""  # why the student's or the GPU's picture is missing

    @property
    def differ(self) -> int | None:
        return None if self.student is None else int(_differing(self.student, self.reference).sum())

    @property
    def differ_gpu(self) -> int | None:
        """Pixels where the student's and the GPU's differ, outside the ambiguous ones."""
        if self.student is None or self.gpu is None:
            return None
        judged = ~self.ambiguous if self.ambiguous is not None else True
        return int((_differing(self.student, self.gpu) & judged).sum())

    def text(self) -> str:
        if self.student is None:
            return f"Picture ({self.title}): not drawn: {self.message}"
        pixels = self.reference.shape[0] * self.reference.shape[1]
        out = f"Picture ({self.title}): {self.differ} of {pixels} pixels differ from the reference's"
        if self.gpu is not None:
            ambiguous = 0 if self.ambiguous is None else int(self.ambiguous.sum())
            out += f", {self.differ_gpu} from the GPU's ({ambiguous} where the driver's rules may legally differ not judged)"
        return out + (f" ({self.message})" if self.message else "")


PICTURES: dict = {}


def _register(picture: Picture):
    if picture.exercise not in COURSE or picture.function not in [f.name for f in COURSE[picture.exercise].functions]:
        raise ValueError(f"picture of {picture.exercise}.{picture.function}: no such course function")
    PICTURES[picture.exercise] = picture


def _function(exercise, name):
    return next(f for f in COURSE[exercise].functions if f.name == name)


def draw(picture: Picture, answers: list, with_gpu: bool = True, backend: str | None = None) -> PictureResult:
    """The picture from the child's answers (sandbox.Answer per call); the GPU's on the
    headless GL `backend` (the default one when None)."""
    reference = picture.image(picture.reference())
    student: np.ndarray | None = None
    message = ""
    failed = next((a for a in answers if a.status != "ok"), None)
    if failed is not None:
        message = failed.message
    else:
        try:
            drawn = np.asarray(picture.image([a.value for a in answers]))
            if drawn.shape == reference.shape:
                student = drawn
            else:
                message = f"the answers make a {drawn.shape} picture, not {reference.shape}"
        except Exception as exc:  # the answers' shapes were wrong: say so, draw nothing
            message = f"the answers do not make a picture ({type(exc).__name__}: {exc})"
    result = PictureResult(picture.title, student, reference, message=message)
    if with_gpu and picture.gpu is not None:
        try:
            result.gpu, result.ambiguous = picture.gpu(backend)
        except Exception as exc:  # no GL driver here: the picture goes on without the GPU's
            result.message = (result.message + "; " if result.message else "") + f"no GPU picture: {exc}"
    return result


def rgb(ids: np.ndarray) -> np.ndarray:
    """An id image as colours, flipped so that row 0 is the top: ids from the palette,
    EMPTY black, OVERLAP white (a colour picture only flipped)."""
    if ids.ndim == 3:
        return ids[::-1]
    out = np.zeros(ids.shape + (3,), np.uint8)
    drawn = ids >= 0
    out[drawn] = PALETTE[ids[drawn] % len(PALETTE)]
    out[ids == OVERLAP] = 255
    return out[::-1]


def difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Red where the two pictures differ, grey where they agree on something drawn."""
    wrong = _differing(a, b)
    out = np.zeros(a.shape[:2] + (3,), np.uint8)
    out[~wrong & ((a != EMPTY) if a.ndim == 2 else (a.max(axis=2) > 0))] = 60
    out[wrong] = (255, 40, 40)
    return out[::-1]


# --- the scenes ---------------------------------------------------------------------------------------------

W, H = 64, 48


def _fan():
    """Eight counter-clockwise triangles around a pixel centre; the shared edges run
    horizontally, vertically and diagonally through pixel centres (the fill rule decides)."""
    c = np.array([32.5, 24.5])
    ring = [c + r for r in ([20, 0], [14, 14], [0, 20], [-14, 14], [-20, 0], [-14, -14], [0, -20], [14, -14])]
    return [np.array([c, ring[k], ring[(k + 1) % 8]]) for k in range(8)]


def _ids_from_coverage(images):
    count = np.sum([np.asarray(im, bool) for im in images], axis=0)
    ids = np.argmax(np.array(images, bool), axis=0)
    return np.where(count == 0, EMPTY, np.where(count > 1, OVERLAP, ids))


def _gpu_ids(triangles, depths=None, backend=None):
    """shaderlab.gl's triangle ids of 2D triangles in window coordinates (y up), [j, i], and
    the pixels where the driver may legally differ from the course's rules."""
    from shaderlab import gl, reference
    from shaderlab.reference.scene import Camera, Mesh, RenderOptions, Scene

    positions = []
    for k, tri in enumerate(triangles):
        z = np.zeros(3) if depths is None else np.asarray(depths[k], float)
        positions += [[2 * x / W - 1, 2 * y / H - 1, zz] for (x, y), zz in zip(tri, z)]
    mesh = Mesh(positions=np.array(positions, float), faces=np.arange(len(positions)).reshape(-1, 3))
    scene = Scene(meshes=(mesh,), lights=(), camera=Camera(view=np.eye(4), projection=np.eye(4)))
    renderer = gl.default_renderer() if backend is None else gl.Renderer(backend)
    options = RenderOptions(width=W, height=H, outputs=("triangle_id", "depth"))
    try:
        frame = renderer.render(scene, options)
        profile = renderer.profile
    finally:
        if backend is not None:
            renderer.release()
    # GL leaves to the driver which triangle owns a centre on a shared edge (softpipe's
    # probed fill rule is top-right, the course's and llvmpipe's top-left): not judged are
    # the pixels where the reference under the driver's profile differs from the course's
    # rules, and those it marks ambiguous.
    driver = reference.render(scene, dataclasses.replace(options, profile=profile))
    course = reference.render(scene, options)
    legal = np.asarray(driver.ambiguous) | (np.asarray(driver.triangle_id) != np.asarray(course.triangle_id))
    return np.asarray(frame.triangle_id)[::-1].astype(int), legal[::-1]


_register(
    Picture(
        "edges",
        "coverage",
        "a fan of eight triangles sharing edges through pixel centres",
        lambda: [(t, W, H) for t in _fan()],
        lambda: [_function("edges", "coverage").expect(t, W, H) for t in _fan()],
        _ids_from_coverage,
        lambda backend: _gpu_ids(_fan(), backend=backend),
    )
)

_PAIR = [np.array([[6.25, 4.5], [58.0, 10.75], [30.5, 44.0]]), np.array([[20.5, 30.25], [14.0, 6.0], [54.75, 26.5]])]
_PAIR_Z = [np.array([0.5, 0.5, 0.5]), np.array([-0.4, 0.1, 0.3])]  # NDC z: the second is nearer everywhere


def _pair_fragments():
    """(i, j, z, triangle) of the pair's fragments, the far triangle's first: coverage by
    the reference, z the NDC plane at the centre mapped to a 24-bit depth."""
    expect = _function("edges", "coverage").expect
    out = []
    for k, (tri, z) in enumerate(zip(_PAIR, _PAIR_Z)):
        j, i = np.nonzero(expect(tri, W, H))
        a, b, c = tri
        px, py = i + 0.5, j + 0.5

        def edge(p, q):  # E(p, q) at the centres: twice the signed area of (p, q, centre)
            return (q[0] - p[0]) * (py - p[1]) - (q[1] - p[1]) * (px - p[0])

        area = (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
        lb, lc = edge(c, a) / area, edge(a, b) / area  # the weights of b and c
        zn = z[0] + lb * (z[1] - z[0]) + lc * (z[2] - z[0])
        out.append((i, j, np.round((zn / 2 + 0.5) * DEPTH_MAX).astype(np.int64), np.full(len(i), k)))
    return [np.concatenate(parts) for parts in zip(*out)]


def _pair_ids(answers):
    _, index = answers[0]
    triangle = _pair_fragments()[3]
    index = np.asarray(index)
    return np.where(index >= 0, triangle[np.clip(index, 0, len(triangle) - 1)], EMPTY)


def _pair_call():
    i, j, z, _ = _pair_fragments()
    return (i, j, z, W, H)


_register(
    Picture(
        "zbuffer",
        "zbuffer_gl",
        "two overlapping triangles, the nearer kept",
        lambda: [_pair_call()],
        lambda: [_function("zbuffer", "zbuffer_gl").expect(*_pair_call())],
        _pair_ids,
        lambda backend: _gpu_ids(_PAIR, _PAIR_Z, backend),
    )
)


def _segments():
    angles = np.arange(24) * 2 * np.pi / 24 + 0.1
    return [(32, 24, int(round(32 + 22 * np.cos(a))), int(round(24 + 22 * np.sin(a)))) for a in angles]


def _lit(answers):
    ids = np.full((H, W), EMPTY)
    for k, pixels in enumerate(answers):
        p = np.asarray(pixels, int).reshape(-1, 2)
        ids[p[:, 1], p[:, 0]] = np.where(ids[p[:, 1], p[:, 0]] == EMPTY, k % 8, 7)  # grey where segments meet
    return ids


_register(
    Picture(
        "lines",
        "bresenham",
        "a fan of 24 segments, every octant",
        _segments,
        lambda: [_function("lines", "bresenham").expect(*s) for s in _segments()],
        _lit,
    )
)


def _view_case():
    """The largest of escape_time's public kinds of view (drawn at a seed of the picture's own)."""
    cases = _function("mandelbrot", "escape_time").cases(np.random.default_rng(0), False)
    return max(cases, key=lambda c: np.size(c.args[0]))


def _bands(answers):
    counts = np.asarray(answers[0])
    iterations = _view_case().args[2]
    return np.where(counts >= iterations, EMPTY, counts % 7)


_register(
    Picture(
        "mandelbrot",
        "escape_time",
        "the largest public view of the Mandelbrot set, bands of escape time",
        lambda: [_view_case().args],
        lambda: [_function("mandelbrot", "escape_time").expect(*_view_case().parent_args)[0]],
        _bands,
    )
)


def _bumpy_ball():
    """An icosphere with a fixed bump, closed: Loop's interior rules at valences 5 and 6."""
    from shaderlab import shapes

    v, f = shapes.icosphere(1)
    return v * (1 + 0.25 * np.sin(3 * v[:, :1]) * np.cos(2 * v[:, 1:2])), f


def _mesh_scene(vertices, faces):
    from shaderlab.reference.scene import Camera, Material, Mesh, PointLight, Scene

    v, f = np.asarray(vertices, float), np.asarray(faces)
    if v.ndim != 2 or v.shape[1] != 3 or f.ndim != 2 or f.shape[1] != 3 or f.min() < 0 or f.max() >= len(v):
        raise ValueError(f"not a triangle mesh: vertices {v.shape}, faces {f.shape}")
    mesh = Mesh(positions=v, faces=f.astype(np.int64), material=Material(color=(0.8, 0.7, 0.6)))
    camera = Camera.look_at(eye=(0.3, 0.4, 3.2), target=(0, 0, 0), fov_y=45.0, near=0.1, far=20.0)
    return Scene(meshes=(mesh,), lights=(PointLight(position=(2, 3, 4)),), camera=camera)


def _mesh_options():
    from shaderlab.reference.scene import RenderOptions

    return RenderOptions(width=W, height=W, shading="flat")


def _shaded(answers):
    from shaderlab import reference

    frame = reference.render(_mesh_scene(*answers[0]), _mesh_options())
    return np.asarray(frame.color)[::-1, :, :3]


def _shaded_gpu(backend):
    from shaderlab import gl, reference

    renderer = gl.default_renderer() if backend is None else gl.Renderer(backend)
    scene = _mesh_scene(*_function("loop", "subdivide").expect(*_bumpy_ball()))
    try:
        frame = renderer.render(scene, _mesh_options())
        profile = renderer.profile
    finally:
        if backend is not None:
            renderer.release()
    ambiguous = reference.render(scene, dataclasses.replace(_mesh_options(), profile=profile)).ambiguous
    return np.asarray(frame.color)[::-1, :, :3], np.asarray(ambiguous)[::-1]


_register(
    Picture(
        "loop",
        "subdivide",
        "a bumpy icosphere subdivided once, flat-shaded by the reference renderer",
        lambda: [_bumpy_ball()],
        lambda: [_function("loop", "subdivide").expect(*_bumpy_ball())],
        _shaded,
        _shaded_gpu,
    )
)


# A triangle across the near plane with a vertex behind the eye (w < 0), and past the right
# and top planes: what the GPU's clipper does before the divide by w.
_CROSSING = np.array([[-0.6, -0.7, 0.3, 1.0], [1.6, -0.2, 0.6, 1.2], [0.1, 1.4, -1.8, -0.6]])


def _polygon_scene(polygon):
    from shaderlab.reference.scene import Camera, Mesh, Scene

    p = np.asarray(polygon, float).reshape(-1, 4)
    if len(p) < 3:
        p = np.zeros((3, 4)) + [0, 0, 0, 1]  # nothing left: a point draws no pixel
    fan = np.array([[0, k, k + 1] for k in range(1, len(p) - 1)])
    # clip coordinates as positions: identity camera; w divided here, since Mesh positions are 3D
    mesh = Mesh(positions=p[:, :3] / p[:, 3:], faces=fan)
    return Scene(meshes=(mesh,), lights=(), camera=Camera(view=np.eye(4), projection=np.eye(4)))


def _covered(answers):
    from shaderlab import reference
    from shaderlab.reference.scene import RenderOptions

    frame = reference.render(_polygon_scene(answers[0]), RenderOptions(width=W, height=H, outputs=("triangle_id",)))
    return np.where(np.asarray(frame.triangle_id)[::-1] >= 0, 0, EMPTY)


def _crossing_scene():
    """The unclipped triangle for the twins' own clippers: three points and the matrix
    that takes them to _CROSSING's clip coordinates (w < 0 included)."""
    from shaderlab.reference.scene import Camera, Mesh, Scene

    points = np.array([[1.0, 0, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1], [0, 0, 0, 1]]).T
    clip = np.c_[_CROSSING.T, [0, 0, 0, 1]]  # the 4th point, the origin, goes to the eye's centre
    projection = clip @ np.linalg.inv(points)
    mesh = Mesh(positions=np.eye(3), faces=np.array([[0, 1, 2]]))
    return Scene(meshes=(mesh,), lights=(), camera=Camera(view=np.eye(4), projection=projection))


def _crossing_gpu(backend):
    from shaderlab import gl, reference
    from shaderlab.reference.scene import RenderOptions

    renderer = gl.default_renderer() if backend is None else gl.Renderer(backend)
    options = RenderOptions(width=W, height=H, outputs=("triangle_id",))
    try:
        frame = renderer.render(_crossing_scene(), options)
        profile = renderer.profile
    finally:
        if backend is not None:
            renderer.release()
    # the clippers' intersection points may round differently from the student's: the
    # pixels the reference twin marks ambiguous (under the driver's rules) are not judged
    twin = reference.render(_crossing_scene(), dataclasses.replace(options, profile=profile))
    return np.where(np.asarray(frame.triangle_id)[::-1] >= 0, 0, EMPTY), np.asarray(twin.ambiguous)[::-1]


_register(
    Picture(
        "clipping",
        "clip_triangle",
        "a triangle across the near plane, one vertex behind the eye, clipped then filled",
        lambda: [(_CROSSING,)],
        lambda: [_function("clipping", "clip_triangle").expect(_CROSSING)],
        _covered,
        _crossing_gpu,
    )
)


_EYE, _LIGHT = np.array([0.3, 0.4, 3.2]), np.array([2.0, 3.0, 4.0])
_MATERIAL = np.array([0.8, 0.5, 0.3, 0.1, 0.7, 0.5, 32.0])  # colour, ka, kd, ks, shininess


def _sphere_call():
    """phong_shading's arguments for every pixel of a sphere: its faces and barycentric
    weights there, from the reference renderer's G-buffer."""
    from shaderlab import reference, shapes
    from shaderlab.reference.scene import Camera, Mesh, RenderOptions, Scene

    v, f = shapes.icosphere(2)
    normals = v / np.linalg.norm(v, axis=1, keepdims=True)
    camera = Camera.look_at(eye=tuple(_EYE), target=(0, 0, 0), fov_y=45.0, near=0.1, far=20.0)
    scene = Scene(meshes=(Mesh(positions=v, faces=f),), lights=(), camera=camera)
    frame = reference.render(scene, RenderOptions(width=W, height=W, outputs=("triangle_id", "barycentrics")))
    ids, weights = np.asarray(frame.triangle_id)[::-1], np.asarray(frame.barycentrics, np.float64)[::-1]
    drawn = ids >= 0
    return (v, normals, f, ids[drawn].astype(np.int64), weights[drawn], _EYE, _LIGHT, _MATERIAL), drawn


def _sphere_image(answers):
    _, drawn = _sphere_call()
    colours = np.asarray(answers[0], float).reshape(-1, 3)
    out = np.zeros(drawn.shape + (3,), np.uint8)
    out[drawn] = np.rint(np.clip(colours, 0, 1) * 255).astype(np.uint8)
    return out


_register(
    Picture(
        "shading",
        "phong_shading",
        "a sphere, Phong-shaded at every pixel from the renderer's barycentric weights",
        lambda: [_sphere_call()[0]],
        lambda: [_function("shading", "phong_shading").expect(*_sphere_call()[0])],
        _sphere_image,
    )
)
