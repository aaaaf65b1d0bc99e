"""The shaderlab command.

    shaderlab demo [-o demo.png]                         the built-in scene
    shaderlab render MESH -o out.png [--backend gpu|reference] [--size WxH]
    shaderlab compare MESH|demo [-o DIR] [--size WxH]    GPU vs reference, report and images
    shaderlab doctor                                     which GL driver this machine has
"""

from __future__ import annotations

import argparse
import sys
import time


def _size(text: str):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 512x384, got {text!r}") from None
    if not (1 <= w <= 16384 and 1 <= h <= 16384):
        raise argparse.ArgumentTypeError(f"size must be between 1x1 and 16384x16384, got {text!r}")
    return w, h


def _scene(source: str, width: int, height: int):
    """The scene for a mesh file (with a camera that frames it) or the word "demo"."""
    from reference import shapes
    from reference.scene import Camera, Material, Mesh, Scene

    aspect = width / height
    if source == "demo":
        return shapes.demo_scene(aspect)
    mesh = Mesh.load(source, material=Material(color=(0.8, 0.72, 0.62)))
    return Scene(meshes=(mesh,), camera=Camera.framing(mesh.bounds, aspect=aspect))


def _options(args, profile: str = "exact"):
    from reference.scene import RenderOptions

    w, h = args.size
    return RenderOptions(width=w, height=h, traversal=args.traversal, cull_back_faces=args.cull,
                         profile=args.profile or profile)


def _renderer(args):
    import gl

    return gl.Renderer(backend=args.gl_backend, device=args.device)


def cmd_render(args) -> int:
    import reference

    scene = _scene(args.scene, *args.size)
    start = time.perf_counter()
    if args.backend == "gpu":
        with _renderer(args) as r:
            frame = r.render(scene, _options(args, r.profile))
    else:
        frame = reference.render(scene, _options(args))
    elapsed = time.perf_counter() - start
    frame.save(args.output)
    covered = int((frame.triangle_id >= 0).sum())
    print(f"{args.output}: {args.size[0]}x{args.size[1]}, {scene.triangle_count} triangles, "
          f"{covered} pixels covered, {args.backend} in {elapsed:.3f} s")
    return 0


def cmd_demo(args) -> int:
    args.scene = "demo"
    return cmd_render(args)


def cmd_compare(args) -> int:
    import reference

    scene = _scene(args.scene, *args.size)
    with _renderer(args) as r:
        options = _options(args, r.profile)
        gpu = r.render(scene, options)
        print(f"GPU: {r.info.renderer} ({r.info.backend}); reference profile: {options.profile}")
    ref = reference.render(scene, options)
    report = reference.compare(gpu, ref, depth_tolerance=args.depth_tolerance, color_tolerance=args.color_tolerance)
    print(report.summary())
    for path in report.write_images(args.output, args.stem):
        print(f"wrote {path}")
    return 0 if report.passed else 1


def cmd_doctor(args) -> int:
    from reference import conventions

    from .context import create_context

    ctx, info = create_context(args.gl_backend, args.device)
    print(info.describe())
    print(f"conventions profile: {conventions.profile_for_renderer(info.renderer).name}")
    ctx.release()
    return 0


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="shaderlab", description="Render offscreen on the GPU and with a numpy "
                                "reference rasterizer, and compare them pixel by pixel.")
    sub = p.add_subparsers(dest="command", required=True)

    def common(q, size="512x512"):
        q.add_argument("--size", type=_size, default=_size(size), help="WxH in pixels (default %(default)s)")
        q.add_argument("--gl-backend", choices=["egl", "osmesa"], default=None,
                       help="headless GL backend (default: EGL, else OSMesa)")
        q.add_argument("--device", type=int, default=None, help="EGL device index on machines with several GPUs")
        q.add_argument("--traversal", choices=["bbox", "scanline", "quadtree"], default="bbox",
                       help="the reference's triangle traversal")
        q.add_argument("--cull", action="store_true", help="cull back faces")
        q.add_argument("--profile", choices=["exact", "llvmpipe"], default=None,
                       help="reference conventions profile (default: the one the GL driver matches)")

    q = sub.add_parser("render", help="render a mesh file (a camera frames it) to a PNG")
    q.add_argument("scene", help="a mesh file (OBJ, PLY, STL, OFF, glTF/GLB) or 'demo'")
    q.add_argument("-o", "--output", default="render.png")
    q.add_argument("--backend", choices=["gpu", "reference"], default="gpu")
    common(q)
    q.set_defaults(run=cmd_render)

    q = sub.add_parser("demo", help="render the built-in scene to a PNG")
    q.add_argument("-o", "--output", default="demo.png")
    q.add_argument("--backend", choices=["gpu", "reference"], default="gpu")
    common(q)
    q.set_defaults(run=cmd_demo)

    q = sub.add_parser("compare", help="render on both sides, print the report, write the three images")
    q.add_argument("scene", help="a mesh file or 'demo'")
    q.add_argument("-o", "--output", default="compare", help="directory for the images (default %(default)s)")
    q.add_argument("--stem", default="compare", help="image name prefix")
    q.add_argument("--depth-tolerance", type=int, default=1, help="24-bit depth units (default %(default)s)")
    q.add_argument("--color-tolerance", type=int, default=0, help="unorm8 units (default %(default)s)")
    common(q)
    q.set_defaults(run=cmd_compare)

    q = sub.add_parser("doctor", help="print the GL backend, driver, version and limits")
    q.add_argument("--gl-backend", choices=["egl", "osmesa"], default=None)
    q.add_argument("--device", type=int, default=None)
    q.set_defaults(run=cmd_doctor)
    return p


def main(argv=None) -> int:
    from reference.meshio import MeshFileError

    from .context import ContextError
    from .programs import ShaderError

    args = parser().parse_args(argv)
    try:
        return args.run(args)
    except (FileNotFoundError, MeshFileError, ShaderError, ContextError, ValueError) as exc:
        print(f"shaderlab: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
