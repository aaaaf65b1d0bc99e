import numpy as np

PLANES = np.array([[-1, 0, 0, 1], [1, 0, 0, 1], [0, -1, 0, 1], [0, 1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]], dtype=float)


def plane_distances(vertices):
    return np.asarray(vertices, float) @ PLANES.T


def clip_triangle(vertices):
    polygon = [np.asarray(v, float) for v in vertices]
    for plane in PLANES:
        if not polygon:
            break
        out = []
        for k in range(len(polygon)):
            a, b = polygon[k - 1], polygon[k]
            da, db = a @ plane, b @ plane
            if (da >= 0) != (db >= 0):
                t = da / (da - db)
                out.append(a + t * (b - a))
            if db >= 0:
                out.append(b)
        polygon = out
    return np.array(polygon).reshape(-1, 4)
