"""Line drawing: DDA, midpoint and Bresenham, for integer endpoints in every octant.

Each returns the pixels from start to end as an (N, 2) int array of (x, y). All three
step one pixel at a time along the major axis (the one with the larger |Δ|) and choose
the minor coordinate; they differ in how:

- DDA adds the slope m = Δminor/Δmajor in floating point and rounds: minor = ⌊y + ½⌋.
- midpoint evaluates the implicit line F at the midpoint between the two candidates.
- Bresenham keeps an integer error term.

On an exact tie (the line passes exactly half-way between two candidate pixels) midpoint
and Bresenham both keep the current minor coordinate: they step only when the line is
strictly past the midpoint, so the two give identical pixels. DDA rounds halves up
(towards +∞), so it steps early on ties when the minor coordinate increases; those ties,
and float error accumulated over long lines, are the only places it differs (see
tests/test_lines.py).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np

from shaderlab.reference.clip import cohen_sutherland


def _octant(x0, y0, x1, y1):
    """Major-axis description: (steep, sx, sy, dmajor, dminor)."""
    dx, dy = x1 - x0, y1 - y0
    steep = abs(dy) > abs(dx)
    return steep, (1 if dx >= 0 else -1), (1 if dy >= 0 else -1), dx, dy


def _ints(*v):
    out = []
    for a in v:
        if int(a) != a:
            raise ValueError(f"line end points must be integers, got {a!r}")
        out.append(int(a))
    return out


def dda(x0, y0, x1, y1) -> np.ndarray:
    """Digital differential analyser: step the major axis by 1, the minor by the slope,
    and round: minor_k = ⌊minor_0 + k·m + ½⌋ with m accumulated in float64."""
    x0, y0, x1, y1 = _ints(x0, y0, x1, y1)
    steps = max(abs(x1 - x0), abs(y1 - y0))
    if steps == 0:
        return np.array([[x0, y0]])
    x_inc, y_inc = (x1 - x0) / steps, (y1 - y0) / steps
    pixels, x, y = [], float(x0), float(y0)
    for _ in range(steps + 1):
        pixels.append((int(np.floor(x + 0.5)), int(np.floor(y + 0.5))))
        x += x_inc
        y += y_inc
    return np.array(pixels)


def midpoint(x0, y0, x1, y1) -> np.ndarray:
    """Midpoint algorithm: with F(M) the implicit line function at the midpoint between
    the two minor-axis candidates (scaled by 2 to stay integer), take the minor step when
    the line passes beyond the midpoint (d > 0 in the direction of travel)."""
    x0, y0, x1, y1 = _ints(x0, y0, x1, y1)
    steep, sx, sy, dx, dy = _octant(x0, y0, x1, y1)
    a, b = (abs(dy), abs(dx)) if not steep else (abs(dx), abs(dy))  # |Δminor|, |Δmajor|
    pixels = []
    major, minor = (x0, y0) if not steep else (y0, x0)
    s_major, s_minor = (sx, sy) if not steep else (sy, sx)
    # d = 2·F(midpoint) with F(p) = |Δminor|·(p_major − start) − |Δmajor|·(p_minor − start):
    # at the first midpoint (1, ½): d = 2a − b.
    d = 2 * a - b
    for _ in range(b + 1):
        pixels.append((major, minor) if not steep else (minor, major))
        if d > 0:
            minor += s_minor
            d -= 2 * b
        d += 2 * a
        major += s_major
    return np.array(pixels)


def bresenham(x0, y0, x1, y1) -> np.ndarray:
    """Bresenham's algorithm: an integer error term e = (exact minor − drawn minor)·Δmajor,
    kept as e' = 2e; step the minor axis when 2·(e + Δminor) > Δmajor, i.e. when the
    exact minor coordinate is strictly more than half a pixel away."""
    x0, y0, x1, y1 = _ints(x0, y0, x1, y1)
    steep, sx, sy, dx, dy = _octant(x0, y0, x1, y1)
    a, b = (abs(dy), abs(dx)) if not steep else (abs(dx), abs(dy))
    major, minor = (x0, y0) if not steep else (y0, x0)
    s_major, s_minor = (sx, sy) if not steep else (sy, sx)
    error = 0
    pixels = []
    for _ in range(b + 1):
        pixels.append((major, minor) if not steep else (minor, major))
        error += a
        if 2 * error > b:
            minor += s_minor
            error -= b
        major += s_major
    return np.array(pixels)


def ties(x0, y0, x1, y1) -> set:
    """The pixels where the true line from (x0, y0) to (x1, y1) passes exactly half-way
    between the two candidates at a major coordinate: both candidates, as (x, y). The
    algorithms above may differ only here (tests/test_lines.py)."""
    x0, y0, x1, y1 = _ints(x0, y0, x1, y1)
    steep = abs(y1 - y0) > abs(x1 - x0)
    m0, m1, n0, n1 = (y0, y1, x0, x1) if steep else (x0, x1, y0, y1)
    out: set[tuple[int, int]] = set()
    if m0 == m1:
        return out
    for m in range(min(m0, m1), max(m0, m1) + 1):
        minor = Fraction(n0) + Fraction((m - m0) * (n1 - n0), m1 - m0)
        low = minor.numerator // minor.denominator
        if minor - low == Fraction(1, 2):
            out.update({(low, m), (low + 1, m)} if steep else {(m, low), (m, low + 1)})
    return out


ALGORITHMS = {"dda": dda, "midpoint": midpoint, "bresenham": bresenham}


def draw_line(image: np.ndarray, p0, p1, color, algorithm: str = "bresenham") -> np.ndarray:
    """Draw the segment p0–p1 into a copy of `image` (H, W[, C], row 0 at the top, x to
    the right). The segment is first clipped to the image with Cohen-Sutherland; the clipped
    end points are rounded to the nearest pixel."""
    if algorithm not in ALGORITHMS:
        raise ValueError(f"unknown line algorithm {algorithm!r}; choose one of {sorted(ALGORITHMS)}")
    out = np.array(image, copy=True)
    h, w = out.shape[:2]
    clipped = cohen_sutherland(p0, p1, (0, 0, w - 1, h - 1))
    if clipped is None:
        return out
    (x0, y0), (x1, y1) = (tuple(int(np.floor(c + 0.5)) for c in q) for q in clipped)
    pixels = ALGORITHMS[algorithm](x0, y0, x1, y1)
    out[pixels[:, 1], pixels[:, 0]] = color
    return out
