"""The scene model: plain, immutable data shared by the GPU and the reference renderer.

Every array is copied on construction and made read-only, so nothing a user passes in is
ever modified and a scene cannot change behind a renderer's cache.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import struct
from dataclasses import dataclass, field

import numpy as np

from shaderlab import conventions, transforms
from shaderlab.extras import require
from shaderlab.io.files import MAX_FILE_BYTES
from shaderlab.io.meshio import read_mesh
from shaderlab.registry import (
    CUBE_FACES,
    ILLUMINATIONS,
    OUTPUTS,
    PRIMITIVES,
    SHADING_MODES,
    SHADOW_FILTERS,
    TEXTURE_FILTERS,
    TRAVERSALS,
    WRAP_MODES,
    outputs_of,
)


def _frozen(array: np.ndarray) -> np.ndarray:
    array = np.array(array, copy=True)
    array.flags.writeable = False
    return array


def _rgba(color, name: str) -> tuple:
    c = tuple(float(x) for x in np.asarray(color, dtype=np.float64).ravel())
    if len(c) == 3:
        c = c + (1.0,)
    if len(c) != 4 or not all(math.isfinite(x) for x in c):
        raise ValueError(f"{name} must be 3 or 4 finite numbers (RGB or RGBA), got {color!r}")
    return c


def _matrix(m, name: str) -> np.ndarray:
    a = np.asarray(m, dtype=np.float64)
    if a.shape != (4, 4) or not np.all(np.isfinite(a)):
        raise ValueError(f"{name} must be a finite 4×4 matrix, got shape {a.shape}")
    return _frozen(a)


MAX_TEXTURE_SIZE = 8192
"""The default of Texture.max_size, texels per side: an 8192² RGBA8 image is 256 MiB (a
third more with its mip levels). A file's size is checked from its header, before it is
decoded, so a small file that would decode to gigabytes (a "decompression bomb") is
refused without the cost. Raise max_size to use larger textures on purpose; the GPU side
also refuses sides over its driver's GL_MAX_TEXTURE_SIZE."""


def _unorm8(image: np.ndarray, where: str) -> np.ndarray:
    """Texel values as uint8: uint8 as they are, uint16 as round(v / 257) (so 0x8000 is
    128 and 0xFFFF is 255), floats clipped to [0, 1] times 255, rounded to nearest."""
    if image.dtype == np.uint8:
        return image
    if image.dtype == np.uint16:
        return ((image.astype(np.uint32) * 255 + 32767) // 65535).astype(np.uint8)
    if image.dtype == bool:
        return image.astype(np.uint8) * 255
    if np.issubdtype(image.dtype, np.floating):
        if not np.all(np.isfinite(image)):
            raise ValueError(f"{where}: {int((~np.isfinite(image)).sum())} texel values are NaN or infinite")
        return np.rint(np.clip(image, 0, 1) * 255).astype(np.uint8)
    raise ValueError(f"{where}: image must be uint8, uint16, or finite floats in [0, 1]; got {image.dtype}")


def _png16_samples(img, reopen) -> np.ndarray | None:
    """The samples of a 16-bit RGB or RGBA PNG as uint16, or None for any other image.
    Pillow decodes those to 8 bits by keeping each sample's high byte (truncating, where
    16-bit grey is kept whole and rounded like every other depth); decoded a second time
    with the little-endian unpacker, the same big-endian bytes give the low bytes. A
    colour key (tRNS) is left to Pillow's own conversion."""
    rawmode = f"{img.mode};16B"
    if img.format != "PNG" or img.mode not in ("RGB", "RGBA") or "transparency" in img.info:
        return None
    if not img.tile or any(t.args != rawmode for t in img.tile):
        return None
    high = np.asarray(img).astype(np.uint16)
    with reopen() as again:
        again.tile = [t._replace(args=f"{img.mode};16L") for t in again.tile]
        low = np.asarray(again).astype(np.uint16)
    return (high << 8) | low


def _pil_pixels(img, where: str, reopen=None) -> np.ndarray:
    """A Pillow image's pixels at their full depth: 16-bit greyscale and (given `reopen`,
    which opens the file again) 16-bit RGB(A) PNGs as uint16, 32-bit float as float32
    (values in [0, 1]), everything else converted to RGBA8 (Pillow's convert("RGBA") would
    clip 16-bit values to 255 and floats to 0 or 1)."""
    deep = _png16_samples(img, reopen) if reopen is not None else None
    if deep is not None:
        return deep
    if img.mode.startswith("I;16"):
        return np.asarray(img).astype(np.uint16)
    if img.mode == "I":  # 32-bit integers: PNG's 16-bit greyscale in some Pillow versions
        a = np.asarray(img)
        if a.min(initial=0) < 0 or a.max(initial=0) > 65535:
            raise ValueError(f"{where}: 32-bit integer pixels outside 0..65535; save it as 8 or 16 bits per channel")
        return a.astype(np.uint16)
    if img.mode == "F":
        return np.asarray(img, dtype=np.float32)
    return np.asarray(img.convert("RGBA"))


@dataclass(frozen=True)
class Texture:
    """An RGBA8 image and how to sample it.

    image (H, W, 4) uint8 with row 0 at the top of the picture, as images are stored
    ((H, W) grey, grey + alpha, RGB, uint16 and float images in [0, 1] are converted);
    texture coordinates follow GL: (0, 0) is the picture's bottom-left corner, (1, 1)
    its top-right. filter: a name in registry.TEXTURE_FILTERS ("nearest" | "bilinear" |
    "bicubic" (Catmull-Rom) | "nearest_mipmap" | "trilinear"); wrap: a name in
    registry.WRAP_MODES ("repeat" | "mirror" | "clamp" (to edge));
    lod_bias is added to the level of detail, which is then clamped to
    [min_lod, max_lod] (mipmapped filters only). max_size: the largest side accepted, in
    texels (MAX_TEXTURE_SIZE unless raised).
    """

    image: np.ndarray
    filter: str = "bilinear"
    wrap: str = "repeat"
    lod_bias: float = 0.0
    min_lod: float = -1000.0  # GL's defaults
    max_lod: float = 1000.0
    name: str = "texture"
    max_size: int = MAX_TEXTURE_SIZE

    def __post_init__(self):
        where = f"texture {self.name!r}"
        if not isinstance(self.max_size, (int, np.integer)) or isinstance(self.max_size, bool) or self.max_size < 1:
            raise ValueError(f"{where}: max_size must be a positive integer, got {self.max_size!r}")
        image = np.asarray(self.image)
        if image.ndim == 2:
            image = image[..., None]
        if image.ndim != 3 or image.shape[2] not in (1, 2, 3, 4) or min(image.shape[:2]) < 1:
            raise ValueError(f"{where}: image must be (H, W), (H, W, 3) or (H, W, 4), got shape {image.shape}")
        _check_texture_size(image.shape[1], image.shape[0], self.max_size, where)
        image = _unorm8(image, where)
        channels = image.shape[2]
        if channels == 1:
            image = np.repeat(image, 3, axis=2)
        elif channels == 2:  # grey + alpha
            image = np.concatenate([np.repeat(image[..., :1], 3, axis=2), image[..., 1:]], axis=2)
        if image.shape[2] == 3:
            image = np.concatenate([image, np.full(image.shape[:2] + (1,), 255, np.uint8)], axis=2)
        TEXTURE_FILTERS.check(self.filter, f"{where}: filter")
        WRAP_MODES.check(self.wrap, f"{where}: wrap")
        for name in ("lod_bias", "min_lod", "max_lod"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{where}: {name} must be finite")
        if self.min_lod > self.max_lod:
            raise ValueError(f"{where}: min_lod {self.min_lod} is above max_lod {self.max_lod}")
        object.__setattr__(self, "image", _frozen(image))

    __hash__ = object.__hash__
    __eq__ = object.__eq__

    @classmethod
    def load(cls, path, max_bytes: int | None = MAX_FILE_BYTES, **options) -> Texture:
        """Read a PNG, JPEG or any image Pillow reads (16-bit greyscale and float images
        at their full depth, rounded to 8 bits); options as for Texture. Only a regular
        file of at most max_bytes bytes is opened (io.files), and the size is checked
        against max_size before the pixels are decoded."""
        import warnings

        from PIL import Image, UnidentifiedImageError

        from shaderlab.io.files import open_regular

        path = os.fspath(path)
        max_size = options.get("max_size", MAX_TEXTURE_SIZE)
        file = open_regular(path, "texture file", ValueError, max_bytes=max_bytes)  # no FIFO, device, directory
        unreadable = (UnidentifiedImageError, OSError, SyntaxError, EOFError, ValueError, struct.error)
        try:
            with file, warnings.catch_warnings():
                warnings.simplefilter("ignore", Image.DecompressionBombWarning)  # our own limit applies
                warnings.simplefilter("ignore", UserWarning)  # e.g. "Corrupt EXIF data"
                img = Image.open(file)
                with img:
                    _check_texture_size(img.size[0], img.size[1], max_size, path)
                    image = _pil_pixels(img, path, reopen=lambda: (file.seek(0), Image.open(file))[1])
        except Image.DecompressionBombError as exc:  # Pillow checks the header against its own limit first
            if max_size**2 < 2 * (Image.MAX_IMAGE_PIXELS or 0):
                raise ValueError(
                    f"{path}: the image is over the texture size limit of {max_size} per side "
                    f"(Texture max_size, default MAX_TEXTURE_SIZE), refused before decoding: {exc}"
                ) from None
            raise ValueError(
                f"{path}: {exc} (Pillow's limit, twice PIL.Image.MAX_IMAGE_PIXELS = "
                f"{Image.MAX_IMAGE_PIXELS}: raise it too, besides max_size, for images this large)"
            ) from None
        except unreadable as exc:  # Pillow's many ways of failing on a damaged file
            if str(exc).startswith(path):  # ours: it names the file already
                raise
            raise ValueError(f"{path}: cannot read this texture image ({type(exc).__name__}: {exc})") from None
        try:
            return cls(image=image, name=os.path.basename(path), **options)
        except ValueError as exc:
            raise ValueError(f"{path}: {exc}") from None

    def with_(self, **changes) -> Texture:
        """A copy with some fields replaced (e.g. texture.with_(filter="nearest"))."""
        return dataclasses.replace(self, **changes)

    @property
    def texels(self) -> np.ndarray:
        """The image as the GPU stores it: row 0 is v = 0, the bottom of the picture."""
        return self.image[::-1]

    @property
    def size(self) -> tuple:
        """(width, height) in texels."""
        return self.image.shape[1], self.image.shape[0]

    @property
    def mipmapped(self) -> bool:
        return TEXTURE_FILTERS[self.filter].mipmapped


CUBE_FILTERS = ("nearest", "bilinear", "nearest_mipmap", "trilinear")
"""The filters a CubeMap takes: the sampler's (bicubic is filtered in the shader, for 2-D
textures only)."""


@dataclass(frozen=True)
class CubeMap:
    """An environment: six square RGBA8 faces, (6, S, S, 4) uint8, in GL's order (+x, −x,
    +y, −y, +z, −z: registry.CUBE_FACES), each as glTexImage2D receives it: row j is
    t = (j + ½)/S, column i is s = (i + ½)/S, with s and t as the specification's
    major-axis table gives them (shaderlab/environment.py). Faces may be given as any
    image Texture accepts (grey, RGB, uint16, floats in [0, 1]), all the same square size.
    filter: a name in CUBE_FILTERS; the mipmapped ones read the mip chain
    (derived.cube_levels) at the level of detail both twins compute alike
    (reference.environment.cube_lod). Sampling is seamless: GL_TEXTURE_CUBE_MAP_SEAMLESS
    (core since GL 3.2), a bilinear footprint that crosses an edge reads the next face."""

    faces: np.ndarray
    filter: str = "bilinear"
    name: str = "environment"
    max_size: int = MAX_TEXTURE_SIZE

    def __post_init__(self):
        where = f"cube map {self.name!r}"
        faces = self.faces
        if isinstance(faces, np.ndarray) and faces.ndim in (3, 4) and len(faces) == 6:
            faces = list(faces)
        if not isinstance(faces, (list, tuple)) or len(faces) != 6:
            raise ValueError(f"{where}: faces must be six images (+x, -x, +y, -y, +z, -z), got {type(faces).__name__}")
        images = []
        for k, face in enumerate(faces):
            image = np.asarray(face)
            # each face through Texture's checks and conversions (channels, depth, size limit)
            label = CUBE_FACE_NAMES[k]
            image = Texture(
                image=image[::-1] if image.ndim >= 2 else image, name=f"{self.name} {label}", max_size=self.max_size
            ).texels
            if image.shape[0] != image.shape[1]:
                raise ValueError(
                    f"{where}: face {label} is {image.shape[1]}×{image.shape[0]}; cube-map faces are square"
                )
            images.append(image)
        sizes = {im.shape[0] for im in images}
        if len(sizes) != 1:
            raise ValueError(f"{where}: the faces differ in size ({', '.join(f'{im.shape[0]}²' for im in images)})")
        if self.filter not in CUBE_FILTERS:
            raise ValueError(f"{where}: filter must be one of {', '.join(CUBE_FILTERS)}; got {self.filter!r}")
        object.__setattr__(self, "faces", _frozen(np.stack(images)))

    __hash__ = object.__hash__
    __eq__ = object.__eq__

    @property
    def size(self) -> int:
        """S, texels per side of each face."""
        return self.faces.shape[1]

    @property
    def mipmapped(self) -> bool:
        return TEXTURE_FILTERS[self.filter].mipmapped

    def with_(self, **changes) -> CubeMap:
        return dataclasses.replace(self, **changes)

    @classmethod
    def load(cls, paths, **options) -> CubeMap:
        """Six image files, in GL's order (+x, −x, +y, −y, +z, −z), each read as
        Texture.load reads one and used as stored (row 0 of the file is t = 0)."""
        paths = [os.fspath(p) for p in paths]
        if len(paths) != 6:
            raise ValueError(f"CubeMap.load takes six files (+x, -x, +y, -y, +z, -z), got {len(paths)}")
        max_size = options.get("max_size", MAX_TEXTURE_SIZE)
        faces = [Texture.load(p, filter="nearest", max_size=max_size).image for p in paths]
        try:
            name = options.pop("name", os.path.basename(paths[0]))
            return cls(faces=faces, name=name, **options)  # type: ignore[arg-type]  # six arrays: stacked in __post_init__
        except ValueError as exc:
            raise ValueError(f"{', '.join(paths)}: {exc}") from None

    @classmethod
    def from_equirectangular(cls, image, size: int | None = None, **options) -> CubeMap:
        """A cube of S² faces from an equirectangular (latitude-longitude) picture, an
        image array (row 0 at the top) or a file: each texel is the picture bilinearly
        filtered at its direction (environment.cube_from_equirectangular: the picture's
        centre looks down −z, its top is +y). size: S, by default a quarter of the
        picture's width (the cube then has about as many texels around its equator)."""
        if isinstance(image, (str, os.PathLike)):
            options.setdefault("name", os.path.basename(os.fspath(image)))
            image = Texture.load(image, filter="nearest", max_size=options.get("max_size", MAX_TEXTURE_SIZE)).image
        else:
            image = Texture(image=image, name=options.get("name", "environment")).image
        size = max(image.shape[1] // 4, 1) if size is None else size
        if (
            not isinstance(size, (int, np.integer))
            or isinstance(size, bool)
            or not 1 <= size <= options.get("max_size", MAX_TEXTURE_SIZE)
        ):
            raise ValueError(
                f"CubeMap.from_equirectangular: size must be a positive integer (texels per face side), got {size!r}"
            )
        from shaderlab.environment import cube_from_equirectangular

        return cls(faces=cube_from_equirectangular(image, int(size)), **options)


CUBE_FACE_NAMES = tuple(CUBE_FACES)


@dataclass(frozen=True)
class Material:
    """Surface appearance for the Phong model: a colour C (RGB or RGBA, linear, 0..1) and
    the coefficients k_a, k_d, k_s and the shininess p. Ambient and diffuse reflection
    are tinted by C, the specular highlight is the light's colour:
    I = Σ_lights k_a·C·I_a + k_d·C·I_d·max(n·l, 0) + k_s·I_s·max(r·v, 0)^p.
    The unlit mode draws C itself.

    texture: a colour Texture that multiplies C (needs mesh uvs). Phong shading lights
    with C·texel; flat and Gouraud shading, whose lighting is not per pixel, multiply the
    lit colour by the texel (as fixed-function GL_MODULATE does).
    normal_map: a tangent-space normal map (RGB = (n + 1) / 2) perturbing the normal in
    Phong shading.

    reflectivity k_r, transmission k_t (each in [0, 1], k_r + k_t <= 1) and ior (the
    index of refraction, in [1/4, 4], relative to the medium the camera is in): the
    global model's mirror and refraction terms (reference/environment.py; Phong shading
    only). With F Schlick's Fresnel weight, E(d) the light arriving along d (the
    environment map, or a traced ray) and I_local the Phong model above:
    I = (1 − k_r − k_t)·I_local + (k_r + k_t·F)·E(reflect(−v, n)) + k_t·(1 − F)·E(refract(−v, n, 1/ior)),
    the three terms the direct, reflected and transmitted components."""

    color: tuple = (0.8, 0.8, 0.8, 1.0)
    ka: float = 0.15
    kd: float = 0.75
    ks: float = 0.35
    shininess: float = 32.0
    texture: Texture | None = None
    normal_map: Texture | None = None
    reflectivity: float = 0.0
    transmission: float = 0.0
    ior: float = 1.5

    def __post_init__(self):
        object.__setattr__(self, "color", _rgba(self.color, "Material.color"))
        if max(abs(c) for c in self.color) > MAX_MATERIAL:
            raise ValueError(f"Material.color {self.color!r} is beyond ±{MAX_MATERIAL:g} (MAX_MATERIAL: float32)")
        for name in ("texture", "normal_map"):
            t = getattr(self, name)
            if t is not None and not isinstance(t, Texture):
                raise TypeError(f"Material.{name} must be a Texture, got {type(t).__name__}")
        for name in ("ka", "kd", "ks", "shininess"):
            v = getattr(self, name)
            if not isinstance(v, (int, float, np.floating, np.integer)) or not math.isfinite(v) or v < 0:
                raise ValueError(f"Material.{name} must be a finite number >= 0, got {v!r}")
            if v > MAX_MATERIAL or (name == "shininess" and 0 < v < MIN_SHININESS):
                low = f"0 or {MIN_SHININESS:g}" if name == "shininess" else "0"
                raise ValueError(
                    f"Material.{name} must be within [{low}, {MAX_MATERIAL:g}] (MAX_MATERIAL: the GPU "
                    f"lights in float32, which overflows past these and flushes tinier values to 0), got {v!r}"
                )
            object.__setattr__(self, name, float(v))
        for name, low, high in (("reflectivity", 0.0, 1.0), ("transmission", 0.0, 1.0), ("ior", 0.25, 4.0)):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)) or not low <= v <= high:
                raise ValueError(f"Material.{name} must be a number in [{low:g}, {high:g}], got {v!r}")
            object.__setattr__(self, name, float(v))
        if self.reflectivity + self.transmission > 1.0:
            raise ValueError(
                f"Material: reflectivity + transmission must be at most 1 (what is left lights "
                f"locally), got {self.reflectivity:g} + {self.transmission:g}"
            )

    @property
    def global_terms(self) -> bool:
        """Whether it reflects or transmits (reflectivity or transmission above 0)."""
        return self.reflectivity > 0 or self.transmission > 0


def _check_texture_size(width: int, height: int, max_size: int, where: str):
    if max(width, height) > max_size:
        raise ValueError(
            f"{where}: {width}×{height} texels is over the texture size limit of {max_size} per side "
            f"(Texture max_size, default MAX_TEXTURE_SIZE); scale the image down, or pass "
            f"max_size={max(width, height)} to use it as it is"
        )


MAX_COORDINATE = 1e15
"""The largest |coordinate| a mesh vertex may have. The GPU side computes in float32:
lighting squares distances (overflowing past 1.8e19) and llvmpipe's clipper drops
triangles with coordinates near 1e38 that the float64 reference draws (measured: a
vertex at 1e37 renders alike, one at 8.5e37 does not). 1e15 leaves room for model
matrices that scale up."""

# The GPU lights in float32 (largest 3.4e38; below the smallest normal, 1.2e-38, drivers flush
# to 0), the reference in float64. A lighting value past float32's range becomes inf or 0 on
# the GPU, and inf·0 = NaN: measured, intensity = 1e308 or attenuation = (1e-308, 0, 0)
# rendered black on llvmpipe where the reference was white. Within the bounds below the
# largest product the lighting forms, MAX_LIGHTS × radiance × 1/attenuation × (ka + kd + ks)
# × colour, is 16 · 1e12 · 1e12 · 3e6 · 1e6 ≈ 5e37, inside float32, and no non-zero value
# is flushed to 0. (Only a light with no constant term, at a distance of ~0 from the surface,
# can still overflow: 1/(l·d + q·d²) itself is infinite there, on both sides.)
MAX_RADIANCE = 1e12
"""The largest colour · intensity of a light, per channel."""
ATTENUATION_RANGE = (1e-12, 1e12)
"""Where each non-zero attenuation coefficient (constant, linear, quadratic) must lie."""
MAX_MATERIAL = 1e6
"""The largest Material ka, kd, ks, shininess and |colour| component."""
MIN_SHININESS = 1e-12
"""The smallest non-zero shininess (0 itself is allowed: max(r·v, 0)^0 is 1 on both sides)."""
MIN_SPOT_FADE = 1e-4
"""The smallest cos(inner) − cos(outer) of a spot light: float32 cosines closer than this
(an ulp of 1 is 6e-8) make the GLSL fade 0/0 where the reference divides exactly."""


MAX_CLIP_COORDINATE = 1e30
"""The largest clip coordinate a scene may produce (bounded from its matrices and mesh
extents when the Scene is made): llvmpipe's float32 clipper drops triangles near 1e38."""


def vertex_normals(positions: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """Each vertex's normal: the normalised average of the unit normals of its faces
    (faces of zero area add nothing; a vertex with no usable face gets (0, 0, 1))."""
    p = positions.astype(np.float64)
    a, b, c = p[faces[:, 0]], p[faces[:, 1]], p[faces[:, 2]]
    face_n = np.cross(b - a, c - a)
    length = np.linalg.norm(face_n, axis=1, keepdims=True)
    face_n = np.divide(face_n, length, out=np.zeros_like(face_n), where=length > 0)
    n = np.zeros_like(p)
    for k in range(3):
        np.add.at(n, faces[:, k], face_n)
    length = np.linalg.norm(n, axis=1, keepdims=True)
    n = np.divide(n, length, out=np.tile([0.0, 0.0, 1.0], (len(p), 1)), where=length > 1e-12)
    return n.astype(np.float32)


MAX_POINT_SIZE = 64.0
"""The largest Mesh.point_size, in pixels (GL guarantees only 1; llvmpipe draws up to 255)."""


def mesh_edges(faces: np.ndarray) -> np.ndarray:
    """Each undirected edge of the faces once, (E, 2), in the order the faces first use
    them (edge (a, b) of a face as it runs a → b): a mesh's wireframe."""
    if not len(faces):
        return np.zeros((0, 2), np.int32)
    directed = np.stack([faces, np.roll(faces, -1, axis=1)], axis=-1).reshape(-1, 2)
    _, first = np.unique(np.sort(directed, axis=1), axis=0, return_index=True)
    return directed[np.sort(first)].astype(np.int32)


@dataclass(frozen=True)
class Mesh:
    """An indexed triangle mesh: positions (N, 3), faces (F, 3) indices into them,
    optional per-vertex normals (N, 3) and uvs (N, 2), a material and a model matrix.

    primitive: how it is drawn, a name in registry.PRIMITIVES: "triangles" (its faces),
    "lines" (one-pixel-wide segments: `lines`, (E, 2) vertex index pairs, by default the
    faces' edges, its wireframe) or "points" (its vertices, squares of point_size pixels).
    depth_offset: (factor, units) of a polygon offset on its triangles (glPolygonOffset),
    pushing them back so that lines drawn over them win the depth test (a wireframe
    overlay; conventions.Profile.polygon_offset). shading: a name in SHADING_MODES that
    this mesh is drawn with instead of RenderOptions.shading (an unlit wire over a Phong
    surface), or None. reference/primitives.py makes polylines, point clouds and overlays.

    Positions, normals and uvs are stored as float32 and faces as int32: exactly what the
    GPU receives, so both renderers start from the same numbers.
    """

    positions: np.ndarray
    faces: np.ndarray
    normals: np.ndarray | None = None
    uvs: np.ndarray | None = None
    material: Material = field(default_factory=Material)
    model: np.ndarray = field(default_factory=lambda: np.eye(4))
    name: str = "mesh"
    primitive: str = "triangles"
    lines: np.ndarray | None = None
    point_size: float = 1.0
    depth_offset: tuple = (0.0, 0.0)
    shading: str | None = None

    def __post_init__(self):
        where = f"mesh {self.name!r}"
        positions = np.asarray(self.positions)
        if positions.ndim != 2 or positions.shape[1] != 3 or positions.shape[0] == 0:
            raise ValueError(f"{where}: positions must have shape (N, 3) with N > 0, got {positions.shape}")
        if not np.issubdtype(positions.dtype, np.number):
            raise ValueError(f"{where}: positions must be numbers, got dtype {positions.dtype}")
        bad = ~np.all(np.isfinite(positions), axis=1)
        if bad.any():
            i = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"{where}: {int(bad.sum())} vertices are NaN or infinite (first: vertex {i} = {positions[i].tolist()})"
            )
        extent = np.abs(positions).max(axis=1)
        self.__dict__["extent"] = float(extent.max())  # the cached property's value, already at hand
        big = extent > MAX_COORDINATE
        if big.any():
            i = int(np.flatnonzero(big)[0])
            raise ValueError(
                f"{where}: vertex {i} = {positions[i].tolist()} is beyond ±{MAX_COORDINATE:g} "
                f"(MAX_COORDINATE: the GPU computes in float32, where such coordinates overflow); "
                f"scale the mesh down, with a model matrix if need be"
            )

        faces = np.asarray(self.faces)
        if faces.ndim != 2 or faces.shape[1] != 3:
            raise ValueError(f"{where}: faces must have shape (F, 3), got {faces.shape}")
        if faces.size and not np.issubdtype(faces.dtype, np.integer):
            if (
                not np.issubdtype(faces.dtype, np.number)
                or not np.all(np.isfinite(faces))
                or not np.all(np.mod(faces, 1) == 0)
                or np.abs(faces).max() >= 2**31
            ):
                raise ValueError(f"{where}: faces must be integer vertex indices, got dtype {faces.dtype}")
        faces = faces.astype(np.int64)
        out_of_range = (faces < 0) | (faces >= len(positions))
        if out_of_range.any():
            f = int(np.flatnonzero(out_of_range.any(axis=1))[0])
            raise ValueError(
                f"{where}: face {f} = {faces[f].tolist()} indexes a vertex out of range "
                f"(the mesh has {len(positions)} vertices, indices 0..{len(positions) - 1})"
            )
        repeated = (faces[:, 0] == faces[:, 1]) | (faces[:, 1] == faces[:, 2]) | (faces[:, 0] == faces[:, 2])
        if repeated.any():
            f = int(np.flatnonzero(repeated)[0])
            raise ValueError(
                f"{where}: {int(repeated.sum())} degenerate faces repeat a vertex "
                f"(first: face {f} = {faces[f].tolist()}); remove them, e.g. with "
                f"Mesh.without_degenerate_faces(positions, faces)"
            )

        positions = positions.astype(np.float32)
        faces = faces.astype(np.int32)
        normals = self.normals
        if normals is None:
            normals = vertex_normals(positions, faces)
        else:
            normals = np.asarray(normals, dtype=np.float32)
            if normals.shape != positions.shape or not np.all(np.isfinite(normals)):
                raise ValueError(f"{where}: normals must be finite with shape {positions.shape}, got {normals.shape}")
        uvs = self.uvs
        if uvs is not None:
            uvs = np.asarray(uvs, dtype=np.float32)
            if uvs.shape != (len(positions), 2) or not np.all(np.isfinite(uvs)):
                raise ValueError(f"{where}: uvs must be finite with shape ({len(positions)}, 2), got {uvs.shape}")
            uvs = _frozen(uvs)
        if not isinstance(self.material, Material):
            raise TypeError(f"{where}: material must be a Material, got {type(self.material).__name__}")
        if uvs is None and (self.material.texture or self.material.normal_map):
            raise ValueError(
                f"{where}: its material has a texture but the mesh has no uvs; give uvs, or generate "
                f"them with reference.texture.spherical_uvs / planar_uvs / cylindrical_uvs"
            )

        object.__setattr__(self, "positions", _frozen(positions))
        object.__setattr__(self, "faces", _frozen(faces))
        object.__setattr__(self, "normals", _frozen(normals))
        object.__setattr__(self, "uvs", uvs)
        object.__setattr__(self, "model", _matrix(self.model, f"{where}: model"))
        _check_invertible(self.model, f"{where}: model")
        self._check_primitive(where)

    def _check_primitive(self, where: str):
        """The primitive fields: a known kind, its lines, point size, depth offset and shading."""
        PRIMITIVES.check(self.primitive, f"{where}: primitive")
        lines = self.lines
        if lines is None and self.primitive == "lines":
            lines = mesh_edges(self.faces)
            if not len(lines):
                raise ValueError(
                    f"{where}: primitive 'lines' needs lines=(E, 2) vertex index pairs, or faces whose edges it draws"
                )
        if lines is not None:
            if self.primitive != "lines":
                raise ValueError(f"{where}: lines= are drawn only with primitive='lines', not {self.primitive!r}")
            lines = np.asarray(lines)
            if lines.ndim != 2 or lines.shape[1] != 2 or (lines.size and not np.issubdtype(lines.dtype, np.integer)):
                raise ValueError(
                    f"{where}: lines must be (E, 2) integer vertex indices, got shape {lines.shape} "
                    f"and dtype {lines.dtype}"
                )
            bad = (lines < 0) | (lines >= len(self.positions))
            if bad.any():
                e = int(np.flatnonzero(bad.any(axis=1))[0])
                raise ValueError(
                    f"{where}: line {e} = {lines[e].tolist()} indexes a vertex out of range "
                    f"(the mesh has {len(self.positions)} vertices)"
                )
            if (lines[:, 0] == lines[:, 1]).any():
                e = int(np.flatnonzero(lines[:, 0] == lines[:, 1])[0])
                raise ValueError(f"{where}: line {e} = {lines[e].tolist()} joins a vertex to itself")
            lines = _frozen(lines.astype(np.int32))
        object.__setattr__(self, "lines", lines)
        size = self.point_size
        if (
            isinstance(size, bool)
            or not isinstance(size, (int, float, np.integer, np.floating))
            or not 0 < size <= MAX_POINT_SIZE
        ):
            raise ValueError(f"{where}: point_size must be a number in (0, {MAX_POINT_SIZE:g}] pixels, got {size!r}")
        object.__setattr__(self, "point_size", float(size))
        offset = np.asarray(self.depth_offset, dtype=np.float64).ravel()
        if offset.shape != (2,) or not np.all(np.isfinite(offset)):
            raise ValueError(
                f"{where}: depth_offset must be (factor, units), two finite numbers, got {self.depth_offset!r}"
            )
        object.__setattr__(self, "depth_offset", (float(offset[0]), float(offset[1])))
        if self.shading is not None:
            SHADING_MODES.check(self.shading, f"{where}: shading")

    @property
    def elements(self) -> np.ndarray:
        """The vertex indices GL draws, (P, k): faces, lines, or each vertex (P, 1)."""
        return PRIMITIVES[self.primitive].elements(self)

    @property
    def primitive_count(self) -> int:
        """How many primitives (triangles, segments or points) the mesh draws."""
        return len(self.elements)

    # Identity is by object: two meshes with equal arrays are still two uploads.
    __hash__ = object.__hash__
    __eq__ = object.__eq__

    @staticmethod
    def without_degenerate_faces(positions, faces) -> np.ndarray:
        """The faces that do not repeat a vertex index (a copy; the input is untouched)."""
        faces = np.asarray(faces)
        keep = (faces[:, 0] != faces[:, 1]) & (faces[:, 1] != faces[:, 2]) & (faces[:, 0] != faces[:, 2])
        return faces[keep].copy()

    @classmethod
    def load(cls, path, material: Material | None = None, model=None) -> Mesh:
        """Read OBJ, PLY, STL, OFF or glTF/GLB (through trimesh). All geometry in the file
        is merged into one mesh, with the file's node transforms applied."""
        data = read_mesh(path)
        return cls(
            positions=data.positions,
            faces=data.faces,
            normals=data.normals,
            uvs=data.uvs,
            material=material or Material(),
            model=np.eye(4) if model is None else model,
            name=os.path.basename(str(path)),
        )

    @classmethod
    def from_trimesh(cls, mesh, material: Material | None = None, model=None, name: str | None = None) -> Mesh:
        """A Mesh from a trimesh.Trimesh: its vertices, faces, vertex normals and (where
        it has a texture visual) uvs, copied; the trimesh object is not kept or changed."""
        uvs = getattr(getattr(mesh, "visual", None), "uv", None)
        return cls(
            positions=np.array(mesh.vertices, dtype=np.float64),
            faces=np.array(mesh.faces, dtype=np.int64),
            normals=np.array(mesh.vertex_normals, dtype=np.float64),
            uvs=None if uvs is None or len(uvs) != len(mesh.vertices) else np.array(uvs, dtype=np.float64),
            material=material or Material(),
            model=np.eye(4) if model is None else model,
            name=name or str(getattr(mesh, "metadata", {}).get("name", "") or "trimesh"),
        )

    def to_trimesh(self):
        """This mesh as a trimesh.Trimesh (positions, faces and normals as given, before
        the model matrix; trimesh's processing off, so nothing is merged or reordered).
        Needs trimesh: pip install 'shaderlab[formats]'."""
        trimesh = require("trimesh", "formats")
        return trimesh.Trimesh(
            vertices=np.array(self.positions),
            faces=np.array(self.faces),
            vertex_normals=np.array(self.normals),
            process=False,
        )

    def with_(self, **changes) -> Mesh:
        """A copy with some fields replaced (e.g. mesh.with_(model=...))."""
        return dataclasses.replace(self, **changes)

    @functools.cached_property
    def extent(self) -> float:
        """The largest |coordinate| of the positions (before the model matrix); found while
        validating them (__post_init__), so this is only the fallback."""
        return float(np.abs(self.positions).max())

    @functools.cached_property
    def bounds(self) -> np.ndarray:
        """(2, 3): the minimum and maximum corner of the positions after the model matrix
        (computed once: a mesh is immutable; every shadowed frame fits its maps to it)."""
        p = transforms.transform_points(self.model, self.positions)
        return _frozen(np.stack([p.min(axis=0), p.max(axis=0)]))


def _check_invertible(model: np.ndarray, where: str):
    """Refuse a model matrix whose linear part (upper 3×3) has no inverse: both renderers
    transform normals by its inverse transpose, and a scale of 0 flattens the mesh."""
    singular = np.linalg.svd(model[:3, :3], compute_uv=False)
    if not singular[-1] > singular[0] * 8 * np.finfo(np.float64).eps:
        raise ValueError(
            f"{where}: the matrix is singular (its 3×3 part has no inverse, singular values "
            f"{', '.join(f'{v:.3g}' for v in singular)}): a scale of 0 along some axis flattens the mesh "
            f"and leaves its normals undefined; give every axis a non-zero scale"
        )


def _vector3(v, name: str, nonzero: bool = False) -> tuple:
    a = np.asarray(v, dtype=np.float64).ravel()
    if a.shape != (3,) or not np.all(np.isfinite(a)) or (nonzero and not a.any()):
        raise ValueError(f"{name} must be three finite numbers{' (not all zero)' if nonzero else ''}, got {v!r}")
    return tuple(float(x) for x in a)


def _light_fields(light, kind: str):
    object.__setattr__(light, "color", _vector3(light.color, f"{kind}.color"))
    if not math.isfinite(light.intensity) or light.intensity < 0:
        raise ValueError(f"{kind}.intensity must be a finite number >= 0, got {light.intensity!r}")
    object.__setattr__(light, "intensity", float(light.intensity))
    radiance = max(abs(c) * light.intensity for c in light.color)
    if radiance > MAX_RADIANCE:
        raise ValueError(
            f"{kind}: color × intensity reaches {radiance:.3g}, over MAX_RADIANCE = {MAX_RADIANCE:g}: the GPU "
            f"lights in float32, where such values overflow (and render black); scale the light down"
        )


def _attenuation(value, kind: str) -> tuple:
    att = _vector3(value, f"{kind}.attenuation")
    low, high = ATTENUATION_RANGE
    if min(att) < 0 or max(att) == 0:
        raise ValueError(f"{kind}.attenuation (constant, linear, quadratic) must be >= 0 and not all 0, got {value!r}")
    if any(a and not low <= a <= high for a in att):
        raise ValueError(
            f"{kind}.attenuation {value!r}: each non-zero coefficient must be within [{low:g}, {high:g}] "
            f"(ATTENUATION_RANGE): the GPU lights in float32, which flushes smaller values to 0 and "
            f"overflows on larger products; use 0 for a term you do not want"
        )
    return att


@dataclass(frozen=True)
class PointLight:
    """A light at `position`. Its intensity I_a = I_d = I_s = color·intensity, divided by
    attenuation (c, l, q) as 1 / (c + l·d + q·d²) at distance d; (1, 0, 0) is none."""

    position: tuple = (2.0, 3.0, 4.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    attenuation: tuple = (1.0, 0.0, 0.0)

    def __post_init__(self):
        object.__setattr__(self, "position", _vector3(self.position, "PointLight.position"))
        _light_fields(self, "PointLight")
        object.__setattr__(self, "attenuation", _attenuation(self.attenuation, "PointLight"))


@dataclass(frozen=True)
class DirectionalLight:
    """Light travelling along `direction` (from the light towards the scene), with
    I_a = I_d = I_s = color·intensity and no attenuation."""

    direction: tuple = (-0.3, -1.0, -0.5)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0

    def __post_init__(self):
        object.__setattr__(self, "direction", _vector3(self.direction, "DirectionalLight.direction", nonzero=True))
        _light_fields(self, "DirectionalLight")


@dataclass(frozen=True)
class SpotLight:
    """A point light at `position` shining along `direction` in a cone: full intensity
    within `inner_angle` of the axis, fading linearly in cos θ to nothing at
    `outer_angle` (degrees), times the attenuation 1 / (c + l·d + q·d²)."""

    position: tuple = (0.0, 4.0, 0.0)
    direction: tuple = (0.0, -1.0, 0.0)
    color: tuple = (1.0, 1.0, 1.0)
    intensity: float = 1.0
    attenuation: tuple = (1.0, 0.0, 0.0)
    inner_angle: float = 20.0
    outer_angle: float = 30.0

    def __post_init__(self):
        object.__setattr__(self, "position", _vector3(self.position, "SpotLight.position"))
        object.__setattr__(self, "direction", _vector3(self.direction, "SpotLight.direction", nonzero=True))
        _light_fields(self, "SpotLight")
        object.__setattr__(self, "attenuation", _attenuation(self.attenuation, "SpotLight"))
        if not 0 <= self.inner_angle < self.outer_angle < 90:
            raise ValueError(
                f"SpotLight angles must satisfy 0 <= inner < outer < 90 degrees, "
                f"got inner={self.inner_angle}, outer={self.outer_angle}"
            )
        fade = math.cos(math.radians(self.inner_angle)) - math.cos(math.radians(self.outer_angle))
        if fade < MIN_SPOT_FADE:
            raise ValueError(
                f"SpotLight angles inner={self.inner_angle}, outer={self.outer_angle} are too close: "
                f"cos(inner) - cos(outer) = {fade:.2g} is under MIN_SPOT_FADE = {MIN_SPOT_FADE:g}, which "
                f"float32 cannot divide by; widen the fade"
            )


@dataclass(frozen=True)
class Camera:
    """A view matrix (world → eye) and a projection matrix (eye → clip), OpenGL
    conventions. Camera(view=np.eye(4), projection=np.eye(4)) makes mesh positions clip
    coordinates."""

    view: np.ndarray = field(default_factory=lambda: np.eye(4))
    projection: np.ndarray = field(default_factory=lambda: np.eye(4))

    def __post_init__(self):
        object.__setattr__(self, "view", _matrix(self.view, "Camera.view"))
        object.__setattr__(self, "projection", _matrix(self.projection, "Camera.projection"))
        if abs(np.linalg.det(self.view)) < 1e-12:
            raise ValueError(
                "Camera.view must be invertible (it maps world to eye space, and lighting needs the "
                "eye's position back)"
            )

    __hash__ = object.__hash__
    __eq__ = object.__eq__

    @classmethod
    def look_at(
        cls,
        eye,
        target=(0.0, 0.0, 0.0),
        up=(0.0, 1.0, 0.0),
        fov_y: float = 45.0,
        near: float = 0.1,
        far: float = 100.0,
        aspect: float = 1.0,
    ) -> Camera:
        """A perspective camera at `eye` looking at `target`; aspect = width / height."""
        return cls(
            view=transforms.look_at(eye, target, up), projection=transforms.perspective(fov_y, aspect, near, far)
        )

    @classmethod
    def framing(cls, bounds, aspect: float = 1.0, fov_y: float = 40.0, direction=(0.35, 0.45, 1.0)) -> Camera:
        """A perspective camera that looks at `bounds` from `direction` and fits its
        bounding sphere into the view. `bounds`: a Mesh or a Scene (their `bounds`), or a
        (2, 3) box: min and max corner."""
        box = np.asarray(getattr(bounds, "bounds", bounds), dtype=np.float64)
        if box.shape != (2, 3) or not np.isfinite(box).all() or (box[0] > box[1]).any():
            raise ValueError(
                "Camera.framing needs a Mesh, a Scene or a (2, 3) box of finite min and max corners, "
                f"got an array of shape {box.shape}" + (f": {box.tolist()}" if box.size <= 6 else "")
            )
        if not (0.0 < fov_y < 180.0 and aspect > 0.0):
            raise ValueError(
                f"Camera.framing: fov_y must lie in (0, 180) and aspect be positive, got {fov_y}, {aspect}"
            )
        if not np.linalg.norm(np.asarray(direction, dtype=np.float64)) > 0.0:
            raise ValueError(f"Camera.framing: direction must be a non-zero vector, got {direction}")
        lo, hi = box
        centre = (lo + hi) / 2
        radius = max(float(np.linalg.norm(hi - lo)) / 2, 1e-6)
        half_fov = np.radians(min(fov_y, fov_y * aspect)) / 2
        distance = radius / np.sin(half_fov) * 1.05
        d = np.asarray(direction, dtype=np.float64)
        eye = centre + d / np.linalg.norm(d) * distance
        return cls.look_at(
            eye,
            centre,
            fov_y=fov_y,
            near=max(distance - radius * 1.5, distance * 1e-3),
            far=distance + radius * 1.5,
            aspect=aspect,
        )


def default_light(camera: Camera, centre) -> PointLight:
    """A light above and to the right of a camera looking at `centre` (how a bare mesh
    file is lit by `shaderlab render` and by batch manifests)."""
    inverse = np.linalg.inv(camera.view)  # its columns: the camera's right, up, backward axes and position
    eye, right, up = inverse[:3, 3], inverse[:3, 0], inverse[:3, 1]
    distance = float(np.linalg.norm(eye - centre))
    return PointLight(position=tuple(eye + (right + up) * 0.5 * distance))


SPECULAR_MODELS = ("phong", "blinn-phong")
COLOR_SPACES = ("linear", "srgb")
MAX_LIGHTS = 16
MAX_DEPTH = 8
"""The deepest RenderOptions.max_depth: a ray split at every glass surface makes up to
2^depth rays per pixel."""
DEFAULT_OUTPUTS = ("color", "depth", "triangle_id")
"""What a render makes unless RenderOptions.outputs says otherwise."""
MAX_PIXELS = 4096 * 4096
"""The default of RenderOptions.max_pixels: frames up to 4096² samples (pixels times
ssaa²) are accepted as they are; a larger one needs max_pixels raised explicitly, since it
costs gigabytes (about 64 bytes per sample on the GPU path, more on the reference's)."""


def _outputs(outputs) -> tuple:
    """RenderOptions.outputs as a tuple of distinct registered names (a single name is one)."""
    names = (outputs,) if isinstance(outputs, str) else outputs
    try:
        names = tuple(names)
    except TypeError:
        raise ValueError(
            f"RenderOptions.outputs must be names of outputs ({', '.join(OUTPUTS.names())}), got {outputs!r}"
        ) from None
    if not names:
        raise ValueError(f"RenderOptions.outputs is empty: ask for at least one of {', '.join(OUTPUTS.names())}")
    for name in names:
        OUTPUTS.check(name, "RenderOptions.outputs")
    if len(set(names)) != len(names):
        raise ValueError(f"RenderOptions.outputs names an output twice: {names!r}")
    return names


@dataclass(frozen=True)
class Scene:
    """Meshes, lights and a camera; environment: a CubeMap, the light arriving from every
    direction far away, which reflective and transmissive materials see and the skybox
    draws behind everything (RenderOptions.skybox), or None (they see the background)."""

    meshes: tuple = ()
    lights: tuple = ()
    camera: Camera = field(default_factory=Camera)
    environment: CubeMap | None = None

    def __post_init__(self):
        if self.environment is not None and not isinstance(self.environment, CubeMap):
            raise TypeError(f"Scene.environment must be a CubeMap or None, got {type(self.environment).__name__}")
        meshes = tuple(self.meshes)
        for m in meshes:
            if not isinstance(m, Mesh):
                raise TypeError(f"Scene.meshes must hold Mesh objects, got {type(m).__name__}")
        object.__setattr__(self, "meshes", meshes)
        lights = tuple(self.lights)
        for light in lights:
            if not isinstance(light, (PointLight, DirectionalLight, SpotLight)):
                raise TypeError(
                    f"Scene.lights must hold PointLight, DirectionalLight or SpotLight, got {type(light).__name__}"
                )
        if len(lights) > MAX_LIGHTS:
            raise ValueError(f"a scene may have at most {MAX_LIGHTS} lights, got {len(lights)}")
        object.__setattr__(self, "lights", lights)
        if not isinstance(self.camera, Camera):
            raise TypeError(f"Scene.camera must be a Camera, got {type(self.camera).__name__}")
        view_projection = self.camera.projection @ self.camera.view
        for m in meshes:
            # |clip coordinate| <= Σ_j |mvp_ij|·max(|p|, 1): what the float32 vertex stage must hold
            largest = float(np.abs(view_projection @ m.model).sum(axis=1).max()) * max(m.extent, 1.0)
            if not largest <= MAX_CLIP_COORDINATE:
                raise ValueError(
                    f"mesh {m.name!r}: its clip coordinates reach {largest:.3g}, beyond "
                    f"MAX_CLIP_COORDINATE = {MAX_CLIP_COORDINATE:g}: the float32 vertex stage and "
                    f"clipper overflow there; scale the scene or the camera's matrices down"
                )

    @property
    def primitive_offsets(self) -> np.ndarray:
        """The scene-wide id of each mesh's first primitive (meshes in order; a mesh of
        triangles, lines or points counts its triangles, segments or points): the ids
        Frame.triangle_id holds."""
        counts = [m.primitive_count for m in self.meshes]
        return np.concatenate([[0], np.cumsum(counts)[:-1]]).astype(np.int64) if counts else np.zeros(0, np.int64)

    triangle_offsets = primitive_offsets
    """The old name of primitive_offsets, kept only while gl/probes.py (being rewritten
    elsewhere) reads it; then this goes."""

    @property
    def primitive_count(self) -> int:
        """Primitives of every kind (the scene-wide ids run 0..primitive_count − 1)."""
        return sum(m.primitive_count for m in self.meshes)

    @property
    def triangle_count(self) -> int:
        """Triangles drawn (of the meshes drawn as triangles)."""
        return sum(len(m.faces) for m in self.meshes if m.primitive == "triangles")

    @property
    def bounds(self) -> np.ndarray:
        if not self.meshes:
            raise ValueError("the scene has no meshes")
        b = np.stack([m.bounds for m in self.meshes])
        return np.stack([b[:, 0].min(axis=0), b[:, 1].max(axis=0)])


@dataclass(frozen=True)
class RenderOptions:
    """width × height pixels; shading, a name in registry.SHADING_MODES ("unlit" | "flat" |
    "gouraud" | "phong"); the
    specular term "phong" (r·v) or "blinn-phong" (n·h); colour output "linear" or "srgb"
    (encoded after lighting); background RGBA (written as given, not encoded);
    back-face culling (off, as in GL); the reference's triangle traversal; the
    conventions profile the reference follows; ssaa = k renders k×k samples per pixel
    and averages them (`derived.resolve_ssaa`, the same code on both sides); msaa = n
    asks the GPU for n-sample multisampling instead (GPU only: compare it with SSAA);
    depth_convention, a name in conventions.DEPTH_CONVENTIONS: "standard" (GL's: near at
    window depth 0, GL_LESS) or "reversed" (near at 1, far at 0, GL_GREATER, clear to 0).

    shadows: shadow maps for every light (Phong shading), shadow_resolution² texels per
    map (six maps for a point light); shadow_filter "hard" (one comparison), "pcf2x2"
    (the sampler's bilinearly weighted 2×2 comparisons) or "pcf" (the mean of
    shadow_pcf_size² comparisons); a point is lit when its light-space depth minus
    shadow_bias + shadow_slope_bias·tan θ (θ between normal and light, tan θ at most 10)
    is at most the stored depth (window depth units, 0..1). See reference/shadow.py.

    max_pixels: the largest frame accepted, in samples (width·height·ssaa²); the default,
    MAX_PIXELS, is 4096²: raise it to render larger frames on purpose.

    outputs: the per-pixel outputs to make, names in registry.OUTPUTS ("color", "depth",
    "triangle_id"); the Frame's other fields are None and neither renderer makes them (on
    the GPU no attachment, shader output or read-back; ask for less, pay for less). Each
    output names the illumination models that make it (Output.illuminations): direct,
    reflected and transmitted are the ray tracer's (illumination="global").

    illumination: a name in registry.ILLUMINATIONS: "local" (rasterized, the local model;
    reflective and transmissive materials look the environment map up) or "global"
    (Whitted ray tracing: reference/raytrace.py, and gl/raytrace.py for untextured
    triangle meshes, where the "ray tracing" probe passes: not softpipe); max_depth: how many reflections and
    refractions a traced ray follows (1..MAX_DEPTH; the global model's); skybox: draw the
    scene's environment where nothing was drawn, instead of the background."""

    width: int = 256
    height: int = 256
    shading: str = "unlit"
    specular: str = "phong"
    color_space: str = "linear"
    background: tuple = (0.0, 0.0, 0.0, 1.0)
    cull_back_faces: bool = False
    traversal: str = "bbox"
    profile: str = conventions.DEFAULT_PROFILE
    ssaa: int = 1
    msaa: int = 0
    depth_convention: str = conventions.DEPTH_CONVENTION
    shadows: bool = False
    shadow_resolution: int = 1024
    shadow_filter: str = "hard"
    shadow_pcf_size: int = 3
    shadow_bias: float = 0.0005
    shadow_slope_bias: float = 0.002
    max_pixels: int = MAX_PIXELS
    outputs: tuple = DEFAULT_OUTPUTS
    illumination: str = "local"
    max_depth: int = 3
    skybox: bool = True

    def __post_init__(self):
        ILLUMINATIONS.check(self.illumination, "RenderOptions.illumination")
        if (
            not isinstance(self.max_depth, (int, np.integer))
            or isinstance(self.max_depth, bool)
            or not 1 <= self.max_depth <= MAX_DEPTH
        ):
            raise ValueError(f"RenderOptions.max_depth must be an integer in 1..{MAX_DEPTH}, got {self.max_depth!r}")
        if not isinstance(self.skybox, (bool, np.bool_)):
            raise ValueError(f"RenderOptions.skybox must be True or False, got {self.skybox!r}")
        for name in ("width", "height", "max_pixels"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 1:
                raise ValueError(f"RenderOptions.{name} must be a positive integer, got {v!r}")
        SHADING_MODES.check(self.shading, "RenderOptions.shading")
        if self.specular not in SPECULAR_MODELS:
            raise ValueError(f"RenderOptions.specular must be one of {SPECULAR_MODELS}, got {self.specular!r}")
        if self.color_space not in COLOR_SPACES:
            raise ValueError(f"RenderOptions.color_space must be one of {COLOR_SPACES}, got {self.color_space!r}")
        TRAVERSALS.check(self.traversal, "RenderOptions.traversal")
        conventions.get_profile(self.profile)
        conventions.DEPTH_CONVENTIONS.check(self.depth_convention, "RenderOptions.depth_convention")
        if not isinstance(self.ssaa, (int, np.integer)) or isinstance(self.ssaa, bool) or not 1 <= self.ssaa <= 8:
            raise ValueError(f"RenderOptions.ssaa must be an integer in 1..8, got {self.ssaa!r}")
        samples = self.width * self.height * self.ssaa**2
        if samples > self.max_pixels:
            grid = (
                f" with ssaa={self.ssaa} ({self.width * self.ssaa}×{self.height * self.ssaa} samples)"
                if self.ssaa > 1
                else ""
            )
            raise ValueError(
                f"a {self.width}×{self.height} frame{grid} is {samples:,} samples, over "
                f"RenderOptions.max_pixels = {self.max_pixels:,}; to render it anyway, raise the "
                f"limit: RenderOptions(..., max_pixels={samples}) (--max-pixels {samples})"
            )
        if not isinstance(self.msaa, (int, np.integer)) or self.msaa not in (0, 2, 4, 8, 16):
            raise ValueError(f"RenderOptions.msaa must be 0 (off), 2, 4, 8 or 16, got {self.msaa!r}")
        if self.msaa and self.ssaa > 1:
            raise ValueError("RenderOptions: choose ssaa or msaa, not both")
        if self.shadows and not SHADING_MODES[self.shading].shadows:
            with_shadows = [m.name for m in SHADING_MODES.values() if m.shadows]
            raise ValueError(
                f"RenderOptions.shadows needs a shading mode that lights per pixel "
                f"({', '.join(with_shadows)}), got shading={self.shading!r}"
            )
        SHADOW_FILTERS.check(self.shadow_filter, "RenderOptions.shadow_filter")
        if not isinstance(self.shadow_resolution, (int, np.integer)) or not 16 <= self.shadow_resolution <= 4096:
            raise ValueError(
                f"RenderOptions.shadow_resolution must be an integer in 16..4096, got {self.shadow_resolution!r}"
            )
        if not isinstance(self.shadow_pcf_size, (int, np.integer)) or self.shadow_pcf_size not in (1, 3, 5, 7, 9):
            raise ValueError(f"RenderOptions.shadow_pcf_size must be odd, 1..9, got {self.shadow_pcf_size!r}")
        for name in ("shadow_bias", "shadow_slope_bias"):
            if not math.isfinite(getattr(self, name)) or getattr(self, name) < 0:
                raise ValueError(f"RenderOptions.{name} must be a finite number >= 0")
        object.__setattr__(self, "background", _rgba(self.background, "RenderOptions.background"))
        object.__setattr__(self, "outputs", _outputs(self.outputs))
        other = [n for n in self.outputs if self.illumination not in OUTPUTS[n].illuminations]
        if other:
            made = outputs_of(self.illumination)
            models = sorted({m for n in other for m in OUTPUTS[n].illuminations})
            raise ValueError(
                f"illumination={self.illumination!r} makes {', '.join(made)}, not {', '.join(other)}; "
                f"ask for {'those' if len(other) > 1 else 'it'} with illumination={' or '.join(map(repr, models))}"
            )
        if self.illumination == "global" and (self.ssaa > 1 or self.msaa):
            raise ValueError("illumination='global' traces one ray per pixel: render with ssaa=1 and msaa=0")

    @property
    def sample_grid(self) -> RenderOptions:
        """The options of the supersampled render behind an ssaa > 1 frame."""
        return dataclasses.replace(self, width=self.width * self.ssaa, height=self.height * self.ssaa, ssaa=1)

    def with_(self, **changes) -> RenderOptions:
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class Frame:
    """One rendered image. Row 0 of every array is the top of the image.

    The outputs (registry.OUTPUTS), each None unless RenderOptions.outputs asked for it:
    color (H, W, 4) uint8; depth (H, W) float32, window depth as stored in the 24-bit
    buffer (depth_clear where nothing was drawn); triangle_id (H, W) int32, the scene-wide
    id of the primitive drawn (a triangle, or a segment or point of a mesh drawn as lines
    or points: Scene.primitive_offsets), −1 where nothing was drawn; the G-buffer outputs
    position, normal (H, W, 3), uv (H, W, 2), barycentrics (H, W, 3) float32, NaN where
    nothing was drawn, and mesh_id (H, W) int32, −1 there; the global model's components
    direct, reflected, transmitted (H, W, 3) float32, linear radiance summing to what color
    encodes, NaN where the primary ray escapes (registry.OUTPUTS describes
    each). depth_clear: the depth
    convention's cleared depth, which no stored fragment has (1.0 under "standard", 0.0
    under "reversed"). Then ambiguous (H, W) bool, on reference frames only: pixels whose
    coverage or visibility a legal difference in rounding could change; lost (H, W) bool,
    on reference frames only: pixels that fragments covered but none was stored, since
    all were at the cleared depth, which the depth test never passes (the geometry is too
    far for the near plane, or on the far plane); depth_bound (H, W) int32,
    on reference frames of profiles with a derived depth bound, and on every traced
    reference frame: the depth difference (24-bit units) `compare` allows at each pixel
    (comparison.derived_depth_bound, comparison.traced_depth_bound).
    """

    color: np.ndarray | None = None
    depth: np.ndarray | None = None
    triangle_id: np.ndarray | None = None
    position: np.ndarray | None = None
    normal: np.ndarray | None = None
    uv: np.ndarray | None = None
    barycentrics: np.ndarray | None = None
    mesh_id: np.ndarray | None = None
    direct: np.ndarray | None = None
    reflected: np.ndarray | None = None
    transmitted: np.ndarray | None = None
    ambiguous: np.ndarray | None = None
    lost: np.ndarray | None = None
    depth_bound: np.ndarray | None = None
    depth_clear: float = 1.0

    @property
    def outputs(self) -> tuple:
        """The names of the outputs this frame holds, in registry order."""
        return tuple(name for name in OUTPUTS if getattr(self, name) is not None)

    def output(self, name: str) -> np.ndarray:
        """The output `name`, or a ValueError saying how to ask for it."""
        value = getattr(self, OUTPUTS[name].name)
        if value is None:
            raise ValueError(
                f"this frame has no {name} (its outputs: {', '.join(self.outputs) or 'none'}); "
                f"render with RenderOptions(outputs=(..., {name!r}))"
            )
        return value

    @property
    def shape(self) -> tuple:
        """(H, W), from whichever outputs it holds."""
        present = [getattr(self, name) for name in self.outputs]
        if not present:
            raise ValueError("this frame holds no outputs")
        return present[0].shape[:2]

    @property
    def depth_units(self) -> np.ndarray:
        """Depth as the stored 24-bit integers (uint32)."""
        return np.rint(self.output("depth").astype(np.float64) * conventions.DEPTH_MAX).astype(np.uint32)

    @property
    def covered(self) -> np.ndarray:
        """Where something was drawn: triangle_id ≥ 0 (or mesh_id ≥ 0), or without ids, depth ≠ depth_clear
        (GL_LESS never stores a fragment at the cleared depth 1.0, nor GL_GREATER at 0.0)."""
        if self.triangle_id is not None:
            return self.triangle_id >= 0
        if self.mesh_id is not None:
            return self.mesh_id >= 0
        if self.depth is not None:
            return self.depth != np.float32(self.depth_clear)
        raise ValueError(
            f"this frame has neither triangle_id nor depth (its outputs: "
            f"{', '.join(self.outputs) or 'none'}), so which pixels were drawn is unknown"
        )

    def save(self, path) -> str:
        """Write the colour image as an RGBA PNG, atomically (atomic.write_png): a failed
        write leaves any previous file at `path` as it was. Returns the path."""
        from shaderlab.io.atomic import write_png

        return write_png(path, self.output("color"))

    def picture(self) -> np.ndarray:
        """(H, W, 3) uint8 to look at: the colour; without it the depth in grey (|depth −
        depth_clear|, so near is bright and nothing drawn is black); without that, the
        covered pixels white."""
        if self.color is not None:
            return np.ascontiguousarray(self.color[..., :3])
        if self.depth is not None:
            grey = np.rint(np.abs(self.depth_clear - self.depth.astype(np.float64)) * 255).astype(np.uint8)
        else:
            grey = np.where(self.covered, 255, 0).astype(np.uint8)
        return np.repeat(grey[..., None], 3, axis=2)

    def _repr_png_(self) -> bytes:
        """How Jupyter shows a Frame: its picture, as PNG."""
        from shaderlab.io.outputs import encode_png

        return encode_png("color", self.picture())
