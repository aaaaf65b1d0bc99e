import numpy as np


def de_casteljau(control, t):
    out = []
    for s in t:
        points = np.array(control, float)
        while len(points) > 1:
            points = (1 - s) * points[:-1] + s * points[1:]
        out.append(points[0])
    return np.array(out)


def de_boor(control, knots, degree, t):
    p, n = degree, len(control) - 1
    out = []
    for s in t:
        k = p
        while k < n and knots[k + 1] <= s:  # the span [t_k, t_k+1) holding s; the last one at s = t_max
            k += 1
        d = [np.array(control[j], float) for j in range(k - p, k + 1)]
        for r in range(1, p + 1):
            for j in range(p, r - 1, -1):
                i = k - p + j
                alpha = (s - knots[i]) / (knots[i + p + 1 - r] - knots[i])
                d[j] = (1 - alpha) * d[j - 1] + alpha * d[j]
        out.append(d[p])
    return np.array(out)
