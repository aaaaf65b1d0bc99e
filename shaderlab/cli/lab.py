"""`shaderlab lab`: the shader lab's commands.

    shaderlab lab list                                   the exercises
    shaderlab lab start NAME [DIR]                       copy an exercise's starter and instructions
    shaderlab lab check NAME FILE.glsl [--json OUT] [--html DIR] [--hidden SEED] [--scenes PATH ...]
    shaderlab lab grade NAME SUBMISSIONS -o OUT [--hidden SEED] [--scenes PATH ...]    (staff)
    shaderlab lab selftest [NAME ...] --solutions DIR [--hidden SEED]                  (staff)
    shaderlab lab autograder NAME -o DIR [--hidden SEED]   the zip a course uploads to Gradescope (staff)
    shaderlab lab serve [NAME] [FILE] [--port N]         the studio: the lab live in the browser

`check` grades in a child process with a wall-clock and a memory limit (--timeout,
--memory; lab/sandbox.py) and writes --json whatever happens. It exits 0 at 100 points, 1
below (a compile error, a timeout or a crash included), 2 when the file cannot be graded
(missing, a link, not text, an include outside the exercise's; an unknown exercise) and 3
when the GL driver cannot draw the exercise even with shaderlab's own program.
"""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

from shaderlab.cli import course

EXIT_FULL, EXIT_PARTIAL, EXIT_USAGE, EXIT_DRIVER = 0, 1, 2, 3


def add_parser(sub, full: bool = True):
    """Add `lab` and its subcommands to the shaderlab command's subparsers. full=False: its
    name and help only, for another command's call, which need not import the lab."""
    lab = sub.add_parser(
        "lab",
        help="shader-lab exercises: start one, check your GLSL against the reference",
        description="Shader-lab exercises: start one, check your GLSL against the reference.",
    )
    lab.set_defaults(run=run)
    if not full:
        return
    from shaderlab.gl.context import BACKENDS
    from shaderlab.lab.feedback import HIDDEN_VISIBILITY, VISIBILITIES
    from shaderlab.lab.model import EXERCISES
    from shaderlab.lab.sandbox import MEMORY_MB, SECONDS

    commands = lab.add_subparsers(dest="lab_command", required=True)
    names = EXERCISES.names() + course.names()  # the course's Python exercises: cli/course.py

    def hidden(q):
        q.add_argument(
            "--hidden",
            type=int,
            default=None,
            metavar="SEED",
            help="staff: add the exercise's hidden scenes, drawn with this seed",
        )
        q.add_argument(
            "--scenes",
            action="append",
            default=[],
            metavar="PATH",
            help="staff: add hidden scenes from a .toml scene file or a folder of them (repeatable)",
        )
        q.add_argument("--gl-backend", choices=BACKENDS.names(), default=None, help="headless GL backend")
        q.add_argument(
            "--timeout",
            type=float,
            default=SECONDS,
            metavar="S",
            help="seconds a check may take before its process is stopped (default %(default)g)",
        )
        q.add_argument(
            "--memory",
            type=int,
            default=MEMORY_MB,
            metavar="MB",
            help="address-space limit of the grading process in MiB, 0 for none (default %(default)s)",
        )

    q = commands.add_parser("list", help="the exercises")
    q.set_defaults(lab_run=cmd_list)

    q = commands.add_parser("start", help="copy an exercise's starter GLSL and instructions into a folder")
    q.add_argument("name", choices=names, metavar="NAME", help=f"the exercise: {', '.join(names)}")
    q.add_argument("directory", nargs="?", default=None, help="where to put them (default: ./NAME)")
    q.add_argument("--force", action="store_true", help="overwrite files that are already there")
    q.set_defaults(lab_run=cmd_start)

    q = commands.add_parser("check", help="grade a GLSL file, stage by stage, against the reference")
    q.add_argument("name", choices=names, metavar="NAME", help=f"the exercise: {', '.join(names)}")
    q.add_argument(
        "file",
        help="your GLSL file, or a folder holding one (or NAME.glsl among several): Gradescope's submission folder",
    )
    q.add_argument("--json", default=None, metavar="OUT", help="write Gradescope's results.json here")
    q.add_argument("--html", default=None, metavar="DIR", help="write the report with pictures into DIR/index.html")
    q.add_argument(
        "--hidden-visibility",
        choices=VISIBILITIES,
        default=HIDDEN_VISIBILITY,
        help="Gradescope visibility of the hidden scenes' tests (default %(default)s)",
    )
    q.add_argument("--quiet", action="store_true", help="print nothing but errors")
    hidden(q)
    q.set_defaults(lab_run=cmd_check)

    q = commands.add_parser("grade", help="staff: grade a folder of submissions, one result each and a summary")
    q.add_argument("name", choices=names, metavar="NAME", help=f"the exercise: {', '.join(names)}")
    q.add_argument("submissions", help="a folder of STUDENT.glsl files, or of STUDENT/ folders with one .glsl each")
    q.add_argument("-o", "--output", required=True, help="folder for STUDENT/results.json, feedback and summary.csv")
    hidden(q)
    q.set_defaults(lab_run=cmd_grade)

    q = commands.add_parser("autograder", help="staff: write the Gradescope autograder zip of an exercise")
    q.add_argument("name", choices=names, metavar="NAME", help=f"the exercise: {', '.join(names)}")
    q.add_argument("-o", "--output", required=True, metavar="DIR", help="folder for NAME-autograder.zip")
    q.add_argument(
        "--hidden", type=int, default=None, metavar="SEED", help="grade on the hidden scenes drawn with this seed too"
    )
    q.add_argument(
        "--requirement",
        default=None,
        help="what setup.sh installs with pip (default: shaderlab==this version; a wheel's URL for a fork)",
    )
    q.set_defaults(lab_run=cmd_autograder)

    q = commands.add_parser("selftest", help="staff: check the lab on this driver against a folder of solutions")
    q.add_argument("names", nargs="*", metavar="NAME", help="exercises (default: all)")
    q.add_argument(
        "--solutions",
        required=True,
        metavar="DIR",
        help="NAME.glsl solutions and mistakes.toml (the project's: tests/lab/solutions)",
    )
    hidden(q)
    q.set_defaults(lab_run=cmd_selftest, hidden=0)

    add_serve(commands, names, BACKENDS.names())
    return lab


def run(args) -> int:
    from shaderlab.lab.grading import DriverProblem, LabError

    try:
        return args.lab_run(args)
    except DriverProblem as exc:
        print(f"shaderlab lab: {exc}", file=sys.stderr)
        return EXIT_DRIVER
    except BrokenPipeError:
        raise  # the reader of stdout went away: main() ends quietly
    except (LabError, OSError) as exc:
        print(f"shaderlab lab: error: {exc}", file=sys.stderr)
        return EXIT_USAGE


def cmd_list(args) -> int:
    from shaderlab.lab.model import EXERCISES

    width = max(len(n) for n in EXERCISES)
    for ex in EXERCISES.values():
        print(f"{ex.name.ljust(width)}  {ex.title}\n{' ' * width}  {ex.summary}; replaces: {', '.join(ex.programs)}")
    print("\n" + "\n".join(course.list_lines()))
    print(
        "\nStart one with `shaderlab lab start NAME`, check it with `shaderlab lab check NAME FILE.glsl` (or FILE.py)."
    )
    return 0


def cmd_start(args) -> int:
    if course.is_course(args.name):
        return course.start(args)
    from shaderlab.lab.grading import LabError
    from shaderlab.lab.model import EXERCISES

    ex = EXERCISES[args.name]
    target = Path(args.directory or ex.name)
    files = {ex.starter: target / ex.starter.name, ex.instructions: target / "README.md"}
    missing = [str(f) for f in files if not f.is_file()]
    if missing:
        raise LabError(f"the installed exercise is incomplete: {', '.join(missing)} missing; reinstall shaderlab")
    existing = [str(t) for t in files.values() if t.exists()]
    if existing and not args.force:
        raise LabError(
            f"{', '.join(existing)} already exist{'s' if len(existing) == 1 else ''}; "
            f"choose another folder, or --force to overwrite"
        )
    target.mkdir(parents=True, exist_ok=True)
    for source, destination in files.items():
        shutil.copyfile(source, destination)
    print(
        f"{ex.title}: wrote {files[ex.starter]} and {files[ex.instructions]}.\n"
        f"Read the instructions, fill in the TODOs, then run:\n"
        f"  shaderlab lab check {ex.name} {files[ex.starter]}"
    )
    return 0


def _limits(args):
    from shaderlab.lab.sandbox import Limits

    return Limits(seconds=args.timeout, memory_mb=args.memory)


def cmd_check(args) -> int:
    if course.is_course(args.name):
        return course.check(args)
    from shaderlab.lab.model import EXERCISES
    from shaderlab.lab.sandbox import DRIVER, REFUSED, Worker
    from shaderlab.lab.staff import submissions

    ex = EXERCISES[args.name]
    path = Path(args.file)
    if path.is_dir() and not path.is_symlink():  # Gradescope's /autograder/submission
        found = submissions(path)
        path = found[0][1] if len(found) == 1 and len(found[0]) == 2 else path / f"{ex.name}.glsl"
    with Worker(ex, _limits(args), args.hidden, args.scenes, args.gl_backend) as worker:
        outcome = worker.check(path, args.json, args.html, args.hidden_visibility)
    if outcome.status in (REFUSED, DRIVER):
        print(f"shaderlab lab: {outcome.text}", file=sys.stderr)
        return EXIT_USAGE if outcome.status == REFUSED else EXIT_DRIVER
    if not args.quiet:
        print(outcome.text)
        if args.html:
            print(f"\nPictures: {Path(args.html) / 'index.html'}")
        elif outcome.graded and 0 < outcome.score < 100:
            print("\nFor pictures of each failing stage (yours, the reference's, the difference): add --html DIR")
    return EXIT_FULL if outcome.score == 100 else EXIT_PARTIAL


def cmd_grade(args) -> int:
    if course.is_course(args.name):
        return course.grade(args)
    from shaderlab.lab.model import EXERCISES
    from shaderlab.lab.staff import grade_folder

    rows = grade_folder(
        EXERCISES[args.name],
        args.submissions,
        args.output,
        args.hidden,
        args.scenes,
        limits=_limits(args),
        backend=args.gl_backend,
    )
    print(f"{len(rows)} submissions; summary: {Path(args.output) / 'summary.csv'}")
    return 0


def cmd_autograder(args) -> int:
    from shaderlab.lab.autograder import pinned_version, write_zip
    from shaderlab.lab.model import EXERCISES

    path = write_zip(EXERCISES[args.name], args.output, args.hidden, args.requirement)
    print(
        f"{path}: setup.sh installs {args.requirement or f'shaderlab=={pinned_version()}'}; run_autograder grades "
        f"/autograder/submission{f' with hidden seed {args.hidden}' if args.hidden is not None else ''}. "
        f"Upload it as the assignment's autograder (Ubuntu base image)."
    )
    return 0


def cmd_selftest(args) -> int:
    from shaderlab.lab.model import EXERCISES
    from shaderlab.lab.staff import selftest

    ok = True
    for name in args.names or EXERCISES.names():
        result = selftest(
            EXERCISES[name], args.solutions, seed=args.hidden, backend=args.gl_backend, scene_files=args.scenes
        )
        print(result.report())
        ok &= result.ok
    return 0 if ok else 1


# --- `lab serve`: the studio (shaderlab/lab/studio) ------------------------------------------------


def add_serve(commands, names, backends):
    q = commands.add_parser(
        "serve",
        help="the studio: your file graded live in the browser, with pictures, a pixel inspector and orbiting",
        description="Serve the studio on 127.0.0.1: every save of FILE is graded as `lab check` does, and the "
        "page shows the score, the hints and, per scene, your image, the reference and the difference.",
    )
    q.add_argument("name", nargs="?", default=None, metavar="NAME", help=f"the exercise: {', '.join(names)}")
    q.add_argument("file", nargs="?", default=None, help="your file (default: NAME/NAME.glsl, as `lab start` made it)")
    q.add_argument("--port", type=int, default=None, help="port on 127.0.0.1 (default: the last one, or any free one)")
    q.add_argument("--timeout", type=float, default=None, metavar="S", help="seconds one check may take")
    q.add_argument(
        "--memory",
        type=int,
        default=None,
        metavar="MB",
        help="address-space limit of the grading process in MiB, 0 for none (default: lab check's)",
    )
    q.add_argument("--gl-backend", choices=backends, default=None, help="headless GL backend")
    q.set_defaults(lab_run=cmd_serve)


def serve_target(name, file) -> tuple:
    """(exercise, file) from `lab serve`'s arguments: NAME FILE; FILE alone (NAME from its
    name); NAME alone (NAME/NAME.glsl or NAME/NAME.py, as `lab start` made it, or the file here).
    A GLSL exercise or a Python one of the course."""
    from shaderlab.lab.course import COURSE
    from shaderlab.lab.grading import LabError
    from shaderlab.lab.model import EXERCISES

    known = EXERCISES.names() + COURSE.names()
    if name is not None and file is None and name not in known and Path(name).is_file():
        name, file = None, name
    if name is None:
        if file is None:
            raise LabError(f"name the exercise ({', '.join(known)}) or your file")
        name = Path(file).stem
        if name not in known:
            raise LabError(f"{file}: which exercise is it? Give its name first: shaderlab lab serve NAME {file}")
    if name not in known:
        raise LabError(f"no exercise {name!r}; known: {', '.join(known)}")
    ex = EXERCISES[name] if name in EXERCISES else COURSE[name]  # the two labs' names are apart
    if file is None:
        mine = f"{name}{ex.starter.suffix}"  # what `lab start` writes: NAME/NAME.glsl or NAME/NAME.py
        found = [p for p in (Path(name) / mine, Path(mine)) if p.is_file()]
        if not found:
            raise LabError(f"no {name}/{mine} here; make it with `shaderlab lab start {name}`, or name your file")
        file = found[0]
    if not Path(file).is_file():
        raise LabError(f"{file}: no such file (the file to grade)")
    return ex, Path(file)


def cmd_serve(args) -> int:
    from shaderlab.extras import MissingExtra
    from shaderlab.lab.grading import LabError
    from shaderlab.lab.studio import serve

    exercise, file = serve_target(args.name, args.file)
    if args.memory is not None and args.memory < 0:
        raise LabError(f"--memory must be a number of MiB >= 0 (0: none), got {args.memory}")
    try:
        return serve(
            exercise, file, port=args.port, backend=args.gl_backend, seconds=args.timeout, memory_mb=args.memory
        )
    except MissingExtra as exc:
        print(f"shaderlab lab serve: {exc}", file=sys.stderr)
        return EXIT_USAGE
