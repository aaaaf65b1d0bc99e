"""Scene files: a camera, meshes (files or built-in shapes) with materials and
transforms, lights and render defaults, in TOML.

    [camera]
    eye = [0.0, 1.2, 3.0]
    target = [0.0, 0.4, 0.0]
    fov_y = 40.0                 # degrees; also up, near, far (aspect follows the image)

    [render]                     # optional defaults; command-line flags override them
    width = 640
    height = 400
    shading = "phong"            # unlit | flat | gouraud | phong
    specular = "phong"           # phong | blinn-phong
    color_space = "linear"       # linear | srgb
    background = [0.05, 0.05, 0.08, 1.0]
    shadows = true               # shadow maps (phong); shadow_resolution, shadow_filter = "hard" |
                                 # "pcf2x2" | "pcf", shadow_pcf_size, shadow_bias, shadow_slope_bias
    illumination = "local"       # or "global" (ray traced, reference side); max_depth = 3; skybox = true

    [environment]                # optional: a cube map the scene sits in (Scene.environment)
    equirectangular = "sky.png"  # relative to this file, with size = 256 (texels per face); or
                                 # faces = ["px.png", "nx.png", "py.png", "ny.png", "pz.png", "nz.png"]
    filter = "bilinear"          # nearest | bilinear | nearest_mipmap | trilinear

    [[mesh]]
    file = "bunny.obj"           # relative to this file; or shape = "icosphere" | "cube" | "grid" | "fan" |
                                 # "teapot" (level = 8) | "bezier_patch" (control_points = 4×4 nested [x, y, z]
                                 # lists, degree <= 3 each way; level = 16) | "terrain" (diamond-square:
                                 # levels = 6, roughness = 0.5, seed = 0, size = 2.0, height = 0.4)
                                 # lines and points: "curve" (kind = "bezier" | "bspline" | "nurbs" |
                                 # "catmull_rom" | "hermite", control_points = [[x, y(, z)], ...], samples = 200,
                                 # and the kind's own keys: knots, degree, weights, alpha, tangents) |
                                 # "koch_snowflake" (level = 4, size = 1.0) | "lsystem" (system = "plant", iterations)
                                 # | "fern" (count = 20000, seed = 0: Barnsley's, as points)
    primitive = "triangles"      # or "lines" (the faces' edges) | "points" (the vertices); point_size = 1.0
    wireframe = true             # also draw the edges over the surface: true, or { color = [0, 0, 0],
                                 # shading = "unlit", offset = [1.0, 1.0] } (shapes.wireframe_overlay)
    # shading = "unlit"          # this mesh's own shading mode; depth_offset = [factor, units] (glPolygonOffset)
    scale = 0.1                  # a number or [sx, sy, sz]
    rotate = [0.0, 30.0, 0.0]    # degrees about x, then y, then z
    translate = [0.0, 0.0, 0.0]
    material = { color = [0.85, 0.7, 0.55], ka = 0.15, kd = 0.75, ks = 0.35, shininess = 32.0 }
    # reflectivity, transmission (0..1, summing to at most 1) and ior: the global model's terms
    # textures: material.texture / material.normal_map = "file.png" or
    #   { file = "file.png", filter = "trilinear", wrap = "repeat", lod_bias = 0.0 }
    # uvs = "spherical" | "cylindrical" | "planar" generates texture coordinates; uv_scale = 4.0 repeats them

    [[light]]
    type = "point"               # or "directional" (direction = [x, y, z]), or "spot" (position,
                                 # direction, inner_angle, outer_angle in degrees)
    position = [2.0, 3.0, 4.0]
    color = [1.0, 1.0, 1.0]
    intensity = 1.0
    attenuation = [1.0, 0.0, 0.0]

Every error names the file and the offending table or key.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from collections.abc import Set as AbstractSet

import numpy as np

from shaderlab import curves, fractals, shapes, transforms
from shaderlab.curves.patches import PatchMesh, bicubic_patch, teapot_patches
from shaderlab.data import DATA_DIR
from shaderlab.io.tomlfile import check_keys, read_toml, table, tables
from shaderlab.registry import CURVES
from shaderlab.scene import (
    Camera,
    CubeMap,
    DirectionalLight,
    Material,
    Mesh,
    PointLight,
    RenderOptions,
    Scene,
    SpotLight,
    Texture,
)

UV_MAPS = {
    "spherical": shapes.spherical_uvs,
    "cylindrical": shapes.cylindrical_uvs,
    "planar": lambda p: shapes.planar_uvs(p, axis=2),
}


def _teapot(level: int = 8):
    return PatchMesh(patches=teapot_patches(), level=level)


def _bezier_patch(control_points=None, level: int = 16):
    return PatchMesh(patches=bicubic_patch(control_points), level=level)


def _curve(kind: str = "bezier", control_points=None, samples: int = 200, **params):
    if control_points is None:
        raise ValueError("shape 'curve' needs control_points = [[x, y], ...] (or [x, y, z] rows)")
    return shapes.polyline(curves.polyline(kind, np.asarray(control_points, np.float64), samples, **params))


def _koch_snowflake(level: int = 4, size: float = 1.0):
    return shapes.polyline(fractals.koch_snowflake(level, size))


def _lsystem(system: str = "plant", iterations: int | None = None):
    return shapes.polylines(fractals.lsystem(system, iterations))


def _fern(count: int = 20_000, seed: int = 0):
    return shapes.point_cloud(fractals.barnsley_fern(count, seed))


SHAPES: dict[str, Callable[..., Mesh | tuple[np.ndarray, np.ndarray]]] = {
    "icosphere": shapes.icosphere,
    "cube": shapes.cube,
    "grid": shapes.grid,
    "fan": shapes.fan,
    "teapot": _teapot,
    "bezier_patch": _bezier_patch,
    "terrain": fractals.terrain,
    "curve": _curve,
    "koch_snowflake": _koch_snowflake,
    "lsystem": _lsystem,
    "fern": _fern,
}
"""Built-in shapes: each makes (positions, faces), or a Mesh (the patch shapes make
PatchMeshes, which the GPU tessellates itself where it can; the curve and fractal figures
make meshes of lines or points)."""
SHAPE_KEYS = {
    "icosphere": {"subdivisions", "radius"},
    "cube": {"size"},
    "grid": {"nx", "ny", "size"},
    "fan": {"segments", "radius"},
    "teapot": {"level"},
    "bezier_patch": {"control_points", "level"},
    "terrain": {"levels", "roughness", "seed", "size", "height"},
    "curve": {"kind", "control_points", "samples"} | {p for c in CURVES.values() for p in c.params},
    "koch_snowflake": {"level", "size"},
    "lsystem": {"system", "iterations"},
    "fern": {"count", "seed"},
}
MESH_KEYS = {
    "file",
    "shape",
    "name",
    "scale",
    "rotate",
    "translate",
    "material",
    "uvs",
    "uv_scale",
    "primitive",
    "point_size",
    "depth_offset",
    "shading",
    "wireframe",
}
WIREFRAME_KEYS = {"color", "shading", "offset"}
TEXTURE_KEYS = {"file", "filter", "wrap", "lod_bias", "min_lod", "max_lod"}
CAMERA_KEYS = {"eye", "target", "up", "fov_y", "near", "far"}
RENDER_KEYS = {
    "width",
    "height",
    "shading",
    "specular",
    "color_space",
    "background",
    "cull_back_faces",
    "traversal",
    "ssaa",
    "shadows",
    "shadow_resolution",
    "shadow_filter",
    "shadow_pcf_size",
    "shadow_bias",
    "shadow_slope_bias",
    "illumination",
    "max_depth",
    "skybox",
}
ENVIRONMENT_KEYS = {"equirectangular", "size", "faces", "filter"}
MATERIAL_KEYS = {"color", "ka", "kd", "ks", "shininess", "texture", "normal_map", "reflectivity", "transmission", "ior"}
LIGHT_KEYS = {
    "point": {"type", "position", "color", "intensity", "attenuation"},
    "directional": {"type", "direction", "color", "intensity"},
    "spot": {"type", "position", "direction", "color", "intensity", "attenuation", "inner_angle", "outer_angle"},
}
LIGHT_TYPES = {"point": PointLight, "directional": DirectionalLight, "spot": SpotLight}


class SceneFileError(ValueError):
    """A scene file that cannot be used; the message names the file and where."""


STRING_KEYS = {
    "file",
    "shape",
    "name",
    "uvs",
    "type",
    "shading",
    "specular",
    "color_space",
    "traversal",
    "shadow_filter",
    "filter",
    "wrap",
    "primitive",
    "kind",
    "system",
    "illumination",
    "equirectangular",
}


def _check_keys(table: dict, allowed: AbstractSet[str], where: str) -> None:
    check_keys(table, allowed, where, SceneFileError, STRING_KEYS)


def _table(data: dict, key: str, where: str) -> dict:
    return table(data, key, where, SceneFileError)


def _tables(data: dict, key: str, where: str) -> list:
    return tables(data, key, where, SceneFileError)


def _numbers(entry: dict, key: str, default: tuple, where: str) -> tuple:
    """entry[key] as three finite numbers (a single number for each axis where `key` is scale)."""
    value = entry.get(key, default)
    if key == "scale" and isinstance(value, (int, float)) and not isinstance(value, bool):
        value = (value, value, value)
    if (
        not isinstance(value, (list, tuple))
        or len(value) != 3
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v) for v in value)
    ):
        what = "a number or [sx, sy, sz]" if key == "scale" else "[x, y, z]"
        raise SceneFileError(f"{where}: {key} must be {what}, finite numbers, got {value!r}")
    return tuple(float(v) for v in value)


def _model(entry: dict, where: str):
    sx, sy, sz = _numbers(entry, "scale", (1.0, 1.0, 1.0), where)
    if 0.0 in (sx, sy, sz):
        raise SceneFileError(
            f"{where}: scale = {entry['scale']!r} is 0 along some axis: that flattens the mesh to nothing "
            f"and leaves its normals undefined; give every axis a non-zero scale"
        )
    rx, ry, rz = _numbers(entry, "rotate", (0.0, 0.0, 0.0), where)
    return transforms.compose(
        transforms.translate(*_numbers(entry, "translate", (0.0, 0.0, 0.0), where)),
        transforms.rotate_z(rz),
        transforms.rotate_y(ry),
        transforms.rotate_x(rx),
        transforms.scale(sx, sy, sz),
    )


def _texture(spec, base: str, where: str) -> Texture:
    if isinstance(spec, str):
        spec = {"file": spec}
    if not isinstance(spec, dict) or "file" not in spec:
        raise SceneFileError(f"{where}: give a file name or a table with 'file'")
    _check_keys(spec, TEXTURE_KEYS, where)
    options = {k: v for k, v in spec.items() if k != "file"}
    return Texture.load(os.path.join(base, spec["file"]), **options)


def _primitive_fields(entry: dict, mesh, where: str) -> dict:
    """The [[mesh]] keys that say how it is drawn."""
    fields = {k: entry[k] for k in ("primitive", "point_size", "depth_offset", "shading") if k in entry}
    if "primitive" in fields and fields["primitive"] != mesh.primitive:
        fields["lines"] = None  # a lines mesh from its faces' edges
    if "depth_offset" in fields and not isinstance(fields["depth_offset"], list):
        raise SceneFileError(f"{where}: depth_offset must be [factor, units], got {fields['depth_offset']!r}")
    return fields


def _with_wireframe(mesh, spec, where: str) -> list:
    """The mesh, and with `wireframe = true` (or a table) its edges over it."""
    if spec is False:
        return [mesh]
    if spec is True:
        spec = {}
    if not isinstance(spec, dict):
        raise SceneFileError(
            f"{where}: wireframe must be true, false or a table {{ color, shading, offset }}, got {spec!r}"
        )
    _check_keys(spec, WIREFRAME_KEYS, f"{where} wireframe")
    if mesh.primitive != "triangles":
        raise SceneFileError(
            f"{where}: wireframe draws a surface's edges over it; this mesh is drawn as {mesh.primitive}"
        )
    return list(shapes.wireframe_overlay(mesh, **spec))


def _environment(entry: dict, base: str, where: str):
    """The [environment] table: a CubeMap from an equirectangular picture or six face files."""
    if not entry:
        return None
    _check_keys(entry, ENVIRONMENT_KEYS, where)
    if ("equirectangular" in entry) == ("faces" in entry):
        raise SceneFileError(f"{where}: give exactly one of 'equirectangular' (a file) or 'faces' (six files)")
    options = {"filter": entry["filter"]} if "filter" in entry else {}
    if "faces" in entry:
        faces = entry["faces"]
        if "size" in entry:
            raise SceneFileError(f"{where}: 'size' goes with 'equirectangular'; six faces have their own")
        if not isinstance(faces, list) or len(faces) != 6 or not all(isinstance(f, str) for f in faces):
            raise SceneFileError(f"{where}: faces must be six file names (+x, -x, +y, -y, +z, -z), got {faces!r}")
        return CubeMap.load([os.path.join(base, f) for f in faces], **options)
    return CubeMap.from_equirectangular(os.path.join(base, entry["equirectangular"]), entry.get("size"), **options)


def load_scene(path, aspect: float | None = None) -> tuple[Scene, RenderOptions]:
    """(Scene, RenderOptions) from a TOML scene file. The camera's aspect is the render
    size's unless `aspect` is given."""
    path = os.fspath(path)
    data = read_toml(path, "scene file", SceneFileError)
    _check_keys(data, {"camera", "render", "mesh", "light", "environment"}, path)
    base = os.path.dirname(os.path.abspath(path))
    try:
        render = _table(data, "render", path)
        _check_keys(render, RENDER_KEYS, f"{path}: [render]")
        options = RenderOptions(**render)

        meshes = []
        for k, entry in enumerate(_tables(data, "mesh", path)):
            where = f"{path}: [[mesh]] #{k + 1}"
            shape = entry.get("shape")
            _check_keys(entry, MESH_KEYS | (SHAPE_KEYS.get(shape, set()) if isinstance(shape, str) else set()), where)
            material_spec = _table(entry, "material", where)
            _check_keys(material_spec, MATERIAL_KEYS, f"{where} material")
            for slot in ("texture", "normal_map"):
                if slot in material_spec:
                    material_spec[slot] = _texture(material_spec[slot], base, f"{where} material.{slot}")
            material = Material(**material_spec)
            if ("file" in entry) == ("shape" in entry):
                raise SceneFileError(f"{where}: give exactly one of 'file' or 'shape'")
            generate = entry.get("uvs")
            if generate is not None and generate not in UV_MAPS:
                raise SceneFileError(f"{where}: uvs must be one of {sorted(UV_MAPS)}, got {generate!r}")
            untextured = Material(**{k: getattr(material, k) for k in ("color", "ka", "kd", "ks", "shininess")})
            if "file" in entry:
                mesh = Mesh.load(os.path.join(base, entry["file"]), material=untextured, model=_model(entry, where))
            else:
                shape = entry["shape"]
                if shape not in SHAPES:
                    raise SceneFileError(f"{where}: unknown shape {shape!r}; choose one of {sorted(SHAPES)}")
                params = {key: entry.pop(key) for key in list(entry) if key in SHAPE_KEYS[shape]}
                try:
                    made = SHAPES[shape](**params)
                except (TypeError, ValueError) as exc:  # a parameter out of range names itself and its limit
                    message = str(exc)
                    for prefix in (f"{shape}: ", "polyline: "):
                        message = message.removeprefix(prefix)
                    raise SceneFileError(f"{where}: shape {shape!r}: {message}") from None
                if isinstance(made, Mesh):
                    mesh = made.with_(material=untextured, model=_model(entry, where), name=entry.get("name", shape))
                else:
                    positions, faces = made
                    mesh = Mesh(
                        positions=positions,
                        faces=faces,
                        material=untextured,
                        model=_model(entry, where),
                        name=entry.get("name", shape),
                    )
            uvs = UV_MAPS[generate](mesh.positions) if generate else mesh.uvs
            if uvs is not None and "uv_scale" in entry:
                uvs = uvs * entry["uv_scale"]
            mesh = mesh.with_(uvs=uvs, material=material, **_primitive_fields(entry, mesh, where))
            meshes.extend(_with_wireframe(mesh, entry.get("wireframe", False), where))
        if not meshes:
            raise SceneFileError(f"{path}: no [[mesh]] tables: a scene needs at least one mesh")

        lights = []
        for k, entry in enumerate(_tables(data, "light", path)):
            where = f"{path}: [[light]] #{k + 1}"
            kind = entry.get("type", "point")
            if not isinstance(kind, str) or kind not in LIGHT_KEYS:
                raise SceneFileError(f"{where}: type must be one of {sorted(LIGHT_KEYS)}, got {kind!r}")
            _check_keys(entry, LIGHT_KEYS[kind], where)
            lights.append(LIGHT_TYPES[kind](**{key: v for key, v in entry.items() if key != "type"}))

        camera = _table(data, "camera", path)
        _check_keys(camera, CAMERA_KEYS, f"{path}: [camera]")
        environment = _environment(_table(data, "environment", path), base, f"{path}: [environment]")
        scene = Scene(meshes=tuple(meshes), lights=tuple(lights), environment=environment)
        aspect = aspect or options.width / options.height
        if "eye" in camera:
            scene = Scene(
                meshes=scene.meshes,
                lights=scene.lights,
                camera=Camera.look_at(aspect=aspect, **camera),
                environment=environment,
            )
        else:
            if camera:
                raise SceneFileError(f"{path}: [camera] needs 'eye' (or leave the table out to frame the scene)")
            scene = Scene(
                meshes=scene.meshes,
                lights=scene.lights,
                camera=Camera.framing(scene.bounds, aspect=aspect),
                environment=environment,
            )
    except (TypeError, ValueError) as exc:
        if isinstance(exc, SceneFileError):
            raise
        raise SceneFileError(f"{path}: {exc}") from None
    return scene, options


def demo_scene(aspect: float | None = None) -> tuple[Scene, RenderOptions]:
    """The built-in scene (shaderlab/data/demo.toml): (Scene, RenderOptions)."""
    return load_scene(DATA_DIR / "demo.toml", aspect=aspect)
