"""Fractals, the shared part: escape-time records, views and images, and the figures (self-similar curves,
L-systems, an iterated function system and fractal terrain). numpy only.

The escape-time records, views and images live here, shared by both twins; the
iteration itself is each twin's (reference/fractals.py, shaders/fractal.glsl).

Figures: koch_snowflake (direct construction), lsystem (string rewriting and a turtle;
LSYSTEMS has the classic ones), ifs / barnsley_fern (the chaos game, seeded). They return
polylines or points as arrays, for line-strip and point drawing. Terrain: midpoint
displacement in 1-D and diamond-square in 2-D (seeded), and terrain_mesh to make a
triangle mesh of a height field.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from shaderlab import conventions
from shaderlab.registry import FRACTAL_PRECISIONS, FRACTALS, LSYSTEMS, FractalKind, FractalPrecision, LSystem
from shaderlab.shapes import check_count, check_length

# --- Escape-time fractals: the records -------------------------------------------------------


def _mandelbrot_start(x, y, parameter):
    return np.zeros_like(x), np.zeros_like(y), x, y


def _julia_start(x, y, parameter):
    cx, cy = (np.full_like(x, v) for v in parameter)
    return x, y, cx, cy


FRACTALS.register(
    FractalKind(
        "mandelbrot",
        code=0,
        start=_mandelbrot_start,
        center=(-0.6, 0.0),
        extent=2.6,
        description="z <- z² + c from z = 0, c the pixel's point",
    )
)
FRACTALS.register(
    FractalKind(
        "julia",
        code=1,
        start=_julia_start,
        center=(0.0, 0.0),
        extent=2.4,
        parameter=(-0.8, 0.156),
        description="z <- z² + c from z = the pixel's point, c fixed",
    )
)
FRACTAL_PRECISIONS.register(
    FractalPrecision("float32", dtype="float32", define=None, color_bound=1, description="GLSL float (every driver)")
)
FRACTAL_PRECISIONS.register(
    FractalPrecision(
        "float64",
        dtype="float64",
        define="FLOAT64",
        color_bound=1,
        description="GLSL double, dvec2 (GL 4.0 or ARB_gpu_shader_fp64)",
    )
)

ESCAPE_RADIUS = 256.0
"""R: large, so that the smooth iteration count ν is smooth (its error falls like 1/log R)."""
ESCAPE_AMBIGUITY = {"float32": 2.0**-20, "float64": 2.0**-49}
"""A pixel is ambiguous when |z|² came within this fraction of R² at some step: sixteen
units of the last place, several times what rounding x·x + y·y differently can change."""
PALETTE_PERIOD = 48.0
"""Iterations per turn of the colour palette."""


@dataclass(frozen=True)
class FractalView:
    """What to draw: kind (a name in registry.FRACTALS), the centre of the image in the
    complex plane (default: the kind's), zoom (1: the kind's extent fills the height),
    width × height pixels, the iteration limit, precision (a name in
    registry.FRACTAL_PRECISIONS), Julia's constant (default: the kind's), smooth
    colouring or bands of equal iteration count, and the conventions profile whose
    arithmetic the reference follows."""

    kind: str = "mandelbrot"
    center: tuple | None = None
    zoom: float = 1.0
    width: int = 512
    height: int = 384
    iterations: int = 256
    precision: str = "float32"
    parameter: tuple | None = None
    smooth: bool = True
    escape_radius: float = ESCAPE_RADIUS
    profile: str = conventions.DEFAULT_PROFILE

    def __post_init__(self):
        FRACTALS.check(self.kind, "FractalView.kind")
        FRACTAL_PRECISIONS.check(self.precision, "FractalView.precision")
        conventions.get_profile(self.profile)
        kind = FRACTALS[self.kind]
        for name, default in (("center", kind.center), ("parameter", kind.parameter or (0.0, 0.0))):
            value = default if getattr(self, name) is None else getattr(self, name)
            pair = tuple(float(v) for v in np.asarray(value, dtype=np.float64).ravel())
            if len(pair) != 2 or not all(math.isfinite(v) for v in pair):
                raise ValueError(f"FractalView.{name} must be two finite numbers (re, im), got {value!r}")
            object.__setattr__(self, name, pair)
        for name in ("width", "height"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or not 1 <= v <= 16384:
                raise ValueError(f"FractalView.{name} must be an integer in 1..16384, got {v!r}")
        if not isinstance(self.iterations, (int, np.integer)) or not 1 <= self.iterations <= 1_000_000:
            raise ValueError(f"FractalView.iterations must be an integer in 1..1000000, got {self.iterations!r}")
        if not math.isfinite(self.zoom) or self.zoom <= 0:
            raise ValueError(f"FractalView.zoom must be a positive number, got {self.zoom!r}")
        if not math.isfinite(self.escape_radius) or self.escape_radius < 2:
            raise ValueError(f"FractalView.escape_radius must be at least 2, got {self.escape_radius!r}")

    @property
    def dtype(self):
        return np.dtype(FRACTAL_PRECISIONS[self.precision].dtype).type

    @property
    def step(self) -> float:
        """The distance between pixel centres in the complex plane (float64)."""
        return FRACTALS[self.kind].extent / (self.zoom * self.height)

    def with_(self, **changes) -> FractalView:
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class FractalImage:
    """color (H, W, 4) uint8, iterations (H, W) int32 (the view's limit where the orbit
    never escaped), row 0 at the top; on the reference's: smooth (H, W) float32, the
    smooth iteration count (NaN inside the set) and ambiguous (H, W) bool."""

    color: np.ndarray
    iterations: np.ndarray
    smooth: np.ndarray | None = None
    ambiguous: np.ndarray | None = None

    def save(self, path) -> str:
        """Write the colour image as an RGBA PNG, atomically (atomic.write_png)."""
        from shaderlab.io.atomic import write_png

        return write_png(path, self.color)


# --- Escape-time fractals: the arithmetic ----------------------------------------------------


@dataclass(frozen=True)
class FractalComparison:
    """Iteration counts compared pixel by pixel (outside and inside the reference's
    ambiguous mask), then colour where the counts agree."""

    pixels: int
    ambiguous: int
    iteration_mismatch: int
    iteration_mismatch_ambiguous: int
    iteration_max_diff: int
    color_max_diff: int
    color_over_tolerance: int
    color_exact_fraction: float
    color_tolerance: int

    @property
    def ambiguous_fraction(self) -> float:
        return self.ambiguous / self.pixels

    @property
    def passed(self) -> bool:
        return self.iteration_mismatch == 0 and self.color_over_tolerance == 0

    def summary(self) -> str:
        return (
            f"{'PASSED' if self.passed else 'FAILED'}: {self.pixels} pixels, ambiguous "
            f"{self.ambiguous} ({self.ambiguous_fraction:.3%}); iteration mismatches {self.iteration_mismatch} "
            f"outside the mask, {self.iteration_mismatch_ambiguous} inside (max {self.iteration_max_diff}); "
            f"colour max diff {self.color_max_diff} (tolerance {self.color_tolerance}), "
            f"{self.color_over_tolerance} over, {100 * self.color_exact_fraction:.3f}% exactly equal"
        )


def compare_fractals(
    image: FractalImage, reference: FractalImage, color_tolerance: int | None = None, precision: str = "float32"
) -> FractalComparison:
    """Compare a GPU image with the reference's (which carries the ambiguous mask)."""
    if image.iterations.shape != reference.iterations.shape:
        raise ValueError(f"images differ in size: {image.iterations.shape} and {reference.iterations.shape}")
    tolerance = FRACTAL_PRECISIONS[precision].color_bound if color_tolerance is None else color_tolerance
    amb = reference.ambiguous if reference.ambiguous is not None else np.zeros(reference.iterations.shape, bool)
    differ = image.iterations != reference.iterations
    color_diff = np.abs(image.color.astype(np.int16) - reference.color.astype(np.int16)).max(axis=2)
    judged = ~differ & ~amb
    return FractalComparison(
        pixels=int(differ.size),
        ambiguous=int(amb.sum()),
        iteration_mismatch=int((differ & ~amb).sum()),
        iteration_mismatch_ambiguous=int((differ & amb).sum()),
        iteration_max_diff=int(np.abs(image.iterations.astype(np.int64) - reference.iterations).max()),
        color_max_diff=int(color_diff[judged].max(initial=0)),
        color_over_tolerance=int((color_diff[judged] > tolerance).sum()),
        color_exact_fraction=float((color_diff[judged] == 0).mean()) if judged.any() else 1.0,
        color_tolerance=int(tolerance),
    )


# --- Koch curve and snowflake --------------------------------------------------------------------


def koch_step(polyline: np.ndarray, outward: float = -1.0) -> np.ndarray:
    """Replace every segment a→b by four: a, a + d, the peak, a + 2d, b with d = (b − a)/3
    and the peak a + d + d rotated by 60° (to the right of the direction of travel for
    outward = −1, to the left for +1)."""
    p = np.asarray(polyline, dtype=np.float64)
    a, b = p[:-1], p[1:]
    d = (b - a) / 3
    angle = outward * math.pi / 3
    rot = np.array([[math.cos(angle), -math.sin(angle)], [math.sin(angle), math.cos(angle)]])
    peak = a + d + d @ rot.T
    out = np.stack([a, a + d, peak, a + 2 * d], axis=1).reshape(-1, 2)
    return np.vstack([out, p[-1:]])


def koch_curve(level: int, start=(0.0, 0.0), end=(1.0, 0.0)) -> np.ndarray:
    """The Koch curve after `level` steps, bumps to the left of start→end: 4^level + 1 points."""
    _check_level(level, 12)
    p = np.array([start, end], dtype=np.float64)
    for _ in range(level):
        p = koch_step(p, outward=1.0)
    return p


def koch_snowflake(level: int, size: float = 1.0) -> np.ndarray:
    """The Koch snowflake: an equilateral triangle of side `size` centred on the origin,
    counter-clockwise, every side a Koch curve bulging outwards. A closed polyline of
    3·4^level + 1 points (the first repeated last); its perimeter is 3·size·(4/3)^level."""
    _check_level(level, 10)
    angles = np.radians([90.0, 210.0, 330.0, 90.0])
    p = size / math.sqrt(3) * np.stack([np.cos(angles), np.sin(angles)], axis=1)
    for _ in range(level):
        p = koch_step(p, outward=-1.0)
    return p


def _check_level(level, most: int, name: str = "level"):
    if isinstance(level, bool) or not isinstance(level, (int, np.integer)) or not 0 <= level <= most:
        raise ValueError(f"{name} must be an integer in 0..{most}, got {level!r}")


def polyline_length(polyline: np.ndarray) -> float:
    return float(np.linalg.norm(np.diff(np.asarray(polyline, float), axis=0), axis=1).sum())


# --- L-systems ---------------------------------------------------------------------------------

MAX_SYMBOLS = 5_000_000
MAX_ITERATIONS = 64
"""An L-system rewritten more often than this is refused (a system that does not grow would
otherwise loop for as long as it is told); the growing ones reach MAX_SYMBOLS long before."""

LSYSTEMS.register(
    LSystem("koch_curve", axiom="F", rules=(("F", "F+F--F+F"),), angle=60.0, iterations=4, description="the Koch curve")
)
LSYSTEMS.register(
    LSystem(
        "koch_snowflake",
        axiom="F--F--F",
        rules=(("F", "F+F--F+F"),),
        angle=60.0,
        iterations=4,
        description="the Koch snowflake, drawn clockwise from the origin",
    )
)
LSYSTEMS.register(
    LSystem(
        "plant",
        axiom="X",
        rules=(("X", "F+[[X]-X]-F[-FX]+X"), ("F", "FF")),
        angle=25.0,
        iterations=5,
        heading=65.0,
        description="Lindenmayer's fractal plant",
    )
)
LSYSTEMS.register(
    LSystem(
        "dragon",
        axiom="FX",
        rules=(("X", "X+YF+"), ("Y", "-FX-Y")),
        angle=90.0,
        iterations=10,
        description="the Heighway dragon",
    )
)
LSYSTEMS.register(
    LSystem(
        "sierpinski",
        axiom="F-G-G",
        rules=(("F", "F-G+F+G-F"), ("G", "GG")),
        angle=120.0,
        iterations=5,
        description="the Sierpiński triangle",
    )
)
LSYSTEMS.register(
    LSystem(
        "hilbert",
        axiom="A",
        rules=(("A", "+BF-AFA-FB+"), ("B", "-AF+BFB+FA-")),
        angle=90.0,
        iterations=5,
        description="the Hilbert curve",
    )
)


def rewrite(axiom: str, rules, iterations: int) -> str:
    """Apply the rules ((symbol, replacement) pairs) to every symbol at once, `iterations` times."""
    table = dict(rules)
    s = axiom
    for _ in range(iterations):
        s = "".join(table.get(ch, ch) for ch in s)
        if len(s) > MAX_SYMBOLS:
            raise ValueError(
                f"the L-system string exceeds {MAX_SYMBOLS:,} symbols after this many iterations; use fewer"
            )
    return s


def turtle(commands: str, angle: float, step: float = 1.0, heading: float = 0.0, start=(0.0, 0.0)) -> list:
    """Draw `commands` with a turtle (LSystem documents the symbols). Returns the drawn
    polylines, (k, 2) arrays: a new one starts after a move without drawing and after
    every ] (the turtle jumps back)."""
    x, y = (float(v) for v in start)
    h = math.radians(heading)
    turn = math.radians(angle)
    stack, lines, current = [], [], [(x, y)]

    def finish():
        if len(current) > 1:
            lines.append(np.array(current))

    for ch in commands:
        if ch in "FG":
            x, y = x + step * math.cos(h), y + step * math.sin(h)
            current.append((x, y))
        elif ch == "f":
            finish()
            x, y = x + step * math.cos(h), y + step * math.sin(h)
            current = [(x, y)]
        elif ch == "+":
            h += turn
        elif ch == "-":
            h -= turn
        elif ch == "[":
            stack.append((x, y, h))
        elif ch == "]":
            if not stack:
                raise ValueError("L-system: ']' without a matching '['")
            finish()
            x, y, h = stack.pop()
            current = [(x, y)]
    finish()
    return lines


def lsystem(system, iterations: int | None = None, step: float = 1.0) -> list:
    """The polylines of an L-system: a name in registry.LSYSTEMS or an LSystem, rewritten
    `iterations` times (default: the system's own) and drawn by the turtle."""
    s = LSYSTEMS[system] if isinstance(system, str) else system
    if not isinstance(s, LSystem):
        raise TypeError(f"lsystem takes a name in LSYSTEMS or an LSystem, got {type(system).__name__}")
    n = s.iterations if iterations is None else iterations
    check_count(n, "iterations", 0, MAX_ITERATIONS, "lsystem", "MAX_ITERATIONS")
    return turtle(rewrite(s.axiom, s.rules, n), s.angle, step, s.heading)


# --- Iterated function systems -------------------------------------------------------------------

MAX_POINTS = 5_000_000
"""The most points ifs (and the fern) makes: 5,000,000 points are 80 MB of float64."""
MAX_SEED = 2**63 - 1

BARNSLEY_FERN = (
    # (a, b, c, d, e, f, probability): (x, y) -> (a x + b y + e, c x + d y + f)
    (0.00, 0.00, 0.00, 0.16, 0.0, 0.00, 0.01),  # the stem
    (0.85, 0.04, -0.04, 0.85, 0.0, 1.60, 0.85),  # ever smaller leaflets
    (0.20, -0.26, 0.23, 0.22, 0.0, 1.60, 0.07),  # the largest left leaflet
    (-0.15, 0.28, 0.26, 0.24, 0.0, 0.44, 0.07),  # the largest right leaflet
)
"""Barnsley's four affine maps and their probabilities."""


def ifs(maps, count: int, seed: int = 0, chains: int = 256, burn_in: int = 32) -> np.ndarray:
    """The chaos game: `count` points (N, 2) of the attractor of the affine maps ((a, b, c,
    d, e, f, probability) rows), from `chains` independent orbits started at the origin,
    each after `burn_in` discarded steps. Deterministic for a seed."""
    count = check_count(count, "count", 1, MAX_POINTS, "ifs", "MAX_POINTS")
    seed = check_count(seed, "seed", 0, MAX_SEED, "ifs")
    chains = check_count(chains, "chains", 1, MAX_POINTS, "ifs")
    burn_in = check_count(burn_in, "burn_in", 0, 10_000, "ifs")
    m = np.asarray(maps, dtype=np.float64)
    if m.ndim != 2 or m.shape[1] != 7 or not np.all(np.isfinite(m)) or np.any(m[:, 6] < 0) or m[:, 6].sum() <= 0:
        raise ValueError("ifs: maps must be rows (a, b, c, d, e, f, probability) with probabilities >= 0")
    rng = np.random.default_rng(seed)
    probability = m[:, 6] / m[:, 6].sum()
    chains = min(chains, count)
    steps = burn_in + -(-count // chains)
    choice = rng.choice(len(m), size=(steps, chains), p=probability)
    x, y = np.zeros(chains), np.zeros(chains)
    out = np.empty((steps - burn_in, chains, 2))
    for k in range(steps):
        a, b, c, d, e, f = m[choice[k], :6].T
        x, y = a * x + b * y + e, c * x + d * y + f
        if k >= burn_in:
            out[k - burn_in, :, 0], out[k - burn_in, :, 1] = x, y
    return out.reshape(-1, 2)[:count]


def barnsley_fern(count: int = 100_000, seed: int = 0) -> np.ndarray:
    """Points of Barnsley's fern (about x in [−2.18, 2.66], y in [0, 10]); count in 1..MAX_POINTS."""
    count = check_count(count, "count", 1, MAX_POINTS, "fern", "MAX_POINTS")
    seed = check_count(seed, "seed", 0, MAX_SEED, "fern")
    return ifs(BARNSLEY_FERN, count, seed)


# --- Fractal terrain -----------------------------------------------------------------------------


def midpoint_displacement(levels: int, roughness: float = 0.5, seed: int = 0, amplitude: float = 1.0) -> np.ndarray:
    """A fractal profile: 2^levels + 1 heights, the ends 0, each pass setting the midpoints
    of the current segments to their ends' mean plus a uniform offset in ±amplitude, the
    amplitude multiplied by 2^−roughness after each pass."""
    _check_level(levels, 24, "levels")
    _check_roughness(roughness)
    rng = np.random.default_rng(check_count(seed, "seed", 0, MAX_SEED, "midpoint_displacement"))
    h = np.zeros(2**levels + 1)
    step = 2**levels
    while step > 1:
        half = step // 2
        mid = np.arange(half, len(h), step)
        h[mid] = (h[mid - half] + h[mid + half]) / 2 + rng.uniform(-amplitude, amplitude, len(mid))
        amplitude *= 2.0**-roughness
        step = half
    return h


def diamond_square(levels: int, roughness: float = 0.5, seed: int = 0, amplitude: float = 1.0) -> np.ndarray:
    """A fractal height field (2^levels + 1)² by diamond-square: the corners get uniform
    values in ±amplitude; then, while squares are left, the diamond step sets each
    square's centre to the mean of its four corners plus an offset, and the square step
    each edge midpoint to the mean of its (three or four) diamond neighbours plus an
    offset; the amplitude is multiplied by 2^−roughness after each pass. Offsets are
    uniform in ±amplitude, drawn in row-major order of the points a step sets, from
    numpy's default_rng(seed): the same seed gives the same terrain."""
    _check_level(levels, 12, "levels")
    _check_roughness(roughness)
    rng = np.random.default_rng(check_count(seed, "seed", 0, MAX_SEED, "diamond_square"))
    n = 2**levels + 1
    h = np.zeros((n, n))
    h[:: n - 1, :: n - 1] = rng.uniform(-amplitude, amplitude, (2, 2))
    step = n - 1
    while step > 1:
        half = step // 2
        # diamond: centres of the squares
        c = np.arange(half, n, step)
        corners = (
            h[c[:, None] - half, c - half]
            + h[c[:, None] - half, c + half]
            + h[c[:, None] + half, c - half]
            + h[c[:, None] + half, c + half]
        )
        h[np.ix_(c, c)] = corners / 4 + rng.uniform(-amplitude, amplitude, (len(c), len(c)))
        # square: edge midpoints, where (row + column) / half is odd
        rows, cols = np.meshgrid(np.arange(0, n, half), np.arange(0, n, half), indexing="ij")
        edge = ((rows + cols) // half) % 2 == 1
        r, q = rows[edge], cols[edge]
        total, count = np.zeros(len(r)), np.zeros(len(r))
        for dr, dq in ((-half, 0), (half, 0), (0, -half), (0, half)):
            rr, qq = r + dr, q + dq
            inside = (rr >= 0) & (rr < n) & (qq >= 0) & (qq < n)
            total[inside] += h[rr[inside], qq[inside]]
            count[inside] += 1
        h[r, q] = total / count + rng.uniform(-amplitude, amplitude, len(r))
        amplitude *= 2.0**-roughness
        step = half
    return h


def _check_roughness(roughness):
    if isinstance(roughness, bool) or not isinstance(roughness, (int, float, np.integer, np.floating)):
        raise ValueError(f"roughness must be a number in [0, 4], got {roughness!r}")
    if not math.isfinite(roughness) or not 0 <= roughness <= 4:
        raise ValueError(
            f"roughness must be in [0, 4] (each pass scales the offsets by 2^-roughness), got {roughness!r}"
        )


def terrain_mesh(heights: np.ndarray, size: float = 2.0, height: float = 0.4):
    """A height field (rows × columns) as a triangle mesh (positions, faces) in y-up
    world space: x across the columns and z across the rows, both spanning [−size/2,
    size/2], y = height · h / max |h|; two triangles per cell, counter-clockwise seen
    from above (+y)."""
    h = np.asarray(heights, dtype=np.float64)
    if h.ndim != 2 or min(h.shape) < 2 or not np.all(np.isfinite(h)):
        raise ValueError(f"terrain_mesh: heights must be a finite 2-D array of at least 2×2, got shape {h.shape}")
    rows, cols = h.shape
    scale = np.abs(h).max()
    y = h * (height / scale if scale > 0 else 0.0)
    x, z = np.meshgrid(np.linspace(-size / 2, size / 2, cols), np.linspace(-size / 2, size / 2, rows))
    positions = np.stack([x.ravel(), y.ravel(), z.ravel()], axis=1)
    i, j = np.meshgrid(np.arange(cols - 1), np.arange(rows - 1))
    a = (j * cols + i).ravel()
    b, c, d = a + 1, a + cols + 1, a + cols  # b: +x, d: +z
    faces = np.concatenate([np.stack([a, d, c], 1), np.stack([a, c, b], 1)])
    return positions, faces


MAX_TERRAIN_LEVELS = 10
"""terrain: (2^10 + 1)² = 1,050,625 vertices and 2,097,152 triangles."""


def terrain(levels: int = 6, roughness: float = 0.5, seed: int = 0, size: float = 2.0, height: float = 0.4):
    """A diamond-square terrain as (positions, faces) (the scene files' "terrain" shape);
    levels in 0..MAX_TERRAIN_LEVELS."""
    levels = check_count(levels, "levels", 0, MAX_TERRAIN_LEVELS, "terrain", "MAX_TERRAIN_LEVELS")
    size = check_length(size, "size", "terrain")
    height = check_length(height, "height", "terrain", positive=False)
    return terrain_mesh(diamond_square(levels, roughness, seed), size, height)
