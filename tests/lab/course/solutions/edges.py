import numpy as np


def edge_function(ax, ay, bx, by, px, py):
    return (bx - ax) * (py - ay) - (by - ay) * (px - ax)


def owns_edge(dx, dy):
    return dy < 0 or (dy == 0 and dx > 0)


def coverage(tri, width, height):
    (ax, ay), (bx, by), (cx, cy) = np.asarray(tri, float)
    area = edge_function(ax, ay, bx, by, cx, cy)
    if area == 0:
        return np.zeros((height, width), bool)
    if area < 0:  # make it counter-clockwise
        (bx, by), (cx, cy) = (cx, cy), (bx, by)
    j, i = np.mgrid[0:height, 0:width]
    px, py = i + 0.5, j + 0.5
    image = np.ones((height, width), bool)
    for (x0, y0), (x1, y1) in (((ax, ay), (bx, by)), ((bx, by), (cx, cy)), ((cx, cy), (ax, ay))):
        e = edge_function(x0, y0, x1, y1, px, py)
        image &= (e > 0) | ((e == 0) & owns_edge(x1 - x0, y1 - y0))
    return image
