import numpy as np


def dda(x0, y0, x1, y1):
    steps = max(abs(x1 - x0), abs(y1 - y0))
    if steps == 0:
        return np.array([[x0, y0]])
    dx, dy = (x1 - x0) / steps, (y1 - y0) / steps
    x, y, out = float(x0), float(y0), []
    for _ in range(steps + 1):
        out.append((int(np.floor(x + 0.5)), int(np.floor(y + 0.5))))
        x += dx
        y += dy
    return np.array(out)


def _octant(x0, y0, x1, y1):
    steep = abs(y1 - y0) > abs(x1 - x0)
    sx, sy = (1 if x1 >= x0 else -1), (1 if y1 >= y0 else -1)
    if steep:
        return steep, abs(x1 - x0), abs(y1 - y0), y0, x0, sy, sx
    return steep, abs(y1 - y0), abs(x1 - x0), x0, y0, sx, sy


def midpoint(x0, y0, x1, y1):
    steep, a, b, major, minor, s_major, s_minor = _octant(x0, y0, x1, y1)
    d = 2 * a - b
    out = []
    for _ in range(b + 1):
        out.append((minor, major) if steep else (major, minor))
        if d > 0:
            minor += s_minor
            d -= 2 * b
        d += 2 * a
        major += s_major
    return np.array(out)


def bresenham(x0, y0, x1, y1):
    steep, a, b, major, minor, s_major, s_minor = _octant(x0, y0, x1, y1)
    error, out = 0, []
    for _ in range(b + 1):
        out.append((minor, major) if steep else (major, minor))
        error += a
        if 2 * error > b:
            minor += s_minor
            error -= b
        major += s_major
    return np.array(out)


def _in_diamond(px, py, cx, cy):
    return abs(px - cx) + abs(py - cy) < 0.5


def _meets_diamond(x0, y0, x1, y1, cx, cy):
    """The segment meets the open diamond: the smallest L1 distance from the centre is at an
    end or where the segment crosses the centre's vertical or horizontal line."""
    points = [(x0, y0), (x1, y1)]
    if x1 != x0:
        t = (cx - x0) / (x1 - x0)
        if 0 <= t <= 1:
            points.append((cx, y0 + t * (y1 - y0)))
    if y1 != y0:
        t = (cy - y0) / (y1 - y0)
        if 0 <= t <= 1:
            points.append((x0 + t * (x1 - x0), cy))
    return any(_in_diamond(px, py, cx, cy) for px, py in points)


def diamond_exit(x0, y0, x1, y1, width, height):
    out = []
    for j in range(max(int(np.floor(min(y0, y1))) - 1, 0), min(int(np.floor(max(y0, y1))) + 2, height)):
        for i in range(max(int(np.floor(min(x0, x1))) - 1, 0), min(int(np.floor(max(x0, x1))) + 2, width)):
            cx, cy = i + 0.5, j + 0.5
            if _meets_diamond(x0, y0, x1, y1, cx, cy) and not _in_diamond(x1, y1, cx, cy):
                out.append((i, j))
    return np.array(out, dtype=int).reshape(-1, 2)
