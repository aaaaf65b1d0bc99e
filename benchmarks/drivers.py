"""Every GL driver this machine can reach, compared with the reference: llvmpipe over EGL
and over OSMesa, softpipe (GALLIUM_DRIVER=softpipe), and every EGL device (an NVIDIA,
AMD or Intel GPU shows up here as one). For each, in its own process: the capability
probes, the profile it matches, and on the parity scenes, under that profile and under
exact, per stage the mismatches outside and inside `ambiguous` and the largest
differences. Ends with the driver × profile table docs/backends.md quotes (the README
quotes its demo row).

    python benchmarks/drivers.py
    python benchmarks/drivers.py --only egl-device-0      # one configuration

On a machine with a GPU, run it there: its driver has no profile of its own, so it is
compared under exact (and its "driver" row is the exact one).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import subprocess
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), ".."))

MAX_DEVICES = 8


def configurations() -> dict:
    """name -> environment and backend/device, for every driver this machine offers."""
    configs = {
        "llvmpipe-egl": ({}, "egl", None),
        "llvmpipe-osmesa": ({}, "osmesa", None),
        "softpipe-egl": ({"GALLIUM_DRIVER": "softpipe"}, "egl", None),
    }
    for k in range(MAX_DEVICES):  # every EGL device, by index (the same driver may come twice)
        configs[f"egl-device-{k}"] = ({}, "egl", k)
    return configs


# --- In the child: one driver --------------------------------------------------------------------


def scenes():
    """The parity scenes, smaller: (name, scene, options, colour-bound key)."""
    from shaderlab import transforms
    from shaderlab.data import BUNNY
    from shaderlab.io import scenefile
    from shaderlab.scene import Camera, DirectionalLight, Material, Mesh, PointLight, RenderOptions, Scene, Texture
    from tests.parity.test_shadow_parity import LIGHTS, bunny_on_plane
    from tests.parity.test_texture_parity import IMAGE, plane_scene

    bunny = Mesh.load(BUNNY, material=Material(color=(0.85, 0.7, 0.55), ks=0.4, shininess=24))
    lit = Scene(
        meshes=(bunny,),
        lights=(
            PointLight(position=(6, 10, 12), intensity=0.9),
            DirectionalLight(direction=(1, -0.3, -0.6), intensity=0.5),
        ),
        camera=Camera.framing(bunny.bounds, direction=(0.2, 0.3, 1.0)),
    )
    for mode in ("unlit", "flat", "gouraud", "phong"):
        yield f"bunny {mode}", lit, RenderOptions(width=200, height=160, shading=mode)
    rng = np.random.default_rng(11)
    meshes = []
    for _ in range(24):
        centre = rng.uniform(-0.6, 0.6, 3) * [1, 1, 0.5] + [0, 0, -3]
        meshes.append(Mesh(positions=centre + rng.normal(size=(3, 3)) * [1.0, 1.0, 0.8], faces=[[0, 1, 2]]))
    yield (
        "interpenetrating",
        Scene(
            meshes=tuple(meshes),
            camera=Camera(view=np.eye(4), projection=transforms.perspective(60.0, 4 / 3, 0.5, 10.0)),
        ),
        RenderOptions(width=200, height=150),
    )
    demo, options = scenefile.demo_scene(1.6)
    yield "demo (textured, phong)", demo, options.with_(width=320, height=200)
    for filt in ("bilinear", "trilinear"):
        yield (
            f"plane {filt}",
            plane_scene(Texture(image=IMAGE, filter=filt)),
            RenderOptions(width=256, height=192, shading="unlit"),
        )
    yield (
        "shadows pcf",
        bunny_on_plane(LIGHTS["spot"]),
        RenderOptions(width=240, height=160, shading="phong", shadows=True, shadow_resolution=512, shadow_filter="pcf"),
    )


def random_triangles(renderer, profile):
    from shaderlab import reference
    from shaderlab.scene import Mesh, RenderOptions, Scene
    from tests.parity.random_triangles import SIZE, families

    options = RenderOptions(width=SIZE, height=SIZE, profile=profile)
    row = {
        "scene": "500 random triangles",
        "ids_out": 0,
        "ids_in": 0,
        "depth_max": 0,
        "depth_over": 0,
        "color_max": 0,
        "equal": 100.0,
        "ambiguous": 0.0,
    }
    ambiguous = pixels = 0
    for k, (_, camera, p) in enumerate(families()):
        if k % 2:
            continue
        scene = Scene(meshes=(Mesh(positions=p, faces=[[0, 1, 2]]),), camera=camera)
        r = reference.compare(renderer.render(scene, options), reference.render(scene, options))
        row["ids_out"] += r.coverage_mismatch + r.id_mismatch
        row["ids_in"] += r.coverage_mismatch_ambiguous + r.id_mismatch_ambiguous
        row["depth_max"] = max(row["depth_max"], r.depth_max_diff)
        row["depth_over"] += r.depth_over_tolerance
        ambiguous += r.ambiguous
        pixels += r.pixels
    row["ambiguous"] = 100 * ambiguous / pixels
    return row


def measure(backend, device):
    from shaderlab import gl, reference
    from shaderlab.comparison import color_bound

    renderer = gl.Renderer(backend=backend, device=device)
    out = {
        "driver": renderer.info.renderer,
        "backend": renderer.info.backend,
        "device": device,
        "version": renderer.info.version,
        "profile": renderer.profile.name,
        "subpixel_bits": renderer.info.subpixel_bits,
        "fill_rule": renderer.capabilities.fill_rule,
        "probes": [r.line() for r in renderer.probes],
        "rows": {},
    }
    for name in dict.fromkeys([renderer.profile.name, "exact"]):
        profile = renderer.profile_named(name)
        rows = [random_triangles(renderer, profile)]
        for label, scene, options in scenes():
            options = options.with_(profile=profile)
            try:
                gpu = renderer.render(scene, options)
            except gl.ProbeError as exc:  # a path this driver lacks: say so, not a row of zeros
                rows.append({"scene": label, "unavailable": str(exc)})
                continue
            r = reference.compare(gpu, reference.render(scene, options), color_tolerance=color_bound(scene, options))
            rows.append(
                {
                    "scene": label,
                    "ids_out": r.coverage_mismatch + r.id_mismatch,
                    "ids_in": r.coverage_mismatch_ambiguous + r.id_mismatch_ambiguous,
                    "depth_max": r.depth_max_diff,
                    "depth_over": r.depth_over_tolerance,
                    "color_max": r.color_max_diff,
                    "equal": 100 * r.color_exact_fraction,
                    "ambiguous": 100 * r.ambiguous_fraction,
                }
            )
        out["rows"][name] = rows
    renderer.release()
    print(json.dumps(out))


# --- In the parent: every driver -----------------------------------------------------------------


def run(name, env, backend, device) -> dict | None:
    environment = {k: v for k, v in os.environ.items() if k not in ("GALLIUM_DRIVER", "SHADERLAB_BACKEND")}
    environment.update(env)
    child = subprocess.run(
        [sys.executable, __file__, "--child", backend, "" if device is None else str(device)],
        env=environment,
        capture_output=True,
        text=True,
    )
    if child.returncode != 0:
        lines = child.stderr.strip().splitlines() or ["failed"]
        reason = next((line.strip() for line in lines if line.strip().startswith(f"{backend}:")), lines[-1])
        return {"unreachable": reason}
    return json.loads(child.stdout.strip().splitlines()[-1])


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--only", action="append", help="only these configurations")
    p.add_argument("--child", nargs=2, help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.child:
        backend, device = args.child
        measure(backend, int(device) if device else None)
        return 0
    print(f"machine: {platform.platform()}, {os.cpu_count()} CPUs")
    seen, results = set(), {}
    for name, (env, backend, device) in configurations().items():
        if args.only and name not in args.only:
            continue
        result = run(name, env, backend, device)
        if "unreachable" in result:
            print(f"\n{name}: not reachable here ({result['unreachable']})")
            if device is not None:
                break  # no more EGL devices
            continue
        key = (result["driver"], result["backend"])
        if key in seen:  # an EGL device that is the default driver again
            print(f"\n{name}: {result['driver']}, the same driver as above")
            continue
        seen.add(key)
        results[name] = result
        print(
            f"\n{name}: {result['driver']} ({result['backend']}{'' if device is None else f', device {device}'}), "
            f"{result['version']}; profile {result['profile']}, {result['subpixel_bits']} subpixel bits, "
            f"fill rule {result['fill_rule']}"
        )
        for line in result["probes"]:
            print(f"  probe {line}")
        for profile, rows in result["rows"].items():
            print(f"  under {profile}:")
            print(
                f"    {'scene':<24}{'ids out/in':>12}{'depth max':>10}{'> bound':>8}{'colour max':>11}"
                f"{'equal %':>9}{'ambig. %':>9}"
            )
            for row in rows:
                if "unavailable" in row:
                    print(f"    {row['scene']:<24}unavailable: {row['unavailable']}")
                    continue
                print(
                    f"    {row['scene']:<24}{str(row['ids_out']) + '/' + str(row['ids_in']):>12}"
                    f"{row['depth_max']:>10}{row['depth_over']:>8}{row['color_max']:>11}{row['equal']:>9.3f}"
                    f"{row['ambiguous']:>9.2f}"
                )
    print(
        "\n| driver | profile | id mismatches outside / inside ambiguous | max depth diff (beyond bound) "
        "| max colour diff | pixels equal |"
    )
    print("| --- | --- | --- | --- | --- | --- |")
    for name, result in results.items():
        for profile, rows in result["rows"].items():
            rows = [r for r in rows if "unavailable" not in r]
            out, inside = sum(r["ids_out"] for r in rows), sum(r["ids_in"] for r in rows)
            depth, over = max(r["depth_max"] for r in rows), sum(r["depth_over"] for r in rows)
            color = max(r["color_max"] for r in rows[1:])
            equal = min(r["equal"] for r in rows[1:])
            print(
                f"| {name} ({result['driver'].split(' (')[0]}) | {profile} | {out} / {inside} | {depth} ({over}) "
                f"| {color} | ≥ {equal:.2f}% |"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
