"""A mutation check: does the test suite notice wrong code? Each mutant is one deliberate
one-line bug in the rasterizer, the clipper, the depth arithmetic, lines and points,
shading, textures, shadows, compare or the GLSL; the script copies the package into a scratch directory,
applies one mutant, runs the tests that cover that code, and counts the mutant killed
when they fail. The working tree is never touched.

    python benchmarks/mutations.py                 # every mutant (about 4 minutes on 2 cores)
    python benchmarks/mutations.py raster clip     # the mutants of some areas
    python benchmarks/mutations.py --list

Mutants of softpipe's model run their tests with GALLIUM_DRIVER=softpipe.
"""

from __future__ import annotations

import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = {
    "shaderlab": "shaderlab",
    "gl": "shaderlab/gl",
    "reference": "shaderlab/reference",
    "shaders": "shaderlab/shaders",
}
"""Repository folder -> where it goes in the scratch copy (pyproject.toml's package-dir)."""

RASTER = ["tests/test_raster.py", "tests/test_conventions.py", "tests/parity/test_raster_parity.py"]
DEPTH = ["tests/parity/test_raster_parity.py", "tests/parity/test_depth_conventions.py", "tests/parity/test_faults.py"]
GBUFFER = ["tests/test_gbuffer.py", "tests/parity/test_gbuffer_parity.py", "tests/parity/test_probe_outcomes.py"]
SHADING = ["tests/test_shading.py", "tests/test_shared.py", "tests/parity/test_shading_parity.py"]
TEXTURE = ["tests/test_texture.py", "tests/test_shared.py", "tests/parity/test_texture_parity.py"]
SHADOW = ["tests/test_shared.py", "tests/parity/test_shadow_parity.py", "tests/parity/test_faults.py"]
COMPARE = ["tests/test_compare.py", "tests/parity/test_faults.py"]
LINES = ["tests/test_primitives.py", "tests/test_lines.py", "tests/parity/test_line_parity.py"]


@dataclass(frozen=True)
class Mutant:
    area: str
    path: str  # in the repository
    original: str  # exactly one occurrence in the file
    mutated: str
    tests: list
    env: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"{self.area}: {self.path}: {self.original.strip()!r} -> {self.mutated.strip()!r}"


SOFTPIPE = {"GALLIUM_DRIVER": "softpipe"}

MUTANTS = [
    # --- lines and points -------------------------------------------------------------------
    Mutant(
        "lines",
        "reference/primitives.py",
        "on_x = np.where(dx > 0, (ax <= cx) & (cx < bx)",
        "on_x = np.where(dx > 0, (ax < cx) & (cx <= bx)",
        LINES,
    ),
    Mutant(
        "lines",
        "reference/primitives.py",
        "    return np.where(p >= 0, np.trunc(p + f32(0.5)), np.trunc(p - f32(0.5))).astype(np.int64)",
        "    return np.rint(p).astype(np.int64)",
        LINES,
    ),
    Mutant(
        "lines",
        "reference/primitives.py",
        "numerator, denominator = 2 * k * dmin[s] + dmaj[s], 2 * dmaj[s]",
        "numerator, denominator = 2 * k * dmin[s] + dmaj[s] - 1, 2 * dmaj[s]",
        LINES,
        SOFTPIPE,
    ),
    Mutant(
        "lines",
        "reference/primitives.py",
        "square_bounds(x.astype(np.float32) + f32(0.125), y.astype(np.float32) - f32(0.125), size)",
        "square_bounds(x.astype(np.float32) + f32(0.125), y.astype(np.float32) + f32(0.125), size)",
        LINES,
        SOFTPIPE,
    ),
    Mutant(
        "lines",
        "reference/primitives.py",
        "o = (np.asarray(units, np.float64) * (2 / DEPTH_MAX))",
        "o = (np.asarray(units, np.float64) * (1 / DEPTH_MAX))",
        LINES,
        SOFTPIPE,
    ),
    Mutant(
        "lines",
        "shaderlab/registry.py",
        'geometry_layout=("lines", "line_strip", 2)',
        'geometry_layout=("triangles", "line_strip", 2)',
        LINES,
    ),
    # --- raster ---------------------------------------------------------------------------
    Mutant(
        "raster",
        "reference/raster.py",
        "np.rint(v * np.float32(1 << subpixel_bits))",
        "np.floor(v * np.float32(1 << subpixel_bits))",
        RASTER,
    ),
    Mutant("raster", "reference/raster.py", "    C = -(A * xa + B * ya)", "    C = -(A * xa - B * ya)", RASTER),
    Mutant(
        "raster",
        "reference/raster.py",
        "bias = (~edge_owned(xb - xa, yb - ya, fill_rule))",
        "bias = (edge_owned(xb - xa, yb - ya, fill_rule))",
        RASTER,
    ),
    Mutant(
        "raster",
        "reference/raster.py",
        "covered = (e[0] >= bias[0]) & (e[1] >= bias[1]) & (e[2] >= bias[2])",
        "covered = (e[0] >= bias[0]) & (e[1] >= bias[1]) & (e[2] > bias[2])",
        RASTER,
    ),
    Mutant(
        "raster",
        "reference/raster.py",
        "lo[pos] = np.maximum(lo[pos], -(K[pos] // a[pos]))",
        "lo[pos] = np.maximum(lo[pos], -(K[pos] // a[pos]) + 1)",
        RASTER,
    ),
    Mutant(
        "raster",
        "reference/raster.py",
        "    return (c[..., :3] / c[..., 3:4] * scale + offset).astype(np.float32)",
        "    return (c[..., :3] / c[..., 3:4] * scale - offset).astype(np.float32)",
        RASTER,
    ),
    Mutant("raster", "reference/raster.py", "    return same & on_grid", "    return same | on_grid", RASTER),
    Mutant(
        "raster",
        "reference/raster.py",
        "    b = np.where(tris.exact_edge[t], 0.0, band)",
        "    b = np.where(tris.exact_edge[t], band, band)",
        RASTER,
        SOFTPIPE,
    ),
    Mutant(
        "raster",
        "reference/raster.py",
        "b = np.where(tris.exact_edge[tm].T, 0.0, band)[..., None, None]",
        "b = np.where(tris.exact_edge[tm].T, band, band)[..., None, None]",
        ["tests/parity/test_faults.py"],
    ),
    Mutant("raster", "reference/raster.py", "    q = screen_weights / w", "    q = screen_weights * w", SHADING),
    Mutant("raster", "reference/softpipe.py", "HALF = F(0.5)", "HALF = F(0.25)", RASTER, SOFTPIPE),
    Mutant("raster", "reference/softpipe.py", "    return np.ceil(y)", "    return np.floor(y)", RASTER, SOFTPIPE),
    Mutant(
        "raster",
        "reference/softpipe.py",
        "    maj_left = one_over_area < 0",
        "    maj_left = one_over_area > 0",
        RASTER,
        SOFTPIPE,
    ),
    # --- clip -----------------------------------------------------------------------------
    Mutant(
        "clip",
        "reference/clip.py",
        "t = np.float32(dist[near] / (dist[near] - dist[far]))",
        "t = np.float32(dist[far] / (dist[near] - dist[far]))",
        ["tests/test_clip.py"] + RASTER,
    ),
    Mutant(
        "clip",
        "reference/clip.py",
        "            if d_prev >= 0:",
        "            if d_prev > 0:",
        ["tests/test_clip.py"] + RASTER,
    ),
    Mutant(
        "clip",
        "reference/clip.py",
        "corners = np.stack([fan, fan + 1, np.zeros_like(fan)], axis=1)",
        "corners = np.stack([fan + 1, fan, np.zeros_like(fan)], axis=1)",
        ["tests/test_clip.py"] + RASTER,
    ),
    Mutant(
        "clip",
        "shaderlab/conventions.py",
        "    (0.0, 0.0, 1.0, 1.0),  # z >= -w (near)",
        "    (0.0, 0.0, 1.0, 2.0),  # z >= -w (near)",
        ["tests/test_clip.py"] + RASTER,
    ),
    # --- depth ----------------------------------------------------------------------------
    Mutant(
        "depth",
        "reference/raster.py",
        'DEPTH_ROUNDINGS = RuleTable("depth_rounding", {"nearest": np.rint, "truncate": np.trunc})',
        'DEPTH_ROUNDINGS = RuleTable("depth_rounding", {"nearest": np.floor, "truncate": np.trunc})',
        DEPTH,
    ),
    Mutant(
        "depth",
        "reference/raster.py",
        'DEPTH_ROUNDINGS = RuleTable("depth_rounding", {"nearest": np.rint, "truncate": np.trunc})',
        'DEPTH_ROUNDINGS = RuleTable("depth_rounding", {"nearest": np.rint, "truncate": np.rint})',
        DEPTH,
        SOFTPIPE,
    ),
    Mutant(
        "depth",
        "reference/raster.py",
        "    return (barycentrics(tris, frags) * tris.window[frags.t, :, 2]).sum(axis=1)",
        "    return (barycentrics(tris, frags)[:, ::-1] * tris.window[frags.t, :, 2]).sum(axis=1)",
        DEPTH,
    ),
    Mutant(
        "depth",
        "reference/raster.py",
        "        a0 = z0 - (dzdx * (x0 - half) + dzdy * (y0 - half))",
        "        a0 = z0 - (dzdx * (x0 + half) + dzdy * (y0 - half))",
        DEPTH,
    ),
    Mutant(
        "depth",
        "reference/raster.py",
        "        np.minimum.at(self.key, pixel, key)",
        "        np.maximum.at(self.key, pixel, key)",
        DEPTH,
    ),
    Mutant(
        "depth",
        "reference/raster.py",
        "pixel, key = frags.j[c] * width + frags.i[c], (self.ordered(depth[c]) << ORDER_BITS) | (order[c] + 1)",
        "pixel, key = frags.j[c] * width + frags.i[c], (self.ordered(depth[c]) << ORDER_BITS) | (1000000 - order[c])",
        DEPTH,
    ),
    Mutant(
        "depth",
        "reference/softpipe.py",
        "        z = np.where(i & 1, z + dzdx, z)",
        "        z = np.where(i & 1, z + dzdy, z)",
        DEPTH,
        SOFTPIPE,
    ),
    Mutant(
        "depth",
        "shaderlab/comparison.py",
        "        snapping = h * (np.abs(zx) + np.abs(zy)) * np.abs(lam).sum(axis=1)",
        "        snapping = 16 * h * (np.abs(zx) + np.abs(zy)) * np.abs(lam).sum(axis=1)",
        COMPARE,
    ),
    # --- shading --------------------------------------------------------------------------
    Mutant(
        "shading",
        "reference/shading.py",
        "    return kd[:, None] * color * radiance * np.maximum(n_dot_l, 0.0)[:, None]",
        "    return kd[:, None] * color * radiance * np.abs(n_dot_l)[:, None]",
        SHADING,
    ),
    Mutant(
        "shading",
        "reference/shading.py",
        "        r = 2.0 * n_dot_l[:, None] * normal - l",
        "        r = 2.0 * n_dot_l[:, None] * normal + l",
        SHADING,
    ),
    Mutant(
        "shading",
        "reference/shading.py",
        "    factor = 1.0 / (c + lin * d + q * d * d)",
        "    factor = 1.0 / (c + lin * d + q * d)",
        SHADING,
    ),
    Mutant(
        "shading",
        "reference/shading.py",
        "    return np.clip((cos_angle - cos_outer) / (cos_inner - cos_outer), 0.0, 1.0)",
        "    return np.clip((cos_angle - cos_inner) / (cos_inner - cos_outer), 0.0, 1.0)",
        SHADING,
    ),
    Mutant(
        "shading",
        "reference/shading.py",
        "    return np.where(c <= 0.0031308, 12.92 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)",
        "    return np.where(c <= 0.0031308, 12.0 * c, 1.055 * np.power(c, 1 / 2.4) - 0.055)",
        SHADING,
    ),
    Mutant(
        "shading",
        "reference/shading.py",
        "    return positions[faces].mean(axis=1)",
        "    return positions[faces][:, :2].mean(axis=1)",
        SHADING,
    ),
    Mutant(
        "shading",
        "shaderlab/conventions.py",
        "    return np.rint(c * np.float32(COLOR_MAX)).astype(np.uint8)",
        "    return np.floor(c * np.float32(COLOR_MAX)).astype(np.uint8)",
        SHADING,
    ),
    # --- texture --------------------------------------------------------------------------
    Mutant(
        "texture",
        "reference/texture.py",
        "    a, b = (x - i)[:, None], (y - j)[:, None]",
        "    a, b = (y - j)[:, None], (x - i)[:, None]",
        TEXTURE,
    ),
    Mutant(
        "texture",
        "reference/texture.py",
        "    return np.where(m < n, m, 2 * n - 1 - m)",
        "    return np.where(m < n, m, 2 * n - m)",
        TEXTURE,
    ),
    Mutant(
        "texture",
        "shaderlab/derived.py",
        "        levels.append(((total + 2) // 4).astype(np.uint8))",
        "        levels.append(((total + 1) // 4).astype(np.uint8))",
        TEXTURE,
    ),
    Mutant(
        "texture",
        "reference/texture.py",
        "            lam = self.log2_rho(w, h, dudx, dvdx, dudy, dvdy) + texture.lod_bias",
        "            lam = self.log2_rho(w, h, dudx, dvdx, dudy, dvdy) - texture.lod_bias",
        TEXTURE,
    ),
    Mutant(
        "texture",
        "reference/texture.py",
        "    return _fetch(level, np.floor(u * w).astype(np.int64), np.floor(v * h).astype(np.int64), wrap)",
        "    return _fetch(level, np.rint(u * w).astype(np.int64), np.floor(v * h).astype(np.int64), wrap)",
        TEXTURE,
    ),
    Mutant(
        "texture",
        "reference/texture.py",
        "    return np.where(x > 0, (e - 1) + (2 * m - 1), -np.inf)",
        "    return np.where(x > 0, e + (2 * m - 1), -np.inf)",
        TEXTURE,
    ),
    Mutant(
        "texture",
        "reference/texture.py",
        "    return np.where(x > 0, (e - 1) + (2 * m - 1), -np.inf)",
        "    return (e - 1) + (2 * m - 1)",
        TEXTURE + ["tests/fuzz/test_regressions.py"],
    ),
    Mutant(
        "texture",
        "reference/texture.py",
        "def cubic_weights(t: np.ndarray, a: float = -0.5) -> np.ndarray:",
        "def cubic_weights(t: np.ndarray, a: float = -0.75) -> np.ndarray:",
        TEXTURE,
    ),
    Mutant(
        "texture",
        "shaderlab/derived.py",
        "    t_face = (e1 * d2[:, 1:2] - e2 * d1[:, 1:2]) * r",
        "    t_face = (e1 * d2[:, 1:2] + e2 * d1[:, 1:2]) * r",
        TEXTURE,
    ),
    Mutant(
        "texture",
        "reference/texture.py",
        '"softpipe": LevelOfDetail(log2_rho_softpipe, derivative_row=1),',
        '"softpipe": LevelOfDetail(log2_rho_softpipe, derivative_row=0),',
        TEXTURE,
        SOFTPIPE,
    ),
    # --- shadow ---------------------------------------------------------------------------
    Mutant(
        "shadow",
        "reference/shadow.py",
        "    return (reference_depth <= stored_depth(smap, face, i, j)).astype(np.float64)",
        "    return (reference_depth < stored_depth(smap, face, i, j)).astype(np.float64)",
        SHADOW,
    ),
    Mutant(
        "shadow",
        "reference/shadow.py",
        "    return (1 - b) * ((1 - a) * lit(0, 0) + a * lit(1, 0)) + b * ((1 - a) * lit(0, 1) + a * lit(1, 1))",
        "    return (1 - a) * ((1 - b) * lit(0, 0) + b * lit(1, 0)) + a * ((1 - b) * lit(0, 1) + b * lit(1, 1))",
        SHADOW,
    ),
    Mutant(
        "shadow", "reference/shadow.py", "    return 2 * axis + negative", "    return 2 * axis + ~negative", SHADOW
    ),
    # --- compare --------------------------------------------------------------------------
    Mutant(
        "compare",
        "shaderlab/comparison.py",
        "        return self.first_failure is None",
        "        return True",
        COMPARE,
    ),
    Mutant(
        "compare",
        "shaderlab/comparison.py",
        "    over = (channel_diff > np.broadcast_to(color_tolerance, channel_diff.shape)).any(axis=2)",
        "    over = (channel_diff > np.broadcast_to(color_tolerance + 1, channel_diff.shape)).any(axis=2)",
        COMPARE,
    ),
    Mutant(
        "compare",
        "shaderlab/comparison.py",
        "    e = linear_error / 255.0",
        "    e = 2 * linear_error / 255.0",
        COMPARE + ["tests/parity/test_hardening_parity.py"],
    ),
    Mutant(
        "compare",
        "shaderlab/comparison.py",
        '        masks["depth"] = same & (depth_diff > depth_tolerance)',
        '        masks["depth"] = same & (depth_diff > depth_tolerance + 1)',
        COMPARE,
    ),
    Mutant(
        "compare",
        "shaderlab/comparison.py",
        '    (coverage, coverage_amb), (ids, ids_amb) = count(m["coverage"]), count(m["triangle_id"])',
        '    (coverage, coverage_amb), (ids_amb, ids) = count(m["coverage"]), count(m["triangle_id"])',
        COMPARE,
    ),
    Mutant("compare", "shaderlab/comparison.py", "    if reference.depth_bound is not None:", "    if False:", COMPARE),
    # --- GLSL -----------------------------------------------------------------------------
    Mutant(
        "glsl",
        "shaders/include/lighting.glsl",
        "    return kd * color * radiance * max(n_dot_l, 0.0);",
        "    return kd * color * radiance * abs(n_dot_l);",
        SHADING,
    ),
    Mutant(
        "glsl",
        "shaders/include/lighting.glsl",
        "    attenuation = 1.0 / (a.x + a.y * d + a.z * d * d);",
        "    attenuation = 1.0 / (a.x + a.y * d + a.z * d);",
        SHADING,
    ),
    Mutant(
        "glsl",
        "shaders/include/outputs.glsl",
        "    frag_triangle_id = triangle_offset + gl_PrimitiveID;",
        "    frag_triangle_id = triangle_offset + gl_PrimitiveID + 1;",
        RASTER,
    ),
    Mutant("glsl", "shaders/phong.glsl", "    vec3 n = normalize(v_normal);", "    vec3 n = v_normal;", SHADING),
    Mutant(
        "glsl",
        "shaders/flat.glsl",
        "    vec3 center = (v_world[0] + v_world[1] + v_world[2]) / 3.0;",
        "    vec3 center = (v_world[0] + v_world[1]) / 2.0;",
        SHADING,
    ),
    Mutant(
        "glsl",
        "shaders/include/texture.glsl",
        "    return m < n ? m : 2 * n - 1 - m;",
        "    return m < n ? m : 2 * n - m;",
        TEXTURE,
    ),
    Mutant(
        "glsl",
        "shaders/include/shadow.glsl",
        "    return reference_depth <= texelFetch(shadow_atlas, texel, 0).r ? 1.0 : 0.0;",
        "    return reference_depth < texelFetch(shadow_atlas, texel, 0).r ? 1.0 : 0.0;",
        SHADOW,
    ),
    Mutant(
        "glsl",
        "shaders/include/outputs.glsl",
        "    frag_barycentrics = vec4(v_corner, 0.0);",
        "    frag_barycentrics = vec4(v_corner.yxz, 0.0);",
        GBUFFER,
    ),
    Mutant(
        "glsl",
        "shaders/include/outputs.glsl",
        "    frag_mesh_id = mesh_id;",
        "    frag_mesh_id = mesh_id + 1;",
        GBUFFER,
    ),
    Mutant(
        "glsl",
        "shaders/include/outputs.glsl",
        "    frag_position = vec4(world, 1.0);",
        "    frag_position = vec4(world * 1.001, 1.0);",
        GBUFFER,
    ),
    Mutant(
        "glsl",
        "shaders/include/lighting.glsl",
        "    return mix(12.92 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, greaterThan(c, vec3(0.0031308)));",
        "    return mix(12.0 * c, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, greaterThan(c, vec3(0.0031308)));",
        SHADING,
    ),
]


def scratch_copy(directory: Path):
    """The package laid out as installed (shaderlab/gl, ...), the tests and the benchmarks."""
    for source, target in PACKAGE.items():
        shutil.copytree(ROOT / source, directory / target, ignore=shutil.ignore_patterns("__pycache__"))
    for extra in ("tests", "benchmarks"):
        shutil.copytree(ROOT / extra, directory / extra, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy(ROOT / "pyproject.toml", directory / "pyproject.toml")


def in_copy(path: str) -> str:
    top, _, rest = path.partition("/")
    return f"{PACKAGE[top]}/{rest}" if top in PACKAGE else path


def run(mutant: Mutant, directory: Path) -> tuple:
    """Apply the mutant, run its tests, restore the file: (killed, seconds, last line)."""
    target = directory / in_copy(mutant.path)
    text = target.read_text()
    if text.count(mutant.original) != 1:
        raise SystemExit(f"mutant does not apply (the line must occur exactly once): {mutant.label}")
    target.write_text(text.replace(mutant.original, mutant.mutated))
    env = {k: v for k, v in os.environ.items() if k not in ("GALLIUM_DRIVER", "SHADERLAB_BACKEND")}
    env.update(PYTHONPATH=str(directory), **mutant.env)
    start = time.perf_counter()
    try:
        result = subprocess.run(
            [sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-m", "not drivers", *mutant.tests],
            cwd=directory,
            env=env,
            capture_output=True,
            text=True,
            timeout=900,
        )
        lines = result.stdout.strip().splitlines()
        return result.returncode != 0, time.perf_counter() - start, lines[-1] if lines else result.stderr[-200:]
    except subprocess.TimeoutExpired:
        return True, time.perf_counter() - start, "timed out (counted as killed)"
    finally:
        target.write_text(text)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("areas", nargs="*", help="only these areas (" + ", ".join(sorted({m.area for m in MUTANTS})) + ")")
    p.add_argument("--list", action="store_true", help="list the mutants and stop")
    args = p.parse_args(argv)
    chosen = [m for m in MUTANTS if not args.areas or m.area in args.areas]
    for m in chosen:
        if (ROOT / m.path).read_text().count(m.original) != 1:
            raise SystemExit(f"mutant does not apply (the line must occur exactly once in {m.path}): {m.label}")
    if args.list:
        for m in chosen:
            print(m.label)
        print(f"{len(chosen)} mutants")
        return 0
    survivors, killed, start = [], 0, time.perf_counter()
    with tempfile.TemporaryDirectory(prefix="shaderlab-mutants-") as tmp:
        directory = Path(tmp)
        scratch_copy(directory)
        baseline = subprocess.run(
            [sys.executable, "-c", "import shaderlab.reference, sys; print(shaderlab.__file__)"],
            cwd=directory,
            env={**os.environ, "PYTHONPATH": str(directory)},
            capture_output=True,
            text=True,
        ).stdout.strip()
        assert baseline.startswith(str(directory)), f"the scratch copy is not what gets imported: {baseline}"
        # Unmutated, every test set must pass: then a failure (or an error, such as a probe
        # refusing the context) under a mutant is the mutant's doing.
        for tests, env in {(tuple(m.tests), tuple(sorted(m.env.items()))) for m in chosen}:
            dead, seconds, last = run(
                Mutant("none", "pyproject.toml", "[project]", "[project]", list(tests), dict(env)), directory
            )
            if dead:
                raise SystemExit(
                    f"the unmutated tests fail in the scratch copy ({' '.join(tests)} {dict(env)}): {last}"
                )
        print("unmutated: every test set passes in the scratch copy", flush=True)
        for k, mutant in enumerate(chosen, 1):
            dead, seconds, last = run(mutant, directory)
            killed += dead
            print(
                f"[{k:>2}/{len(chosen)}] {'killed ' if dead else 'SURVIVED'} {seconds:5.1f} s  {mutant.label}\n"
                f"          {last}",
                flush=True,
            )
            if not dead:
                survivors.append(mutant)
    print(
        f"\n{killed} of {len(chosen)} mutants killed ({100 * killed / len(chosen):.1f}%) in "
        f"{(time.perf_counter() - start) / 60:.1f} minutes, the unmutated runs included"
    )
    for m in survivors:
        print(f"  survived: {m.label}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
