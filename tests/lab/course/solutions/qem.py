import numpy as np


def plane_quadric(a, b, c):
    n = np.cross(b - a, c - a)
    n = n / np.linalg.norm(n)
    p = np.append(n, -n @ a)
    return np.outer(p, p)


def collapse(q, pu, pv):
    A, b = q[:3, :3], q[:3, 3]
    det, trace = np.linalg.det(A), np.trace(A)
    if det > 1e-6 * trace**3:
        x = np.linalg.solve(A, -b)
    else:  # the best point of the segment: the cost is a parabola in t
        d = pv - pu
        slope, curvature = (A @ pu + b) @ d, d @ A @ d
        if curvature > 0:
            t = min(1.0, max(0.0, -slope / curvature))
        else:
            t = 0.5 if slope == 0 else (0.0 if slope > 0 else 1.0)
        x = pu + t * d
    v = np.append(x, 1.0)
    return x, v @ q @ v


def simplify(vertices, faces, target):
    v = np.array(vertices, float)
    f = [tuple(t) for t in faces.tolist()]
    quadrics = np.zeros((len(v), 4, 4))
    for a, b, c in f:
        k = plane_quadric(v[a], v[b], v[c])
        quadrics[a] += k
        quadrics[b] += k
        quadrics[c] += k
    while len(f) > target:
        edges = {(min(a, b), max(a, b)) for t in f for a, b in ((t[0], t[1]), (t[1], t[2]), (t[2], t[0]))}
        best = None
        for a, b in edges:
            x, cost = collapse(quadrics[a] + quadrics[b], v[a], v[b])
            if best is None or cost < best[0]:
                best = (cost, a, b, x)
        _, a, b, x = best
        v[a] = x
        quadrics[a] += quadrics[b]
        f = [tuple(a if i == b else i for i in t) for t in f]
        f = [t for t in f if len(set(t)) == 3]
    used = sorted({i for t in f for i in t})
    remap = {old: new for new, old in enumerate(used)}
    return v[used], np.array([[remap[i] for i in t] for t in f])
