import numpy as np

FAR = (1 << 24) - 1


def zbuffer_gl(i, j, z, width, height):
    depth = np.full((height, width), FAR, dtype=np.int64)
    index = np.full((height, width), -1, dtype=np.int64)
    for k in range(len(i)):
        if z[k] < depth[j[k], i[k]]:
            depth[j[k], i[k]] = z[k]
            index[j[k], i[k]] = k
    return depth, index


def zbuffer_course(i, j, z, width, height):
    depth = np.zeros((height, width), dtype=np.int64)
    index = np.full((height, width), -1, dtype=np.int64)
    for k in range(len(i)):
        if z[k] > depth[j[k], i[k]]:
            depth[j[k], i[k]] = z[k]
            index[j[k], i[k]] = k
    return depth, index
