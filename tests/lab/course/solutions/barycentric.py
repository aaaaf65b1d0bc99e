import numpy as np


def barycentric(tri, i, j):
    (ax, ay), (bx, by), (cx, cy) = np.asarray(tri, float)
    px, py = np.asarray(i) + 0.5, np.asarray(j) + 0.5
    area = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax)
    la = ((cx - bx) * (py - by) - (cy - by) * (px - bx)) / area
    lb = ((ax - cx) * (py - cy) - (ay - cy) * (px - cx)) / area
    lc = ((bx - ax) * (py - ay) - (by - ay) * (px - ax)) / area
    return np.stack([la, lb, lc], axis=1)


def perspective_correct(weights, w):
    q = np.asarray(weights) / np.asarray(w)
    return q / q.sum(axis=1, keepdims=True)


def interpolate(tri, w, attributes, i, j):
    return perspective_correct(barycentric(tri, i, j), w) @ np.asarray(attributes)
