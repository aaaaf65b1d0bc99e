"""The bias stage measured: on llvmpipe and on softpipe (each in its own process, so that
GALLIUM_DRIVER takes effect), for the parity scenes of benchmarks/drivers.py and SSAA,
under the driver's own profile and under exact, the mean signed colour difference
(GPU − reference, the channel farthest from 0) over the judged pixels, the bias bound
the policy gives (comparison.policy_bounds), their ratio and the verdict (the first stage
that fails, if any: a scene over the policy's colour bound, as softpipe's LOD under exact,
is judged by its own measured bound in tests/parity); then the same frame with its right
half darkened by 1%, which must fail at the bias stage (ratio over 1) whether or not the
per-pixel bound also sees it.

    python benchmarks/bias.py
    python benchmarks/bias.py --only softpipe
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.dirname(__file__))

DRIVERS = {"llvmpipe": {}, "softpipe": {"GALLIUM_DRIVER": "softpipe"}}


def scenes():
    """benchmarks/drivers.py's parity scenes, and those of tests/parity whose means were
    the largest: SSAA of the demo scene (test_antialiasing) and trilinear LOD bias and
    range on the plane (test_texture_parity.test_lod_bias_and_range)."""
    from drivers import scenes as parity_scenes

    from shaderlab.io import scenefile
    from shaderlab.scene import RenderOptions, Texture
    from tests.parity.test_texture_parity import IMAGE, plane_scene

    yield from parity_scenes()
    demo, options = scenefile.demo_scene(160 / 100)
    for mode in ("unlit", "phong"):
        for k in (2, 4):
            yield f"demo {mode} ssaa {k}", demo, options.with_(width=160, height=100, shading=mode, ssaa=k)
    for change in ({"lod_bias": 1.5}, {"lod_bias": -0.75}, {"min_lod": 1.0, "max_lod": 2.5}):
        label = "plane " + ", ".join(f"{k} {v}" for k, v in change.items())
        scene = plane_scene(Texture(image=IMAGE, filter="trilinear", **change))
        yield label, scene, RenderOptions(width=256, height=192, shading="unlit")


def darkened(frame, factor=0.99):
    import dataclasses

    color = frame.color.astype(np.float64)
    color[:, frame.shape[1] // 2 :, :3] *= factor
    return dataclasses.replace(frame, color=np.clip(np.round(color), 0, 255).astype(np.uint8))


def measure():
    from shaderlab import gl, reference
    from shaderlab.comparison import policy_bounds

    renderer = gl.Renderer()
    rows = []
    for profile_name in dict.fromkeys([renderer.profile.name, "exact"]):
        profile = renderer.profile_named(profile_name)
        for label, scene, options in scenes():
            options = options.with_(profile=profile)
            try:
                gpu = renderer.render(scene, options)
            except gl.ProbeError as exc:
                rows.append({"scene": label, "profile": profile_name, "unavailable": str(exc)})
                continue
            ref = reference.render(scene, options)
            bounds = policy_bounds(scene, options, ref)
            r, dark = bounds.compare(gpu, ref), bounds.compare(darkened(gpu), ref)
            rows.append(
                {
                    "scene": label,
                    "profile": profile_name,
                    "pixels": r.bias_compared,
                    "mean": r.bias_max,
                    "bound": float(min(bounds.bias)),
                    "ratio": r.bias_ratio,
                    "verdict": r.first_failure or "passed",
                    "dark_ratio": dark.bias_ratio,
                    "dark_failure": dark.first_failure,
                }
            )
    print(json.dumps({"driver": renderer.info.renderer, "rows": rows}))
    renderer.release()


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", choices=list(DRIVERS), action="append")
    p.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        measure()
        return 0
    worst = {}
    for name in args.only or DRIVERS:
        env = {k: v for k, v in os.environ.items() if k != "GALLIUM_DRIVER"} | DRIVERS[name]
        child = subprocess.run([sys.executable, __file__, "--child"], env=env, capture_output=True, text=True)
        if child.returncode != 0:
            print(f"{name}: failed: {(child.stderr.strip().splitlines() or ['?'])[-1]}")
            continue
        out = json.loads(child.stdout.strip().splitlines()[-1])
        print(f"\n{name}: {out['driver']}")
        print(
            f"  {'scene':<30} {'profile':<9} {'pixels':>7} {'mean':>8} {'bound':>6} {'ratio':>6} {'verdict':<8} 1% darker on half: ratio, first failure"
        )
        for row in out["rows"]:
            if "unavailable" in row:
                print(f"  {row['scene']:<30} {row['profile']:<9} unavailable: {row['unavailable']}")
                continue
            print(
                f"  {row['scene']:<30} {row['profile']:<9} {row['pixels']:>7} {row['mean']:>+8.4f} "
                f"{row['bound']:>6.3f} {row['ratio']:>6.2f} {row['verdict']:<8} {row['dark_ratio']:>5.2f}, {row['dark_failure']}"
            )
        measured = [r for r in out["rows"] if r.get("verdict") in ("passed", "bias")]  # legal by every other stage
        worst[name] = (
            max(r["ratio"] for r in measured),
            max(abs(r["mean"]) for r in measured),
            min(r["dark_ratio"] for r in measured),
        )
    print()
    for name, (ratio, mean, dark) in worst.items():
        print(
            f"{name}: on the scenes every other stage passes, largest |mean| {mean:.4f} units, largest "
            f"ratio to the bound {ratio:.2f}; 1% darker on half: smallest ratio {dark:.2f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
