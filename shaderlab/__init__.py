"""shaderlab: render 3D scenes offscreen twice, with GLSL on a headless OpenGL context and
with a pure-numpy reference rasterizer that follows the same rules, and diff the two.

    from shaderlab import gl, reference

    gpu = gl.render(scene, options)             # the GPU side (moderngl over EGL or OSMesa)
    ref = reference.render(scene, options)      # the reference side (numpy only)
    report = reference.compare(gpu, ref)        # stage by stage: coverage, ids, depth, colour

The repository's top-level folders are this package's subpackages: gl/ is shaderlab.gl,
reference/ is shaderlab.reference, shaders/ is shaderlab.shaders (see pyproject.toml).
Subpackages are imported on first use, so the reference side never loads moderngl.
"""

__version__ = "0.1.0"
