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
from common import machine_line  # noqa: E402

from shaderlab import conventions, gl, reference, shapes  # noqa: E402
from shaderlab.reference import lines, primitives  # noqa: E402
from shaderlab.scene import Camera, Mesh, RenderOptions, Scene  # noqa: E402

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
    return dataclasses.replace(
        conventions.get_profile(renderer.profile), name=f"{renderer.profile.name}+{rule}", line_rasterization=rule
    )


def course_table(renderer, n: int):
    """[1]: the four rules on n segments between pixel centres."""
    segs = integer_segments(n)
    options = RenderOptions(width=SIZE, height=SIZE, profile=renderer.profile)
    rules = {
        "DDA": lambda s: course_pixels("dda", s),
        "midpoint": lambda s: course_pixels("midpoint", s),
        "Bresenham": lambda s: course_pixels("bresenham", s),
        "GL, exact (diamond exit)": lambda s: diamond_pixels(s) | {s[2:]},
    }
    pixels = {name: [rule(s) for s in segs] for name, rule in rules.items()}
    gpu_raw = [
        lit(renderer.render(Scene(meshes=(segment_mesh(np.array(s, float).reshape(2, 2) + 0.5),)), options))
        for s in segs
    ]
    gpu_name = f"GPU ({renderer.info.renderer.split(' (')[0]})"
    pixels[gpu_name] = [g | {s[2:]} for g, s in zip(gpu_raw, segs)]
    ties = [tie_pixels(s) for s in segs]
    total = sum(len(p) for p in pixels["Bresenham"])
    print(
        f"[1] {n} segments between pixel centres, all octants ({total} Bresenham pixels; GL's sets with their "
        f"last pixel added back). Pixels / segments that differ (segments whose differences are all at ties):\n"
    )
    names = list(pixels)
    print("| | " + " | ".join(names[1:]) + " |")
    print("|---" * len(names) + "|")
    for a in names[:-1]:
        cells = []
        for b in names[1:]:
            if names.index(b) <= names.index(a):
                cells.append("")
                continue
            d = [len(p ^ q) for p, q in zip(pixels[a], pixels[b])]
            at_ties = sum(not ((p ^ q) - t) for p, q, t in zip(pixels[a], pixels[b], ties) if p != q)
            cells.append(f"{sum(d)} / {sum(x > 0 for x in d)} ({at_ties})")
        print(f"| {a} | " + " | ".join(cells) + " |")
    first = [s for g, s in zip(gpu_raw, segs) if s[:2] not in g]
    down = [s for s in segs if abs(s[3] - s[1]) > abs(s[2] - s[0]) and s[3] < s[1]]
    last = sum(s[2:] in g for g, s in zip(gpu_raw, segs))
    print(
        f"\n    end-point rule: GL lights the first pixel and not the last (the GPU lit the last of {last}); the GPU "
        f"left out the first pixel of {len(first)} segments, {sum(s in down for s in first)} of them y-major and "
        f"running downwards ({len(down)} such segments in all)"
    )
    unexplained = sum(bool((g ^ diamond_pixels(s)) - {s[:2]} - t) for g, s, t in zip(gpu_raw, segs, ties))
    print(
        f"    the GPU against the diamond-exit rule: {unexplained} segments differ anywhere but at ties and that "
        f"first pixel"
    )
    forward = [diamond_pixels(s) for s in segs]
    backward = [diamond_pixels(s, reverse=True) for s in segs]
    same = sum((f | {s[2:]}) == (b | {s[:2]}) for f, b, s in zip(forward, backward, segs))
    symmetric = sum(course_pixels("bresenham", s) == course_pixels("bresenham", s[2:] + s[:2]) for s in segs)
    print(
        f"    symmetry: reversed, the diamond-exit rule lights the same pixels (end points aside) for {same} of {n} "
        f"segments, Bresenham for {symmetric}"
    )
    return segs, pixels


def driver_table(renderer, n: int):
    """[2]: segments anywhere, GPU against each line rule."""
    from tests.parity.random_segments import families

    options = RenderOptions(width=SIZE, height=SIZE, profile=renderer.profile)
    stats = {}
    for family, camera, positions in families(n):
        scene = Scene(
            meshes=(Mesh(positions=positions, faces=np.zeros((0, 3), int), primitive="lines", lines=[[0, 1]]),),
            camera=camera,
        )
        gpu = renderer.render(scene, options)
        for rule in ("llvmpipe", "diamond_exit", "bresenham"):
            ref = reference.render(scene, options.with_(profile=rule_profile(renderer, rule)))
            diff = gpu.triangle_id != ref.triangle_id
            s = stats.setdefault((family, rule), [0, 0, 0, 0])
            s[0] += 1
            s[1] += int((gpu.triangle_id >= 0).sum())
            s[2] += int(diff.sum())
            s[3] += int((diff & ~ref.ambiguous).sum())
    print(
        f"\n[2] {n} segments anywhere ({renderer.info.renderer}), pixels where each line rule differs from the "
        f"GPU (outside the reference's ambiguous mask):"
    )
    print(
        f"    {'family':<12}{'segments':>9}{'GPU pixels':>12}"
        + "".join(f"{r:>22}" for r in ("llvmpipe", "diamond_exit", "bresenham"))
    )
    for family in dict.fromkeys(f for f, _ in stats):
        n_seg, px = stats[(family, "llvmpipe")][:2]
        cells = [
            f"{stats[(family, r)][2]} ({stats[(family, r)][3]})" for r in ("llvmpipe", "diamond_exit", "bresenham")
        ]
        print(f"    {family:<12}{n_seg:>9}{px:>12}" + "".join(f"{c:>22}" for c in cells))


def picture(renderer, path: str):
    """A fan of 32 segments from one pixel, 28 pixels along the major axis and 0, 6, 14,
    22 or 28 across (every slope but 0 and 1 has ties), drawn by DDA, the midpoint method,
    Bresenham and the GPU (GL's rule), each pixel a 4×4 block: dark where the rule lights
    it; red where it lights a pixel the diamond-exit rule does not, blue where it misses
    one that rule lights (GL's sets count their last pixel as lit, as in the table)."""
    from PIL import Image, ImageDraw

    c = SIZE // 2 - 1
    offsets = {
        (sx * a, sy * b)
        for a, b in [(28, m) for m in (0, 6, 14, 22, 28)] + [(m, 28) for m in (6, 14, 22)]
        for sx in (-1, 1)
        for sy in (-1, 1)
    }
    ends = [(c + dx, c + dy) for dx, dy in sorted(offsets)]
    options = RenderOptions(width=SIZE, height=SIZE, profile=renderer.profile)
    scale, label = 4, 14
    panels = []
    for name, title in (
        ("dda", "DDA"),
        ("midpoint", "midpoint"),
        ("bresenham", "Bresenham"),
        ("gpu", f"GL: {renderer.info.renderer.split(' (')[0]}"),
    ):
        lit_here, spec = set(), set()
        for end in ends:
            seg = (c, c) + end
            spec |= diamond_pixels(seg) | {end}
            if name == "gpu":
                lit_here |= lit(
                    renderer.render(Scene(meshes=(segment_mesh(np.array(seg, float).reshape(2, 2) + 0.5),)), options)
                ) | {end}
            else:
                lit_here |= course_pixels(name, seg)
        image = np.full((SIZE, SIZE, 3), 255, np.uint8)
        for pixels, colour in (
            (lit_here & spec, (45, 45, 45)),
            (lit_here - spec, (220, 40, 40)),
            (spec - lit_here, (60, 110, 230)),
        ):
            for x, y in pixels:
                image[SIZE - 1 - y, x] = colour
        big = np.kron(image, np.ones((scale, scale, 1), np.uint8))
        big[::scale] = np.minimum(big[::scale], 232)
        big[:, ::scale] = np.minimum(big[:, ::scale], 232)
        panel = Image.fromarray(np.concatenate([np.full((label, big.shape[1], 3), 255, np.uint8), big]))
        ImageDraw.Draw(panel).text((2, 1), title, fill=(0, 0, 0))
        panels.append(np.asarray(panel))
    gap = np.full((panels[0].shape[0], 8, 3), 255, np.uint8)
    Image.fromarray(np.concatenate([x for p in panels for x in (p, gap)][:-1], axis=1)).save(path)
    print(f"\nwrote {path}")


# --- The measurements behind conventions.Profile's line, point and polygon-offset rules ---------

PROBE_VS = """#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 mvp;
flat out int id;
void main() { gl_Position = mvp * vec4(position, 1.0); id = gl_VertexID; }"""
PROBE_SIZED_VS = """#version 330 core
layout(location = 0) in vec3 position;
uniform mat4 mvp;
uniform float size;
flat out int id;
void main() { gl_Position = mvp * vec4(position, 1.0); id = gl_VertexID; gl_PointSize = size; }"""
PROBE_FS = """#version 330 core
flat in int id;
layout(location = 0) out int frag_id;
void main() { frag_id = id; }"""


class Probe:
    """Draws one primitive at a time into a SIZE × SIZE R32I + 24-bit depth target and reads
    back which pixels it lit and the depth stored. Its id comes from a flat vertex output,
    not gl_PrimitiveID, which softpipe's fragment stage does not provide (with it, softpipe
    draws nothing at all): so the probe measures softpipe too."""

    def __init__(self, ctx):
        import moderngl

        self.ctx, self.moderngl = ctx, moderngl
        self.program = ctx.program(vertex_shader=PROBE_VS, fragment_shader=PROBE_FS)
        self.sized = ctx.program(vertex_shader=PROBE_SIZED_VS, fragment_shader=PROBE_FS)
        self.ids = ctx.texture((SIZE, SIZE), 1, dtype="i4")
        self.depth = ctx.depth_renderbuffer((SIZE, SIZE))
        self.fbo = ctx.framebuffer([self.ids], self.depth)
        self.clear = np.full(SIZE * SIZE, -1, np.int32).tobytes()

    def draw(self, positions, mvp, mode: str, point_size: float = 1.0, shader_size: bool = False):
        """(lit (H, W) bool, depth (H, W) stored 24-bit units), row 0 at the bottom; points
        sized by glPointSize, or with shader_size by gl_PointSize (GL_PROGRAM_POINT_SIZE)."""
        ctx, program = self.ctx, self.sized if shader_size else self.program
        self.fbo.use()
        ctx.viewport = (0, 0, SIZE, SIZE)
        ctx.enable_only(self.moderngl.DEPTH_TEST | (self.moderngl.PROGRAM_POINT_SIZE if shader_size else 0))
        ctx.depth_func = "<"
        ctx.point_size = 1.0 if shader_size else point_size
        if shader_size:
            program["size"].value = point_size
        self.fbo.clear(depth=1.0)
        self.ids.write(self.clear)
        program["mvp"].write(np.ascontiguousarray(np.asarray(mvp, np.float32).T))
        vbo = ctx.buffer(np.ascontiguousarray(positions, np.float32))
        vao = ctx.vertex_array(program, [(vbo, "3f", "position")])
        vao.render(getattr(self.moderngl, mode))
        lit = np.frombuffer(self.fbo.read(components=1, attachment=0, dtype="i4"), np.int32).reshape(SIZE, SIZE) >= 0
        depth = (
            np.frombuffer(self.fbo.read(components=1, attachment=-1, dtype="u4"), np.uint32).reshape(SIZE, SIZE) >> 8
        )
        vao.release()
        vbo.release()
        return lit, depth.astype(np.int64)


def _line_matches(probe, segments, profile, rules):
    """For each rule, how many of the segments light the probe's pixels, and store its
    depth too, with the profile's vertex and viewport arithmetic; and how many pixels the
    probe lit."""
    from shaderlab.reference import pipeline
    from shaderlab.reference.state import RasterState

    state = RasterState.of(RenderOptions(width=SIZE, height=SIZE, profile=profile))
    pixels_equal, depth_equal, drawn = dict.fromkeys(rules, 0), dict.fromkeys(rules, 0), 0
    for _family, camera, positions in segments:
        scene = Scene(
            meshes=(Mesh(positions=positions, faces=np.zeros((0, 3), int), primitive="lines", lines=[[0, 1]]),),
            camera=camera,
        )
        lit, depth = probe.draw(positions, camera.projection @ camera.view, "LINES")
        drawn += int(lit.sum())
        window = pipeline.line_stage(scene, state).window
        for rule in rules:
            f = primitives.rasterize_lines(window, SIZE, SIZE, rule, band=0)
            stored = primitives.line_depth(window, f, rule)
            keep = stored < conventions.DEPTH_MAX
            mine = np.zeros((SIZE, SIZE), bool)
            mine[f.j[keep], f.i[keep]] = True
            same = np.array_equal(mine, lit)
            pixels_equal[rule] += same
            depth_equal[rule] += same and np.array_equal(stored[keep], depth[f.j[keep], f.i[keep]])
    return pixels_equal, depth_equal, drawn


def line_and_point_rules(renderer, n: int = 2000):
    """Each line, point and polygon-offset rule against the driver: the random segments of
    the parity tests, drawn one at a time by the probe (so softpipe too), points of eight
    sizes, and triangles with glPolygonOffset through the renderer."""
    from tests.parity.random_segments import families

    profile = conventions.get_profile(renderer.profile)
    with renderer.ctx:
        probe = Probe(renderer.ctx)
        rules = conventions.RULES["line_rasterization"]
        pixels_equal, depth_equal, drawn = _line_matches(probe, families(n), profile, rules)
        print(
            f"  lines ({n} random segments, {drawn} pixels: every octant, ties, sub-pixel, outside the viewport, "
            f"across the near plane):"
        )
        for rule in rules:
            print(
                f"    line_rasterization={rule:<13} {pixels_equal[rule]:>5} of {n} light the same pixels, "
                f"{depth_equal[rule]:>5} of them store the same depth"
            )
        rng = np.random.default_rng(3)
        counts = {r: 0 for r in primitives.POINT_RULES}
        total = by_shader = 0
        for size in (0.3, 1, 1.5, 2, 2.7, 3, 5.5, 8):
            for _ in range(150):
                grid = rng.choice([2, 4, 256, 1024])
                xy = np.round(rng.uniform(8, SIZE - 8, 2) * grid) / grid
                position = np.array([[*(xy * (2 / SIZE) - 1), 0.0]])
                lit, _ = probe.draw(position, np.eye(4), "POINTS", size)
                by_shader += np.array_equal(lit, probe.draw(position, np.eye(4), "POINTS", size, shader_size=True)[0])
                total += 1
                for rule in counts:
                    f = primitives.rasterize_points(np.array([[*xy, 0.5]]), size, SIZE, SIZE, rule, band=0)
                    mine = np.zeros((SIZE, SIZE), bool)
                    mine[f.j, f.i] = True
                    counts[rule] += np.array_equal(mine, lit)
        print(f"  points ({total}, sizes 0.3 to 8, on the 1/2 to 1/1024 pixel grid):")
        for rule, same in counts.items():
            print(f"    point_rasterization={rule:<9} {same:>5} of {total} light the same pixels")
        print(f"    sized by gl_PointSize instead of glPointSize: {by_shader} of {total} light the same pixels")
    polygon_offset_rule(renderer)


def polygon_offset_rule(renderer):
    """900 random triangles with glPolygonOffset (factor, units) through the renderer."""
    rng = np.random.default_rng(2)
    options = RenderOptions(width=SIZE, height=SIZE)
    equal = {rule: 0 for rule in conventions.RULES["polygon_offset"]}
    total = 0
    for factor, units in ((0, 1), (1, 0), (1, 1), (2.5, 3), (0, 100), (-1, -1)):
        for _ in range(150):
            p = np.column_stack([rng.uniform(-1, 1, (3, 2)), rng.uniform(-0.9, 0.9, 3)])
            scene = Scene(meshes=(Mesh(positions=p, faces=[[0, 1, 2]], depth_offset=(factor, units)),))
            gpu = renderer.render(scene, options.with_(profile=renderer.profile))
            covered = gpu.triangle_id >= 0
            total += int(covered.sum())
            for rule in equal:
                profile = dataclasses.replace(
                    conventions.get_profile(renderer.profile), name=f"offset {rule}", polygon_offset=rule
                )
                ref = reference.render(scene, options.with_(profile=profile))
                equal[rule] += int(((ref.depth_units == gpu.depth_units) & covered).sum())
    print(f"  polygon offset (900 random triangles, 6 (factor, units) settings, {total} pixels):")
    for rule, same in equal.items():
        print(f"    polygon_offset={rule:<9} {same:>7} of {total} pixels store the same depth")


def primitives_picture(renderer, path: str):
    """The bunny (QEM-simplified to 900 faces) in Phong with its wireframe over it, the same
    edges alone (unlit), and a 10,000-point cloud sampled on the full bunny, coloured by
    position, each checked against the reference as it is drawn."""
    from PIL import Image

    from shaderlab.data import BUNNY
    from shaderlab.geometry import sample_points, simplify_qem
    from shaderlab.scene import DirectionalLight, Material

    full = Mesh.load(BUNNY)
    v, f = simplify_qem(full.positions.astype(float), full.faces.astype(int), target_faces=900)
    bunny = Mesh(positions=v, faces=f, material=Material(color=(0.85, 0.72, 0.6)), name="bunny")
    surface, wire = shapes.wireframe_overlay(bunny, color=(0.15, 0.1, 0.08))
    bunny = full
    cloud = sample_points(bunny.positions, bunny.faces, 10_000, seed=4)
    lo, hi = cloud.points.min(axis=0), cloud.points.max(axis=0)
    dots = shapes.point_cloud(cloud, colors=0.15 + 0.8 * (cloud.points - lo) / (hi - lo), size=2)
    camera = Camera.framing(bunny.bounds)
    light = (DirectionalLight(direction=(-0.4, -0.5, -1.0)),)
    panels = []
    alone = wire.with_(material=Material(color=(0.45, 0.3, 0.2)))
    for meshes, shading in (((surface, wire), "phong"), ((alone,), "unlit"), ((dots,), "unlit")):
        scene = Scene(meshes=meshes, lights=light, camera=camera)
        options = RenderOptions(
            width=320, height=320, shading=shading, background=(1, 1, 1, 1), profile=renderer.profile
        )
        gpu = renderer.render(scene, options)
        c = reference.compare(gpu, reference.render(scene, options))
        print(
            f"    {' + '.join(m.name for m in meshes):<34} ids differ at {c.id_mismatch} pixels, depth by at most "
            f"{c.depth_max_diff}, colour by at most {c.color_max_diff}"
        )
        panels.append(gpu.color[40:290, 20:300, :3])
    gap = np.full((panels[0].shape[0], 6, 3), 255, np.uint8)
    Image.fromarray(np.concatenate([x for p in panels for x in (p, gap)][:-1], axis=1)).save(path)
    print(f"wrote {path}")


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--picture", help="write the four rules on a segment fan to this PNG")
    parser.add_argument("--primitives-picture", help="write the wireframe and point-cloud picture to this PNG")
    parser.add_argument("--segments", type=int, default=2000)
    parser.add_argument(
        "--rules",
        action="store_true",
        help="only the measurements behind the profiles' line and point rules (any driver)",
    )
    args = parser.parse_args()
    print(machine_line())
    with gl.Renderer() as renderer:
        print(f"GPU: {renderer.info.renderer} ({renderer.info.backend}), profile {renderer.profile.name}\n")
        if args.rules:
            line_and_point_rules(renderer, args.segments)
            return
        course_table(renderer, args.segments)
        driver_table(renderer, args.segments)
        if args.picture:
            picture(renderer, args.picture)
        if args.primitives_picture:
            primitives_picture(renderer, args.primitives_picture)


if __name__ == "__main__":
    main()
