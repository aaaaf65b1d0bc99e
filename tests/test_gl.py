"""The GPU side's own behaviour: contexts, program loading and errors, caching."""

import dataclasses

import numpy as np
import pytest

from shaderlab import gl, reference
from shaderlab.data import BUNNY
from shaderlab.gl import context as glcontext
from shaderlab.gl.programs import ShaderError, load_program
from shaderlab.scene import Camera, Mesh, RenderOptions, Scene


def test_doctor_info(renderer):
    text = renderer.info.describe()
    for field in ("backend", "vendor", "renderer", "GL version", "subpixel bits", "max texture size", "max samples"):
        assert field in text
    assert renderer.info.subpixel_bits == renderer.profile.subpixel_bits  # the profile reads the context
    if "llvmpipe" in renderer.info.renderer:
        assert renderer.info.software and "software renderer" in text
        assert renderer.profile.name == "llvmpipe"


def test_osmesa_renders_the_same_frame_as_egl(renderer):
    bunny = Mesh.load(BUNNY)
    scene = Scene(meshes=(bunny,), camera=Camera.framing(bunny.bounds))
    options = RenderOptions(width=96, height=80, profile=renderer.profile)
    with gl.Renderer(backend="osmesa") as osmesa:
        assert osmesa.info.backend == "osmesa"
        frame = osmesa.render(scene, options)
    egl = renderer.render(scene, options)
    assert np.array_equal(frame.triangle_id, egl.triangle_id)
    assert np.array_equal(frame.depth, egl.depth) and np.array_equal(frame.color, egl.color)


def test_no_backend_error_names_each_backend_and_the_fix():
    def fail_egl(device):
        raise OSError("libEGL.so.1: cannot open shared object file")

    def fail_osmesa(device):
        raise OSError("libOSMesa not found")

    def fail_native(device):
        raise OSError("GLX: (standalone) XOpenDisplay: cannot open display")

    egl = dataclasses.replace(glcontext.BACKENDS["egl"], create=fail_egl)
    native = dataclasses.replace(glcontext.BACKENDS["native"], create=fail_native)
    osmesa = dataclasses.replace(glcontext.BACKENDS["osmesa"], create=fail_osmesa)
    with (
        glcontext.BACKENDS.replaced(egl),
        glcontext.BACKENDS.replaced(native),
        glcontext.BACKENDS.replaced(osmesa),
        pytest.raises(gl.ContextError) as e,
    ):
        gl.Renderer()
    message = str(e.value)
    assert "egl: OSError: libEGL.so.1" in message and "osmesa: OSError: libOSMesa not found" in message
    assert "native: OSError: GLX: (standalone) XOpenDisplay" in message
    assert "apt-get install libegl1" in message and "apt-get install libosmesa6" in message


def test_bad_device_and_backend_names():
    with pytest.raises(gl.ContextError, match="egl: .*device index 99"):
        glcontext.create_context("egl", device=99)
    with pytest.raises(ValueError, match="unknown GL backend 'vulkan'"):
        glcontext.create_context("vulkan")


BROKEN = """#version 330 core
// a replacement program with an error on line 9
#if defined VERTEX_SHADER
layout(location = 0) in vec3 position;
void main() { gl_Position = vec4(position, 1.0); }
#elif defined FRAGMENT_SHADER
out vec4 frag_color;
void main() {
    frag_color = vec4(undefined_name, 1.0);
}
#endif
"""


def test_compile_error_names_glsl_file_and_line(renderer, tmp_path):
    path = tmp_path / "broken.glsl"
    path.write_text(BROKEN)
    with pytest.raises(ShaderError, match=r"broken\.glsl:9\(\d+\): error: .*undefined_name"):
        with renderer.ctx:
            load_program(renderer.ctx, path)


def test_error_inside_an_include_names_the_include(renderer, tmp_path):
    (tmp_path / "helpers.glsl").write_text("// helpers\nfloat helper() {\n    return nonsense;\n}\n")
    prog = BROKEN.replace("frag_color = vec4(undefined_name, 1.0);", "frag_color = vec4(helper());")
    prog = prog.replace("out vec4 frag_color;", '#include "helpers.glsl"\nout vec4 frag_color;')
    (tmp_path / "uses.glsl").write_text(prog)
    with pytest.raises(ShaderError, match=r"helpers\.glsl:3\(\d+\): error: .*nonsense"), renderer.ctx:
        load_program(renderer.ctx, tmp_path / "uses.glsl")
    # lines after the include keep their own numbers: put an error after it
    (tmp_path / "helpers.glsl").write_text("float helper() { return 1.0; }\n")
    (tmp_path / "uses.glsl").write_text(prog.replace("vec4(helper())", "vec4(helper(), oops)"))
    with pytest.raises(ShaderError, match=r"uses\.glsl:10\(\d+\): error: .*oops"), renderer.ctx:
        load_program(renderer.ctx, tmp_path / "uses.glsl")


def test_missing_program_and_include(renderer, tmp_path):
    with pytest.raises(ShaderError, match="no shader program named 'nonexistent'.*available: .*unlit"):
        load_program(renderer.ctx, "nonexistent")  # found missing before any GL call
    (tmp_path / "inc.glsl").write_text(BROKEN.replace("out vec4 frag_color;", '#include "missing.glsl"'))
    with pytest.raises(ShaderError, match=r'inc\.glsl:7: #include "missing.glsl" not found'):
        load_program(renderer.ctx, tmp_path / "inc.glsl")  # found missing before any GL call


def test_a_user_program_replaces_one_of_ours(tmp_path):
    text = (
        (gl.programs.SHADER_DIR / "unlit.glsl")
        .read_text()
        .replace("shaded = color * sample_color_texture(v_uv);", "shaded = vec4(1.0) - color;")
    )
    path = tmp_path / "inverted.glsl"
    path.write_text(text)
    scene = Scene(meshes=(Mesh(positions=[[-1, -1, 0], [3, -1, 0], [-1, 3, 0]], faces=[[0, 1, 2]]),))
    with gl.Renderer(programs={"unlit": path}) as r:
        frame = r.render(scene, RenderOptions(width=4, height=4))
    assert (frame.color[..., :3] == 255 - 204).all()  # 1 − 0.8


def test_uploads_are_cached_per_mesh(renderer):
    bunny = Mesh.load(BUNNY)
    scene = Scene(meshes=(bunny,), camera=Camera.framing(bunny.bounds))
    options = RenderOptions(width=32, height=32)
    renderer.render(scene, options)
    buffers = len(renderer.meshes.entries)
    renderer.render(scene.__class__(meshes=(bunny,), camera=Camera.framing(bunny.bounds, direction=(1, 0, 0))), options)
    assert len(renderer.meshes.entries) == buffers
    key = id(bunny)
    del bunny, scene
    import gc

    gc.collect()
    renderer.render(Scene(), options)  # releases happen inside the renderer's context
    assert key not in renderer.meshes.entries


def test_forget_frees_a_live_mesh_and_its_texture(renderer):
    """Renderer.forget: the buffers and texture of a mesh the caller keeps go at the next
    render; drawn again, it is uploaded again and renders the same bytes; forgetting it
    over and over piles no finalizers on it (a batch job alternating scenes does that)."""
    from shaderlab.reference.texture import Texture
    from shaderlab.shapes import spherical_uvs

    texture = Texture(np.full((4, 4, 4), 200, np.uint8), filter="nearest")
    mesh = Mesh.load(BUNNY)
    mesh = dataclasses.replace(
        mesh, uvs=spherical_uvs(mesh.positions), material=dataclasses.replace(mesh.material, texture=texture)
    )
    scene = Scene(meshes=(mesh,), camera=Camera.framing(mesh.bounds))
    options = RenderOptions(width=32, height=32, profile=renderer.profile)
    first = renderer.render(scene, options)
    assert id(mesh) in renderer.meshes.entries and id(texture) in renderer.textures.entries
    finalizers = len(renderer.meshes.finalizers)
    for _ in range(5):
        renderer.forget(scene.meshes)
        assert id(mesh) not in renderer.meshes.entries and id(texture) not in renderer.textures.entries
        assert renderer.meshes.dead and renderer.textures.dead  # released inside the next render
        again = renderer.render(scene, options)
        assert not renderer.textures.dead
        assert np.array_equal(again.color, first.color) and np.array_equal(again.triangle_id, first.triangle_id)
    assert len(renderer.meshes.finalizers) == finalizers
    assert len(weakref_finalizers_on(mesh)) == 1


def weakref_finalizers_on(obj) -> list:
    import weakref

    return [f for f in weakref.finalize._registry.values() if f.weakref() is obj]


def test_frame_layout_row_zero_is_the_top(renderer):
    # a triangle covering only the upper half of NDC appears in the top rows of the frame
    scene = Scene(meshes=(Mesh(positions=[[-1, 0.1, 0], [1, 0.1, 0], [0, 1, 0]], faces=[[0, 1, 2]]),))
    options = RenderOptions(width=16, height=16, profile=renderer.profile)
    for frame in (renderer.render(scene, options), reference.render(scene, options)):
        assert (frame.triangle_id[:8] >= 0).any() and (frame.triangle_id[8:] == -1).all()
        assert frame.color.shape == (16, 16, 4) and frame.depth.dtype == np.float32
        assert frame.triangle_id.dtype == np.int32


def test_a_new_mesh_never_gets_a_collected_mesh_buffers(renderer):
    """Python reuses the ids of collected objects: the caches must not hand a new mesh the
    buffers of a dead one (seen once as an intermittent parity failure)."""
    import gc

    options = RenderOptions(width=24, height=24, profile=renderer.profile)
    for k in range(40):
        size = 0.2 + 0.02 * k
        scene = Scene(meshes=(Mesh(positions=[[-size, -size, 0], [size, -size, 0], [0, size, 0]], faces=[[0, 1, 2]]),))
        assert np.array_equal(renderer.coverage_count(scene, options), reference.coverage_count(scene, options))
        assert np.array_equal(renderer.render(scene, options).triangle_id, reference.render(scene, options).triangle_id)
        del scene
        gc.collect()


def test_an_unknown_program_key_is_refused_before_any_context_is_made():
    with pytest.raises(
        ValueError,
        match=r"programs=\{...\}: 'phong_typo' is not a program to replace; "
        r"the keys are shading modes \(unlit, flat, gouraud, phong\) or "
        r"shadow_depth, coverage_count",
    ):
        gl.Renderer(programs={"phong_typo": "x.glsl"})
