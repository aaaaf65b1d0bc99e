"""Batch jobs: items (scene, camera, options, outputs), camera helpers, TOML manifests.

    items = turntable("bunny", scene, views=500, elevation=20, options=RenderOptions(width=128, height=128))
    items = load_manifest("job.toml")          # the same from a file (below)

A manifest (every key but the entries' name and scene is optional):

    outputs = ["color", "depth", "triangle_id"]   # defaults for every entry (default: ["color"])
    formats = ["png"]                             # "png" and/or "npz" (outputs.py)
    [render]                                      # over each scene file's own [render] table
    width = 128
    height = 128

    [[item]]                                      # one view
    name = "front"
    scene = "scene.toml"      # a .toml scene file, a mesh file (framed, lit from the camera) or "demo",
                              # relative to the manifest
    camera = { eye = [0.0, 0.2, 3.0], target = [0.0, 0.1, 0.0] }   # optional: the scene's own
    render = { shading = "flat" }                 # and outputs, formats: this entry only

    [[turntable]]                                 # `views` views around the vertical (y) axis: name_000, ...
    name = "bunny"
    scene = "bunny.obj"
    views = 500
    elevation = 20.0          # degrees above the target; also start (azimuth of the first view),
                              # distance, target, fov_y (default: framing the scene's bounds)

    [[grid]]                                      # every azimuth at every elevation, row by row
    name = "views"
    scene = "bunny.obj"
    azimuths = 8              # a count (evenly spaced from 0) or a list of degrees
    elevations = [-20.0, 0.0, 40.0]

Errors name the manifest, the entry and the key (TOML syntax errors: the line).
"""

from __future__ import annotations

import dataclasses
import hashlib
import math
import os
from dataclasses import dataclass, field

import numpy as np

from shaderlab.io.atomic import check_stem
from shaderlab.io.outputs import check_request
from shaderlab.io.tomlfile import check_keys, read_toml, table, tables
from shaderlab.scene import Camera, RenderOptions, Scene

DEFAULT_OUTPUTS = ("color",)
DEFAULT_FORMATS = ("png",)


@dataclass(frozen=True)
class Item:
    """One render of a job: `scene` seen through `camera` (None: the scene's own), with
    `options`, saving `outputs` (names in outputs.OUTPUTS) in `formats`. `name` is the
    files' prefix (no path separator, no leading dot); `meta` goes into the output
    manifest as it is (the helpers put each view's azimuth and elevation there)."""

    name: str
    scene: Scene
    camera: Camera | None = None
    options: RenderOptions = field(default_factory=RenderOptions)
    outputs: tuple = DEFAULT_OUTPUTS
    formats: tuple = DEFAULT_FORMATS
    meta: dict = field(default_factory=dict)

    def __post_init__(self):
        try:
            check_stem(self.name)
        except ValueError:
            raise ValueError(
                f"item name {self.name!r} must be a plain file-name prefix (no path separator, not starting with '.')"
            ) from None
        if not isinstance(self.scene, Scene):
            raise TypeError(f"item {self.name!r}: scene must be a Scene, got {type(self.scene).__name__}")
        if self.camera is not None and not isinstance(self.camera, Camera):
            raise TypeError(f"item {self.name!r}: camera must be a Camera or None, got {type(self.camera).__name__}")
        if not isinstance(self.options, RenderOptions):
            raise TypeError(f"item {self.name!r}: options must be RenderOptions, got {type(self.options).__name__}")
        outputs, formats = check_request(self.outputs, self.formats, f"item {self.name!r}")
        object.__setattr__(self, "outputs", outputs)
        object.__setattr__(self, "formats", formats)

    @property
    def view(self) -> Camera:
        return self.camera if self.camera is not None else self.scene.camera


def check_names(items) -> list:
    """The items as a list, after checking that no two share a name (their files would)."""
    items = list(items)
    seen: dict[str, int] = {}  # name: its index
    for k, item in enumerate(items):
        if not isinstance(item, Item):
            raise TypeError(f"job entry #{k + 1} is a {type(item).__name__}, not a batch Item")
        if item.name in seen:
            raise ValueError(
                f"two items are named {item.name!r} (#{seen[item.name] + 1} and #{k + 1}); "
                f"their files would overwrite each other"
            )
        seen[item.name] = k
    return items


# --- cameras around a scene ---------------------------------------------------------------------


def orbit_camera(
    bounds,
    azimuth: float,
    elevation: float,
    *,
    aspect: float = 1.0,
    fov_y: float = 40.0,
    distance: float | None = None,
    target=None,
) -> Camera:
    """A perspective camera looking at `target` (default: the centre of `bounds`, a (2, 3)
    box) from `azimuth` degrees about the y axis (0: from +z, 90: from +x) and `elevation`
    degrees above it, at `distance` (default: fitting the box's bounding sphere into the
    view, as Camera.framing does), y up."""
    if not math.isfinite(elevation) or abs(elevation) >= 90:
        raise ValueError(f"elevation must be strictly between -90 and 90 degrees (y is up), got {elevation}")
    if not math.isfinite(azimuth):
        raise ValueError(f"azimuth must be finite, got {azimuth}")
    lo, hi = np.asarray(bounds, dtype=np.float64)
    centre = (lo + hi) / 2 if target is None else np.asarray(target, dtype=np.float64)
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    radius = max(float(np.linalg.norm(corners - centre, axis=1).max()), 1e-6)
    if distance is None:
        distance = radius / math.sin(math.radians(min(fov_y, fov_y * aspect)) / 2) * 1.05
    if not (math.isfinite(distance) and distance > 0):
        raise ValueError(f"distance must be a positive number, got {distance}")
    a, e = math.radians(azimuth), math.radians(elevation)
    eye = centre + distance * np.array([math.sin(a) * math.cos(e), math.sin(e), math.cos(a) * math.cos(e)])
    return Camera.look_at(
        eye,
        centre,
        fov_y=fov_y,
        near=max(distance - radius * 1.5, distance * 1e-3),
        far=distance + radius * 1.5,
        aspect=aspect,
    )


def _views(name: str, scene: Scene, angles, options: RenderOptions, outputs, formats, **camera) -> list:
    if not isinstance(scene, Scene):
        raise TypeError(f"{name}: scene must be a Scene, got {type(scene).__name__}")
    digits = max(3, len(str(len(angles) - 1)))
    aspect = options.width / options.height
    return [
        Item(
            f"{name}_{k:0{digits}d}",
            scene,
            orbit_camera(scene.bounds, a, e, aspect=aspect, **camera),
            options,
            outputs,
            formats,
            meta={"azimuth": a, "elevation": e},
        )
        for k, (a, e) in enumerate(angles)
    ]


def turntable(
    name: str,
    scene: Scene,
    views: int,
    *,
    elevation: float = 20.0,
    start: float = 0.0,
    options: RenderOptions | None = None,
    outputs=DEFAULT_OUTPUTS,
    formats=DEFAULT_FORMATS,
    distance: float | None = None,
    target=None,
    fov_y: float = 40.0,
) -> list:
    """`views` items name_000, name_001, ... around the y axis at equal steps of azimuth,
    from `start` degrees, at `elevation` (orbit_camera has the rest)."""
    if not isinstance(views, int) or isinstance(views, bool) or views < 1:
        raise ValueError(f"{name}: views must be a positive integer, got {views!r}")
    angles = [(start + 360.0 * k / views, float(elevation)) for k in range(views)]
    return _views(
        name, scene, angles, options or RenderOptions(), outputs, formats, distance=distance, target=target, fov_y=fov_y
    )


def camera_grid(
    name: str,
    scene: Scene,
    azimuths,
    elevations,
    *,
    options: RenderOptions | None = None,
    outputs=DEFAULT_OUTPUTS,
    formats=DEFAULT_FORMATS,
    distance: float | None = None,
    target=None,
    fov_y: float = 40.0,
) -> list:
    """An item for every azimuth at every elevation (elevation by elevation); `azimuths`
    is a count (evenly spaced from 0 degrees) or a list of degrees, `elevations` a list."""
    if isinstance(azimuths, int) and not isinstance(azimuths, bool):
        if azimuths < 1:
            raise ValueError(f"{name}: azimuths must be a positive count or a list of degrees, got {azimuths}")
        azimuths = [360.0 * k / azimuths for k in range(azimuths)]
    azimuths, elevations = [float(a) for a in azimuths], [float(e) for e in elevations]
    if not azimuths or not elevations:
        raise ValueError(f"{name}: the grid needs at least one azimuth and one elevation")
    angles = [(a, e) for e in elevations for a in azimuths]
    return _views(
        name, scene, angles, options or RenderOptions(), outputs, formats, distance=distance, target=target, fov_y=fov_y
    )


# --- what makes an item the same item -------------------------------------------------------------

KEY_VERSION = b"shaderlab-batch-1"


def _feed(digest, value):
    """Everything `value` is made of, tagged by type, into `digest`; an unknown type is an
    error rather than something left out of the key."""
    if value is None or isinstance(value, (bool, int, float, str)):
        digest.update(f"{type(value).__name__}:{value!r};".encode())
    elif isinstance(value, np.ndarray):
        array = np.ascontiguousarray(value)
        digest.update(f"array:{array.dtype.str}:{array.shape};".encode())
        digest.update(array.tobytes())
    elif isinstance(value, np.generic):
        _feed(digest, value.item())
    elif isinstance(value, (tuple, list)):
        digest.update(f"seq:{len(value)};".encode())
        for v in value:
            _feed(digest, v)
    elif isinstance(value, dict):
        digest.update(f"map:{len(value)};".encode())
        for k in sorted(value):
            _feed(digest, k)
            _feed(digest, value[k])
    elif dataclasses.is_dataclass(value):
        digest.update(f"{type(value).__module__}.{type(value).__qualname__};".encode())
        for f in dataclasses.fields(value):
            _feed(digest, f.name)
            _feed(digest, getattr(value, f.name))
    else:
        raise TypeError(f"cannot fingerprint a {type(value).__name__} in a batch item")


def scene_key(scene: Scene) -> str:
    """A digest of everything in the scene: meshes (every array), materials, textures
    (their texels), lights and camera."""
    digest = hashlib.sha256(KEY_VERSION)
    _feed(digest, scene)
    return digest.hexdigest()


def item_key(item: Item, scene_digest: str | None = None) -> str:
    """What decides that a finished item need not be rendered again: the digest of its
    scene, camera, options, outputs and formats (not its name)."""
    digest = hashlib.sha256(KEY_VERSION)
    _feed(digest, scene_digest or scene_key(item.scene))
    _feed(digest, (item.view, item.options, item.outputs, item.formats))
    return digest.hexdigest()


# --- manifests ------------------------------------------------------------------------------------


class ManifestError(ValueError):
    """A batch manifest that cannot be used; the message names the file and where."""


COMMON_KEYS = {"name", "scene", "render", "outputs", "formats"}
ORBIT_KEYS = {"distance", "target", "fov_y"}
ENTRY_KEYS = {
    "item": COMMON_KEYS | {"camera"},
    "turntable": COMMON_KEYS | ORBIT_KEYS | {"views", "elevation", "start"},
    "grid": COMMON_KEYS | ORBIT_KEYS | {"azimuths", "elevations"},
}
TOP_KEYS = {"outputs", "formats", "render"} | set(ENTRY_KEYS)


def _check_keys(table: dict, allowed: set, where: str):
    check_keys(table, allowed, where, ManifestError)


class _Scenes:
    """Each scene a manifest names, loaded once per render size (its camera's aspect)."""

    def __init__(self, base: str):
        self.base = base
        self.loaded: dict[tuple[str, float | None], tuple[Scene, RenderOptions]] = {}

    def get(self, name: str, aspect: float | None) -> tuple[Scene, RenderOptions]:
        key = (name, aspect)
        if key not in self.loaded:
            self.loaded[key] = self._load(name, aspect)
        return self.loaded[key]

    def _load(self, name: str, aspect: float | None) -> tuple[Scene, RenderOptions]:
        from shaderlab.io import scenefile
        from shaderlab.scene import Material, Mesh, default_light

        if name == "demo":
            return scenefile.demo_scene(aspect)
        path = os.path.join(self.base, name)
        if name.lower().endswith(".toml"):
            return scenefile.load_scene(path, aspect)
        mesh = Mesh.load(path, material=Material(color=(0.8, 0.72, 0.62)))  # as `shaderlab render` does
        options = RenderOptions(width=512, height=512, shading="phong")
        camera = Camera.framing(mesh.bounds, aspect=aspect or options.width / options.height)
        return Scene(meshes=(mesh,), lights=(default_light(camera, mesh.bounds.mean(axis=0)),), camera=camera), options


def _strings(value, key: str, where: str) -> list:
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ManifestError(f"{where}: {key} must be a list of names, got {value!r}")
    return value


def load_manifest(path) -> list:
    """The items of a TOML batch manifest (module docstring), in file order: [[item]]
    tables, then [[turntable]], then [[grid]]."""
    from shaderlab.io.meshio import MeshFileError
    from shaderlab.io.scenefile import CAMERA_KEYS, RENDER_KEYS, SceneFileError

    path = os.fspath(path)
    data = read_toml(path, "batch manifest", ManifestError)
    _check_keys(data, TOP_KEYS, path)
    defaults = table(data, "render", path, ManifestError)
    _check_keys(defaults, RENDER_KEYS, f"{path}: [render]")
    scenes = _Scenes(os.path.dirname(os.path.abspath(path)))
    items = []
    for kind, allowed in ENTRY_KEYS.items():
        for k, entry in enumerate(tables(data, kind, path, ManifestError)):
            where = f"{path}: [[{kind}]] #{k + 1}"
            if isinstance(entry.get("name"), str):
                where += f" ({entry['name']!r})"
            _check_keys(entry, allowed, where)
            for key in ("name", "scene"):
                if not isinstance(entry.get(key), str) or not entry[key]:
                    raise ManifestError(f'{where}: needs {key} = "..." (a string)')
            render = entry.get("render", {})
            if not isinstance(render, dict):
                raise ManifestError(f"{where}: render must be a table, e.g. render = {{ width = 128 }}")
            _check_keys(render, RENDER_KEYS, f"{where} render")
            camera = entry.get("camera")
            if camera is not None:
                if not isinstance(camera, dict) or "eye" not in camera:
                    raise ManifestError(
                        f"{where}: camera must be a table with eye (and target, up, fov_y, near, "
                        f"far), e.g. camera = {{ eye = [0, 0, 3] }}"
                    )
                _check_keys(camera, CAMERA_KEYS, f"{where} camera")
            outputs = _strings(entry.get("outputs", data.get("outputs", list(DEFAULT_OUTPUTS))), "outputs", where)
            formats = _strings(entry.get("formats", data.get("formats", list(DEFAULT_FORMATS))), "formats", where)
            try:
                _, scene_options = scenes.get(entry["scene"], None)
                options = scene_options.with_(**{**defaults, **render})
                aspect = options.width / options.height
                scene, _ = scenes.get(entry["scene"], aspect)
                check_request(outputs, formats, where)
                if kind == "item":
                    view = Camera.look_at(aspect=aspect, **camera) if camera else None
                    items.append(Item(entry["name"], scene, view, options, tuple(outputs), tuple(formats)))
                    continue
                orbit = {key: entry[key] for key in ORBIT_KEYS & set(entry)}
                if kind == "turntable":
                    items += turntable(
                        entry["name"],
                        scene,
                        entry.get("views", 36),
                        elevation=entry.get("elevation", 20.0),
                        start=entry.get("start", 0.0),
                        options=options,
                        outputs=tuple(outputs),
                        formats=tuple(formats),
                        **orbit,
                    )
                else:
                    if "elevations" not in entry or "azimuths" not in entry:
                        raise ManifestError(
                            f"{where}: a grid needs azimuths (a count or a list of degrees) and "
                            f"elevations (a list of degrees)"
                        )
                    items += camera_grid(
                        entry["name"],
                        scene,
                        entry["azimuths"],
                        entry["elevations"],
                        options=options,
                        outputs=tuple(outputs),
                        formats=tuple(formats),
                        **orbit,
                    )
            except ManifestError:
                raise
            except (SceneFileError, MeshFileError, FileNotFoundError) as exc:
                raise ManifestError(f"{where}: scene {entry['scene']!r}: {exc}") from None
            except (TypeError, ValueError) as exc:
                raise ManifestError(f"{where}: {exc}") from None
    if not items:
        raise ManifestError(f"{path}: no [[item]], [[turntable]] or [[grid]] tables: nothing to render")
    try:
        return check_names(items)
    except ValueError as exc:
        raise ManifestError(f"{path}: {exc}") from None
