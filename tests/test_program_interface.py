"""The uniform interface a replacement program must keep (programs.UNIFORMS), checked
when the program is first used: a mistyped uniform is a ShaderError that names the file
and the declaration, not a struct.error from moderngl."""

from __future__ import annotations

import pytest

from shaderlab import gl
from shaderlab.gl import passes
from shaderlab.gl.programs import SHADER_DIR, UNIFORMS, ShaderError, uniform_type
from shaderlab.registry import OUTPUTS, SHADING_MODES, SHADOW_FILTERS
from shaderlab.scene import DEFAULT_OUTPUTS, Mesh, RenderOptions, Scene

TRIANGLE = Scene(meshes=(Mesh(positions=[[-1, -1, 0], [3, -1, 0], [-1, 3, 0]], faces=[[0, 1, 2]]),))
UNLIT = (SHADER_DIR / "unlit.glsl").read_text()

VARIANTS = [
    {**passes.output_defines(DEFAULT_OUTPUTS), **v}
    for v in [{}, {"COLOR_TEXTURE": 1}, {"COLOR_TEXTURE": 2, "NORMAL_MAP": 2}]
    + [{"SHADOWS": 1, "SHADOW_FILTER": f.code, "COLOR_TEXTURE": 1, "NORMAL_MAP": 1} for f in SHADOW_FILTERS.values()]
    + [{**passes.output_defines(OUTPUTS), "NORMAL_MAP": 1}]  # the G-buffer's: every output
    + [{"GLOBAL_TERMS": 1, "ENVIRONMENT": e} for e in (0, 2)]  # reflective materials, without and with a cube
]
AUXILIARY_VARIANTS = {"skybox": [{"ENVIRONMENT": 1}, {"ENVIRONMENT": 2}]}


def test_our_programs_declare_the_interface_the_renderer_sets(renderer):
    """UNIFORMS restates what gl/passes.py sets; every uniform of every variant of our own
    programs must be in it with the same type, so the table cannot drift."""
    seen = set()
    with renderer.ctx:
        for key in list(SHADING_MODES) + ["shadow_depth", "coverage_count", "skybox"]:
            shadows = key in SHADING_MODES and SHADING_MODES[key].shadows  # per pixel: shadows, global terms
            for defines in VARIANTS if key in SHADING_MODES else AUXILIARY_VARIANTS.get(key, [{}]):
                if ("SHADOWS" in defines or "GLOBAL_TERMS" in defines) and not shadows:
                    continue
                program = renderer.program(key, defines)
                for name in program:
                    member = program[name]
                    if hasattr(member, "gl_type") and type(member).__name__ == "Uniform":
                        assert name in UNIFORMS, f"{key}{defines}: uniform {name} is missing from programs.UNIFORMS"
                        assert uniform_type(member) in UNIFORMS[name].split("|"), (key, defines, name)
                        seen.add(name)
    assert seen == set(UNIFORMS), f"UNIFORMS lists uniforms no program declares: {set(UNIFORMS) - seen}"


def replacement(tmp_path, name: str, text: str):
    path = tmp_path / name
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    "edit, message",
    [
        (("uniform vec4 color;", "uniform vec3 color;"), r"`uniform vec3 color` should be `uniform vec4 color`"),
        (("uniform vec4 color;", "uniform int color;"), r"`uniform int color` should be `uniform vec4 color`"),
        (("uniform mat4 mvp;", "uniform mat3 mvp;"), r"`uniform mat3 mvp` should be `uniform mat4 mvp`"),
    ],
)
def test_a_replacement_with_a_missing_or_mistyped_uniform_is_refused(tmp_path, edit, message):
    old, new = edit
    text = UNLIT.replace(old, new)
    if "vec3 color" in new:
        text = text.replace("shaded = color * sample_color_texture(v_uv);", "shaded = vec4(color, 1.0);")
    if "int color" in new:
        text = text.replace("shaded = color * sample_color_texture(v_uv);", "shaded = vec4(float(color));")
    if "mat3 mvp" in new:
        text = text.replace("gl_Position = mvp * vec4(position, 1.0);", "gl_Position = vec4(mvp * position, 1.0);")
    path = replacement(tmp_path, "mine.glsl", text)
    with gl.Renderer(programs={"unlit": path}) as r, pytest.raises(ShaderError, match=rf"mine\.glsl: {message}"):
        r.render(TRIANGLE, RenderOptions(width=4, height=4))


def test_a_replacement_light_array_longer_than_the_renderer_sets_is_refused(tmp_path):
    """A shorter one is fine (the compiler shortens arrays indexed by constants, and the
    renderer writes what is kept); a longer one cannot be filled."""
    text = (SHADER_DIR / "gouraud.glsl").read_text()
    lighting = (SHADER_DIR / "include" / "lighting.glsl").read_text()
    (tmp_path / "lighting.glsl").write_text(
        lighting.replace("uniform int light_kind[MAX_LIGHTS];", "uniform int light_kind[32];")
    )
    path = replacement(tmp_path, "gouraud32.glsl", text)  # its #include finds the edited lighting.glsl first
    with (
        gl.Renderer(programs={"gouraud": path}) as r,
        pytest.raises(ShaderError, match=r"`uniform int light_kind\[32\]` should be `uniform int light_kind\[16\]`"),
    ):
        r.render(TRIANGLE, RenderOptions(width=4, height=4, shading="gouraud"))


def test_a_replacement_may_leave_the_renderer_s_uniforms_unused(tmp_path):
    """As the shader lab's starters do: no triangle_offset (ids from gl_PrimitiveID alone),
    here in the replacement's own include/outputs.glsl (its #include finds it first)."""
    outputs = (SHADER_DIR / "include" / "outputs.glsl").read_text()
    edited = outputs.replace("uniform int triangle_offset;", "").replace(
        "frag_triangle_id = triangle_offset + gl_PrimitiveID;", "frag_triangle_id = gl_PrimitiveID;"
    )
    assert edited.count("triangle_offset") == 0 and edited != outputs
    (tmp_path / "outputs.glsl").write_text(edited)
    path = replacement(tmp_path, "plain.glsl", UNLIT)
    with gl.Renderer(programs={"unlit": path}) as r:
        frame = r.render(TRIANGLE, RenderOptions(width=4, height=4))
    assert (frame.triangle_id == 0).all()
