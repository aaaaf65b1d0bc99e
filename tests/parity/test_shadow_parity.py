"""Shadow parity, stage by stage: the shadow buffers themselves (24-bit, every texel outside
ambiguous ones), then the in-shadow mask of hard shadows, then colour with PCF."""

import dataclasses

import numpy as np
import pytest

from shaderlab import derived, reference, shapes
from shaderlab import transforms as T
from shaderlab.data import BUNNY
from shaderlab.reference import shading, shadow
from shaderlab.reference.render import surface_points
from shaderlab.registry import SHADOW_FILTERS
from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene, SpotLight

from ..conftest import assert_parity
from .claims import claim_for, table

LIGHTS = {
    "directional": DirectionalLight(direction=(-0.5, -1.0, -0.3)),
    "spot": SpotLight(position=(1.0, 2.0, 1.0), direction=(-0.5, -1.0, -0.5), outer_angle=35.0),
    "point": PointLight(position=(0.8, 1.4, 0.6)),
}
MARGIN = 1e-5  # window-depth units: a comparison this close may go either way in float32
# (comparison_margin first takes off the depth difference a driver may show at the texel)

SHADOW_AMBIGUOUS = {"llvmpipe": 0.1, "softpipe": 0.1, "exact": 0.8}
"""% of shadow-map texels ambiguous: measured at most 0.085% with the driver's profile (and
under exact on llvmpipe), 0.74% under exact on softpipe (its 4-bit edge band)."""
MASK_AGREES = {"llvmpipe": 100.0, "softpipe": 100.0, "exact": 99.98}
"""% of visible pixels where the hard in-shadow masks agree: every one with the driver's
profile; under exact 99.990% on softpipe (2 of 20,491 pixels, in ambiguous pixels or at a
shadow boundary), 100% on llvmpipe."""
PCF = {
    # (max colour difference, % equal, % ambiguous) outside the excused pixels, the worst of the three lights
    "pcf": table(
        {
            "llvmpipe": (1, 99.99, 1.25),
            "softpipe": (1, 99.99, 1.25),
            "exact/llvmpipe": (1, 99.99, 3.2),
            "exact": (1, 99.99, 11.5),
        }
    ),
    "pcf2x2": table(
        {
            "llvmpipe": (1, 99.99, 0.35),
            "softpipe": (1, 99.99, 0.35),
            "exact/llvmpipe": (1, 99.99, 1.2),
            "exact": (1, 99.99, 6.3),
        }
    ),
}
"""240×160 Phong, 512² maps; excused as well as ambiguous pixels: those whose comparison is
within MARGIN of its threshold (after the texel's own depth bound), and under exact those
whose filter reads an ambiguous shadow-map texel (another triangle's depth may be stored
there): up to 3.1% of the pixels on llvmpipe and 11.5% on softpipe, whose 4 subpixel bits
make many texels ambiguous. Everywhere else the colour is within 1, on every driver and
profile."""


def bunny_on_plane(light):
    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.72, 0.55)), model=T.scale(0.1))
    p, f = shapes.grid(1, 1, 3.0)
    ground = Mesh(
        positions=p, faces=f, model=T.rotate_x(-90), material=Material(color=(0.6, 0.6, 0.6), ks=0.0), name="ground"
    )
    return Scene(
        meshes=(bunny, ground),
        lights=(light,),
        camera=Camera.look_at(eye=(0.3, 1.4, 2.6), target=(0, 0.3, 0), aspect=1.5),
    )


def options_for(profile, **changes):
    return RenderOptions(
        width=240, height=160, shading="phong", shadows=True, shadow_resolution=512, profile=profile, **changes
    )


@pytest.mark.parametrize("kind", list(LIGHTS))
def test_shadow_buffers_equal(renderer, profile, kind):
    scene, options = bunny_on_plane(LIGHTS[kind]), options_for(profile)
    gpu = renderer.shadow_maps(scene, options)[0]
    ref = shadow.render_shadow_map(scene, LIGHTS[kind], options)
    assert gpu.shape == ref.depth.shape == ((6 if kind == "point" else 1), 512, 512)
    diff = np.abs(gpu - ref.depth)
    # the driver's own profile: bit-equal outside ambiguous texels; exact: within the derived bound
    allowed = 0 if profile.depth_bound == "one_unit" else ref.depth_bound
    over = (diff > allowed) & ~ref.ambiguous
    covered = int((ref.depth < 2**24 - 1).sum())
    print(
        f"measured shadow buffer {kind} [{profile.name}]: {covered} texels covered, {int((diff > 0).sum())} differ "
        f"(max {diff.max()}), {int(over.sum())} beyond the bound outside ambiguous; ambiguous "
        f"{100 * ref.ambiguous.mean():.3f}%"
    )
    assert covered > 0.1 * gpu.size and not over.any()
    assert 100 * ref.ambiguous.mean() <= SHADOW_AMBIGUOUS[profile.name if profile.name in SHADOW_AMBIGUOUS else "exact"]


def _shadow_mask(frame_with, frame_without):
    """Pixels darker with shadows than without: in shadow (or partly, with PCF)."""
    return (frame_without.color[..., :3].astype(int) - frame_with.color[..., :3].astype(int)).max(axis=2) > 3


@pytest.mark.parametrize("kind", list(LIGHTS))
def test_hard_shadow_masks_agree_and_differ_only_at_boundaries(renderer, profile, kind):
    light = LIGHTS[kind]
    scene, options = bunny_on_plane(light), options_for(profile)
    unshadowed = options.with_(shadows=False)
    gpu = _shadow_mask(renderer.render(scene, options), renderer.render(scene, unshadowed))
    ref = _shadow_mask(reference.render(scene, options), reference.render(scene, unshadowed))
    visible = reference.render(scene, unshadowed).triangle_id >= 0
    agree = (gpu == ref)[visible].mean()
    disagree = np.argwhere(visible & (gpu != ref))
    # every disagreement lies within one shadow-map texel of a shadow boundary
    position, normal = surface_points(scene, options)
    p, n = position[tuple(disagree.T)], normal[tuple(disagree.T)]
    l, _ = shading.light_direction(derived.LightArrays.from_lights([light]), 0, p)
    smap = shadow.render_shadow_map(scene, light, options)
    near = shadow.near_shadow_boundary(smap, light, p, n, l, options)
    close = shadow.comparison_margin(smap, light, p, n, l, options) < MARGIN
    close |= reference.render(scene, options).ambiguous[tuple(disagree.T)]
    print(
        f"measured hard shadow mask {kind} [{profile.name}]: agrees at {100 * agree:.3f}% of {int(visible.sum())} "
        f"visible pixels ({int(ref[visible].sum())} in shadow); {len(disagree)} disagree, {int(near.sum())} within "
        f"a texel of a boundary, {int((close & ~near).sum())} more within {MARGIN} of the threshold"
    )
    assert ref[visible].sum() > 500
    assert 100 * agree >= MASK_AGREES[profile.name if profile.name in MASK_AGREES else "exact"]
    assert (near | close).all()


@pytest.mark.parametrize("filter", [f for f in SHADOW_FILTERS if f != "hard"])
@pytest.mark.parametrize("kind", list(LIGHTS))
def test_pcf_colour_within_the_phong_bound_away_from_near_equal_comparisons(renderer, profile, kind, filter):
    light = LIGHTS[kind]
    scene, options = bunny_on_plane(light), options_for(profile, shadow_filter=filter)
    gpu, ref = renderer.render(scene, options), reference.render(scene, options)
    position, normal = surface_points(scene, options)
    hit = ~np.isnan(position[..., 0])
    l, _ = shading.light_direction(derived.LightArrays.from_lights([light]), 0, position[hit])
    smap = shadow.render_shadow_map(scene, light, options)
    close = np.zeros(hit.shape, bool)
    close[hit] = shadow.comparison_margin(smap, light, position[hit], normal[hit], l, options) < MARGIN
    excused = dataclasses.replace(ref, ambiguous=ref.ambiguous | close)
    assert_parity(gpu, excused, f"shadow_{kind}_{filter}_{profile.name}", claim_for(PCF[filter], renderer, profile))
    print(
        f"measured {kind} {filter} [{profile.name}]: {int(close.sum())} pixels with a comparison within "
        f"{MARGIN} of its threshold excused"
    )


def _plane_and(occluder_positions, occluder_faces, light, resolution=256, **options):
    p, f = shapes.grid(1, 1, 4.0)
    ground = Mesh(positions=p, faces=f, model=T.rotate_x(-90), name="ground")
    occluder = Mesh(positions=occluder_positions, faces=occluder_faces, name="occluder")
    scene = Scene(meshes=(ground, occluder), lights=(light,), camera=Camera.look_at(eye=(0, 5, 0.01)))
    return scene, RenderOptions(shading="phong", shadows=True, shadow_resolution=resolution, **options)


def _ground_visibility(scene, options, light, extent=2.0, samples=400):
    xs = np.linspace(-extent, extent, samples)
    X, Z = np.meshgrid(xs, xs)
    P = np.column_stack([X.ravel(), np.zeros(X.size), Z.ravel()])
    N = np.tile([0.0, 1.0, 0.0], (len(P), 1))
    l, _ = shading.light_direction(derived.LightArrays.from_lights([light]), 0, P)
    smap = shadow.render_shadow_map(scene, light, options)
    return X, Z, shadow.light_visibility(smap, light, P, N, l, options).reshape(X.shape), smap


def test_square_occluder_casts_its_projected_square():
    """A 1×1 square 1 unit above the plane, light straight down: the shadow is the square,
    to within one shadow-map texel along its edges."""
    light = DirectionalLight(direction=(0.0, -1.0, 0.0))
    sq = np.array([[-0.5, 1.0, -0.5], [0.5, 1.0, -0.5], [0.5, 1.0, 0.5], [-0.5, 1.0, 0.5]])
    scene, options = _plane_and(sq, [[0, 2, 1], [0, 3, 2]], light)
    X, Z, vis, smap = _ground_visibility(scene, options, light)
    _, radius = derived.bounding_sphere(scene)
    texel = 2 * radius / options.shadow_resolution  # world size of a texel of the fitted map
    inside = (np.abs(X) < 0.5 - texel) & (np.abs(Z) < 0.5 - texel)
    outside = (np.abs(X) > 0.5 + texel) | (np.abs(Z) > 0.5 + texel)
    assert (vis[inside] == 0).all() and (vis[outside] == 1).all()
    cell = (X[0, 1] - X[0, 0]) ** 2
    area = (vis == 0).sum() * cell
    print(f"shadow area {area:.4f} (square 1.0000, texel {texel:.4f})")
    assert abs(area - 1.0) < 4 * texel + 4 * np.sqrt(cell)


def test_no_acne_at_grazing_light_angles():
    """A lit plane with nothing above it, light 80° from its normal: uniformly lit."""
    for elevation in (10.0, 30.0, 60.0):
        d = (np.cos(np.radians(elevation)), -np.sin(np.radians(elevation)), 0.0)
        light = DirectionalLight(direction=d)
        far = np.array([[5, 3, 5], [5.1, 3, 5], [5, 3, 5.1]])  # a speck far outside the view
        scene, options = _plane_and(far, [[0, 1, 2]], light)
        _, _, vis, _ = _ground_visibility(scene, options, light, extent=1.5)
        assert (vis == 1).all(), f"acne at elevation {elevation}°: {int((vis < 1).sum())} samples shadowed"


def test_no_peter_panning_beyond_the_stated_bias():
    """A box standing on the plane: its shadow starts at its foot, the gap no wider than the
    bias (converted to world units along the light) plus one texel."""
    elevation = 45.0
    light = DirectionalLight(direction=(np.cos(np.radians(elevation)), -np.sin(np.radians(elevation)), 0.0))
    p, f = shapes.cube(0.6)
    p = p + [0, 0.3, 0]
    scene, options = _plane_and(p, f, light)
    X, Z, vis, smap = _ground_visibility(scene, options, light, extent=1.2, samples=480)
    row = vis[np.argmin(np.abs(Z[:, 0])), :]  # the line z = 0 through the box
    x = X[0]
    behind = (x > 0.3) & (row == 0)  # shadow falls towards +x
    gap = x[behind].min() - 0.3 if behind.any() else np.inf
    _, radius = derived.bounding_sphere(scene)
    texel = 2 * radius / options.shadow_resolution
    depth_range = radius * 3.01 - radius * 0.99  # the fitted ortho map's far − near
    bias_world = (options.shadow_bias + options.shadow_slope_bias * np.tan(np.radians(90 - elevation))) * depth_range
    allowed = bias_world / np.tan(np.radians(elevation)) + texel + (x[1] - x[0])
    print(f"peter-panning gap {gap:.4f} world units, allowed {allowed:.4f} (bias {bias_world:.4f}, texel {texel:.4f})")
    assert gap <= allowed


def test_zero_bias_shadows_agree_away_from_ties(renderer, profile):
    """No bias at all, constant or slope: surfaces shadow themselves (acne) wherever rounding
    puts the stored depth below a point's own. The hard masks of both sides agree at every
    visible pixel whose comparison is not within MARGIN of its threshold (with the texel's
    own depth bound, and ambiguous texels under exact), and acne is there to be compared."""
    light = LIGHTS["directional"]
    scene = bunny_on_plane(light)
    options = options_for(profile, shadow_bias=0.0, shadow_slope_bias=0.0)
    unshadowed = options.with_(shadows=False)
    gpu = _shadow_mask(renderer.render(scene, options), renderer.render(scene, unshadowed))
    biased = _shadow_mask(reference.render(scene, options_for(profile)), reference.render(scene, unshadowed))
    ref_frame = reference.render(scene, options)
    ref = _shadow_mask(ref_frame, reference.render(scene, unshadowed))
    visible = ref_frame.triangle_id >= 0
    position, normal = surface_points(scene, options)
    l, _ = shading.light_direction(derived.LightArrays.from_lights([light]), 0, position[visible])
    smap = shadow.render_shadow_map(scene, light, options)
    close = np.zeros(visible.shape, bool)
    close[visible] = shadow.comparison_margin(smap, light, position[visible], normal[visible], l, options) < MARGIN
    judged = visible & ~close & ~ref_frame.ambiguous
    acne = ref & ~biased
    print(
        f"measured zero bias [{profile.name}]: {int(acne.sum())} acne pixels, {int(close[visible].sum())} ties "
        f"excused, masks disagree at {int((gpu != ref)[judged].sum())} of {int(judged.sum())} judged pixels"
    )
    assert acne.sum() > 100
    assert (gpu == ref)[judged].all()
