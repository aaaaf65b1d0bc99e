import numpy as np


def shadow_coordinates(matrix, positions, resolution):
    clip = np.c_[positions, np.ones(len(positions))] @ np.asarray(matrix, float).T
    ndc = clip[:, :3] / clip[:, 3:]
    x = (ndc[:, 0] + 1) / 2 * resolution
    y = (ndc[:, 1] + 1) / 2 * resolution
    z = ndc[:, 2] / 2 + 0.5
    return np.stack([x, y, z], axis=1)


def lit(depth, x, y, z, bias):
    r = depth.shape[0]
    i = np.clip(np.floor(x).astype(int), 0, r - 1)
    j = np.clip(np.floor(y).astype(int), 0, r - 1)
    stored = depth[j, i] / float((1 << 24) - 1)
    return (z - bias <= stored).astype(float)
