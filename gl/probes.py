"""Capability probes: before a Renderer is handed out, small scenes whose every pixel is
known in advance are drawn through each path a frame can take, and each path is judged
against that expectation, computed here with numpy and the shared model (the GPU twin
never imports the reference twin).

    capabilities = probes.run(renderer)     # a Capabilities record, also renderer.capabilities

A Renderer takes its record from gl/probe_cache.py, which runs the probes once per driver and
keeps what they found on disk. One probe is deferred (Probe.deferred, the ray tracer's: a
child process of up to 10 s): it runs when its feature is first asked for, once per driver.

Each probe is one record of the PROBES registry. Its check draws on the renderer and
returns None when the path works, or what went wrong. A probe that fails may have a
workaround (another way to draw the same thing): it is switched on (a field of the
renderer's Capabilities, which render.py, passes.py and programs.py dispatch on) and the
probe runs again, the other path judged by the same expectation. Where a required path
fails with no working alternative, ProbeError (a ContextError) names the driver, the path
and what failed; an optional one (MSAA) is marked unavailable, and asking for it raises
the same error.

Why the expectations are exact: each scene is drawn under the identity or an orthographic
camera with its vertices inside the view, so window coordinates are affine in position and
nothing is clipped (the shadow caster lies wholly behind the frame's camera). Then

  - the triangle a pixel (or texel) centre sees is an edge test and the depth order,
    judged only where no edge that can show there passes within EDGE_MARGIN pixels (1/8
    texel in a shadow map): no legal snapping or rounding moves an edge that far (half a
    subpixel: 1/32 pixel on softpipe's 1/16 grid);
  - depth is the visible triangle's plane. In the split scene, whose vertices lie on the
    pixel grid under the identity transform, a constant depth is exact but for the stored
    value's legal choice between the two nearest integers (one unit), and the sloped one
    is within comparison.derived_depth_bound without its snapping term; in a shadow map,
    within the derived bound plus the float32 vertex transform's rounding;
  - the G-buffer outputs are affine in window coordinates (w = 1): within their
    registered bounds (comparison.output_bound), far below a wrong attribute's error;
  - filtered colours are sampled where every bilinear weight is ½ (textures), or where
    the light's matrix gives each comparison's weight (shadows): within the registered
    colour bounds.

A probe therefore fails only when a path is broken, not when a driver rounds differently;
each check's docstring says which broken driver behaviour it catches. The judge_*
functions take frames, so tests/test_probes.py feeds them deliberately wrong ones, and
checks the expectations against the reference twin (tests may import both twins).

Measured on Mesa 22.3: llvmpipe (EGL and OSMesa) passes every probe; softpipe drops every
draw whose fragment stage reads gl_PrimitiveID when no geometry stage runs (the unlit,
Gouraud and Phong programs drew nothing), which the pass-through geometry stage of
gl/programs.py fixes; its sampler fetches texels from another tile where a bilinear
footprint straddles its texture tiles (51 units off on the probe; filtered in the
shader instead); its comparison sampler compares the filtered depth, so pcf2x2 penumbrae are hard
(weighted in the shader instead); it offers no multisampling (GL_MAX_SAMPLES 1); and its
interpreter does not finish the ray tracer's 4×4 probe frame (TRACE_BUDGET_S).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np

from shaderlab import conventions, transforms
from shaderlab.conventions import DEPTH_AMBIGUITY_UNITS, DEPTH_MAX, to_unorm8
from shaderlab.derived import light_cameras, mvp_matrix, texture_levels
from shaderlab.gl.context import ContextError
from shaderlab.registry import OUTPUTS, SHADING_MODES, TEXTURE_FILTERS, Registry
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, RenderOptions, Scene, Texture

SIZE = 16
"""Probe frames are SIZE × SIZE pixels (shadow maps SIZE² texels): big enough for every
stage, cheap everywhere."""

SPLIT_SIZE = 2 * SIZE
"""The split scene's frames are SPLIT_SIZE²: room for pixels EDGE_MARGIN from every edge."""

EDGE_MARGIN = 2.0
"""Pixels: coverage, ids and everything read at a pixel are judged only at centres at
least this far from every edge of the scene (the edge's line) that can show there."""

PASSED, WORKED_AROUND, UNAVAILABLE, DEFERRED = "passed", "worked around", "unavailable", "deferred"
OUTCOMES = (PASSED, WORKED_AROUND, UNAVAILABLE, DEFERRED)
"""DEFERRED: a deferred probe (Probe.deferred) not run yet: nothing has asked for its feature."""


class ProbeError(ContextError):
    """A path the renderer needs is broken on this driver and nothing else draws it."""


@dataclass(frozen=True)
class ProbeResult:
    name: str
    path: str
    outcome: str  # PASSED, WORKED_AROUND or UNAVAILABLE
    detail: str = ""  # what failed, and what was done about it

    def line(self) -> str:
        return f"{self.name:<26} {self.outcome}{': ' + self.detail if self.detail else ''}"


@dataclass(frozen=True)
class Capabilities:
    """What probing found out about a driver, and which workarounds it switched on: the
    record render.py, passes.py and programs.py dispatch on (Renderer.capabilities).

    fill_rule: the driver's fill rule (a conventions.FILL_RULES name), which the live
    profile takes. shader_linear: bilinear and trilinear textures are filtered in the
    shader with texelFetch, not by the sampler. shader_pcf2x2: pcf2x2 shadows are compared
    and weighted in the shader, not by the comparison sampler. geometry_passthrough:
    programs whose fragment stage reads gl_PrimitiveID get a pass-through geometry stage.
    unavailable: feature (a Probe.feature) -> why it does not work here (read-only).
    results: a ProbeResult per probe, in PROBES order. origin: how this process got the
    record (probed now, or read from the probe cache: gl/probe_cache.py), for `shaderlab
    doctor`; not part of what was found, so two records that differ only there are equal.

    Capabilities() is what a renderer assumes before probing: the default fill rule, no
    workaround, everything available."""

    fill_rule: str = conventions.FILL_RULE
    shader_linear: bool = False
    shader_pcf2x2: bool = False
    geometry_passthrough: bool = False
    unavailable: Mapping[str, str] = field(default_factory=dict)
    results: tuple[ProbeResult, ...] = ()
    origin: str = field(default="", compare=False)

    def __post_init__(self):
        object.__setattr__(self, "unavailable", MappingProxyType(dict(self.unavailable)))
        object.__setattr__(self, "results", tuple(self.results))


@dataclass(frozen=True)
class Workaround:
    """Another way to draw what a failing probe draws: apply(capabilities) -> the same
    capabilities with it switched on."""

    name: str
    apply: Callable[[Capabilities], Capabilities]
    description: str


@dataclass(frozen=True)
class Probe:
    """One path through the renderer. check(renderer) -> None when it works, else what
    failed; required: without it the renderer cannot work (else the feature is marked
    unavailable); feature: what a caller asks `Renderer.require` for; found(renderer):
    what a passing probe found out, for the report; deferred: an optional probe that costs
    more than all the others together and that few renders need (the ray tracer's), run
    by the first Renderer.require or unavailable() of its feature (settle()), not before
    a renderer is handed out."""

    name: str
    path: str
    check: Callable
    required: bool = True
    workaround: Workaround | None = None
    feature: str = ""
    found: Callable | None = None
    deferred: bool = False

    def __post_init__(self):
        if self.deferred and (self.required or not self.feature):
            raise ValueError(f"probe {self.name!r}: only an optional probe of a feature can be deferred")


PROBES: Registry[Probe] = Registry("capability probe")


def _pixel_centre(i: float) -> float:
    """The NDC x (or y) of pixel centre i of a SIZE-pixel frame: exact in float32."""
    return (i + 0.5) * 2.0 / SIZE - 1.0


def _options(renderer, **changes) -> RenderOptions:
    return RenderOptions(**{"width": SIZE, "height": SIZE, "profile": renderer.profile_named("exact"), **changes})


# --- Analytic rasterization: the edge test and the plane of each triangle ------------------------


def _edge_test(window: np.ndarray, x: np.ndarray, y: np.ndarray):
    """Triangles at window coordinates `window` (T, 3, 3) at points (x, y) (N,): the signed
    distance in pixels of each point from each triangle's nearest edge line, positive
    inside, (T, N), and its screen-space barycentrics, (T, N, 3)."""
    v = np.asarray(window, np.float64)
    x, y = np.asarray(x, np.float64)[None], np.asarray(y, np.float64)[None]
    area = (v[:, 1, 0] - v[:, 0, 0]) * (v[:, 2, 1] - v[:, 0, 1]) - (v[:, 2, 0] - v[:, 0, 0]) * (v[:, 1, 1] - v[:, 0, 1])
    weights, distances = [], []
    for k in range(3):  # the edge opposite corner k, from corner k + 1 to corner k + 2
        a, b = v[:, (k + 1) % 3, :2], v[:, (k + 2) % 3, :2]
        ex, ey = (b[:, 0] - a[:, 0])[:, None], (b[:, 1] - a[:, 1])[:, None]
        f = ex * (y - a[:, 1:2]) - ey * (x - a[:, 0:1])
        weights.append(f / area[:, None])
        distances.append(f * np.sign(area)[:, None] / np.hypot(ex, ey))
    return np.min(distances, axis=0), np.stack(weights, axis=-1)


def _gradients(window: np.ndarray) -> tuple:
    """Each triangle's window-depth gradient per pixel, (z_x (T,), z_y (T,))."""
    v = np.asarray(window, np.float64)
    d1, d2 = v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]
    area = d1[:, 0] * d2[:, 1] - d2[:, 0] * d1[:, 1]
    return (d1[:, 2] * d2[:, 1] - d2[:, 2] * d1[:, 1]) / area, (d1[:, 0] * d2[:, 2] - d2[:, 0] * d1[:, 2]) / area


@dataclass(frozen=True)
class Visible:
    """What each of N points sees of a list of triangles drawn in order with GL_LESS:
    index (N,) of the triangle, −1 for none; weights (N, 3) its screen-space barycentrics
    there; depth (N,) its window depth; clear (N,) whether the answer holds within the
    margin all round (only there is it exact)."""

    index: np.ndarray
    weights: np.ndarray
    depth: np.ndarray
    clear: np.ndarray


def visible(window: np.ndarray, x: np.ndarray, y: np.ndarray, margin: float = EDGE_MARGIN) -> Visible:
    """The triangle (window coordinates (T, 3, 3)) each point (x, y) sees: inside it, and
    nearest of those (the earliest where depths tie, as GL_LESS keeps it). The answer is
    clear where every triangle's edges are at least `margin` pixels away, but for a
    triangle behind the visible one all round (its edges cannot show there)."""
    x, y = np.ravel(x), np.ravel(y)
    v = np.asarray(window, np.float64)
    distance, weights = _edge_test(v, x, y)
    depth = (weights * v[:, None, :, 2]).sum(axis=2)  # every triangle's plane at every point, (T, N)
    nearest = np.where(distance > 0, depth, np.inf)
    index = np.argmin(nearest, axis=0)
    points = np.arange(len(x))
    hit = np.isfinite(nearest[index, points])
    zx, zy = _gradients(v)
    robust = hit & (distance[index, points] >= margin)
    change = (np.abs(zx[:, None] - zx[index][None]) + np.abs(zy[:, None] - zy[index][None])) * margin
    behind = robust[None] & (depth - depth[index, points][None] > change)
    return Visible(
        index=np.where(hit, index, -1),
        weights=np.where(hit[:, None], weights[index, points], np.nan),
        depth=np.where(hit, depth[index, points], np.nan),
        clear=((np.abs(distance) >= margin) | behind).all(axis=0),
    )


def depth_bound(window: np.ndarray, weights: np.ndarray, x, y, subpixel_bits: int, rounding) -> np.ndarray:
    """The depth bound (24-bit units) at points (x, y) of triangles `window` (N, 3, 3),
    given their barycentrics there: comparison.derived_depth_bound, plus the float32
    vertex transform's rounding of window z (`rounding`, window_triangles), without the
    snapping term for a triangle whose corners lie on the driver's subpixel grid (within
    float32 rounding: snapping leaves them where they are)."""
    from shaderlab.comparison import derived_depth_bound  # here: a warm start runs no probe (probe_cache)

    w = np.asarray(window, np.float64)
    step = 2.0**-subpixel_bits
    on_grid = (np.abs(w[..., :2] / step - np.rint(w[..., :2] / step)) < 1e-3).all(axis=(1, 2))
    snapped = derived_depth_bound(w, weights, x, y, subpixel_bits)
    exact = derived_depth_bound(w, weights, x, y, 30)
    return np.where(on_grid, exact, snapped) + rounding


def pixel_centres(width: int, height: int):
    """Window x and y of every pixel centre, (H, W) each, in frame order (row 0 at the top)."""
    return np.meshgrid(np.arange(width) + 0.5, height - 0.5 - np.arange(height))


def window_triangles(scene: Scene, width: int, height: int) -> tuple:
    """Every triangle of the scene in window coordinates (standard depth convention),
    exact in float64 from the float32 mvp each mesh is drawn with: (T, 3, 3), with each
    triangle's scene-wide id, mesh index, world corners (T, 3, 3), uv corners (T, 3, 2),
    and the float32 vertex transform's rounding of window z, in 24-bit units (T,)."""
    from shaderlab.comparison import EVALUATION_ULPS, FLOAT32_UNIT

    window, ids, meshes, world, uvs, rounding = [], [], [], [], [], []
    for k, (mesh, offset) in enumerate(zip(scene.meshes, scene.triangle_offsets)):
        mvp = mvp_matrix(scene, mesh).astype(np.float64)
        p = np.c_[np.asarray(mesh.positions, np.float64), np.ones(len(mesh.positions))]
        clip = p @ mvp.T
        ndc = clip[:, :3] / clip[:, 3:]
        win = np.c_[(ndc[:, 0] + 1) * width / 2, (ndc[:, 1] + 1) * height / 2, (ndc[:, 2] + 1) / 2]
        terms = np.abs(p * mvp[2]).sum(axis=1) + np.abs(ndc[:, 2:3] * p * mvp[3]).sum(axis=1)
        faces = np.asarray(mesh.faces)
        window.append(win[faces])
        ids.append(offset + np.arange(len(faces)))
        meshes.append(np.full(len(faces), k))
        world.append(transforms.transform_points(mesh.model, mesh.positions)[faces])
        uvs.append(
            (np.zeros((len(mesh.positions), 2)) if mesh.uvs is None else np.asarray(mesh.uvs, np.float64))[faces]
        )
        rounding.append(np.ceil(EVALUATION_ULPS * FLOAT32_UNIT * terms[faces].max(axis=1) / 2 * DEPTH_MAX))
    return tuple(np.concatenate(a) for a in (window, ids, meshes, world, uvs, rounding))


# --- The split scene: ids, depth, G-buffer outputs and MSAA ---------------------------------------

SPLIT_COLORS = ((1.0, 0.0, 0.0, 1.0), (0.0, 0.0, 1.0, 1.0))
"""The split scene's two mesh colours (exact in unorm8), over a black background."""


def split_scene() -> Scene:
    """Three triangles under the identity camera, vertices on the pixel grid, nothing
    clipped: A (constant depth) and B (sloped) split the left three quarters of the view
    along a diagonal through no pixel centre; C, a constant depth behind B, drawn last,
    shows right of them, above its slanted edge nothing. A is the second triangle of mesh 0
    (its first lies outside the view), so its id needs gl_PrimitiveID 1; B and C are mesh
    1's, ids 2 and 3, which need triangle_offset. Each triangle has its own corners with its
    face normal and uvs affine in position."""

    def triangle_mesh(corners, color):
        p = np.asarray(corners, np.float64).reshape(-1, 3)
        faces = np.arange(len(p)).reshape(-1, 3)
        n = np.cross(p[faces[:, 1]] - p[faces[:, 0]], p[faces[:, 2]] - p[faces[:, 0]])
        n /= np.linalg.norm(n, axis=1, keepdims=True)
        uv = np.c_[0.25 * p[:, 0] + 0.5, 0.75 - 0.5 * p[:, 1]]
        return Mesh(positions=p, faces=faces, normals=np.repeat(n, 3, axis=0), uvs=uv, material=Material(color=color))

    outside = [[2.0, 2.0, 0.0], [3.0, 2.0, 0.0], [2.0, 3.0, 0.0]]
    a = [[-1.0, -1.0, 0.25], [0.5, 1.0, 0.25], [-1.0, 1.0, 0.25]]
    b = [[-1.0, -1.0, -0.5], [0.5, -1.0, 0.0], [0.5, 1.0, 0.5]]
    c = [[0.0, -1.0, 0.75], [1.0, -1.0, 0.75], [1.0, 0.25, 0.75]]
    return Scene(
        meshes=(triangle_mesh([outside, a], SPLIT_COLORS[0]), triangle_mesh([b, c], SPLIT_COLORS[1])),
        camera=Camera(view=np.eye(4), projection=np.eye(4)),
        lights=(DirectionalLight(direction=(-0.3, -0.2, -1.0)),),
    )


@dataclass(frozen=True)
class SplitExpectation:
    """The split scene's frame, known in advance (frame order, row 0 at the top): ids and
    mesh_id (−1 where nothing is drawn), judged (where that is exact), window depth and
    its bound in 24-bit units (0 where nothing is drawn), and the float outputs (NaN
    where nothing is drawn) by name; color: the unlit colour (unorm8); palette (K, 4): the
    unlit colours of the background and each mesh."""

    triangle_id: np.ndarray
    mesh_id: np.ndarray
    judged: np.ndarray
    depth: np.ndarray
    depth_bound: np.ndarray
    outputs: dict
    color: np.ndarray
    palette: np.ndarray


_EXPECTED: dict = {}
"""Expectations computed once per process (they depend on the subpixel bits alone)."""


def split_expectation(subpixel_bits: int = conventions.SUBPIXEL_BITS) -> SplitExpectation:
    key = ("split", subpixel_bits)
    if key not in _EXPECTED:
        _EXPECTED[key] = _split_expectation(split_scene(), subpixel_bits)
    return _EXPECTED[key]


def _split_expectation(scene: Scene, subpixel_bits: int) -> SplitExpectation:
    window, ids, meshes, world, uvs, rounding = window_triangles(scene, SPLIT_SIZE, SPLIT_SIZE)
    px, py = pixel_centres(SPLIT_SIZE, SPLIT_SIZE)
    seen = visible(window, px, py)
    hit, k = seen.index >= 0, np.maximum(seen.index, 0)
    lam = np.where(hit[:, None], seen.weights, 0.0)
    bound = depth_bound(window[k], lam, px.ravel(), py.ravel(), subpixel_bits, rounding[k])
    # A constant depth under the identity transform is exact (z/2 + 1/2 of 0.25 or 0.75, a plane of
    # gradient 0) but for the stored value's legal choice between the two nearest integers.
    flat = np.all(window[k, :, 2] == window[k, :1, 2], axis=1)
    bound = np.where(flat, DEPTH_AMBIGUITY_UNITS, bound)
    normal = np.cross(world[:, 1] - world[:, 0], world[:, 2] - world[:, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    colors = np.array([to_unorm8((0.0, 0.0, 0.0, 1.0))] + [to_unorm8(m.material.color) for m in scene.meshes])
    outputs = {
        "position": (lam[:, :, None] * world[k]).sum(axis=1),
        "normal": normal[k],
        "uv": (lam[:, :, None] * uvs[k]).sum(axis=1),
        "barycentrics": lam,
    }
    shape = (SPLIT_SIZE, SPLIT_SIZE)
    return SplitExpectation(
        triangle_id=np.where(hit, ids[k], -1).reshape(shape),
        mesh_id=np.where(hit, meshes[k], -1).reshape(shape),
        judged=seen.clear.reshape(shape),
        depth=np.where(hit, seen.depth, 1.0).reshape(shape),
        depth_bound=np.where(hit, bound, 0).reshape(shape),
        outputs={
            name: np.where(hit[:, None], value, np.nan).reshape(shape + value.shape[1:])
            for name, value in outputs.items()
        },
        color=colors[np.where(hit, meshes[k] + 1, 0)].reshape(shape + (4,)),
        palette=colors,
    )


def judge_ids(frame, expected: SplitExpectation) -> str | None:
    """None when the frame's coverage and triangle ids are the expected ones wherever
    that is exact; else how many pixels differ."""
    ids, judged = frame.triangle_id, expected.judged
    if not (ids >= 0).any():
        return "nothing was drawn"
    coverage = judged & ((ids >= 0) != (expected.triangle_id >= 0))
    wrong = judged & (ids >= 0) & (expected.triangle_id >= 0) & (ids != expected.triangle_id)
    if coverage.any() or wrong.any():
        return (
            f"{int(coverage.sum())} pixels differ in coverage and {int(wrong.sum())} in triangle id from what the "
            f"edge test gives, of {int(judged.sum())} judged ({int((judged & (expected.triangle_id >= 0)).sum())} "
            f"covered)"
        )
    return None


def judge_depth(frame, expected: SplitExpectation) -> str | None:
    """None when the depth read back is 1.0 wherever nothing was drawn and the visible
    plane's, within its bound, wherever the expected triangle was drawn."""
    if (frame.depth[frame.triangle_id < 0] != 1.0).any():
        return "the depth buffer is not 1.0 where nothing was drawn"
    shown = expected.judged & (expected.triangle_id >= 0) & (frame.triangle_id == expected.triangle_id)
    if not shown.any():
        return "no pixel shows the expected triangle, so no depth could be compared"
    units = np.rint(frame.depth.astype(np.float64) * DEPTH_MAX) - np.rint(expected.depth * DEPTH_MAX)
    over = shown & (np.abs(units) > expected.depth_bound)
    if over.any():
        return (
            f"depth differs from the triangles' planes beyond the bound at {int(over.sum())} of {int(shown.sum())} "
            f"pixels (max {int(np.abs(units[over]).max())} units)"
        )
    return None


def judge_float_outputs(frame, expected: SplitExpectation, names) -> str | None:
    """None when ids and mesh ids are the expected ones, and each float output `names` is
    NaN where nothing was drawn and within its registered bound of the exact value where
    the expected triangle was."""
    from shaderlab.comparison import output_bound

    failure = judge_ids(frame, expected)
    if failure:
        return f"triangle_id: {failure}"
    shown = expected.judged & (expected.triangle_id >= 0)
    drawn = frame.triangle_id >= 0
    if (frame.mesh_id[shown] != expected.mesh_id[shown]).any() or (frame.mesh_id[~drawn] != -1).any():
        return "mesh_id is not the drawn mesh's index where drawn and -1 elsewhere"
    for name in names:
        got, want = getattr(frame, name).astype(np.float64), expected.outputs[name]
        if not np.isnan(got[~drawn]).all():
            return f"{name} is not NaN where nothing was drawn"
        bound = output_bound(name, want, shown)
        worst = float(np.abs(got[shown] - want[shown]).max())
        if not worst <= bound:
            return f"{name} differs from its exact value by up to {worst:.3g} (bound {bound:.3g})"
    return None


def judge_msaa(color: np.ndarray, expected: SplitExpectation, samples: int) -> str | None:
    """None when every pixel whose whole square shows one surface (or none) keeps its
    single-sample colour, and some pixel on an edge is a blend of two (a colour none of the
    scene's surfaces has)."""
    interior = msaa_interior()
    changed = (color != expected.color).any(axis=2) & interior
    if changed.any():
        return f"{int(changed.sum())} pixels inside triangles changed colour under {samples}× MSAA"
    blended = ~(color[:, :, None, :] == expected.palette[None, None]).all(axis=3).any(axis=2)
    if not blended.any():
        return f"{samples}× MSAA changed no edge pixel: the resolve did not blend"
    return None


def msaa_interior() -> np.ndarray:
    """Pixels whose whole square sees one triangle of the split scene, or none: the answer
    at the centre holds within √½ pixel all round (every point of the square is that
    near), so any sample a driver places in the pixel sees it."""
    if "msaa interior" not in _EXPECTED:
        window = window_triangles(split_scene(), SPLIT_SIZE, SPLIT_SIZE)[0]
        px, py = pixel_centres(SPLIT_SIZE, SPLIT_SIZE)
        clear = visible(window, px, py, margin=np.sqrt(0.5) + 1e-6).clear
        _EXPECTED["msaa interior"] = clear.reshape(SPLIT_SIZE, SPLIT_SIZE)
    return _EXPECTED["msaa interior"]


# --- The probes -----------------------------------------------------------------------------


def fill_rule_of(counts: np.ndarray) -> tuple:
    """(the fill rule's name, None), or (None, what is wrong), from the coverage counts of
    check_fill_rule's squares (row 0 at the top)."""
    counts = counts[::-1]  # row j = window y j
    shared_column, shared_row = counts[4:7, 7], counts[8, 3:6]
    if (counts > 1).any() or not (shared_column == 1).all() or not (shared_row == 1).all():
        return None, "shared edges are not drawn exactly once"
    left_owns_vertical = bool(counts[4:7, 2].all() and not counts[4:7, 12].any())
    right_owns_vertical = bool(counts[4:7, 12].all() and not counts[4:7, 2].any())
    bottom_owns_horizontal = bool(counts[3, 3:6].all() and not counts[13, 3:6].any())
    top_owns_horizontal = bool(counts[13, 3:6].all() and not counts[3, 3:6].any())
    if left_owns_vertical == right_owns_vertical or bottom_owns_horizontal == top_owns_horizontal:
        return None, "the pixel centres on the squares' outer edges follow no fill rule"
    # FILL_RULES are named for the image read back, row 0 at the top: y-up bottom is "top"
    name = ("top" if bottom_owns_horizontal else "bottom") + "-" + ("left" if left_owns_vertical else "right")
    if name not in conventions.FILL_RULES:
        return None, f"the driver's fill rule {name!r} is not one of {', '.join(conventions.FILL_RULES)}"
    return name, None


def fill_rule_scene() -> Scene:
    """Two pairs of squares sharing an edge through a column and a row of pixel centres
    (vertices at pixel centres, so exact everywhere), under the identity camera."""
    c = _pixel_centre
    p = np.array(
        [
            [c(2), c(3), 0],
            [c(7), c(3), 0],
            [c(7), c(8), 0],
            [c(2), c(8), 0],
            [c(12), c(3), 0],
            [c(12), c(8), 0],
            [c(7), c(13), 0],
            [c(2), c(13), 0],
        ]
    )
    # left square, right square (sharing x = 7), top square (sharing y = 8 with the left one)
    faces = np.array([[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2], [3, 2, 6], [3, 6, 7]])
    return Scene(meshes=(Mesh(positions=p, faces=faces),), camera=Camera(view=np.eye(4), projection=np.eye(4)))


def check_fill_rule(renderer) -> str | None:
    """fill_rule_scene(): which square owns the shared centres names the rule; every
    centre must be drawn exactly once. Catches a driver that draws a shared edge twice or
    not at all (cracks, double blending), or follows no rule. Records the rule in
    renderer.capabilities.fill_rule."""
    name, failure = fill_rule_of(renderer.coverage_count(fill_rule_scene(), _options(renderer)))
    if failure:
        return failure
    renderer.capabilities = dataclasses.replace(renderer.capabilities, fill_rule=name)
    return None


def check_clear(renderer) -> str | None:
    """An empty frame: the R32I attachment cleared to −1, colour to the background.
    Catches an integer attachment cleared through the float path (0 or garbage ids) and
    a colour clear that is not applied or converted wrong."""
    outside = np.array([[2.0, 2.0, 0.0], [3.0, 2.0, 0.0], [2.0, 3.0, 0.0]])  # outside the view
    mesh = Mesh(positions=outside, faces=np.array([[0, 1, 2]]))
    options = _options(renderer, background=(0.25, 0.5, 0.75, 1.0))
    frame = renderer.render(Scene(meshes=(mesh,), camera=Camera(view=np.eye(4), projection=np.eye(4))), options)
    if (frame.triangle_id != -1).any():
        return f"{int((frame.triangle_id != -1).sum())} pixels of an empty frame have a triangle id (not −1)"
    expected = to_unorm8(options.background)
    if (frame.color != expected).any():
        return f"the cleared colour is {frame.color[0, 0].tolist()}, not {expected.tolist()}"
    return None


def _split_frame(renderer, **changes):
    return renderer.render(split_scene(), _options(renderer, width=SPLIT_SIZE, height=SPLIT_SIZE, **changes))


def check_ids_without_geometry_stage(renderer) -> str | None:
    """Triangle ids from gl_PrimitiveID in a fragment stage with no geometry stage (unlit),
    on the split scene: exact by the edge test away from edges. Catches a driver that
    drops such draws (softpipe: nothing drawn), reads gl_PrimitiveID as 0 (A would be 1),
    numbers primitives across draws or loses the depth test (C, drawn last, would
    cover B)."""
    return judge_ids(_split_frame(renderer, shading="unlit"), split_expectation(renderer.info.subpixel_bits))


def check_ids_with_geometry_stage(renderer) -> str | None:
    """Triangle ids written by a geometry stage (flat shading's gl_PrimitiveID =
    gl_PrimitiveIDIn), judged as check_ids_without_geometry_stage. Catches a geometry
    stage whose primitive ids or emitted vertices are wrong."""
    return judge_ids(_split_frame(renderer, shading="flat"), split_expectation(renderer.info.subpixel_bits))


def check_every_shading_mode(renderer) -> str | None:
    """Every registered shading mode's program draws the split scene with the expected
    coverage, ids and depth. Catches a program the driver miscompiles or drops, or whose
    vertices or depths land elsewhere."""
    expected = split_expectation(renderer.info.subpixel_bits)
    for mode in SHADING_MODES:
        frame = _split_frame(renderer, shading=mode)
        failure = judge_ids(frame, expected) or judge_depth(frame, expected)
        if failure:
            return f"{mode}: {failure}"
    return None


def check_depth(renderer) -> str | None:
    """The 24-bit depth read back on the split scene: A's and C's constant depths (window
    0.625 and 0.875, exact) within one unit, B's sloped plane within the derived bound,
    and 1.0 where nothing was drawn. Catches a depth attachment of fewer bits (a 16-bit
    one misses by up to 128 units), a depth read-back converted wrong, a depth range or
    viewport transform that moves z, and an uncleared buffer."""
    return judge_depth(_split_frame(renderer), split_expectation(renderer.info.subpixel_bits))


def check_texture_levels(renderer) -> str | None:
    """A 12×6 trilinear texture: every mip level read back from the GPU is the one uploaded
    (derived.texture_levels). Catches mip levels of the wrong size (a 12×6 chain halves
    to odd sizes), lost or misplaced level uploads."""
    image = np.random.default_rng(3).integers(0, 256, (6, 12, 4), dtype=np.uint8)
    texture = Texture(image=image, filter="trilinear")
    with renderer.ctx:
        gl_texture = renderer.textures.get(texture)
        for k, level in enumerate(texture_levels(texture)):
            h, w = level.shape[:2]
            data = np.frombuffer(gl_texture.read(level=k), np.uint8).reshape(h, w, 4)
            if not np.array_equal(data, level):
                return f"mip level {k} ({w}×{h}) reads back differently from what was uploaded"
    return None


LINEAR_FILTERS = ("bilinear", "trilinear")
"""The sampler filters check_linear_filters draws: the upper half of the frame, then the lower."""


def linear_filter_scene() -> Scene:
    """Two quads, each half the view, of a 256² repeat-wrapped random texture: bilinear
    above, trilinear at λ = ½ (min_lod = max_lod) below, unlit white. Their uvs put every
    pixel centre at texel coordinate 32·(k + 1) − ½ of level 0 and 16·(k + 1) − ½ of level
    1: on a corner of its 2×2 footprint, all four weights ½ · ½, the footprint straddling
    a 32-texel tile boundary, and at k = 7 the wrap."""
    if "linear image" not in _EXPECTED:
        _EXPECTED["linear image"] = np.random.default_rng(5).integers(0, 256, (256, 256, 4), dtype=np.uint8)
    image = _EXPECTED["linear image"]
    a, b = 0.5 / 8, (SIZE + 0.5) / 8  # u at the left and right edges of the view
    lo, hi = 0.5 / 8, (SIZE / 2 + 0.5) / 8  # v at the bottom and the top of each half
    meshes = []
    for name, (y0, y1) in zip(LINEAR_FILTERS, ((0.0, 1.0), (-1.0, 0.0))):
        texture = Texture(image=image, filter=name, wrap="repeat")
        if name == "trilinear":
            texture = texture.with_(min_lod=0.5, max_lod=0.5)
        meshes.append(
            Mesh(
                positions=np.array([[-1, y0, 0], [1, y0, 0], [1, y1, 0], [-1, y1, 0]]),
                faces=np.array([[0, 1, 2], [0, 2, 3]]),
                uvs=np.array([[a, lo], [b, lo], [b, hi], [a, hi]]),
                material=Material(color=(1, 1, 1), texture=texture),
            )
        )
    return Scene(meshes=tuple(meshes), camera=Camera(view=np.eye(4), projection=np.eye(4)))


def linear_filter_expectation(scene: Scene) -> np.ndarray:
    """The exact colour (float, unorm8 units) of every pixel of linear_filter_scene: the
    mean of the four texels of each footprint (wrapped), for trilinear the mean of those
    of levels 0 and 1, alpha as the texels'."""
    out = np.zeros((SIZE, SIZE, 4))
    k = np.arange(SIZE // 2)  # pixel centres of a half, from its bottom
    for half, mesh in enumerate(scene.meshes):
        texture = mesh.material.texture
        used = texture_levels(texture)[: 2 if texture.filter == "trilinear" else 1]
        colour = np.zeros((SIZE // 2, SIZE, 4))
        for level in used:
            h, w = level.shape[:2]
            cols = (np.arange(SIZE)[:, None] + 1) * w // 8 - 1 + np.array([0, 1])  # each footprint's columns
            rows = (k[:, None] + 1) * h // 8 - 1 + np.array([0, 1])
            texels = level[rows[:, :, None, None] % h, cols[None, None, :, :] % w]  # (8, 2, 16, 2, 4)
            colour = colour + texels.astype(np.float64).mean(axis=(1, 3)) / len(used)
        out[half * SIZE // 2 : (half + 1) * SIZE // 2] = colour[::-1]  # frame rows run top down
    return out


def judge_linear_filters(color: np.ndarray, scene: Scene) -> str | None:
    """None when each half of the frame is within its filter's registered colour bound of
    the exact filtered colour."""
    d = np.abs(color.astype(np.float64) - linear_filter_expectation(scene)).max(axis=2)
    for half, mesh in enumerate(scene.meshes):
        name = mesh.material.texture.filter
        bound = TEXTURE_FILTERS[name].color_bound
        rows = d[half * SIZE // 2 : (half + 1) * SIZE // 2]
        if (rows > bound).any():
            return (
                f"{name}: {int((rows > bound).sum())} of {rows.size} pixels beyond the bound {bound} of the exact "
                f"filtered colour (max {rows.max():.3g})"
            )
    return None


def check_linear_filters(renderer) -> str | None:
    """Bilinear and trilinear sampling (or, with the shader filtering on, the shader's
    texelFetch filters) of linear_filter_scene, one render: every weight is ½, so the
    expected colour is the exact mean of known texels. Catches a sampler that fetches
    from the wrong tile (softpipe, 51 units off), wraps wrongly, weighs wrongly or ignores
    the LOD range."""
    scene = linear_filter_scene()
    return judge_linear_filters(renderer.render(scene, _options(renderer)).color, scene)


def shadow_scene(lights: int = 1) -> Scene:
    """A 2×2 ground square at y = 0 under a smaller, tilted square (its shadow caster, drawn
    first), lit straight down by a directional light; seen straight down through an
    orthographic camera whose view is the ground (nothing clipped), from below the caster
    (so only its shadow shows). The scene's bounds make the light's map span x, z in
    [−1.5, 1.5], 3/16 a texel: the caster's edges lie on texel boundaries. lights=2 adds
    a slanted directional light (a second map face, blitted into the atlas)."""
    caster = Mesh(
        positions=np.array(
            [[-0.375, 0.75, -0.1875], [0.1875, 1.0, -0.1875], [0.1875, 1.0, 0.5625], [-0.375, 0.75, 0.5625]]
        ),
        faces=np.array([[0, 2, 1], [0, 3, 2]]),
        material=Material(color=(0.8, 0.3, 0.2), ks=0.0),
    )
    ground = Mesh(
        positions=np.array([[-1.0, 0.0, -1.0], [1.0, 0.0, -1.0], [1.0, 0.0, 1.0], [-1.0, 0.0, 1.0]]),
        faces=np.array([[0, 2, 1], [0, 3, 2]]),
        normals=np.array([[0.0, 1.0, 0.0]] * 4),
        material=Material(color=(1.0, 1.0, 1.0), ka=0.2, kd=0.6, ks=0.0),
    )
    camera = Camera(
        view=transforms.look_at((0.0, 0.5, 0.0), (0.0, 0.0, 0.0), up=(0.0, 0.0, -1.0)),
        projection=transforms.orthographic(-1.0, 1.0, -1.0, 1.0, 0.1, 1.0),
    )
    sun = (DirectionalLight(direction=(0.0, -1.0, 0.0)), DirectionalLight(direction=(0.5, -1.0, 0.25)))
    return Scene(meshes=(caster, ground), lights=sun[:lights], camera=camera)


def shadow_map_expectation(scene: Scene, light, resolution: int, subpixel_bits: int) -> tuple:
    """The shadow map of `light` (its derived.light_cameras face), known in advance, texel
    order (row 0 at the bottom): (stored 24-bit depths (R, R), their bound, judged)."""
    (camera,) = light_cameras(light, scene)
    face = Scene(meshes=scene.meshes, camera=camera)
    window, _, _, _, _, rounding = window_triangles(face, resolution, resolution)
    x, y = np.meshgrid(np.arange(resolution) + 0.5, np.arange(resolution) + 0.5)
    seen = visible(window, x, y, margin=1 / 8)
    hit, k = seen.index >= 0, np.maximum(seen.index, 0)
    lam = np.where(hit[:, None], seen.weights, 0.0)
    bound = depth_bound(window[k], lam, x.ravel(), y.ravel(), subpixel_bits, rounding[k])
    shape = (resolution, resolution)
    depth = np.where(hit, np.rint(np.where(hit, seen.depth, 1.0) * DEPTH_MAX), DEPTH_MAX)
    return depth.reshape(shape), np.where(hit, bound, 0).reshape(shape), seen.clear.reshape(shape)


def judge_shadow_maps(maps, expected) -> str | None:
    """None when each light's map is within its bound of the expected one wherever that
    is exact (a map of one face per directional light)."""
    for k, (got, (depth, bound, judged)) in enumerate(zip(maps, expected)):
        if got.shape[0] != 1:
            return f"light {k}: {got.shape[0]} faces, not one"
        over = judged & (np.abs(got[0].astype(np.int64) - depth) > bound)
        if over.any():
            return (
                f"light {k}: {int(over.sum())} of {int(judged.sum())} shadow-map texels differ from the planes "
                f"beyond the bound (max {int(np.abs(got[0] - depth)[over].max())} units)"
            )
    return None


def check_shadow_atlas(renderer) -> str | None:
    """Both faces of shadow_scene(lights=2) (SIZE² each) rendered, the first in place, the
    second blitted into its atlas tile, and read back: every texel the ground's constant
    depth, the caster's sloped plane or the cleared 2²⁴ − 1, within the derived bound.
    Catches a face rendered with the wrong matrix, depth test or depth range, a blit to
    the wrong tile or of the wrong size, flipped, and a depth read-back of fewer bits."""
    scene, options = shadow_scene(lights=2), _options(renderer, shading="phong", shadows=True, shadow_resolution=SIZE)
    expected = [shadow_map_expectation(scene, light, SIZE, renderer.info.subpixel_bits) for light in scene.lights]
    return judge_shadow_maps(renderer.shadow_maps(scene, options), expected)


def shadow_filter_expectation(scene: Scene) -> tuple:
    """The pcf2x2 frame of shadow_scene(), known in advance: (colour (H, W, 3) in unorm8
    units, float; visibility (H, W)). Each pixel sees the ground at a point the camera's
    matrix gives; the light's matrix gives its lookup in the map, whose texels are the
    caster's where their centres lie over it (its edges on texel boundaries, so exact),
    and the four comparisons around the lookup (lit but under the caster) are weighted
    bilinearly. With the light along the ground's normal and ks = 0 the Phong colour is
    material · (ka + kd · visibility)."""
    ground, light = scene.meshes[1], scene.lights[0]
    px, py = pixel_centres(SIZE, SIZE)
    ndc = np.stack([px / SIZE * 2 - 1, py / SIZE * 2 - 1], axis=-1)
    inverse = np.linalg.inv(scene.camera.projection @ scene.camera.view)
    ends = [np.c_[ndc.reshape(-1, 2), np.full(SIZE * SIZE, z), np.ones(SIZE * SIZE)] @ inverse.T for z in (-1, 1)]
    near, far = (e[:, :3] / e[:, 3:] for e in ends)
    points = near + (far - near) * (near[:, 1:2] / (near[:, 1:2] - far[:, 1:2]))  # on the ground, y = 0
    (camera,) = light_cameras(light, scene)
    to_map = camera.projection @ camera.view

    def map_xy(p):
        clip = np.c_[p, np.ones(len(p))] @ to_map.T
        return (clip[:, :2] / clip[:, 3:] + 1) / 2 * SIZE

    corners = map_xy(np.asarray(scene.meshes[0].positions, np.float64))
    lo, hi = corners.min(axis=0), corners.max(axis=0)
    centres = np.arange(SIZE) + 0.5
    shaded_x = (centres > lo[0]) & (centres < hi[0])
    shaded_y = (centres > lo[1]) & (centres < hi[1])
    lit = ~(shaded_y[:, None] & shaded_x[None, :])  # (row j, column i), texel order
    cell = np.clip(map_xy(points), 0.5, SIZE - 0.5) - 0.5
    base = np.minimum(np.floor(cell).astype(int), SIZE - 2)
    w = cell - base
    i, j = base[:, 0], base[:, 1]
    visibility = (
        (1 - w[:, 1]) * ((1 - w[:, 0]) * lit[j, i] + w[:, 0] * lit[j, i + 1])
        + w[:, 1] * ((1 - w[:, 0]) * lit[j + 1, i] + w[:, 0] * lit[j + 1, i + 1])
    ).reshape(SIZE, SIZE)
    m = ground.material
    colour = np.asarray(m.color[:3]) * np.asarray(light.color) * light.intensity
    value = np.clip(colour * (m.ka + m.kd * visibility[:, :, None]), 0, 1) * conventions.COLOR_MAX
    return value, visibility


def judge_shadow_filter(color: np.ndarray, scene: Scene) -> str | None:
    """None when every pixel is within the Phong bound of the expected colour, and the
    penumbra (visibility strictly between 0 and 1) is where the frame shows it."""
    value, visibility = shadow_filter_expectation(scene)
    d = np.abs(color[:, :, :3].astype(np.float64) - value).max(axis=2)
    bound = SHADING_MODES["phong"].color_bound
    if (d > bound).any():
        penumbra = (visibility > 0) & (visibility < 1)
        return (
            f"{int((d > bound).sum())} of {d.size} pixels beyond the Phong bound {bound} of the colour the 2×2 "
            f"weighted comparisons give ({int((penumbra & (d > bound)).sum())} of the {int(penumbra.sum())} "
            f"in the penumbra; max {d.max():.3g})"
        )
    return None


def check_shadow_filter(renderer) -> str | None:
    """pcf2x2 (the comparison sampler's bilinearly weighted 2×2, or with the shader pcf2x2
    on, the shader's) on shadow_scene()'s 16² map, seen at SIZE²: lit, shadowed and
    penumbra pixels of exactly known visibility, every comparison far from its threshold
    (the ground is square to the light, so its own texels hold its depth at every lookup
    and the bias keeps it lit). Catches a comparison sampler that compares the filtered
    depth (softpipe: penumbra pixels lit or shadowed whole, up to 140 units off), weighs or
    places its footprint wrongly, or ignores the comparison."""
    scene = shadow_scene()
    options = _options(renderer, shading="phong", shadows=True, shadow_resolution=SIZE, shadow_filter="pcf2x2")
    return judge_shadow_filter(renderer.render(scene, options).color, scene)


def check_msaa(renderer) -> str | None:
    """Multisampled colour of the split scene (unlit), resolved by the driver: pixels
    whose whole square shows one surface keep its exact unlit colour, and some edge
    pixels are blends. Catches a resolve that averages wrongly or not at all, and
    samples that land outside their pixel."""
    samples = min(4, renderer.info.max_samples)
    if samples < 2:
        return f"the driver offers {renderer.info.max_samples} sample(s) (GL_MAX_SAMPLES)"
    frame = _split_frame(renderer, shading="unlit", msaa=samples, outputs=("color",))
    return judge_msaa(frame.color, split_expectation(renderer.info.subpixel_bits), samples)


TRACE_SIZE = 4
"""The ray-tracing probe's frames are TRACE_SIZE² pixels: cheap wherever the tracer runs."""

TRACE_BUDGET_S = 10.0
"""Seconds the ray-tracing probe's process may take, start-up, probes and both traces
included. A draw call cannot be interrupted, so the trace runs in a child process
(gl/trace_probe.py) that is killed at the budget. Measured on Mesa 22.3 (the child prints
its time: `python -m shaderlab.gl.trace_probe`): llvmpipe finishes in about a second, the
traces themselves in milliseconds; softpipe does not finish trace_scene()'s frame at all
within minutes (2×3 pixels of a sphere over a floor ran past 150 s, while each 1×3 or 2×2
part of it took 40 ms), so any real frame would not either. The probe is deferred: it runs
when ray tracing is first asked for (the first render with illumination="global" on the
GPU, or `shaderlab doctor`), once per driver (the result is cached), and only there does a
first softpipe user wait the budget out: 10 s is ten times llvmpipe's measured second, for
a loaded machine."""

TRACE_CHILD = "_SHADERLAB_TRACE_PROBE_CHILD"
"""Set in the child's environment: there the probe traces in-process."""


def trace_scene() -> Scene:
    """A mirror sphere (an icosphere) over a floor triangle under the identity camera:
    primary rays along −z whose hits are an edge test (visible()), and, within one 2×2
    quad, rays that diverge (sphere, floor, background; reflected and shadow rays), which
    softpipe's interpreter does not trace to the end."""
    from shaderlab import shapes

    p, f = shapes.icosphere(1)
    sphere = Mesh(positions=p * 0.55 + [0.1, 0.15, 0.0], faces=f, material=Material(reflectivity=0.5), name="sphere")
    floor = Mesh(
        positions=np.array([[-0.95, -0.95, 0.5], [0.95, -0.95, 0.5], [-0.95, 0.95, 0.5]]),
        faces=np.array([[0, 1, 2]]),
        normals=np.tile([0.0, 0.0, 1.0], (3, 1)),
        material=Material(color=(0.6, 0.6, 0.5, 1.0)),
        name="floor",
    )
    return Scene(
        meshes=(sphere, floor),
        camera=Camera(view=np.eye(4), projection=np.eye(4)),
        lights=(DirectionalLight(direction=(0.3, -0.4, 1.0)),),
    )


def judge_trace(frame) -> str | None:
    """None when the traced frame's ids are trace_scene()'s wherever that is clear (a
    quarter pixel from the edges: the tracer does not snap) and some rays hit something,
    and the background's colour where nothing was hit; else what went wrong."""
    window, ids, *_ = window_triangles(trace_scene(), TRACE_SIZE, TRACE_SIZE)
    d1, d2 = window[:, 1, :2] - window[:, 0, :2], window[:, 2, :2] - window[:, 0, :2]
    seen_edge_on = np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0]) < 1e-9  # the sphere's rim: no ray hits them
    window, ids = window[~seen_edge_on], ids[~seen_edge_on]
    px, py = pixel_centres(TRACE_SIZE, TRACE_SIZE)
    seen = visible(window, px, py, margin=0.25)
    expected = np.where(seen.index >= 0, ids[np.maximum(seen.index, 0)], -1).reshape(TRACE_SIZE, TRACE_SIZE)
    judged = seen.clear.reshape(TRACE_SIZE, TRACE_SIZE)
    if not (frame.triangle_id >= 0).any():
        return "no primary ray hit anything"
    wrong = judged & (frame.triangle_id != expected)
    if wrong.any():
        return f"{int(wrong.sum())} of {int(judged.sum())} primary rays hit another triangle than the edge test gives"
    if (frame.color[frame.triangle_id < 0] != to_unorm8((0.0, 0.0, 0.0, 1.0))).any():
        return "a ray that hit nothing is not the background's colour"
    return None


def trace_options(renderer) -> RenderOptions:
    return _options(
        renderer,
        width=TRACE_SIZE,
        height=TRACE_SIZE,
        illumination="global",
        max_depth=1,
        outputs=("color", "triangle_id"),
        background=(0.0, 0.0, 0.0, 1.0),
    )


def check_ray_tracing(renderer) -> str | None:
    """trace_scene() traced at depth 1 (illumination="global": gl/raytrace.py) in a child
    process on the same backend and driver, killed after TRACE_BUDGET_S. Catches a tracer
    whose rays miss or hit the wrong triangle (a wrong inverse camera, a BVH or
    intersection read wrongly from its textures), that writes no background, and a driver
    that does not finish a tiny frame in the budget (softpipe)."""
    import os

    if os.environ.get(TRACE_CHILD):  # the child itself (gl/trace_probe.py)
        return judge_trace(renderer.render(trace_scene(), trace_options(renderer)))
    return run_trace_child(renderer.info.backend, TRACE_BUDGET_S)


def run_trace_child(backend: str, budget: float) -> str | None:
    """The child's verdict: None when it traced the scene as expected within `budget`
    seconds, else why not (its failure, its exit, or the time it ran before it was killed)."""
    import json
    import os
    import subprocess
    import sys
    import time

    # the child neither reads nor writes the probe cache (probe_cache.NO_CACHE; not imported: it imports this module)
    env = {**os.environ, TRACE_CHILD: "1", "SHADERLAB_NO_CACHE": "1"}
    # -P: not the working directory first on sys.path, where a source checkout's shaderlab/
    # (which holds no gl/: the install maps it in) would hide the installed package
    command = [sys.executable, "-P", "-m", "shaderlab.gl.trace_probe", backend]
    start = time.perf_counter()
    try:
        done = subprocess.run(command, env=env, capture_output=True, text=True, timeout=budget)
    except subprocess.TimeoutExpired:
        return (
            f"a {TRACE_SIZE}×{TRACE_SIZE} trace of a sphere over a floor at depth 1 did not finish "
            f"in {budget:g} s (the probe's budget, start-up included): this driver is too slow to trace a frame"
        )
    lines = done.stdout.strip().splitlines()
    if done.returncode != 0 or not lines:
        tail = (done.stderr.strip().splitlines() or ["no output"])[-1]
        return f"the tracing child process exited with status {done.returncode}: {tail}"
    result = json.loads(lines[-1])
    if result["outcome"] != PASSED:
        return result["detail"]
    return None if time.perf_counter() - start <= budget else f"it took over {budget:g} s"


FLOAT_OUTPUTS = tuple(name for name in OUTPUTS if OUTPUTS[name].kind == "float")


def check_float_outputs(renderer) -> str | None:
    """The G-buffer outputs (registry.OUTPUTS of kind "float", RGBA32F or RG32F
    attachments cleared to NaN, and mesh_id) of the split scene, drawn by every shading
    program: position, normal, uv and barycentrics are affine in window coordinates there
    (w = 1), so within their registered bounds of the exact values; NaN where nothing was
    drawn; mesh ids 0 and 1. Catches a missing float attachment or write, a clear that is
    not NaN, an attribute interpolated wrongly or another output's value (10⁻² and up)."""
    expected = split_expectation(renderer.info.subpixel_bits)
    names = ("triangle_id",) + FLOAT_OUTPUTS + ("mesh_id",)
    for mode in SHADING_MODES:
        failure = judge_float_outputs(_split_frame(renderer, shading=mode, outputs=names), expected, FLOAT_OUTPUTS)
        if failure:
            return f"{mode}: {failure}"
    return None


def check_stages(renderer) -> str | None:
    """Which optional programmable stages the GL version offers (recorded, not drawn:
    no program of the project uses them)."""
    version = renderer.info.gl_version
    missing = [stage for stage, needs in OPTIONAL_STAGES.items() if version < needs]
    if missing:
        return f"GL {version // 100}.{version // 10 % 10} has no {' or '.join(missing)} stage"
    return None


OPTIONAL_STAGES = {"tessellation": 400, "compute": 430}
"""Programmable stages beyond GL 3.3's vertex, geometry and fragment, and the GL version
(× 100) that brings each."""


SHADER_LINEAR = Workaround(
    "shader filtering",
    lambda capabilities: dataclasses.replace(capabilities, shader_linear=True),
    "bilinear and trilinear textures are filtered in the shader with texelFetch, trilinear at the sampler's own "
    "level of detail",
)
SHADER_PCF2X2 = Workaround(
    "shader pcf2x2",
    lambda capabilities: dataclasses.replace(capabilities, shader_pcf2x2=True),
    "the 2×2 comparisons are made with texelFetch and weighted in the shader",
)
PASSTHROUGH = Workaround(
    "pass-through geometry stage",
    lambda capabilities: dataclasses.replace(capabilities, geometry_passthrough=True),
    "programs without a geometry stage get one that copies the vertex outputs and writes gl_PrimitiveID",
)

PROBES.register(
    Probe(
        "fill rule",
        "coverage of edges through pixel centres (coverage_count program)",
        check_fill_rule,
        found=lambda r: r.capabilities.fill_rule,
    )
)
PROBES.register(Probe("clear", "R32I id clear to −1 and colour clear", check_clear))
PROBES.register(
    Probe(
        "ids, no geometry stage",
        "gl_PrimitiveID in a fragment stage (unlit program)",
        check_ids_without_geometry_stage,
        workaround=PASSTHROUGH,
    )
)
PROBES.register(
    Probe("ids, geometry stage", "gl_PrimitiveID from a geometry stage (flat program)", check_ids_with_geometry_stage)
)
PROBES.register(Probe("shading modes", "every registered shading mode's program", check_every_shading_mode))
PROBES.register(Probe("depth read-back", "24-bit depth attachment read back", check_depth))
PROBES.register(Probe("texture levels", "upload and read-back of every mip level", check_texture_levels))
PROBES.register(
    Probe(
        "linear filters",
        "bilinear and trilinear sampling across texture tiles (repeat wrap)",
        check_linear_filters,
        required=False,
        workaround=SHADER_LINEAR,
        feature="linear filters",
    )
)
PROBES.register(
    Probe("shadow atlas", "shadow-map face rendered, blitted into the atlas, read back", check_shadow_atlas)
)
PROBES.register(
    Probe(
        "shadow filter",
        "comparison sampler with linear filtering (pcf2x2)",
        check_shadow_filter,
        required=False,
        workaround=SHADER_PCF2X2,
        feature="pcf2x2",
    )
)
PROBES.register(
    Probe(
        "msaa",
        "multisampled colour resolved by the driver",
        check_msaa,
        required=False,
        feature="msaa",
        found=lambda r: f"up to {r.info.max_samples} samples",
    )
)
PROBES.register(
    Probe(
        "float outputs",
        "G-buffer outputs: float32 attachments (NaN clear) and mesh ids, every shading program",
        check_float_outputs,
        required=False,
        feature="float outputs",
    )
)
PROBES.register(
    Probe(
        "ray tracing",
        f"the Whitted tracer's fragment program (raytrace), {TRACE_SIZE}×{TRACE_SIZE} at depth 1, in a child process",
        check_ray_tracing,
        required=False,
        feature="ray tracing",
        deferred=True,
    )
)
PROBES.register(
    Probe(
        "optional stages",
        "GL 4.x tessellation and compute stages",
        check_stages,
        required=False,
        feature="gl4_stages",
        found=lambda r: ", ".join(stages(r.info.gl_version)),
    )
)


def run(renderer) -> Capabilities:
    """Run every probe on `renderer` in order, switching on workarounds where a probe
    fails; returns the Capabilities found (also set as renderer.capabilities, which the
    probes update as they go), or raises ProbeError for a required path that no
    workaround mends. A Renderer calls it through gl/probe_cache.py, which runs it once per
    driver, not once per process."""
    renderer.capabilities = _run(renderer)
    return renderer.capabilities


def stages(gl_version: int) -> tuple:
    """The programmable stages a context of this GL version (× 100) offers."""
    return ("vertex", "geometry", "fragment") + tuple(s for s, needs in OPTIONAL_STAGES.items() if gl_version >= needs)


def pending(capabilities: Capabilities, feature: str) -> bool:
    """Whether the probe of `feature` is deferred and has not run yet in `capabilities`."""
    return any(r.outcome == DEFERRED and PROBES[r.name].feature == feature for r in capabilities.results)


def settle(renderer, feature: str) -> Capabilities:
    """renderer.capabilities with the deferred probe of `feature` run (its workaround, had
    it one, switched on as in run()); the same record where it has run already."""
    capabilities = renderer.capabilities
    index = next(
        (k for k, r in enumerate(capabilities.results) if r.outcome == DEFERRED and PROBES[r.name].feature == feature),
        None,
    )
    if index is None:
        return capabilities
    result = _judge(PROBES[capabilities.results[index].name], renderer)
    results = list(capabilities.results)
    results[index] = result
    unavailable = dict(capabilities.unavailable)
    if result.outcome == UNAVAILABLE:
        unavailable[feature] = f"{result.path}: {result.detail}"
    return dataclasses.replace(renderer.capabilities, unavailable=unavailable, results=tuple(results))


def _run(renderer) -> Capabilities:
    renderer.capabilities = Capabilities()
    results, unavailable = [], {}
    for probe in PROBES.values():
        if probe.deferred:
            results.append(
                ProbeResult(probe.name, probe.path, DEFERRED, f"runs when {probe.feature} is first asked for")
            )
            continue
        result = _judge(probe, renderer)
        results.append(result)
        if result.outcome == UNAVAILABLE:
            unavailable[probe.feature] = f"{probe.path}: {result.detail}"
    return dataclasses.replace(renderer.capabilities, unavailable=unavailable, results=tuple(results))


def _judge(probe: Probe, renderer) -> ProbeResult:
    """Run one probe, and its workaround where it fails (left switched on in
    renderer.capabilities where it helps): its result, or ProbeError for a required path
    that nothing mends."""
    failure = _attempt(probe, renderer)
    if failure is None:
        return ProbeResult(probe.name, probe.path, PASSED, probe.found(renderer) if probe.found else "")
    if probe.workaround is not None:
        before = renderer.capabilities
        renderer.capabilities = probe.workaround.apply(before)
        retry = _attempt(probe, renderer)
        if retry is None:
            return ProbeResult(
                probe.name,
                probe.path,
                WORKED_AROUND,
                f"{failure}; with the {probe.workaround.name} ({probe.workaround.description}) it passes",
            )
        renderer.capabilities = before  # it does not help: left off
        failure = f"{failure}; with the {probe.workaround.name} too: {retry}"
    if probe.required:
        raise ProbeError(
            f"{renderer.info.renderer} ({renderer.info.backend}): the path '{probe.path}' "
            f"is broken: {failure}. No alternative draws it, so shaderlab cannot render "
            f"on this driver; `shaderlab doctor` lists every probe."
        )
    return ProbeResult(probe.name, probe.path, UNAVAILABLE, failure)


def _attempt(probe: Probe, renderer) -> str | None:
    try:
        return probe.check(renderer)
    except ProbeError:
        raise
    except Exception as exc:  # a crash in a path is a failure of that path, reported as such
        return f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else 'failed'}"
