import numpy as np


def escape_time(cx, cy, iterations, radius):
    counts = np.full(cx.shape, iterations, dtype=np.int64)
    x, y = np.zeros_like(cx), np.zeros_like(cy)
    alive = np.ones(cx.shape, bool)
    for n in range(iterations):
        escaped = alive & (x * x + y * y > radius * radius)
        counts[escaped] = n
        alive &= ~escaped
        x, y = np.where(alive, x * x - y * y + cx, x), np.where(alive, 2 * x * y + cy, y)
    return counts
