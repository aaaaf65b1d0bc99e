import numpy as np


def bilinear(texels, u, v):
    h, w = texels.shape[:2]
    x, y = u * w - 0.5, v * h - 0.5
    i, j = np.floor(x).astype(int), np.floor(y).astype(int)
    a, b = (x - i)[:, None], (y - j)[:, None]

    def texel(di, dj):
        return texels[(j + dj) % h, (i + di) % w] / 255.0

    bottom = texel(0, 0) + a * (texel(1, 0) - texel(0, 0))
    top = texel(0, 1) + a * (texel(1, 1) - texel(0, 1))
    return bottom + b * (top - bottom)


def mip_chain(texels):
    levels = [texels]
    while levels[-1].shape[0] > 1 or levels[-1].shape[1] > 1:
        above = levels[-1].astype(int)
        h, w = above.shape[:2]
        if h == 1:
            above = np.concatenate([above, above], axis=0)
        if w == 1:
            above = np.concatenate([above, above], axis=1)
        nh, nw = max(h // 2, 1), max(w // 2, 1)
        a = above[: 2 * nh, : 2 * nw]
        total = a[0::2, 0::2] + a[1::2, 0::2] + a[0::2, 1::2] + a[1::2, 1::2]
        levels.append(((total + 2) // 4).astype(np.uint8))
    return tuple(levels)


def level_of_detail(dudx, dvdx, dudy, dvdy, width, height):
    rho2 = np.maximum((dudx * width) ** 2 + (dvdx * height) ** 2, (dudy * width) ** 2 + (dvdy * height) ** 2)
    return 0.5 * np.log2(rho2)


def trilinear(texels, u, v, lod):
    levels = mip_chain(texels)
    last = len(levels) - 1
    out = np.zeros((len(u), 4))
    for n in range(len(u)):
        if lod[n] <= 0:
            out[n] = bilinear(levels[0], u[n : n + 1], v[n : n + 1])[0]
            continue
        d = min(int(np.floor(lod[n])), last)
        f = lod[n] - np.floor(lod[n]) if d < last else 0.0
        a = bilinear(levels[d], u[n : n + 1], v[n : n + 1])[0]
        b = bilinear(levels[min(d + 1, last)], u[n : n + 1], v[n : n + 1])[0]
        out[n] = a + f * (b - a)
    return out
