"""The course's line algorithms beside GL's: which pixels DDA, the midpoint method and
Bresenham light, against the GL specification's diamond-exit rule (the reference's
`exact` profile) and what the GPU lights (through gl.Renderer), on random segments
between pixel centres in every octant; then GL's rule on segments anywhere (subpixel end
points, outside the viewport, across the near plane), against the driver's profile.

    python benchmarks/lines.py [--picture docs/line_rules.png] [--segments 4000]

The course's pixel (x, y) is GL's pixel whose centre is (x + ½, y + ½): a segment between
two pixels is GL's segment between their centres. The course's algorithms light both end
pixels; GL lights the first and not the last (a strip of segments lights each shared end
once), so the last pixel is compared apart ("the end-point rule").
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys
from fractions import Fraction

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from raster import machine_line  # noqa: E402

from shaderlab import gl, reference  # noqa: E402
from shaderlab.reference import conventions, lines, primitives  # noqa: E402
from shaderlab.reference.scene import Camera, Mesh, RenderOptions, Scene  # noqa: E402

SIZE = 64
"""Frames of 64×64: a power of two, so that window coordinates on a 1/1024 grid pass the
viewport transform exactly."""


def clip_of(window_xy: np.ndarray, z: float = 0.0) -> np.ndarray:
    """Positions whose clip coordinates (identity camera) land on window_xy exactly."""
    xy = np.asarray(window_xy, np.float64) * (2.0 / SIZE) - 1.0
    return np.column_stack([xy, np.full(len(xy), z)])


def segment_mesh(window_ends: np.ndarray, z=(0.0, 0.0)) -> Mesh:
    p = clip_of(window_ends)
    p[:, 2] = z
    return Mesh(positions=p, faces=np.zeros((0, 3), int), primitive="lines", lines=[[0, 1]], name="segment")


def lit(frame) -> set:
    """The pixels a frame drew, as course coordinates (x, y), y up."""
    rows, cols = np.nonzero(frame.triangle_id[::-1] >= 0)
    return set(zip(cols.tolist(), rows.tolist()))


def integer_segments(n: int, seed: int = 7):
    """n segments between random pixels (all octants, lengths 1 to 40, the first half with
    a slope that makes exact ties common: Δminor/Δmajor of a half-integer kind)."""
    rng = np.random.default_rng(seed)
    out = []
    while len(out) < n:
        x0, y0 = rng.integers(8, SIZE - 8, 2)
        if len(out) < n // 2:
            major = int(rng.integers(2, 24)) * 2
            minor = int(rng.integers(0, major // 2 + 1)) * int(rng.choice([1, 2, 3]) if major > 6 else 1)
            d = np.array([major, min(minor, major)]) * rng.choice([-1, 1], 2)
            d = d[::-1] if rng.random() < 0.5 else d
        else:
            d = rng.integers(-40, 41, 2)
        x1, y1 = np.clip([x0 + d[0], y0 + d[1]], 0, SIZE - 1)
        if (x1, y1) != (x0, y0):
            out.append((int(x0), int(y0), int(x1), int(y1)))
    return out


def course_pixels(algorithm: str, seg) -> set:
    return set(map(tuple, lines.ALGORITHMS[algorithm](*seg).tolist()))


def diamond_pixels(seg, reverse: bool = False) -> set:
    x0, y0, x1, y1 = seg
    ends = np.array([[[x0 + 0.5, y0 + 0.5, 0.5], [x1 + 0.5, y1 + 0.5, 0.5]]], np.float32)
    if reverse:
        ends = ends[:, ::-1]
    f = primitives.rasterize_lines(ends, SIZE, SIZE, "diamond_exit", band=0)
    return set(zip(f.i.tolist(), f.j.tolist()))


def tie_pixels(seg) -> set:
    """The pixels of `seg` where the true line passes exactly half-way between two
    candidates at the pixel's major coordinate (both candidates)."""
    x0, y0, x1, y1 = seg
    steep = abs(y1 - y0) > abs(x1 - x0)
    m0, m1, n0, n1 = (y0, y1, x0, x1) if steep else (x0, x1, y0, y1)
    out = set()
    for m in range(min(m0, m1), max(m0, m1) + 1):
        minor = n0 + Fraction((m - m0) * (n1 - n0), m1 - m0)
        if minor - (minor.numerator // minor.denominator) == Fraction(1, 2):
            for n in (minor.numerator // minor.denominator, minor.numerator // minor.denominator + 1):
                out.add((n, m) if steep else (m, n))
    return out


def rule_profile(renderer, rule: str):
    """The renderer's profile with another line rule."""
    return dataclasses.replace(conventions.get_profile(renderer.profile), name=f"{renderer.profile}+{rule}",
                               line_rasterization=rule)


def course_table(renderer, n: int):
    """[1]: the four rules on n segments between pixel centres."""
    segs = integer_segments(n)
    options = RenderOptions(width=SIZE, height=SIZE, profile=renderer.profile)
    rules = {"DDA": lambda s: course_pixels("dda", s), "midpoint": lambda s: course_pixels("midpoint", s),
             "Bresenham": lambda s: course_pixels("bresenham", s),
             "GL, exact (diamond exit)": lambda s: diamond_pixels(s) | {s[2:]}}
    pixels = {name: [rule(s) for s in segs] for name, rule in rules.items()}
    gpu_raw = [lit(renderer.render(Scene(meshes=(segment_mesh(np.array(s, float).reshape(2, 2) + 0.5),)), options))
               for s in segs]
    gpu_name = f"GPU ({renderer.info.renderer.split(' (')[0]})"
    pixels[gpu_name] = [g | {s[2:]} for g, s in zip(gpu_raw, segs)]
    ties = [tie_pixels(s) for s in segs]
    total = sum(len(p) for p in pixels["Bresenham"])
    print(f"[1] {n} segments between pixel centres, all octants ({total} Bresenham pixels; GL's sets with the "
          f"last pixel added back):")
    names = list(pixels)
    print("    pixels differing (segments)   " + "".join(f"{m[:22]:>24}" for m in names[1:]))
    for a in names[:-1]:
        cells = []
        for b in names[1:]:
            if names.index(b) <= names.index(a):
                cells.append("")
                continue
            d = [len(p ^ q) for p, q in zip(pixels[a], pixels[b])]
            at_ties = sum(len((p ^ q) - t) == 0 for p, q, t in zip(pixels[a], pixels[b], ties) if p != q)
            cells.append(f"{sum(d)} ({sum(x > 0 for x in d)}, {at_ties} ties only)")
        print(f"    {a[:30]:<30}" + "".join(f"{c:>24}" for c in cells))
    last = sum(s[2:] in g for g, s in zip(gpu_raw, segs))
    first = sum(s[:2] not in g for g, s in zip(gpu_raw, segs))
    counts = sum(len(g) == max(abs(s[2] - s[0]), abs(s[3] - s[1])) for g, s in zip(gpu_raw, segs))
    print(f"    end-point rule: the GPU lit the last pixel of {last} segments, missed the first of {first}; "
          f"{counts} of {n} light max(|Δx|, |Δy|) pixels, one per column (or row)")
    forward = [diamond_pixels(s) for s in segs]
    backward = [diamond_pixels(s, reverse=True) for s in segs]
    same = sum((f | {s[2:]}) == (b | {s[:2]}) for f, b, s in zip(forward, backward, segs))
    print(f"    octant symmetry: the diamond-exit rule lights the same pixels both ways (end points aside) for "
          f"{same} of {n} segments; Bresenham {sum(course_pixels('bresenham', s) == course_pixels('bresenham', s[2:] + s[:2]) for s in segs)}")
    return segs, pixels


def driver_table(renderer, n: int):
    """[2]: segments anywhere, GPU against each line rule."""
    from tests.parity.random_segments import families

    options = RenderOptions(width=SIZE, height=SIZE, profile=renderer.profile)
    stats = {}
    for family, camera, positions in families(n):
        scene = Scene(meshes=(Mesh(positions=positions, faces=np.zeros((0, 3), int), primitive="lines",
                                   lines=[[0, 1]]),), camera=camera)
        gpu = renderer.render(scene, options)
        for rule in ("llvmpipe", "diamond_exit", "bresenham"):
            ref = reference.render(scene, options.with_(profile=rule_profile(renderer, rule)))
            diff = gpu.triangle_id != ref.triangle_id
            s = stats.setdefault((family, rule), [0, 0, 0, 0])
            s[0] += 1
            s[1] += int((gpu.triangle_id >= 0).sum())
            s[2] += int(diff.sum())
            s[3] += int((diff & ~ref.ambiguous).sum())
    print(f"\n[2] {n} segments anywhere ({renderer.info.renderer}), pixels where each line rule differs from the "
          f"GPU (outside the reference's ambiguous mask):")
    print(f"    {'family':<12}{'segments':>9}{'GPU pixels':>12}" + "".join(f"{r:>22}" for r in ("llvmpipe", "diamond_exit",
                                                                                                  "bresenham")))
    for family in dict.fromkeys(f for f, _ in stats):
        n_seg, px = stats[(family, "llvmpipe")][:2]
        cells = [f"{stats[(family, r)][2]} ({stats[(family, r)][3]})" for r in ("llvmpipe", "diamond_exit", "bresenham")]
        print(f"    {family:<12}{n_seg:>9}{px:>12}" + "".join(f"{c:>22}" for c in cells))


def picture(renderer, path: str, segs_pixels=None):
    """A fan of segments from one pixel drawn by DDA, midpoint, Bresenham and the GPU."""
    from PIL import Image

    centre = (31, 31)
    ends = [(31 + int(round(28 * np.cos(a))), 31 + int(round(28 * np.sin(a)))) for a in np.linspace(0, np.pi / 2, 7)]
    options = RenderOptions(width=SIZE, height=SIZE, profile=renderer.profile)
    panels = []
    scale = 5
    for name in ("dda", "midpoint", "bresenham", "gpu"):
        image = np.full((SIZE, SIZE, 3), 255, np.uint8)
        for x1, y1 in ends:
            seg = centre + (x1, y1)
            if name == "gpu":
                px = lit(renderer.render(Scene(meshes=(segment_mesh(np.array(seg, float).reshape(2, 2) + 0.5),)),
                                         options))
            else:
                px = course_pixels(name, seg)
            for x, y in px:
                image[SIZE - 1 - y, x] = (40, 40, 40)
        big = np.kron(image, np.ones((scale, scale, 1), np.uint8))
        big[::scale] = np.minimum(big[::scale], 225)
        big[:, ::scale] = np.minimum(big[:, ::scale], 225)
        panels.append(big[(SIZE // 2 - 2) * scale:, (SIZE // 2 - 2) * scale:])
    gap = np.full((panels[0].shape[0], 6, 3), 255, np.uint8)
    Image.fromarray(np.concatenate([x for p in panels for x in (p, gap)][:-1], axis=1)).save(path)
    print(f"\nwrote {path}")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--picture", help="write the four rules on a segment fan to this PNG")
    parser.add_argument("--segments", type=int, default=2000)
    args = parser.parse_args()
    print(machine_line())
    with gl.Renderer() as renderer:
        print(f"GPU: {renderer.info.renderer} ({renderer.info.backend}), profile {renderer.profile}\n")
        course_table(renderer, args.segments)
        driver_table(renderer, args.segments)
        if args.picture:
            picture(renderer, args.picture)


if __name__ == "__main__":
    main()
