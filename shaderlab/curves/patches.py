"""Bicubic Bézier patches tessellated in float32: the twin of shaders/bezier_patch.glsl.

The GPU tessellates a patch over a (level + 1)² grid of (u, v) points in a tessellation
evaluation shader; this module evaluates the same points with the same float32
operations in the same order, so that the positions agree to the bit (tests/parity/
test_tessellation_parity.py measures it). The rules both sides follow:

- the grid: u_i = float32(i) · float32(1 / level), likewise v_j. Mesa's tessellator hands
  the shader gl_TessCoord in 16.16 fixed point (1/7 arrives as 0.14285278, not
  0.14285715), so the shader rounds gl_TessCoord · level to the index i first
  (conventions.TESSELLATION_GRID);
- the Bernstein weights in float32, products left to right: s = 1 − t,
  (s·s·s, 3·t·s·s, 3·t·t·s, t·t·t), and their derivatives;
- S(u, v) = Σ_j B_j(v) (Σ_i B_i(u) P_ij): for each j the sum over i first, each sum taken
  left to right, no fused multiply-add (the shader marks these `precise`);
- S_u and S_v the same way with the derivative weights, the normal S_u × S_v written out
  component by component, and normalised as n / sqrt(n·n);
- where the normal is degenerate (one derivative vanishes, as at the pole of the teapot's
  lid, or the two are parallel) the derivatives are taken at a point moved 2⁻⁸ of the way
  towards the patch centre instead.

Each patch becomes its own (level + 1)² vertices (row j = v, column i = u: vertex
j·(level + 1) + i), uvs (u, v), and two triangles per grid cell, (a, b, c) and (a, c, d)
with a = (i, j), b = (i + 1, j), c = (i + 1, j + 1), d = (i, j + 1): counter-clockwise
seen from the side S_u × S_v points to. The GPU draws exactly these triangles from its
own tessellated vertices (gl/tessellation.py), so ids, draw order and every shading mode
are the mesh's own; only where the vertices come from differs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from shaderlab.curves.surfaces import control_net, to_bicubic
from shaderlab.data import TEAPOT
from shaderlab.scene import Mesh

F = np.float32
MAX_LEVEL = 64
"""GL_MAX_TESS_GEN_LEVEL is at least 64 on every driver."""
DEGENERATE = F(2.0**-24)
"""A normal is degenerate when |n|² <= DEGENERATE·|S_u|²|S_v|² (parallel derivatives) or
one of |S_u|², |S_v|² is at most DEGENERATE times the other (a vanishing derivative)."""
NUDGE = F(2.0**-8)
"""...and is then taken at (u + (½ − u)·NUDGE, v + (½ − v)·NUDGE)."""


def grid_parameters(level: int) -> np.ndarray:
    """u_i = i · (1/level) in float32, i = 0 … level."""
    return np.arange(level + 1, dtype=F) * (F(1) / F(level))


def bernstein3(t: np.ndarray) -> np.ndarray:
    """The cubic Bernstein weights (…, 4) in float32, s = 1 − t."""
    t = np.asarray(t, dtype=F)
    s = F(1) - t
    return np.stack([s * s * s, F(3) * t * s * s, F(3) * t * t * s, t * t * t], axis=-1)


def bernstein3_derivative(t: np.ndarray) -> np.ndarray:
    """d/dt of bernstein3: (−3s², 3s² − 6ts, 6ts − 3t², 3t²) in float32."""
    t = np.asarray(t, dtype=F)
    s = F(1) - t
    return np.stack([F(-3) * s * s, F(3) * s * s - F(6) * t * s, F(6) * t * s - F(3) * t * t, F(3) * t * t], axis=-1)


def patch_columns(control: np.ndarray, bu: np.ndarray) -> np.ndarray:
    """Σ_i B_i(u) P_ij for each j, left to right: control (…, 4, 4, 3) [i, j], bu (…, 4)
    -> (…, 4, 3) (the leading dimensions broadcast)."""
    b = bu[..., :, None, None]
    return (
        (b[..., 0, :, :] * control[..., 0, :, :] + b[..., 1, :, :] * control[..., 1, :, :])
        + b[..., 2, :, :] * control[..., 2, :, :]
    ) + b[..., 3, :, :] * control[..., 3, :, :]


def patch_point(columns: np.ndarray, bv: np.ndarray) -> np.ndarray:
    """Σ_j B_j(v) column_j, left to right: columns (…, 4, 3), bv (…, 4) -> (…, 3)."""
    b = bv[..., :, None]
    return (
        (b[..., 0, :] * columns[..., 0, :] + b[..., 1, :] * columns[..., 1, :]) + b[..., 2, :] * columns[..., 2, :]
    ) + b[..., 3, :] * columns[..., 3, :]


def patch_derivatives(control: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(S_u, S_v) at (u, v), float32, control (N, 4, 4, 3)."""
    bu, bv = bernstein3(u), bernstein3(v)
    su = patch_point(patch_columns(control, bernstein3_derivative(u)), bv)
    sv = patch_point(patch_columns(control, bu), bernstein3_derivative(v))
    return su, sv


def cross3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a × b written out: (a.y b.z − a.z b.y, a.z b.x − a.x b.z, a.x b.y − a.y b.x)."""
    return np.stack(
        [
            a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1],
            a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2],
            a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0],
        ],
        axis=-1,
    )


def dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(a.x b.x + a.y b.y) + a.z b.z."""
    return (a[..., 0] * b[..., 0] + a[..., 1] * b[..., 1]) + a[..., 2] * b[..., 2]


def degenerate_normal(su: np.ndarray, sv: np.ndarray, n: np.ndarray) -> np.ndarray:
    """Where S_u × S_v cannot be trusted (DEGENERATE)."""
    su2, sv2, nn = dot3(su, su), dot3(sv, sv), dot3(n, n)
    return (nn <= DEGENERATE * (su2 * sv2)) | (su2 <= DEGENERATE * sv2) | (sv2 <= DEGENERATE * su2)


def unit_normal(
    su: np.ndarray, sv: np.ndarray, control: np.ndarray | _PerVertex, u: np.ndarray, v: np.ndarray
) -> np.ndarray:
    """S_u × S_v / |S_u × S_v| (N, 3) float32 from the derivatives at (u, v) (N,), with the
    nudge where the normal is degenerate (control (N, 4, 4, 3) is needed only there), and
    (0, 0, 1) where even that leaves nothing (a patch that is a single point)."""
    n = cross3(su, sv)
    bad = degenerate_normal(su, sv, n)
    if bad.any():
        nu = u[bad] + (F(0.5) - u[bad]) * NUDGE
        nv = v[bad] + (F(0.5) - v[bad]) * NUDGE
        n[bad] = cross3(*patch_derivatives(control[bad], nu, nv))
    nn = dot3(n, n)
    with np.errstate(invalid="ignore", divide="ignore"):
        unit = n / np.sqrt(nn)[:, None]
    unit[nn == 0] = (0, 0, 1)
    return unit


def patch_normal(control: np.ndarray, u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """The unit normal at (u, v) (N,) of the patches control (N, 4, 4, 3), float32."""
    return unit_normal(*patch_derivatives(control, u, v), control, u, v)


@dataclass(frozen=True)
class Tessellation:
    """A tessellated set of patches: positions, normals (V, 3), uvs (V, 2) float32, and
    faces (F, 3) int32; V = P·(level + 1)², F = 2·P·level²."""

    positions: np.ndarray
    normals: np.ndarray
    uvs: np.ndarray
    faces: np.ndarray


def grid_faces(patches: int, level: int) -> np.ndarray:
    """Two counter-clockwise triangles per grid cell, patch by patch, row (v) by row."""
    side = level + 1
    i, j = np.meshgrid(np.arange(level), np.arange(level))
    a = (j * side + i).ravel()
    b, c, d = a + 1, a + side + 1, a + side
    cell = np.stack([np.stack([a, b, c], 1), np.stack([a, c, d], 1)], axis=1).reshape(-1, 3)
    base = (np.arange(patches) * side * side)[:, None, None]
    return (cell[None] + base).reshape(-1, 3).astype(np.int32)


def tessellate(patches, level: int) -> Tessellation:
    """Evaluate every patch (P, 4, 4, 3) over the (level + 1)² grid, as the GPU does: the
    same elementwise operations, broadcast over (patch, v, u) instead of one point at a time."""
    control = check_patches(patches)
    level = check_level(level)
    t = grid_parameters(level)
    side, P = level + 1, len(control)
    b, db = bernstein3(t), bernstein3_derivative(t)  # (side, 4): rows for u and for v alike
    grid = control[:, None]  # (P, 1, 4, 4, 3)
    columns, d_columns = patch_columns(grid, b[None]), patch_columns(grid, db[None])  # (P, side (u), 4, 3)
    at = (slice(None), None, slice(None))  # columns for every v: (P, 1, side (u), 4, 3)
    positions = patch_point(columns[at], b[None, :, None])  # (P, side (v), side (u), 3)
    su = patch_point(d_columns[at], b[None, :, None])
    sv = patch_point(columns[at], db[None, :, None])
    # vertex k = p·side² + j·side + i  ->  u = t[i], v = t[j]
    u = np.tile(t, P * side)
    v = np.tile(np.repeat(t, side), P)
    normals = unit_normal(su.reshape(-1, 3), sv.reshape(-1, 3), _PerVertex(control, side * side), u, v)
    return Tessellation(positions.reshape(-1, 3), normals, np.stack([u, v], axis=1), grid_faces(P, level))


class _PerVertex:
    """control[k] of vertex k without repeating every patch (side²) times in memory: only
    the few degenerate vertices are ever looked up."""

    def __init__(self, control: np.ndarray, per_patch: int):
        self.control, self.per_patch = control, per_patch

    def __getitem__(self, mask: np.ndarray) -> np.ndarray:
        return self.control[np.flatnonzero(mask) // self.per_patch]


def check_patches(patches) -> np.ndarray:
    """Bicubic patches as a float32 (P, 4, 4, 3) array, or ValueError."""
    a = np.asarray(patches)
    if a.ndim == 3:
        a = a[None]
    if a.ndim != 4 or a.shape[1:] != (4, 4, 3) or len(a) == 0:
        raise ValueError(
            f"patches must have shape (P, 4, 4, 3): bicubic Bézier control points [patch, i (u), "
            f"j (v), xyz]; got {np.shape(patches)} (surfaces.to_bicubic converts lower degrees)"
        )
    with np.errstate(over="ignore", invalid="ignore"):
        a = np.ascontiguousarray(a, dtype=F)
    if not np.all(np.isfinite(a)):
        raise ValueError("patch control points must be finite and within float32's range")
    return a


def check_level(level) -> int:
    if not isinstance(level, (int, np.integer)) or isinstance(level, bool) or not 1 <= level <= MAX_LEVEL:
        raise ValueError(f"tessellation level must be an integer in 1..{MAX_LEVEL}, got {level!r}")
    return int(level)


@dataclass(frozen=True, eq=False)
class PatchMesh(Mesh):
    """A Mesh made of bicubic Bézier patches, tessellated at `level`: its positions,
    normals, uvs and faces are `tessellate(patches, level)`, computed here. Renderers draw
    it like any mesh; the GPU renderer tessellates the patches itself where the driver
    has a tessellation stage (gl/tessellation.py) and uses these vertices otherwise.

        PatchMesh(patches=teapot_patches(), level=12, material=Material(...))

    The vertices follow from the patches: passing other positions, faces, normals or uvs
    is an error (convert with .as_mesh() to edit them)."""

    # None is only the constructor's "not given": __post_init__ sets the computed arrays
    positions: np.ndarray = None  # type: ignore[assignment]
    faces: np.ndarray = None  # type: ignore[assignment]
    patches: np.ndarray = None  # type: ignore[assignment]
    level: int = 8
    name: str = "patches"

    def __post_init__(self):
        if self.patches is None:
            raise ValueError("PatchMesh needs patches: (P, 4, 4, 3) bicubic Bézier control points")
        control = check_patches(self.patches)
        control.flags.writeable = False
        t = tessellate(control, self.level)
        for field_name in ("positions", "faces", "normals", "uvs"):
            given = getattr(self, field_name)
            if given is not None and not np.array_equal(np.asarray(given), getattr(t, field_name)):
                raise ValueError(
                    f"mesh {self.name!r}: a PatchMesh's {field_name} come from its patches and level; "
                    f"change those, or edit mesh.as_mesh()"
                )
            object.__setattr__(self, field_name, getattr(t, field_name))
        object.__setattr__(self, "patches", control)
        super().__post_init__()

    def as_mesh(self) -> Mesh:
        """The tessellation as a plain Mesh (drawn as triangles everywhere)."""
        return Mesh(
            positions=self.positions,
            faces=self.faces,
            normals=self.normals,
            uvs=self.uvs,
            material=self.material,
            model=self.model,
            name=self.name,
        )


# --- Built-in patch sets -----------------------------------------------------------------------


def read_patch_file(path) -> np.ndarray:
    """Patches in the layout of Newell's teapot file: a line with the patch count, one line
    of 16 comma-separated 1-based vertex indices per patch (4 rows of 4), a line with the
    vertex count, one line "x,y,z" per vertex. Returns (P, 4, 4, 3) float64 indexed
    [patch, row, column]."""
    from shaderlab.io.files import read_regular

    text = read_regular(path, "patch file", ValueError, max_bytes=64 << 20).decode("ascii", errors="replace")
    lines = [line.strip() for line in text.splitlines() if line.strip()]
    try:
        count = int(lines[0])
        indices = np.array([[int(x) for x in line.split(",")] for line in lines[1 : count + 1]])
        vertex_count = int(lines[count + 1])
        vertices = np.array(
            [[float(x) for x in line.split(",")] for line in lines[count + 2 : count + 2 + vertex_count]]
        )
    except (ValueError, IndexError) as exc:
        raise ValueError(f"{path}: not a patch file ({exc})") from None
    if (
        indices.shape != (count, 16)
        or vertices.shape != (vertex_count, 3)
        or indices.min() < 1
        or indices.max() > vertex_count
    ):
        raise ValueError(f"{path}: expected {count} patches of 16 indices into {vertex_count} vertices")
    return vertices[indices - 1].reshape(count, 4, 4, 3)


def teapot_patches() -> np.ndarray:
    """The Utah teapot (Newell, 1975): 32 bicubic patches (rim, body, handle, spout, lid,
    bottom), as float32 [patch, i (u), j (v), xyz]. The data is z-up; here y is up, the
    teapot stands on y = 0 with its spout towards +x (x, y, z) -> (x, z, −y). In the file
    a patch's rows run down the surface and its columns around it, so u is the column and
    v the row, and S_u × S_v points out of the pot."""
    rows = read_patch_file(TEAPOT)  # [patch, row, column]
    control = rows.transpose(0, 2, 1, 3)  # [patch, column (u), row (v)]
    x, y, z = control[..., 0], control[..., 1], control[..., 2]
    return np.stack([x, z, -y], axis=-1).astype(F)


def example_patch() -> np.ndarray:
    """A wavy bicubic patch over [−1, 1]², heights from a fixed pattern (y up)."""
    grid = np.linspace(-1.0, 1.0, 4)
    heights = np.array([[0.0, 0.3, -0.2, 0.1], [0.4, 1.1, 0.6, -0.3], [-0.1, 0.8, 1.0, 0.2], [0.2, -0.4, 0.1, 0.0]])
    x, z = np.meshgrid(grid, grid, indexing="ij")
    return np.stack([x, heights * 0.6, -z], axis=-1)


def bicubic_patch(control_points=None) -> np.ndarray:
    """One patch from a control net of degree at most 3 each way ((m+1, n+1, 3), elevated
    to bicubic); the example patch by default."""
    net = example_patch() if control_points is None else control_net(control_points, "control_points")
    if net.shape[2] != 3:
        raise ValueError(f"control_points must be 3-D points, got shape {net.shape}")
    return to_bicubic(net)[None].astype(F)
