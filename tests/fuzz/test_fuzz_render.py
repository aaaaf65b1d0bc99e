"""Random scenes through both renderers and compare: every frame the GPU makes must pass
against the reference under the policy's bounds, and every input must be accepted or
refused alike by both sides (validation lives in the scene model, not in a renderer)."""

from __future__ import annotations

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from shaderlab import reference
from shaderlab.comparison import color_bound
from shaderlab.scene import Camera, Material, Mesh, RenderOptions, Scene

from .budget import run
from .scenes import cases


def test_random_scenes_pass_on_both_sides(renderer):
    @given(cases(renderer.profile))
    def check(case):
        scene, options = case
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        report = reference.compare(gpu, ref, color_tolerance=color_bound(scene, options, ref))
        assert report.passed, report.summary()

    run(check, examples=400)


def test_random_shadowed_scenes_agree_on_ids_and_depth(renderer):
    """Shadows change colour only, and a lit/shadowed decision within 1e-5 of its threshold
    may go either way (the shadow parity tests excuse those): here the stages before
    colour must agree and both sides must render."""

    @given(cases(renderer.profile, shadows=True))
    def check(case):
        scene, options = case
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        report = reference.compare(gpu, ref, color_tolerance=255)
        assert report.passed, report.summary()

    run(check, examples=100)


NUMBERS = st.one_of(
    st.integers(-3, 70000),
    st.floats(allow_nan=True, allow_infinity=True),
    st.booleans(),
    st.just(None),
    st.text(max_size=3),
    st.lists(st.integers(0, 3), max_size=4),
)
OPTION_FIELDS = [
    "width",
    "height",
    "ssaa",
    "msaa",
    "shadow_resolution",
    "shadow_pcf_size",
    "shadow_bias",
    "max_pixels",
    "background",
    "shading",
    "color_space",
    "shadows",
]


def _triangle(**changes):
    fields = dict(positions=[[-1, -1, 0], [1, -1, 0], [0, 1, 0]], faces=[[0, 1, 2]])
    fields.update(changes)
    return Mesh(**fields)


BUILDERS = {
    "options": lambda v, field: (Scene(meshes=(_triangle(),)), RenderOptions(width=8, height=8, **{field: v})),
    "positions": lambda v, field: (
        Scene(meshes=(_triangle(positions=[[v, 0, 0], [1, -1, 0], [0, 1, 0]]),)),
        RenderOptions(width=8, height=8),
    ),
    "faces": lambda v, field: (Scene(meshes=(_triangle(faces=[[0, 1, v]]),)), RenderOptions(width=8, height=8)),
    "material": lambda v, field: (
        Scene(meshes=(_triangle(material=Material(**{field: v})),)),
        RenderOptions(width=8, height=8, shading="phong"),
    ),
    "camera": lambda v, field: (
        Scene(meshes=(_triangle(),), camera=Camera.look_at(eye=(0, 0, 3), **{field: v})),
        RenderOptions(width=8, height=8),
    ),
}
BUILDER_FIELDS = {
    "options": OPTION_FIELDS,
    "positions": [None],
    "faces": [None],
    "material": ["ka", "ks", "shininess", "color"],
    "camera": ["fov_y", "near", "far"],
}


@st.composite
def hostile(draw):
    kind = draw(st.sampled_from(sorted(BUILDERS)))
    return kind, draw(st.sampled_from(BUILDER_FIELDS[kind])), draw(NUMBERS)


def test_hostile_values_are_refused_by_the_scene_model_or_rendered_by_both(renderer):
    """A value either fails where the scene or options are made, with a ValueError or
    TypeError that names the field, or both renderers render it. The one deliberate
    difference: MSAA exists only on the GPU, and the reference says so."""

    @given(hostile())
    def check(case):
        kind, field, value = case
        try:
            scene, options = BUILDERS[kind](value, field)
        except (ValueError, TypeError) as exc:
            assert str(exc), "an error without a message"
            return
        frames = []
        for side, render in (("gpu", renderer.render), ("reference", reference.render)):
            try:
                frames.append(render(scene, options.with_(profile=renderer.profile)))
            except ValueError as exc:  # MSAA: on the GPU only, and up to the driver's sample count
                gpu_only = side == "reference" and "MSAA is the GPU's own" in str(exc)
                driver_limit = side == "gpu" and "this driver" in str(exc)
                assert options.msaa and (gpu_only or driver_limit), (
                    f"{kind} {field}={value!r} accepted by the scene model, refused by the {side}: {exc}"
                )
        for frame in frames:
            assert frame.color.shape == (options.height, options.width, 4)
            assert np.all(np.isfinite(frame.depth))
        if len(frames) == 2:
            report = reference.compare(*frames, color_tolerance=color_bound(scene, options, frames[1]))
            # a near plane too close for the depth buffer loses everything: compare says so
            assert report.passed or report.first_failure == "depth range", (
                f"{kind} {field}={value!r}:\n{report.summary()}"
            )

    run(check, examples=200)
