import numpy as np


def _setup(tri):
    """The triangle counter-clockwise, or None when it has no area."""
    (ax, ay), (bx, by), (cx, cy) = np.asarray(tri, float)
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    if area == 0:
        return None
    return [(ax, ay), (bx, by), (cx, cy)] if area > 0 else [(ax, ay), (cx, cy), (bx, by)]


def _owns(dx, dy):
    return dy < 0 or (dy == 0 and dx > 0)


def _inside(v, px, py):
    ok = True
    for k in range(3):
        (x0, y0), (x1, y1) = v[k], v[(k + 1) % 3]
        e = (x1 - x0) * (py - y0) - (y1 - y0) * (px - x0)
        ok = ok & ((e > 0) | ((e == 0) & _owns(x1 - x0, y1 - y0)))
    return ok


def _box(v, width, height):
    xs, ys = [p[0] for p in v], [p[1] for p in v]
    i0, i1 = max(int(np.ceil(min(xs) - 0.5)), 0), min(int(np.floor(max(xs) - 0.5)), width - 1)
    j0, j1 = max(int(np.ceil(min(ys) - 0.5)), 0), min(int(np.floor(max(ys) - 0.5)), height - 1)
    return i0, i1, j0, j1


def bounding_box(tri, width, height):
    v = _setup(tri)
    if v is None:
        return np.zeros((0, 2), int), 0
    i0, i1, j0, j1 = _box(v, width, height)
    out, visited = [], 0
    for j in range(j0, j1 + 1):
        for i in range(i0, i1 + 1):
            visited += 1
            if _inside(v, i + 0.5, j + 0.5):
                out.append((i, j))
    return np.array(out, int).reshape(-1, 2), visited


def scanline(tri, width, height):
    v = _setup(tri)
    if v is None:
        return np.zeros((0, 2), int), 0
    i0, i1, j0, j1 = _box(v, width, height)
    out = []
    for j in range(j0, j1 + 1):
        py = j + 0.5
        lo, hi = i0, i1
        for k in range(3):
            (x0, y0), (x1, y1) = v[k], v[(k + 1) % 3]
            # E(i) = a·(i + ½) + K: the edge function along the row
            a, K = -(y1 - y0), (x1 - x0) * (py - y0) + (y1 - y0) * x0
            owned = _owns(x1 - x0, y1 - y0)
            if a == 0:
                if K < 0 or (K == 0 and not owned):
                    hi = -1
                continue
            bound = -K / a - 0.5  # where E = 0, in pixel indices
            if a > 0:
                first = int(np.ceil(bound))
                if first == bound and not owned:
                    first += 1
                lo = max(lo, first)
            else:
                last = int(np.floor(bound))
                if last == bound and not owned:
                    last -= 1
                hi = min(hi, last)
        out += [(i, j) for i in range(lo, hi + 1)]
    return np.array(out, int).reshape(-1, 2), len(out)


def quadtree(tri, width, height):
    v = _setup(tri)
    if v is None:
        return np.zeros((0, 2), int), 0
    i0, i1, j0, j1 = _box(v, width, height)
    if i0 > i1 or j0 > j1:
        return np.zeros((0, 2), int), 0
    size = 1
    while size < max(i1 - i0, j1 - j0) + 1:
        size *= 2
    out, visited, stack = [], 0, [(i0, j0, size)]
    while stack:
        bx, by, s = stack.pop()
        ex, ey = min(bx + s - 1, i1), min(by + s - 1, j1)
        if bx > i1 or by > j1:
            continue
        corners = [(bx, by), (ex, by), (bx, ey), (ex, ey)]
        visited += 4
        outside = full = False
        full = True
        for k in range(3):
            (x0, y0), (x1, y1) = v[k], v[(k + 1) % 3]
            owned = _owns(x1 - x0, y1 - y0)
            es = [(x1 - x0) * (cj + 0.5 - y0) - (y1 - y0) * (ci + 0.5 - x0) for ci, cj in corners]
            if all(e < 0 or (e == 0 and not owned) for e in es):
                outside = True
            if not all(e > 0 or (e == 0 and owned) for e in es):
                full = False
        if outside:
            continue
        if full:
            out += [(i, j) for j in range(by, ey + 1) for i in range(bx, ex + 1)]
        elif s == 1:
            pass  # a single pixel neither inside nor outside cannot be: its corners are its centre
        else:
            h = s // 2
            stack += [(bx, by, h), (bx + h, by, h), (bx, by + h, h), (bx + h, by + h, h)]
    return np.array(out, int).reshape(-1, 2), visited
