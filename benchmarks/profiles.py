"""How far the GPU is from the specification's exact arithmetic, and how far from the
profile that models its driver: the same scenes compared against the reference under the
driver's profile and under exact (whose depth bound is derived per pixel; the "depth >
bound" column counts pixels beyond it, the "depth > 1" column those beyond one unit).

    python benchmarks/profiles.py                       # the default driver
    GALLIUM_DRIVER=softpipe python benchmarks/profiles.py
"""

from __future__ import annotations

import os
import platform
import sys

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
from shaderlab import (
    gl,  # noqa: E402
    reference,  # noqa: E402
)
from shaderlab.io import scenefile  # noqa: E402
from shaderlab.registry import SHADING_MODES  # noqa: E402
from shaderlab.scene import Mesh, RenderOptions, Scene  # noqa: E402
from tests.parity.random_triangles import SIZE, families  # noqa: E402


def random_triangles(renderer, profile):
    ids = depth_max = depth_over = beyond_one = pixels = 0
    options = RenderOptions(width=SIZE, height=SIZE, profile=profile)
    for _, camera, p in families():
        scene = Scene(meshes=(Mesh(positions=p, faces=[[0, 1, 2]]),), camera=camera)
        gpu, ref = renderer.render(scene, options), reference.render(scene, options)
        report = reference.compare(gpu, ref)
        ids += (
            report.id_mismatch
            + report.id_mismatch_ambiguous
            + report.coverage_mismatch
            + report.coverage_mismatch_ambiguous
        )
        depth_max = max(depth_max, report.depth_max_diff)
        depth_over += report.depth_over_tolerance
        beyond_one += reference.compare(gpu, ref, depth_tolerance=1).depth_over_tolerance
        pixels += report.depth_compared
    return ids, depth_max, depth_over, beyond_one, pixels


def main():
    print(f"machine: {platform.platform()}, {os.cpu_count()} CPUs")
    renderer = gl.Renderer()
    print(f"GPU: {renderer.info.renderer} ({renderer.info.backend}); matches profile '{renderer.profile.name}'\n")
    print(
        f"{'scene':<28}{'profile':<10}{'id/coverage':>12}{'depth max':>10}{'> bound':>9}{'depth >1':>10}"
        f"{'colour max':>11}{'colour =':>10}"
    )
    names = list(dict.fromkeys([renderer.profile.name, "exact"]))
    for name in names:
        ids, dmax, dover, beyond_one, pixels = random_triangles(renderer, renderer.profile_named(name))
        print(
            f"{'1,000 random triangles':<28}{name:<10}{ids:>12}{dmax:>10}{dover:>9}{beyond_one:>10}{'-':>11}{'-':>10}"
        )
    scene, demo_options = scenefile.demo_scene(320 / 200)
    for mode in SHADING_MODES:
        for name in names:
            options = demo_options.with_(width=320, height=200, shading=mode, profile=renderer.profile_named(name))
            gpu, ref = renderer.render(scene, options), reference.render(scene, options)
            r = reference.compare(gpu, ref, color_tolerance=SHADING_MODES[mode].color_bound)
            beyond_one = reference.compare(gpu, ref, depth_tolerance=1).depth_over_tolerance
            print(
                f"{'demo scene, ' + mode:<28}{name:<10}{r.id_mismatch + r.coverage_mismatch:>12}"
                f"{r.depth_max_diff:>10}{r.depth_over_tolerance:>9}{beyond_one:>10}{r.color_max_diff:>11}"
                f"{100 * r.color_exact_fraction:>9.3f}%"
            )
    print(
        "\nid/coverage: pixels whose triangle differs (outside `ambiguous` for the demo, all pixels for the"
        "\nrandom set); depth in 24-bit units where both drew the same triangle; colour in unorm8 units."
    )
    renderer.release()


if __name__ == "__main__":
    main()
