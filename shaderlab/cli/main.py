"""The shaderlab command.

    shaderlab demo [-o demo.png]                            the built-in scene
    shaderlab render SCENE -o out.png [--backend gpu|reference] [--gl-backend egl|native|osmesa] [--size WxH] [--shading MODE]
    shaderlab compare SCENE [-o DIR]                        GPU vs reference: report and images
    shaderlab doctor [--refresh]                            which GL driver this machine has (--refresh: probe again)
    shaderlab fractal mandelbrot|julia -o m.png [--center X Y] [--zoom Z] [--iterations N]
    shaderlab lab list | start | check | grade | selftest   shader-lab exercises (shaderlab/cli/lab.py)
    shaderlab batch MANIFEST -o DIR [--workers N] [--dask ADDRESS]   many renders, resumable (shaderlab/cli/batch.py)

SCENE is a mesh file (a camera frames it), a .toml scene file, or "demo".
"""

from __future__ import annotations

import argparse
import gc
import os
import sys
import time


def _size(text: str):
    try:
        w, h = (int(v) for v in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"size must look like 512x384, got {text!r}") from None
    if w < 1 or h < 1:
        raise argparse.ArgumentTypeError(f"size must be at least 1x1, got {text!r}")
    return w, h  # the limit on the pixel count is RenderOptions.max_pixels (--max-pixels)


def _load(args):
    """(Scene, RenderOptions) for the SCENE argument, with the command-line flags applied."""
    from shaderlab.scene import Camera, Material, Mesh, RenderOptions, Scene, default_light

    aspect = args.size[0] / args.size[1] if args.size else None
    if args.scene == "demo" or args.scene.lower().endswith(".toml"):
        from shaderlab.io import scenefile  # a bare mesh needs nothing scene files are built from

        if args.scene == "demo":
            scene, options = scenefile.demo_scene(aspect)
        else:
            scene, options = scenefile.load_scene(args.scene, aspect)
    else:
        mesh = Mesh.load(args.scene, material=Material(color=(0.8, 0.72, 0.62)))
        options = RenderOptions(width=512, height=512, shading="phong")
        w, h = args.size or (options.width, options.height)
        camera = Camera.framing(mesh.bounds, aspect=w / h)
        scene = Scene(meshes=(mesh,), lights=(default_light(camera, mesh.bounds.mean(axis=0)),), camera=camera)
    meshes = _drawn_as(tuple(_reshape(m, args) for m in scene.meshes), args)
    if meshes != scene.meshes:
        scene = Scene(meshes=meshes, lights=scene.lights, camera=scene.camera, environment=scene.environment)
    changes = {
        k: v
        for k, v in (
            ("shading", args.shading),
            ("traversal", args.traversal),
            ("cull_back_faces", args.cull or None),
            ("color_space", args.color_space),
            ("ssaa", args.ssaa),
            ("shadow_filter", args.shadows),
            ("shadows", True if args.shadows else None),
            ("illumination", args.illumination),
            ("max_depth", args.max_depth),
        )
        if v is not None
    }
    if args.size:
        changes["width"], changes["height"] = args.size
    if args.max_pixels is not None:
        changes["max_pixels"] = args.max_pixels
    return scene, options.with_(**changes)


def _drawn_as(meshes: tuple, args) -> tuple:
    """Apply --primitive / --points (how every mesh is drawn), then --wireframe (each
    surface's edges over it: shapes.wireframe_overlay)."""
    from shaderlab import shapes

    kind = "points" if args.points is not None else args.primitive
    if kind is not None:
        meshes = tuple(
            m
            if m.primitive == kind and args.points is None
            else m.with_(primitive=kind, lines=None, **({"point_size": args.points} if args.points else {}))
            for m in meshes
        )
    if args.wireframe:
        meshes = tuple(
            part for m in meshes for part in (shapes.wireframe_overlay(m) if m.primitive == "triangles" else (m,))
        )
    return meshes


def _renderer(args):
    from shaderlab.gl.render import Renderer

    return Renderer(backend=args.gl_backend, device=args.device)


def _check_reshape(args):
    """Refuse bad --simplify / --subdivide values before any file is read."""
    if args.simplify is not None and not 0 < args.simplify <= 1:
        raise ValueError(f"--simplify takes the fraction of faces to keep, in (0, 1], got {args.simplify}")
    if args.subdivide < 0:
        raise ValueError(f"--subdivide takes a number of levels >= 0, got {args.subdivide}")
    from shaderlab.scene import MAX_POINT_SIZE

    if getattr(args, "points", None) is not None and not 0 < args.points <= MAX_POINT_SIZE:
        raise ValueError(f"--points takes a point size in pixels, in (0, {MAX_POINT_SIZE:g}], got {args.points:g}")


def _reshape(mesh, args):
    """Apply --simplify (QEM, keep this fraction of faces), then --subdivide (Loop, N levels)."""
    if args.simplify is None and not args.subdivide:
        return mesh
    from shaderlab.geometry import loop_subdivide, simplify_qem

    v, f = mesh.positions.astype(float), mesh.faces.astype(int)
    if args.simplify is not None:
        v, f = simplify_qem(v, f, target_faces=max(4, int(round(len(f) * args.simplify))))
    if args.subdivide:
        limit = {} if args.max_faces is None else {"max_faces": args.max_faces}
        v, f = loop_subdivide(v, f, iterations=args.subdivide, **limit)
    print(f"{mesh.name}: {len(mesh.faces)} -> {len(f)} faces")
    return mesh.with_(positions=v, faces=f, normals=None, uvs=None)


def _other_outputs(args) -> tuple:
    """--outputs as distinct names beside colour (always drawn: the PNG -o names)."""
    from shaderlab.registry import OUTPUTS

    names = [n.strip() for n in (args.outputs or "").split(",") if n.strip()]
    for n in names:
        if n not in OUTPUTS:
            raise ValueError(f"--outputs: unknown output {n!r}; choose from {', '.join(OUTPUTS.names())}")
    return tuple(dict.fromkeys(n for n in names if n != "color"))


def _other_output_files(frame, png_path: str, names: tuple, npz: bool) -> dict:
    """{path: bytes} of the outputs asked for beside the colour PNG out.png, each by its
    kind (gl.batch.outputs): out.<name>.png (8- or 16-bit), and out.npz holding every
    output asked for, exactly, when --npz is given or an output has no PNG form. Encoded
    before anything is written, so a refusal leaves no file behind."""
    from shaderlab.io.outputs import encode_npz, encode_png, png_kind

    directory, stem = os.path.split(os.path.splitext(png_path)[0])
    npz = npz or any(png_kind(n) is None for n in names)
    files = {}
    for name in (n for n in names if png_kind(n)):
        try:
            files[os.path.join(directory, f"{stem}.{name}.png")] = encode_png(name, frame.output(name))
        except ValueError as exc:  # more ids than a 16-bit PNG holds
            reason = exc.args[0].split("; ")[0]
            if not npz:
                raise ValueError(f"{reason}; add --npz to write it to {stem}.npz") from None
            print(f"  {name}: no 16-bit PNG ({reason}), in {stem}.npz only")
    if npz:
        files[os.path.join(directory, f"{stem}.npz")] = encode_npz({n: frame.output(n) for n in ("color",) + names})
    return files


def cmd_render(args) -> int:
    from shaderlab.io.atomic import atomic_write, check_png_path
    from shaderlab.registry import ILLUMINATIONS

    check_png_path(args.output)  # before the work, not after it
    others = _other_outputs(args)
    scene, options = _load(args)
    # the PNG, the pixels covered it reports, and the outputs asked for
    options = options.with_(outputs=tuple(dict.fromkeys(("color", "triangle_id") + others)))
    start = time.perf_counter()
    traced = not ILLUMINATIONS[options.illumination].gpu
    if traced and args.backend == "gpu":
        raise SystemExit(
            f"shaderlab render: --illumination {options.illumination} renders on the reference side only "
            f"({ILLUMINATIONS[options.illumination].description}); leave out --backend gpu"
        )
    args.backend = args.backend or ("reference" if traced else "gpu")
    if (args.backend or "gpu") == "gpu":
        with _renderer(args) as r:
            frame = r.render(scene, options.with_(profile=r.profile_named(args.profile) if args.profile else r.profile))
    else:
        from shaderlab import reference

        frame = reference.render(scene, options.with_(profile=args.profile or options.profile))
    elapsed = time.perf_counter() - start
    beside = _other_output_files(frame, args.output, others, args.npz) if others or args.npz else {}
    frame.save(args.output)
    for path, data in beside.items():  # each whole or not at all
        atomic_write(path, lambda f, data=data: f.write(data))
    covered = int((frame.triangle_id >= 0).sum())
    drawn = f"{scene.triangle_count} triangles"
    if scene.primitive_count != scene.triangle_count:
        drawn += f", {scene.primitive_count - scene.triangle_count} lines and points"
    print(
        f"{args.output}: {options.width}x{options.height} {options.shading}, {drawn}, "
        f"{covered} pixels covered, {args.backend} in {elapsed:.3f} s"
    )
    for path in beside:
        print(f"  {path}")
    return 0


def cmd_demo(args) -> int:
    args.scene = "demo"
    return cmd_render(args)


def cmd_compare(args) -> int:
    from shaderlab import reference
    from shaderlab.io.atomic import check_stem

    check_stem(args.stem)
    if os.path.exists(args.output) and not os.path.isdir(args.output):
        raise NotADirectoryError(
            f"-o {args.output}: exists and is not a directory (compare writes its images into a directory)"
        )
    scene, options = _load(args)
    with _renderer(args) as r:
        options = options.with_(profile=r.profile_named(args.profile) if args.profile else r.profile)
        gpu = r.render(scene, options)
        print(f"GPU: {r.info.renderer} ({r.info.backend}); reference profile: {options.profile.name}")
    ref = reference.render(scene, options)
    from shaderlab.comparison import policy_bounds

    bounds = policy_bounds(
        scene, options, ref, color=args.color_tolerance, depth=args.depth_tolerance, bias=args.bias_tolerance
    )
    report = bounds.compare(gpu, ref)
    print(report.summary())
    for path in report.write_images(args.output, args.stem):
        print(f"wrote {path}")
    return 0 if report.passed else 1


def cmd_doctor(args) -> int:
    from shaderlab.gl.context import survey
    from shaderlab.gl.fractal import supports_precision

    print("backends, in the default order:")
    for backend, info, failure in survey(args.device):
        state = f"works: {info.renderer}, {info.version}" if info else f"failed: {failure}"
        print(f"  {backend.name:<7} {state}")
        if not info:
            print(f"          fix: {backend.install_hint}")
    from shaderlab.gl.probes import PROBES
    from shaderlab.gl.render import Renderer

    # runs the capability probes (gl/probes.py) unless the probe cache has this driver; a broken path is an error
    with Renderer(backend=args.gl_backend, device=args.device, refresh_probes=args.refresh) as r:
        print(r.info.describe())
        print(
            f"conventions profile: {r.profile.name} (subpixel bits {r.profile.subpixel_bits}, "
            f"fill rule {r.profile.fill_rule})"
        )
        print(f"probes: {r.capabilities.origin}")
        for probe in PROBES.values():
            if probe.deferred:  # run on first use elsewhere; a doctor asks for everything
                r.unavailable(probe.feature)
        for result in r.probes:
            print(f"  {result.line()}")
        print(f"patches tessellated on: {r.tessellation.describe()}")
        fp64 = supports_precision(r, "float64")
        print(f"float64 fractals:       {'available' if fp64 else 'unavailable (needs GL 4.0 or ARB_gpu_shader_fp64)'}")
    return 0


def cmd_fractal(args) -> int:
    """An escape-time fractal (reference.fractals.FractalView) on the GPU or the reference."""
    from shaderlab import fractals
    from shaderlab.io.atomic import check_png_path
    from shaderlab.reference import fractals as ref_fractals

    check_png_path(args.output)  # before the work, not after it

    w, h = args.size or (768, 576)
    view = fractals.FractalView(
        kind=args.kind,
        center=args.center,
        zoom=args.zoom,
        width=w,
        height=h,
        iterations=args.iterations,
        precision=args.precision,
        parameter=args.parameter,
        smooth=not args.bands,
    )
    start = time.perf_counter()
    args.backend = args.backend or "gpu"
    if args.backend == "gpu":
        from shaderlab.gl.fractal import render_fractal

        with _renderer(args) as r:
            image = render_fractal(r, view.with_(profile=r.profile))
    else:
        image = ref_fractals.render_fractal(view)
    elapsed = time.perf_counter() - start
    image.save(args.output)
    inside = int((image.iterations >= view.iterations).sum())
    assert view.center is not None  # FractalView.__post_init__ fills in the kind's default
    print(
        f"{args.output}: {w}x{h} {view.kind} at {view.center[0]}{view.center[1]:+}i, zoom {view.zoom:g}, "
        f"{view.iterations} iterations in {view.precision}; {inside} pixels never escaped; "
        f"{args.backend} in {elapsed:.3f} s"
    )
    return 0


def parser(command: str | None = None) -> argparse.ArgumentParser:
    """The shaderlab command's parser. command: the subcommand about to run, when known; the
    lab's and batch's subcommands are then added only for themselves (their choices import
    the lab and the batch machinery, 50-200 ms that a render does not need)."""
    from shaderlab.conventions import PROFILES
    from shaderlab.gl.context import BACKENDS
    from shaderlab.registry import ILLUMINATIONS, PRIMITIVES, SHADING_MODES, SHADOW_FILTERS, TRAVERSALS
    from shaderlab.scene import COLOR_SPACES, MAX_PIXELS

    p = argparse.ArgumentParser(
        prog="shaderlab",
        description="Render offscreen on the GPU and with a numpy "
        "reference rasterizer, and compare them pixel by pixel.",
    )
    sub = p.add_subparsers(dest="command", required=True)

    def common(q):
        q.add_argument("--size", type=_size, default=None, help="WxH in pixels (default: the scene file's, or 512x512)")
        q.add_argument(
            "--shading",
            choices=SHADING_MODES.names(),
            default=None,
            help="shading mode (default: the scene file's, or phong)",
        )
        q.add_argument("--color-space", choices=COLOR_SPACES, default=None, help="colour output encoding")
        q.add_argument(
            "--shadows",
            choices=SHADOW_FILTERS.names(),
            default=None,
            help="shadow maps for every light, with this filter (Phong shading)",
        )
        q.add_argument(
            "--illumination",
            choices=ILLUMINATIONS.names(),
            default=None,
            help="local (rasterized; the environment map for reflections) or global (Whitted ray tracing, "
            "on the GPU for untextured scenes on llvmpipe, or --backend reference)",
        )
        q.add_argument(
            "--max-depth", type=int, default=None, metavar="N", help="reflections and refractions a traced ray follows"
        )
        q.add_argument("--ssaa", type=int, default=None, metavar="K", help="K×K supersampling")
        q.add_argument("--subdivide", type=int, default=0, metavar="N", help="Loop-subdivide meshes N times")
        q.add_argument(
            "--simplify",
            type=float,
            default=None,
            metavar="F",
            help="QEM-simplify meshes to this fraction of their faces",
        )
        q.add_argument(
            "--max-faces",
            type=int,
            default=None,
            metavar="N",
            help="refuse to subdivide beyond N faces (default: geometry.subdivision.MAX_FACES)",
        )
        q.add_argument(
            "--max-pixels",
            type=int,
            default=None,
            metavar="N",
            help=f"refuse frames of more than N samples (default {MAX_PIXELS}, i.e. 4096x4096)",
        )
        q.add_argument(
            "--gl-backend",
            choices=BACKENDS.names(),
            default=None,
            help="headless GL backend (default: the first that works, in this order)",
        )
        q.add_argument("--device", type=int, default=None, help="EGL device index on machines with several GPUs")
        q.add_argument(
            "--traversal", choices=TRAVERSALS.names(), default="bbox", help="the reference's triangle traversal"
        )
        q.add_argument("--cull", action="store_true", help="cull back faces")
        q.add_argument(
            "--profile",
            choices=PROFILES.names(),
            default=None,
            help="reference conventions profile (default: the one the GL driver matches)",
        )
        drawn = q.add_mutually_exclusive_group()
        drawn.add_argument(
            "--primitive",
            choices=PRIMITIVES.names(),
            default=None,
            help="draw every mesh as this (lines: its edges; points: its vertices)",
        )
        drawn.add_argument(
            "--points",
            type=float,
            nargs="?",
            const=2.0,
            default=None,
            metavar="SIZE",
            help="draw every mesh as its vertices, squares of SIZE pixels (default 2)",
        )
        q.add_argument(
            "--wireframe",
            action="store_true",
            help="draw each surface's edges over it, unlit black (a polygon offset pushes it back)",
        )

    def outputs_choice(q):
        q.add_argument(
            "--outputs",
            default=None,
            metavar="NAME,...",
            help="outputs to write beside the colour PNG out.png, named as in RenderOptions.outputs "
            "(registry.OUTPUTS): out.<name>.png for those with a PNG form (ids and depth as "
            "16-bit), out.npz holding every one asked for where one has none",
        )
        q.add_argument("--npz", action="store_true", help="also write out.npz with every output asked for, exactly")

    def side(value: str) -> str:
        if value in ("gpu", "reference"):
            return value
        hint = f"; the GL backend is chosen with --gl-backend {value}" if value in BACKENDS else ""
        raise argparse.ArgumentTypeError(f"{value!r} is not gpu or reference{hint}")

    def backend_choice(q):
        q.add_argument(
            "--backend",
            type=side,
            default=None,
            metavar="gpu|reference",
            help="gpu (through --gl-backend, by default the first GL backend that works) or reference (numpy); "
            "by default gpu, or reference where the illumination model is the reference's only",
        )

    q = sub.add_parser("render", help="render a mesh or scene file to a PNG")
    q.add_argument("scene", help="a mesh file (OBJ, PLY, STL, OFF, glTF/GLB), a .toml scene file or 'demo'")
    q.add_argument("-o", "--output", default="render.png")
    backend_choice(q)
    outputs_choice(q)
    common(q)
    q.set_defaults(run=cmd_render)

    q = sub.add_parser("demo", help="render the built-in scene to a PNG")
    q.add_argument("-o", "--output", default="demo.png")
    backend_choice(q)
    outputs_choice(q)
    common(q)
    q.set_defaults(run=cmd_demo)

    q = sub.add_parser("compare", help="render on both sides, print the report, write the three images")
    q.add_argument("scene", help="a mesh file, a .toml scene file or 'demo'")
    q.add_argument("-o", "--output", default="compare", help="directory for the images (default %(default)s)")
    q.add_argument("--stem", default="compare", help="image name prefix")
    q.add_argument(
        "--depth-tolerance",
        type=int,
        default=None,
        help="24-bit depth units (default: one unit, or the bound derived per pixel under the exact profile)",
    )
    q.add_argument(
        "--color-tolerance",
        type=int,
        default=None,
        help="unorm8 units (default: the policy's bound for the shading mode and texture filters)",
    )
    q.add_argument(
        "--bias-tolerance",
        type=float,
        default=None,
        help="unorm8 units, the bound on the mean signed colour difference per channel (default: "
        "derived from the colour bound and the pixels judged, comparison.bias_bound)",
    )
    common(q)
    q.set_defaults(run=cmd_compare)

    q = sub.add_parser("fractal", help="render an escape-time fractal to a PNG")
    q.set_defaults(run=cmd_fractal)
    if command in (None, "fractal"):  # its choices import the fractals (registry.FRACTALS), which a render does not
        from shaderlab.registry import FRACTAL_PRECISIONS, FRACTALS

        q.add_argument("kind", choices=FRACTALS.names())
        q.add_argument("-o", "--output", default="fractal.png")
        q.add_argument(
            "--center",
            type=float,
            nargs=2,
            metavar=("X", "Y"),
            default=None,
            help="the image centre in the complex plane (default: the fractal's own)",
        )
        q.add_argument("--zoom", type=float, default=1.0, help="magnification (1: the whole set)")
        q.add_argument("--iterations", type=int, default=256, help="iteration limit (default %(default)s)")
        q.add_argument(
            "--precision",
            choices=FRACTAL_PRECISIONS.names(),
            default="float32",
            help="float32, or float64 (dvec2; needs GL 4.0 or ARB_gpu_shader_fp64)",
        )
        q.add_argument(
            "--parameter",
            type=float,
            nargs=2,
            metavar=("RE", "IM"),
            default=None,
            help="Julia's constant c (default -0.8 0.156)",
        )
        q.add_argument("--bands", action="store_true", help="colour by the integer iteration count, not smoothly")
        q.add_argument("--size", type=_size, default=None, help="WxH in pixels (default 768x576)")
        backend_choice(q)
        q.add_argument("--gl-backend", choices=BACKENDS.names(), default=None)
        q.add_argument("--device", type=int, default=None)

    from shaderlab.cli.lab import add_parser as add_lab_parser

    add_lab_parser(sub, full=command in (None, "lab"))

    from shaderlab.cli.batch import add_parser as add_batch_parser

    add_batch_parser(sub, full=command in (None, "batch"))

    q = sub.add_parser("doctor", help="print the GL backend, driver, version and limits")
    q.add_argument("--gl-backend", choices=BACKENDS.names(), default=None)
    q.add_argument("--device", type=int, default=None)
    q.add_argument(
        "--refresh",
        action="store_true",
        help="run the capability probes even if the probe cache holds this driver's record, and rewrite it",
    )
    q.set_defaults(run=cmd_doctor)
    return p


INTERRUPTED = 130
"""The exit status after Ctrl-C: 128 + SIGINT, as shells report a process ended by it."""

READER_GONE = 141
"""The exit status when what reads the output stops reading (`shaderlab lab list | head -3`):
128 + SIGPIPE, as shells report a Unix tool ended by that signal, and nothing printed."""


def main(argv=None) -> int:
    """The command line. Ctrl-C ends every command with one line and status 130; every file
    is written whole or not at all (io.atomic), and a batch job's manifest lists what was done.
    A closed pipe on stdout ends it quietly with status 141."""
    try:
        status = _main(argv)
        sys.stdout.flush()  # here, where a reader gone away is met below, not in the exit's own flush
        return status
    except KeyboardInterrupt:
        print("shaderlab: interrupted", file=sys.stderr)
        return INTERRUPTED
    except BrokenPipeError:
        if not _stdout_reader_gone():
            raise  # another pipe broke: an error of its own, not the reader leaving
        # stdout's buffer still holds what the reader did not take: the exit would flush it
        # into the closed pipe and print a traceback, so stdout goes to /dev/null first
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return READER_GONE


def _stdout_reader_gone() -> bool:
    """Whether stdout is a pipe whose reader has closed it (poll reports an error on it)."""
    import select

    try:
        poll = select.poll()
        poll.register(sys.stdout.fileno(), select.POLLOUT)
        return any(events & select.POLLERR for _, events in poll.poll(0))
    except (AttributeError, OSError, ValueError):  # no fd (a StringIO), or no poll here
        return False


def run(argv=None) -> int:
    """The `shaderlab` script: main(), then every object left is frozen out of the garbage
    collector (gc.freeze), so that the interpreter's exit does not sweep them all once more
    only to free memory the process is about to give back: 15 ms of a 0.2 s render
    (benchmarks/startup.py). Everything else an exit does still runs (atexit, flushing,
    finalizers). Not main's job: a process that calls main() goes on living."""
    try:
        return main(argv)
    finally:
        gc.freeze()


USER_ERRORS = {
    "shaderlab.io.meshio": "MeshFileError",
    "shaderlab.io.scenefile": "SceneFileError",
    "shaderlab.gl.programs": "ShaderError",
    "shaderlab.gl.context": "ContextError",
    "shaderlab.gl.fractal": "PrecisionUnavailable",
    "shaderlab.batch.run": "WorkerStartError",
}
"""The errors a user's input or machine causes, reported in one line (with ValueError, OSError
and MemoryError), by module: each is looked up only where its module was imported, since only
code of that module raises it, so a command imports nothing for the errors it cannot meet."""


def _user_error(exc: BaseException) -> bool:
    """Whether exc is reported in one line; a broken pipe is not, main() decides what it means."""
    errors = [getattr(sys.modules[m], name) for m, name in USER_ERRORS.items() if m in sys.modules]
    return isinstance(exc, (ValueError, OSError, MemoryError, *errors)) and not isinstance(exc, BrokenPipeError)


def _main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    command = next((a for a in argv if not a.startswith("-")), None)
    p = parser(command)
    args = p.parse_args(argv)
    try:
        if hasattr(args, "subdivide"):  # the commands that render a scene
            _check_reshape(args)
        return args.run(args)
    except Exception as exc:
        if not _user_error(exc):
            raise
        message = str(exc) or ("out of memory" if isinstance(exc, MemoryError) else type(exc).__name__)
        if isinstance(exc, OSError) and exc.strerror and exc.filename:  # e.g. a full disk while writing
            message = f"{exc.filename}: {exc.strerror}"
        print(f"shaderlab: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(run())
