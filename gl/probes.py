"""Capability probes: before a Renderer is handed out, tiny known scenes are drawn through
each path a frame can take and checked against the reference.

    results = probes.run(renderer)      # a ProbeResult per probe, in PROBES order

Each probe is one record of the PROBES registry. Its check draws on the renderer and
returns None when the path works, or what went wrong. A probe that fails may have a
workaround (another way to draw the same thing); it is switched on and the probe runs
again. Where a required path fails with no working alternative, ProbeError (a
ContextError) names the driver, the path and what failed; an optional one (MSAA) is
marked unavailable, and asking for it raises the same error.

The checks compare against the reference under the `exact` profile of the live context,
with the derived depth bound: what any conformant driver must meet, so a probe fails
only when a path is broken, not when a driver rounds differently.

Measured on Mesa 22.3: llvmpipe (EGL and OSMesa) passes every probe; softpipe drops every
draw whose fragment stage reads gl_PrimitiveID when no geometry stage runs (the unlit,
Gouraud and Phong programs drew nothing), which the pass-through geometry stage of
gl/programs.py fixes, and offers no multisampling (GL_MAX_SAMPLES 1).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable

import numpy as np

from shaderlab import derived
from shaderlab.reference import shadow

from shaderlab import conventions
from shaderlab.comparison import compare
from shaderlab.reference.render import render as render_reference
from shaderlab.reference.render import surface_points
from shaderlab.conventions import to_unorm8
from shaderlab.reference.shading import light_direction
from shaderlab.derived import LightArrays
from shaderlab.registry import OUTPUTS, SHADING_MODES, TEXTURE_FILTERS, Registry
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene, Texture
from shaderlab.gl.context import ContextError

SIZE = 16
"""Probe scenes are SIZE × SIZE pixels: big enough for every stage, cheap everywhere."""

PASSED, WORKED_AROUND, UNAVAILABLE = "passed", "worked around", "unavailable"


class ProbeError(ContextError):
    """A path the renderer needs is broken on this driver and nothing else draws it."""


@dataclass(frozen=True)
class Workaround:
    """Another way to draw what a failing probe draws: apply(renderer) switches it on."""

    name: str
    apply: Callable
    description: str


@dataclass(frozen=True)
class Probe:
    """One path through the renderer. check(renderer) -> None when it works, else what
    failed; required: without it the renderer cannot work (else the feature is marked
    unavailable); feature: what a caller asks `Renderer.require` for; found(renderer):
    what a passing probe found out, for the report."""

    name: str
    path: str
    check: Callable
    required: bool = True
    workaround: Workaround | None = None
    feature: str = ""
    found: Callable | None = None


@dataclass(frozen=True)
class ProbeResult:
    name: str
    path: str
    outcome: str          # PASSED, WORKED_AROUND or UNAVAILABLE
    detail: str = ""      # what failed, and what was done about it

    def line(self) -> str:
        return f"{self.name:<26} {self.outcome}{': ' + self.detail if self.detail else ''}"


PROBES: Registry[Probe] = Registry("capability probe")


# --- The known scenes -----------------------------------------------------------------------

def _pixel_centre(i: float) -> float:
    """The NDC x (or y) of pixel centre i of a SIZE-pixel frame: exact in float32."""
    return (i + 0.5) * 2.0 / SIZE - 1.0


def probe_scene() -> Scene:
    """Two overlapping triangles at different depths, a tilted one behind, two lights."""
    p = np.array([[-0.8, -0.7, 0.2], [0.7, -0.5, -0.3], [-0.1, 0.8, 0.1],
                  [-0.6, 0.6, -0.5], [-0.2, -0.9, 0.4], [0.9, 0.3, 0.0],
                  [-0.95, -0.95, 0.9], [0.95, -0.95, 0.6], [0.95, 0.95, 0.3]])
    mesh = Mesh(positions=p, faces=[[0, 1, 2], [3, 4, 5], [6, 7, 8]],
                material=Material(color=(0.8, 0.5, 0.3), ks=0.5, shininess=16))
    camera = Camera(view=np.eye(4), projection=np.eye(4))
    return Scene(meshes=(mesh,), camera=camera,
                 lights=(PointLight(position=(0.5, 1.0, 2.0)), DirectionalLight(direction=(-0.3, -0.2, -1.0))))


def _options(renderer, **changes) -> RenderOptions:
    return RenderOptions(**{"width": SIZE, "height": SIZE, "profile": renderer.profile_named("exact"), **changes})


def _ids_differ(renderer, scene, options) -> str | None:
    """None when the GPU's ids match the reference's outside ambiguous pixels."""
    gpu = renderer.render(scene, options)
    ref = render_reference(scene, options)
    report = compare(gpu, ref)
    if not (gpu.triangle_id >= 0).any():
        return "nothing was drawn"
    if report.coverage_mismatch or report.id_mismatch:
        return (f"{report.coverage_mismatch} pixels differ in coverage and {report.id_mismatch} in triangle id "
                f"from the reference, of {int((ref.triangle_id >= 0).sum())} covered")
    if report.depth_over_tolerance:
        return f"depth differs beyond the derived bound at {report.depth_over_tolerance} pixels"
    return None


# --- The probes -----------------------------------------------------------------------------

def check_fill_rule(renderer) -> str | None:
    """Two pairs of squares sharing an edge through a column and a row of pixel centres
    (vertices at pixel centres, so exact everywhere): which square owns the shared
    centres names the rule; every centre must be drawn exactly once. Sets
    renderer.fill_rule."""
    c = _pixel_centre
    p = np.array([[c(2), c(3), 0], [c(7), c(3), 0], [c(7), c(8), 0], [c(2), c(8), 0],
                  [c(12), c(3), 0], [c(12), c(8), 0], [c(7), c(13), 0], [c(2), c(13), 0]])
    # left square, right square (sharing x = 7), top square (sharing y = 8 with the left one)
    faces = [[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2], [3, 2, 6], [3, 6, 7]]
    scene = Scene(meshes=(Mesh(positions=p, faces=faces),), camera=Camera(view=np.eye(4), projection=np.eye(4)))
    counts = renderer.coverage_count(scene, _options(renderer))[::-1]        # row j = window y j
    shared_column, shared_row = counts[4:7, 7], counts[8, 3:6]
    if (counts > 1).any() or not (shared_column == 1).all() or not (shared_row == 1).all():
        return "shared edges are not drawn exactly once"
    left_owns_vertical = bool(counts[4:7, 2].all() and not counts[4:7, 12].any())
    right_owns_vertical = bool(counts[4:7, 12].all() and not counts[4:7, 2].any())
    bottom_owns_horizontal = bool(counts[3, 3:6].all() and not counts[13, 3:6].any())
    top_owns_horizontal = bool(counts[13, 3:6].all() and not counts[3, 3:6].any())
    if left_owns_vertical == right_owns_vertical or bottom_owns_horizontal == top_owns_horizontal:
        return "the pixel centres on the squares' outer edges follow no fill rule"
    # FILL_RULES are named for the image read back, row 0 at the top: y-up bottom is "top"
    name = ("top" if bottom_owns_horizontal else "bottom") + "-" + ("left" if left_owns_vertical else "right")
    if name not in conventions.FILL_RULES:
        return f"the driver's fill rule {name!r} is not one of {', '.join(conventions.FILL_RULES)}"
    renderer.fill_rule = name
    return None


def check_clear(renderer) -> str | None:
    """An empty frame: the R32I attachment cleared to −1, colour to the background."""
    mesh = Mesh(positions=[[2, 2, 0], [3, 2, 0], [2, 3, 0]], faces=[[0, 1, 2]])   # outside the view
    options = _options(renderer, background=(0.25, 0.5, 0.75, 1.0))
    frame = renderer.render(Scene(meshes=(mesh,), camera=Camera(view=np.eye(4), projection=np.eye(4))), options)
    if (frame.triangle_id != -1).any():
        return f"{int((frame.triangle_id != -1).sum())} pixels of an empty frame have a triangle id (not −1)"
    expected = to_unorm8(options.background)
    if (frame.color != expected).any():
        return f"the cleared colour is {frame.color[0, 0].tolist()}, not {expected.tolist()}"
    return None


def check_ids_without_geometry_stage(renderer) -> str | None:
    """Triangle ids from gl_PrimitiveID in a fragment stage with no geometry stage (unlit)."""
    return _ids_differ(renderer, probe_scene(), _options(renderer, shading="unlit"))


def check_ids_with_geometry_stage(renderer) -> str | None:
    """Triangle ids written by a geometry stage (flat shading's)."""
    return _ids_differ(renderer, probe_scene(), _options(renderer, shading="flat"))


def check_every_shading_mode(renderer) -> str | None:
    """Every registered shading mode draws the probe scene with the reference's ids."""
    for mode in SHADING_MODES:
        failure = _ids_differ(renderer, probe_scene(), _options(renderer, shading=mode))
        if failure:
            return f"{mode}: {failure}"
    return None


def check_depth(renderer) -> str | None:
    """The 24-bit depth read back: within the derived bound of the reference on the probe
    scene (three depths, one tilted triangle), and 1.0 where nothing was drawn."""
    scene, options = probe_scene(), _options(renderer)
    gpu, ref = renderer.render(scene, options), render_reference(scene, options)
    if (gpu.depth[gpu.triangle_id < 0] != 1.0).any():
        return "the depth buffer is not 1.0 where nothing was drawn"
    report = compare(gpu, ref)
    if not report.depth_compared:
        return (f"no pixel shows the reference's triangle (the reference drew {report.drawn} pixels, "
                f"{report.coverage_mismatch + report.coverage_mismatch_ambiguous} differ in coverage and "
                f"{report.id_mismatch + report.id_mismatch_ambiguous} in triangle id), so no depth could be compared")
    if report.depth_over_tolerance:
        return (f"depth differs beyond the derived bound at {report.depth_over_tolerance} of "
                f"{report.depth_compared} pixels (max {report.depth_max_diff} units)")
    return None


def check_texture_levels(renderer) -> str | None:
    """A 12×6 trilinear texture: every mip level read back from the GPU is the reference's."""
    image = np.random.default_rng(3).integers(0, 256, (6, 12, 4), dtype=np.uint8)
    texture = Texture(image=image, filter="trilinear")
    with renderer.ctx:
        gl_texture = renderer.textures.get(texture)
        for k, level in enumerate(derived.texture_levels(texture)):
            h, w = level.shape[:2]
            data = np.frombuffer(gl_texture.read(level=k), np.uint8).reshape(h, w, 4)
            if not np.array_equal(data, level):
                return f"mip level {k} ({w}×{h}) reads back differently from what was uploaded"
    return None


def check_linear_filters(renderer) -> str | None:
    """Bilinear, and trilinear at λ = ½ (min_lod = max_lod), of a 256² repeat-wrapped
    texture, every pixel centre on a corner of the sampler's 2×2 footprint at
    u, v = (k + 1)/8, so that footprints straddle the sampler's texture tiles: within the
    filter's bound of the reference. softpipe's sampler returns texels from another tile
    there (up to 58 units off)."""
    image = np.random.default_rng(5).integers(0, 256, (256, 256, 4), dtype=np.uint8)
    a, b = 0.5 / 8, (SIZE + 0.5) / 8
    for texture in (Texture(image=image, filter="bilinear", wrap="repeat"),
                    Texture(image=image, filter="trilinear", wrap="repeat", min_lod=0.5, max_lod=0.5)):
        mesh = Mesh(positions=[[-1, -1, 0], [1, -1, 0], [1, 1, 0], [-1, 1, 0]], faces=[[0, 1, 2], [0, 2, 3]],
                    uvs=[[a, a], [b, a], [b, b], [a, b]], material=Material(color=(1, 1, 1), texture=texture))
        scene = Scene(meshes=(mesh,), camera=Camera(view=np.eye(4), projection=np.eye(4)))
        options = _options(renderer)
        gpu, ref = renderer.render(scene, options), render_reference(scene, options)
        bound = TEXTURE_FILTERS[texture.filter].color_bound
        d = np.abs(gpu.color.astype(int) - ref.color.astype(int)).max(axis=2)
        if (d > bound).any():
            return (f"{texture.filter}: {int((d > bound).sum())} of {d.size} pixels beyond the bound {bound} "
                    f"(max {d.max()})")
    return None


def check_shadow_atlas(renderer) -> str | None:
    """A directional light's 16² shadow map, rendered into a face and blitted into the
    atlas: read back within the derived bound of the reference's outside ambiguous texels."""
    scene = probe_scene()
    light = scene.lights[1]
    options = _options(renderer, shading="phong", shadows=True, shadow_resolution=SIZE)
    gpu = renderer.shadow_maps(Scene(meshes=scene.meshes, lights=(light,), camera=scene.camera), options)[0]
    ref = shadow.render_shadow_map(scene, light, options)
    if not (ref.depth < conventions.DEPTH_MAX).any():
        return "the reference's probe shadow map is empty"
    over = (np.abs(gpu - ref.depth) > ref.depth_bound) & ~ref.ambiguous
    if over.any():
        return f"{int(over.sum())} shadow-map texels differ beyond the derived bound"
    return None


SHADOW_MARGIN = 1e-5
"""Window-depth units: a shadow comparison this close to its threshold may go either way."""


def shadow_scene():
    """A ground square under a smaller square, lit from above at a slant."""
    c = 0.6
    ground = Mesh(positions=[[-1, 0, -1], [1, 0, -1], [1, 0, 1], [-1, 0, 1]], faces=[[0, 2, 1], [0, 3, 2]],
                  material=Material(color=(0.8, 0.8, 0.8), ks=0.0))
    occluder = Mesh(positions=[[-c / 2, 0.5, -c / 2], [c / 2, 0.5, -c / 2], [c / 2, 0.5, c / 2], [-c / 2, 0.5, c / 2]],
                    faces=[[0, 2, 1], [0, 3, 2]], material=Material(color=(0.8, 0.3, 0.2), ks=0.0))
    return Scene(meshes=(ground, occluder), lights=(DirectionalLight(direction=(0.3, -1.0, 0.2)),),
                 camera=Camera.look_at(eye=(0.0, 3.0, 0.01), fov_y=40.0))


def check_shadow_filter(renderer) -> str | None:
    """pcf2x2, the comparison sampler's bilinearly weighted 2×2, on a coarse 16² map seen at
    32×32: the colour within the Phong bound of the reference wherever no comparison is
    within SHADOW_MARGIN of its threshold. softpipe compares the bilinearly filtered depth
    instead, so its penumbra is hard."""
    scene = shadow_scene()
    options = _options(renderer, width=2 * SIZE, height=2 * SIZE, shading="phong", shadows=True,
                       shadow_resolution=SIZE, shadow_filter="pcf2x2")
    gpu, ref = renderer.render(scene, options), render_reference(scene, options)
    position, normal = surface_points(scene, options)
    hit = ref.triangle_id >= 0
    light = scene.lights[0]
    to_light, _ = light_direction(LightArrays.from_lights([light]), 0, position[hit])
    smap = shadow.render_shadow_map(scene, light, options)
    close = np.zeros(hit.shape, bool)
    close[hit] = shadow.comparison_margin(smap, light, position[hit], normal[hit], to_light, options) < SHADOW_MARGIN
    d = np.abs(gpu.color.astype(int) - ref.color.astype(int)).max(axis=2)
    bound = SHADING_MODES["phong"].color_bound
    bad = (d > bound) & ~close & ~ref.ambiguous
    if bad.any():
        return f"{int(bad.sum())} of {int(hit.sum())} pixels beyond the Phong bound {bound} (max {d[bad].max()})"
    return None


def check_msaa(renderer) -> str | None:
    """Multisampled colour resolved by the driver: pixels inside a triangle keep the
    single-sample colour, and some edge pixels are blends."""
    samples = min(4, renderer.info.max_samples)
    if samples < 2:
        return f"the driver offers {renderer.info.max_samples} sample(s) (GL_MAX_SAMPLES)"
    scene = probe_scene()
    options = _options(renderer, shading="unlit")
    plain = renderer.render(scene, options)
    msaa = renderer.render(scene, options.with_(msaa=samples))
    ids = plain.triangle_id
    interior = np.zeros(ids.shape, bool)
    interior[1:-1, 1:-1] = ((ids[1:-1, 1:-1] == ids[:-2, 1:-1]) & (ids[1:-1, 1:-1] == ids[2:, 1:-1])
                            & (ids[1:-1, 1:-1] == ids[1:-1, :-2]) & (ids[1:-1, 1:-1] == ids[1:-1, 2:]))
    differ = (msaa.color != plain.color).any(axis=2)
    if differ[interior].any():
        return f"{int(differ[interior].sum())} pixels inside triangles changed colour under {samples}× MSAA"
    if not differ[~interior].any():
        return f"{samples}× MSAA changed no edge pixel: the resolve did not blend"
    return None


def check_float_outputs(renderer) -> str | None:
    """The G-buffer outputs (registry.OUTPUTS of kind "float", RGBA32F or RG32F
    attachments cleared to NaN, and mesh_id): every one drawn by every shading program,
    NaN where nothing was drawn, and within 10⁻³ of the reference where both drew the
    same triangle: a broken path (no float attachment, a missing write) misses by far more."""
    scene = probe_scene()
    names = ("triangle_id",) + tuple(name for name in OUTPUTS if OUTPUTS[name].kind == "float") + ("mesh_id",)
    for mode in SHADING_MODES:
        options = _options(renderer, shading=mode, outputs=names)
        gpu, ref = renderer.render(scene, options), render_reference(scene, options)
        same = (gpu.triangle_id == ref.triangle_id) & (ref.triangle_id >= 0) & ~ref.ambiguous
        if not same.any():
            return f"{mode}: nothing was drawn"
        if (gpu.mesh_id[same] != 0).any() or (gpu.mesh_id[gpu.triangle_id < 0] != -1).any():
            return f"{mode}: mesh_id is not 0 where drawn and -1 elsewhere"
        for name in names[1:-1]:
            a, b = getattr(gpu, name), getattr(ref, name)
            if not np.isnan(a[gpu.triangle_id < 0]).all():
                return f"{mode}: {name} is not NaN where nothing was drawn"
            worst = float(np.abs(a[same] - b[same]).max())
            if not worst <= 1e-3:
                return f"{mode}: {name} differs from the reference by up to {worst:.3g}"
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


def _shader_linear(renderer):
    renderer.shader_linear = True


SHADER_LINEAR = Workaround(
    "shader filtering", _shader_linear,
    "bilinear and trilinear textures are filtered in the shader with texelFetch, trilinear at the sampler's own "
    "level of detail")


def _shader_pcf2x2(renderer):
    renderer.shader_pcf2x2 = True


SHADER_PCF2X2 = Workaround(
    "shader pcf2x2", _shader_pcf2x2,
    "the 2×2 comparisons are made with texelFetch and weighted in the shader")


def _passthrough(renderer):
    with renderer.ctx:     # the same cache (others hold it), emptied: programs compile again with the stage
        renderer.programs.release()
    renderer.programs.geometry_passthrough = True


PASSTHROUGH = Workaround(
    "pass-through geometry stage", _passthrough,
    "programs without a geometry stage get one that copies the vertex outputs and writes gl_PrimitiveID")

PROBES.register(Probe("fill rule", "coverage of edges through pixel centres (coverage_count program)",
                      check_fill_rule, found=lambda r: r.fill_rule))
PROBES.register(Probe("clear", "R32I id clear to −1 and colour clear", check_clear))
PROBES.register(Probe("ids, no geometry stage", "gl_PrimitiveID in a fragment stage (unlit program)",
                      check_ids_without_geometry_stage, workaround=PASSTHROUGH))
PROBES.register(Probe("ids, geometry stage", "gl_PrimitiveID from a geometry stage (flat program)",
                      check_ids_with_geometry_stage))
PROBES.register(Probe("shading modes", "every registered shading mode's program", check_every_shading_mode))
PROBES.register(Probe("depth read-back", "24-bit depth attachment read back", check_depth))
PROBES.register(Probe("texture levels", "upload and read-back of every mip level", check_texture_levels))
PROBES.register(Probe("linear filters", "bilinear and trilinear sampling across texture tiles (repeat wrap)",
                      check_linear_filters, required=False, workaround=SHADER_LINEAR, feature="linear filters"))
PROBES.register(Probe("shadow atlas", "shadow-map face rendered, blitted into the atlas, read back",
                      check_shadow_atlas))
PROBES.register(Probe("shadow filter", "comparison sampler with linear filtering (pcf2x2)", check_shadow_filter,
                      required=False, workaround=SHADER_PCF2X2, feature="pcf2x2"))
PROBES.register(Probe("msaa", "multisampled colour resolved by the driver", check_msaa, required=False,
                      feature="msaa", found=lambda r: f"up to {r.info.max_samples} samples"))
PROBES.register(Probe("float outputs", "G-buffer outputs: float32 attachments (NaN clear) and mesh ids, every "
                      "shading program", check_float_outputs, required=False, feature="float outputs"))
PROBES.register(Probe("optional stages", "GL 4.x tessellation and compute stages", check_stages, required=False,
                      feature="gl4_stages", found=lambda r: ", ".join(stages(r.info.gl_version))))


_RESULTS: dict = {}
"""Probe results per driver (backend, device, GL_RENDERER, GL_VERSION), kept for the
process: a second Renderer on the same driver takes them, and their workarounds, as found."""


def run(renderer) -> tuple:
    """Run every probe on `renderer` in order, switching on workarounds where a probe
    fails; returns the ProbeResults, or raises ProbeError for a required path that no
    workaround mends. Sets renderer.fill_rule. Once per driver and process."""
    info = renderer.info
    key = (info.backend, info.device, info.renderer, info.version)
    if key in _RESULTS:
        results, renderer.fill_rule = _RESULTS[key]
        for result in results:
            probe = PROBES[result.name]
            if result.outcome == WORKED_AROUND:
                probe.workaround.apply(renderer)
        return results
    results = _run(renderer)
    _RESULTS[key] = (results, renderer.fill_rule)
    return results


def stages(gl_version: int) -> tuple:
    """The programmable stages a context of this GL version (× 100) offers."""
    return ("vertex", "geometry", "fragment") + tuple(s for s, needs in OPTIONAL_STAGES.items() if gl_version >= needs)


def _run(renderer) -> tuple:
    results = []
    for probe in PROBES.values():
        failure = _attempt(probe, renderer)
        if failure is None:
            results.append(ProbeResult(probe.name, probe.path, PASSED, probe.found(renderer) if probe.found else ""))
            continue
        if probe.workaround is not None:
            probe.workaround.apply(renderer)
            retry = _attempt(probe, renderer)
            if retry is None:
                results.append(ProbeResult(probe.name, probe.path, WORKED_AROUND,
                                           f"{failure}; with the {probe.workaround.name} "
                                           f"({probe.workaround.description}) it passes"))
                continue
            failure = f"{failure}; with the {probe.workaround.name} too: {retry}"
        if probe.required:
            raise ProbeError(f"{renderer.info.renderer} ({renderer.info.backend}): the path '{probe.path}' "
                             f"is broken: {failure}. No alternative draws it, so shaderlab cannot render "
                             f"on this driver; `shaderlab doctor` lists every probe.")
        results.append(ProbeResult(probe.name, probe.path, UNAVAILABLE, failure))
    return tuple(results)


def _attempt(probe: Probe, renderer) -> str | None:
    try:
        return probe.check(renderer)
    except ProbeError:
        raise
    except Exception as exc:   # a crash in a path is a failure of that path, reported as such
        return f"{type(exc).__name__}: {str(exc).strip().splitlines()[0] if str(exc).strip() else 'failed'}"
