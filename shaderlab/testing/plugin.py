"""shaderlab's pytest plugin: image-diff tests for CI (enabled by installing shaderlab,
through the `pytest11` entry point; `-p no:shaderlab` turns it off).

Fixtures:

    image_baseline(image, name=None, *, key=None, **tolerance)
        compare an (H, W, 3|4) uint8 array, a Frame or a PIL image with its stored PNG
        baselines for this environment key (several may be accepted); tolerances as in
        shaderlab.testing.imagediff (max_diff, fuzzy, ssim, flip), every tier alpha too.
    assert_matches_reference(scene, options=None, *, programs=None, name=None,
                             depth_tolerance=None, color_tolerance=None,
                             bias_tolerance=None, profile=None)
        render on the GPU and on the reference and compare stage by stage (coverage and
        ids, depth, colour, bias) with the policy's bounds (comparison.policy_bounds, as
        `shaderlab compare`); no stored image: the reference is the oracle and its
        ambiguity mask replaces a global tolerance. programs={...} renders with the
        user's own GLSL (gl.Renderer(programs=...)), relative paths from the test's file.
    shaderlab_renderer
        the session's gl.Renderer (--shaderlab-backend, else $SHADERLAB_BACKEND).

An image_baseline tolerance is taken whole from ONE place, the nearest that states one:
the call's arguments, else the nearest @pytest.mark.shaderlab_tolerance(...) (test, class,
then module), else pyproject.toml's [tool.shaderlab.tolerance], else exact. Tolerances
replace, they never merge: image_baseline(img, max_diff=0) is exact whatever the project
allows, and fields the chosen one leaves out are the defaults (exact, no SSIM, no FLIP).
The failure message says where the tolerance in force came from.
assert_frames_match() is the same comparison as assert_matches_reference for frames
rendered elsewhere, callable from any helper while a test runs.
"""

from __future__ import annotations

import os
import shlex
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, NoReturn

import pytest

from shaderlab.testing import baselines as bl
from shaderlab.testing.imagediff import TOLERANCE_FIELDS, Tolerance

if TYPE_CHECKING:
    import numpy as np

    from shaderlab.testing.imagediff import ImageDiff

CONFIG_KEYS = ("baselines", "key", "report", "report_passing", "tolerance")
KEY_ENVIRONMENT = ("GALLIUM_DRIVER", "LIBGL_ALWAYS_SOFTWARE", "MESA_LOADER_DRIVER_OVERRIDE", "SHADERLAB_BACKEND")
"""Environment variables that change which driver renders: repeated in update commands."""

MARKER = "shaderlab_tolerance"


# --- Settings ---------------------------------------------------------------------------------


@dataclass
class Settings:
    """The plugin's configuration, from [tool.shaderlab] in pyproject.toml and the
    command line (which wins)."""

    rootdir: Path
    layout: bl.Layout
    key_fields: tuple = bl.KEY_FIELDS
    tolerance: Tolerance = Tolerance()
    tolerance_source: str = "the default: exact"
    report: Path | None = None
    report_passing: bool = False
    update: bool = False
    add: bool = False
    warn_unused: bool = False
    backend: str | None = None
    command_options: tuple = ()  # options repeated in the update commands we print
    source: str = "defaults"


def _pyproject(config) -> Path | None:
    if config.inipath is not None and config.inipath.name == "pyproject.toml":
        return config.inipath
    candidate = config.rootpath / "pyproject.toml"
    return candidate if candidate.is_file() else None


def _read_table(path: Path) -> dict:
    import tomllib

    try:
        with open(path, "rb") as f:
            return tomllib.load(f).get("tool", {}).get("shaderlab", {})
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise pytest.UsageError(f"{path}: cannot read [tool.shaderlab]: {exc}") from None


def load_settings(config) -> Settings:
    rootdir = Path(config.rootpath)
    table, where, base = {}, "defaults", rootdir
    path = _pyproject(config)
    if path is not None:
        table, base = _read_table(path), path.parent
        where = f"{path} [tool.shaderlab]" if table else "defaults"
    unknown = sorted(set(table) - set(CONFIG_KEYS))
    if unknown:
        raise pytest.UsageError(
            f"{where}: unknown key {', '.join(map(repr, unknown))}; the keys are {', '.join(CONFIG_KEYS)}"
        )
    if not isinstance(table.get("tolerance", {}), dict):
        raise pytest.UsageError(
            f"{where}: tolerance must be a table ([tool.shaderlab.tolerance]) of {', '.join(TOLERANCE_FIELDS)}"
        )
    try:
        tolerance = Tolerance().updated(dict(table.get("tolerance", {})), f"{path} [tool.shaderlab.tolerance]")
        key_fields = bl.check_key_fields(table.get("key", bl.KEY_FIELDS), where)
    except (ValueError, TypeError) as exc:
        raise pytest.UsageError(str(exc)) from None
    for name in ("baselines", "report"):
        if name in table and not isinstance(table[name], str):
            raise pytest.UsageError(f"{where}: {name} must be a path (a string), got {table[name]!r}")
    if not isinstance(table.get("report_passing", False), bool):
        raise pytest.UsageError(f"{where}: report_passing must be true or false")

    invoked = Path(config.invocation_params.dir)
    option = config.getoption
    command_options = []
    root = None
    if option("shaderlab_baselines"):
        root = (invoked / option("shaderlab_baselines")).resolve()
        command_options += ["--shaderlab-baselines", option("shaderlab_baselines")]
    elif "baselines" in table:
        root = (base / table["baselines"]).resolve()
    report = None
    if option("shaderlab_report"):
        report = (invoked / option("shaderlab_report")).resolve()
    elif "report" in table:
        report = (base / table["report"]).resolve()
    backend = option("shaderlab_backend") or os.environ.get("SHADERLAB_BACKEND") or None
    if option("shaderlab_backend"):
        command_options += ["--shaderlab-backend", option("shaderlab_backend")]
    if option("shaderlab_update") and option("shaderlab_add_baseline"):
        raise pytest.UsageError(
            "--shaderlab-update replaces a test's baselines, --shaderlab-add-baseline adds one beside them: choose one"
        )
    return Settings(
        rootdir=rootdir,
        layout=bl.Layout(rootdir=rootdir, root=root),
        key_fields=key_fields,
        tolerance=tolerance,
        tolerance_source=f"{path} [tool.shaderlab.tolerance]" if "tolerance" in table else Settings.tolerance_source,
        report=report,
        report_passing=bool(option("shaderlab_report_passing") or table.get("report_passing", False)),
        update=bool(option("shaderlab_update")),
        add=bool(option("shaderlab_add_baseline")),
        warn_unused=bool(option("shaderlab_warn_unused")),
        backend=backend,
        command_options=tuple(command_options),
        source=where,
    )


# --- Session state ----------------------------------------------------------------------------


@dataclass
class State:
    settings: Settings
    worker: bool
    _key: bl.EnvironmentKey | Exception | None = None  # made on first use, or the error that prevented one
    renderers: dict = field(default_factory=dict)
    current: object = None  # the item running now (for assert_frames_match)
    records: list = field(default_factory=list)  # the controller's: every comparison's record
    unused: list = field(default_factory=list)
    report_paths: dict = field(default_factory=dict)

    def key(self) -> bl.EnvironmentKey:
        """The environment key of the GL driver the session renders with (made once)."""
        if self._key is None:
            try:
                from shaderlab.gl.context import create_context

                ctx, info = create_context(self.settings.backend)
                ctx.release()
                self._key = bl.EnvironmentKey.of(info, self.settings.key_fields)
            except Exception as exc:  # no driver at all: say why wherever a key is needed
                self._key = exc
        if isinstance(self._key, Exception):
            raise RuntimeError(
                f"shaderlab: no environment key, because no GL context could be made "
                f"({type(self._key).__name__}: {self._key}); image_baseline(..., key='name') "
                f"stores baselines that do not depend on the driver"
            ) from None
        return self._key

    def renderer(self, programs: dict | None = None):
        """One gl.Renderer per set of replaced programs, kept for the session."""
        from shaderlab.gl.render import Renderer

        signature = tuple(sorted((k, str(v)) for k, v in (programs or {}).items()))
        if signature not in self.renderers:
            self.renderers[signature] = Renderer(backend=self.settings.backend, programs=programs)
        return self.renderers[signature]


STATE = pytest.StashKey[State]()
RECORDS = pytest.StashKey[list]()  # an item's comparisons, until its reports carry them
NAMES = pytest.StashKey[set]()  # names an item has used


def _state(config) -> State:
    return config.stash[STATE]


# --- Hooks: options, configuration, header ----------------------------------------------------


def pytest_addoption(parser):
    group = parser.getgroup("shaderlab", "shaderlab image comparisons (baselines and the reference oracle)")
    group.addoption(
        "--shaderlab-baselines",
        metavar="DIR",
        help="where baselines live (default: [tool.shaderlab] baselines, else 'baselines' beside each test module)",
    )
    group.addoption(
        "--shaderlab-update",
        action="store_true",
        help="write the baselines that the selected tests miss or no longer match (replacing "
        "that image's baselines for this environment key); matching ones are left alone",
    )
    group.addoption(
        "--shaderlab-add-baseline",
        action="store_true",
        help="where an image matches none of its baselines, keep them and add it as another "
        "accepted one (name@2.png, ...)",
    )
    group.addoption(
        "--shaderlab-warn-unused",
        action="store_true",
        help="list the baselines of this environment key that no test used",
    )
    group.addoption(
        "--shaderlab-report",
        metavar="DIR",
        help="write DIR/index.html (self-contained), DIR/summary.json and DIR/failed-images.txt",
    )
    group.addoption(
        "--shaderlab-report-passing",
        action="store_true",
        help="include the images of passing comparisons in the report",
    )
    group.addoption(
        "--shaderlab-backend",
        metavar="NAME",
        help="GL backend for the fixtures: egl, native or osmesa (default: $SHADERLAB_BACKEND, "
        "else the first that works)",
    )


def pytest_configure(config):
    config.addinivalue_line(
        "markers",
        f"{MARKER}(max_diff=0, fuzzy=(), ssim=None, flip=None): the tolerance of this module's, "
        f"class's or test's image_baseline comparisons, replacing the project's whole (shaderlab)",
    )
    state = State(settings=load_settings(config), worker=hasattr(config, "workerinput"))
    config.stash[STATE] = state
    if not state.worker:
        config.pluginmanager.register(Controller(config, state), "shaderlab-controller")
    _ACTIVE.append(config)


def pytest_unconfigure(config):
    if config in _ACTIVE:
        _ACTIVE.remove(config)


_ACTIVE: list = []
"""The configs of the pytest sessions running in this process, innermost last (for
assert_frames_match, which gets no fixture)."""


def pytest_report_header(config):
    state = _state(config)
    s = state.settings
    where = s.layout.root or "'baselines' beside each test module"
    lines = [f"shaderlab: baselines in {where} (settings: {s.source})"]
    try:
        key = state.key()
        lines.insert(0, f"shaderlab: environment key {key.slug} ({key.describe()})")
    except RuntimeError as exc:
        lines.insert(0, str(exc))
    if s.report:
        lines.append(f"shaderlab: report in {s.report}")
    return lines


# --- Hooks: tracking items, carrying records to the controller --------------------------------


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item, nextitem):
    state = _state(item.config)
    state.current = item
    try:
        yield
    finally:
        state.current = None


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    outcome = yield
    records = item.stash.get(RECORDS, [])
    if records:  # carried to the controller on the report: pytest-xdist serialises a report's extras
        outcome.get_result().shaderlab_records = list(records)
        records.clear()


def pytest_runtest_teardown(item):
    marked = any(True for _ in item.iter_markers(MARKER))
    if marked and not any(kind == "baseline" for kind, _ in item.stash.get(NAMES, set())):
        item.warn(
            pytest.PytestWarning(
                f"@pytest.mark.{MARKER} has no effect here: the test made no image_baseline comparison"
            )
        )


class Controller:
    """What the process that reports (the only one, or pytest-xdist's controller) keeps:
    every comparison's record, each test's outcome and the collected node ids; at the
    end it writes the report and lists unused baselines."""

    def __init__(self, config, state: State):
        self.config, self.state = config, state
        self.collected: list = []
        self.outcomes: dict = {}
        self.failed: dict = {}  # node id -> True, in the order pytest reported them failed
        self.report_error: str | None = None

    def pytest_runtest_logreport(self, report):
        self.state.records.extend(getattr(report, "shaderlab_records", ()))
        self.outcomes[report.nodeid] = self.outcomes.get(report.nodeid, True) and report.passed
        if report.failed:
            self.failed[report.nodeid] = True

    def pytest_collection_finish(self, session):
        self.collected = [item.nodeid for item in session.items]

    @pytest.hookimpl(optionalhook=True)
    def pytest_xdist_node_collection_finished(self, node, ids):
        self.collected = self.collected or list(ids)

    def pytest_sessionstart(self, session):
        if self.state.settings.report:
            from shaderlab.testing import report

            try:
                report.prepare(self.state.settings.report)
            except OSError as exc:
                raise pytest.UsageError(f"--shaderlab-report: {exc}") from None

    def pytest_sessionfinish(self, session):
        s = self.state.settings
        if s.warn_unused:
            self.state.unused = self.unused()
        if s.report:
            from shaderlab.testing import report

            try:
                self.state.report_paths = report.write(
                    s.report,
                    self.state.records,
                    _environment(self.state),
                    unused=self.state.unused,
                    cwd=Path(self.config.invocation_params.dir),
                    failed_tests=list(self.failed),
                )
            except OSError as exc:  # a full disk, a read-only folder: the run fails, saying why
                self.report_error = f"could not write the report into {s.report}: {exc}"
                if session.exitstatus == 0:
                    session.exitstatus = pytest.ExitCode.TESTS_FAILED

    def pytest_terminal_summary(self, terminalreporter):
        state, tr, config = self.state, terminalreporter, self.config
        records = state.records
        if not records and not state.settings.warn_unused and not state.report_paths and not self.report_error:
            return
        tr.section("shaderlab")
        if self.report_error:
            tr.write_line(f"ERROR: {self.report_error}", red=True)
        if records:
            counts = {
                s: sum(r["status"] == s for r in records) for s in ("passed", "failed", "error", "missing", "written")
            }
            keys = sorted({r["key"] for r in records})
            tr.write_line(
                f"{len(records)} image comparisons: "
                + ", ".join(f"{n} {s}" for s, n in counts.items() if n)
                + f"; environment key {', '.join(keys)}"
            )
        for r in records:
            for path in r.get("written", ()):
                tr.write_line(f"wrote {_shown(path, config)}")
            for path in r.get("removed", ()):
                tr.write_line(f"removed {_shown(path, config)} (replaced by the one written)")
        if state.settings.warn_unused:
            if state.unused:
                tr.write_line(
                    f"{len(state.unused)} unused baselines (no test of this run used them; "
                    f"other environment keys are not judged):",
                    yellow=True,
                )
                for path in state.unused:
                    tr.write_line(f"  {_shown(path, config)}", yellow=True)
            else:
                tr.write_line("no unused baselines for this environment key")
        if state.report_paths:
            tr.write_line(f"report: {state.report_paths['html']} (summary.json, failed-images.txt beside it)")

    def unused(self) -> list:
        """The baselines of this run's environment keys that no test used (baselines.unused)."""
        state, config = self.state, self.config
        s = state.settings
        keys = {r["key"] for r in state.records if r["kind"] == "baseline"}
        try:
            keys.add(state.key().slug)
        except RuntimeError:
            pass
        invoked = Path(config.invocation_params.dir)
        partial = {(invoked / a.split("::")[0]).resolve() for a in config.args if "::" in a}
        deselecting = any(config.getoption(name, None) for name in ("keyword", "markexpr", "deselect", "lf"))
        modules, tests = {}, {}
        for nodeid in self.collected:
            module_part, _, test = nodeid.partition("::")
            module = (s.rootdir / module_part).resolve()
            modules[module] = not deselecting and module not in partial
            for key in keys:
                tests[s.layout.test_dir(module, test, key)] = self.outcomes.get(nodeid, False)
        used = {p for r in state.records for p in r.get("baselines", []) + r.get("written", [])}
        return sorted(p for key in sorted(keys) for p in bl.unused(s.layout, key, modules, tests, used))


def pytest_sessionfinish(session):
    state = _state(session.config)
    for renderer in state.renderers.values():
        renderer.release()
    state.renderers.clear()


def _environment(state: State) -> dict:
    try:
        key = state.key()
        return {**key.as_dict(), "description": key.describe()}
    except RuntimeError as exc:
        return {"slug": "none", "description": str(exc)}


# --- Commands ---------------------------------------------------------------------------------


def _command(item, flag: str) -> str:
    """The exact command that reruns `item` with `flag`, from where pytest was invoked,
    with the environment variables that choose the driver."""
    s = _state(item.config).settings
    invoked = Path(item.config.invocation_params.dir)
    target = item.nodeid
    if s.rootdir.resolve() != invoked.resolve():
        path, _, rest = target.partition("::")
        target = os.path.relpath(s.rootdir / path, invoked) + ("::" + rest if rest else "")
    env = [f"{name}={shlex.quote(os.environ[name])}" for name in KEY_ENVIRONMENT if os.environ.get(name)]
    words = ["python", "-m", "pytest", flag, *s.command_options, target]
    return " ".join(env + [shlex.quote(w) for w in words])


# --- Recording --------------------------------------------------------------------------------


def _unique_name(item, name: str, kind: str) -> str:
    names = item.stash.setdefault(NAMES, set())
    if (kind, name) in names:
        if kind == "baseline":
            raise ValueError(
                f"image_baseline: the name {name!r} is already used in this test; give each comparison its own name="
            )
        n = 2
        while (kind, f"{name}-{n}") in names:
            n += 1
        name = f"{name}-{n}"
    names.add((kind, name))
    return name


def _images_dir(item) -> Path:
    """The report's images folder, else a results folder in pytest's temporary directory
    (which pytest rotates), else one in the system's."""
    s = _state(item.config).settings
    if s.report:
        return s.report / "images"
    factory = getattr(item.config, "_tmp_path_factory", None)
    if factory is not None:
        return Path(factory.getbasetemp()) / "shaderlab"
    import tempfile

    return Path(tempfile.gettempdir()) / f"shaderlab-results-{os.getpid()}"


def _record(item, record: dict, images: dict, keep_images: bool) -> dict:
    from shaderlab.testing import report

    __tracebackhide__ = True
    s = _state(item.config).settings
    record["images"] = {}
    if keep_images or s.report_passing:
        try:
            record["images"] = report.write_images(_images_dir(item), item.nodeid, record["name"], images)
        except OSError as exc:
            _io_failure(item, record, f"cannot write its images into {_shown(_images_dir(item), item.config)}", exc)
    item.stash.setdefault(RECORDS, []).append(record)
    return record


@contextmanager
def _counted(item, kind: str, name: str | None):
    """Count a comparison that raises (the caller's mistake, a missing driver) in the
    report as an error, so the report's failures are pytest's."""
    try:
        yield
    except Exception as exc:
        _error_record(item, kind, name, f"{type(exc).__name__}: {exc}")
        raise


def _error_record(item, kind: str, name: str | None, summary: str) -> None:
    """Record a comparison that could not be made, with why."""
    item.stash.setdefault(RECORDS, []).append(
        {
            "nodeid": item.nodeid,
            "name": name or kind,
            "kind": kind,
            "key": "none",
            "key_description": "the comparison did not run",
            "tolerance": "",
            "status": "error",
            "summary": summary,
            "metrics": {},
            "images": {},
            "baselines": [],
            "written": [],
            "removed": [],
            "update_command": None,
            "add_command": None,
        }
    )


def _fail(message: str) -> NoReturn:
    __tracebackhide__ = True
    pytest.fail(message, pytrace=False)


# --- image_baseline ---------------------------------------------------------------------------


def _tolerance(item, project: Tolerance, source: str, arguments: dict) -> tuple:
    """(Tolerance, where it came from) for an image_baseline call: the nearest source that
    states one replaces all the others, fields it leaves out taking the defaults (exact,
    no SSIM or FLIP): the call's arguments, else the nearest @pytest.mark.shaderlab_tolerance
    (test, class, module), else the project's [tool.shaderlab.tolerance]. Nothing merges,
    so a strict call is never loosened by the project, and each error names one source."""
    if arguments:
        where = f"image_baseline(...) in {item.nodeid}"
        return Tolerance().updated(arguments, where), where
    mark = item.get_closest_marker(MARKER)
    if mark is None:
        return project, source
    where = f"@pytest.mark.{MARKER} on {item.nodeid}"
    if mark.args:
        raise ValueError(f"{where}: give the tolerances by name ({', '.join(TOLERANCE_FIELDS)})")
    return Tolerance().updated(dict(mark.kwargs), where), where


def check_baseline(item, image, name: str | None = None, *, key=None, **tolerance):
    """image_baseline's comparison for `item` (see the fixture)."""
    __tracebackhide__ = True
    from shaderlab.io.images import MAX_IMAGE_PIXELS
    from shaderlab.testing.imagediff import as_image, compare_images, read_png

    state = _state(item.config)
    s = state.settings
    try:  # the user's mistakes, raised from here so that the traceback ends at their call
        obtained = as_image(image, "image_baseline")
        name = _unique_name(item, bl.safe_name(name) if name else "image", "baseline")
        merged, tolerance_source = _tolerance(item, s.tolerance, s.tolerance_source, tolerance)
    except (TypeError, ValueError) as exc:
        raise type(exc)(str(exc)) from None
    if key is None:
        env: bl.EnvironmentKey | str
        try:
            env = state.key()
        except RuntimeError as exc:
            env = str(exc)  # failed outside the except block: the report shows no chained traceback
        if isinstance(env, str):
            _error_record(item, "baseline", name, env)
            _fail(env)
        key_slug, key_text = env.slug, env.describe()
    else:
        key_slug, key_text = bl.safe_name(str(key)), f"given by the test: key={key!r}"
    test_dir = s.layout.test_dir(Path(item.path), item.nodeid.partition("::")[2], key_slug)
    existing = bl.accepted(test_dir, name)
    record = {
        "nodeid": item.nodeid,
        "name": name,
        "kind": "baseline",
        "key": key_slug,
        "key_description": key_text,
        "tolerance": f"{merged.describe()} (from {tolerance_source})",
        "baselines": [str(p) for p in existing],
        "written": [],
        "removed": [],
        "metrics": {},
        "update_command": _command(item, "--shaderlab-update"),
        "add_command": _command(item, "--shaderlab-add-baseline"),
    }
    where = f"{item.nodeid} · {name}\n  environment key: {key_slug} ({key_text})"

    if not existing:
        target = test_dir / f"{name}.png"
        if s.update or s.add:
            _write_baseline(item, record, target, obtained)
            record.update(
                status="written", written=[str(target)], summary=f"new baseline {_shown(target, item.config)}"
            )
            _record(item, record, {"obtained": obtained}, keep_images=False)
            return None
        record.update(
            status="missing",
            summary=f"no baseline for this environment key: {_shown(target, item.config)} does not exist",
        )
        record["add_command"] = None
        _record(item, record, {"obtained": obtained}, keep_images=True)
        _fail(
            f"shaderlab: no baseline for {where}\n  expected at: {_shown(target, item.config)}\n"
            f"  create it with: {record['update_command']}{_image_lines(item, record)}"
        )

    diffs, unreadable = [], []
    for path in existing:
        try:
            # a baseline larger than the image cannot match it: its header is enough to say so
            expected = read_png(path, max_pixels=max(obtained.shape[0] * obtained.shape[1], MAX_IMAGE_PIXELS))
        except ValueError as exc:
            unreadable.append(str(exc))
            continue
        try:
            diff = compare_images(obtained, expected, merged)
        except (ValueError, ImportError) as exc:  # e.g. ssim= on an image under 7×7 pixels
            raise type(exc)(f"image_baseline in {item.nodeid}: {exc}") from None
        diffs.append((diff, path, expected))
        if diff.passed:
            break
    if unreadable and not s.update:
        record.update(status="failed", summary="\n".join(unreadable))
        _record(item, record, {"obtained": obtained}, keep_images=True)
        _fail(
            f"shaderlab: unreadable baseline for {where}\n  "
            + "\n  ".join(unreadable)
            + f"\n  replace it with: {record['update_command']}"
        )

    best: ImageDiff | None = None
    closest_image: np.ndarray | None = None
    if diffs:
        best, best_path, closest_image = next(
            ((d, p, e) for d, p, e in diffs if d.passed), min(diffs, key=lambda t: t[0].badness)
        )
        closest = f" (the closest of {len(existing)})" if not best.passed and len(existing) > 1 else ""
        record.update(
            closest=str(best_path),
            metrics=best.metrics(),
            summary=f"compared with {_shown(best_path, item.config)}{closest}\n{best.summary()}",
        )
    images: dict[str, np.ndarray | None] = {"expected": closest_image, "obtained": obtained}
    if best is not None:
        images.update(diff=best.diff, flip=best.flip_map)
    if best is not None and best.passed and not unreadable:
        record["status"] = "passed"
        _record(item, record, images, keep_images=False)
        return best

    if s.update or s.add:  # replace this image's baselines, or add one beside them
        target = test_dir / f"{name}.png" if s.update else bl.next_alternative(test_dir, name)
        _write_baseline(item, record, target, obtained)
        if s.update:
            record["removed"] = [str(p) for p in existing if p != target]
            for p in record["removed"]:
                try:
                    Path(p).unlink(missing_ok=True)
                except OSError as exc:
                    _io_failure(item, record, f"cannot remove the replaced baseline {_shown(p, item.config)}", exc)
        record.update(status="written", written=[str(target)])
        record.setdefault("summary", f"replaced unreadable baselines with {_shown(target, item.config)}")
        _record(item, record, images, keep_images=False)
        return None
    if best is None:  # no baseline could be read: refused above unless --shaderlab-update replaced them
        raise RuntimeError(f"shaderlab: {where}: no baseline was compared (a plugin bug)")
    record["status"] = "failed"
    _record(item, record, images, keep_images=True)
    others = "".join(f"\n               {_shown(p, item.config)}" for p in existing if p != best_path)
    _fail(
        f"shaderlab: image differs from its baseline: {where}\n  baseline:    {_shown(best_path, item.config)}"
        f"{' (the closest)' if len(existing) > 1 else ''}{others}\n"
        + "\n".join("  " + line for line in best.summary().splitlines())
        + f"\n  tolerance from: {tolerance_source}"
        + f"{_image_lines(item, record)}\n  update:      {record['update_command']}"
        f"\n  or accept it as another baseline: {record['add_command']}"
    )


def _write_baseline(item, record: dict, target: Path, image) -> None:
    from shaderlab.io.atomic import write_png

    try:
        write_png(target, image, parents=True)
    except OSError as exc:
        _io_failure(item, record, f"cannot write the baseline {_shown(target, item.config)}", exc)


def _io_failure(item, record: dict, what: str, exc: OSError):
    """Fail the test in one line, naming the file and the system's reason (a read-only
    folder, a full disk), and count it in the report as an error."""
    __tracebackhide__ = True
    message = f"shaderlab: {item.nodeid} · {record['name']}: {what}: {exc.strerror or exc}"
    record.update(status="error", summary=message, images={})
    item.stash.setdefault(RECORDS, []).append(record)
    _fail(message)


def _image_lines(item, record: dict) -> str:
    if not record["images"]:
        return ""
    return "\n  images: " + "\n          ".join(_shown(p, item.config) for p in record["images"].values())


def _shown(path, config) -> str:
    """`path` relative to where pytest was invoked, when it is below it."""
    try:
        return Path(path).resolve().relative_to(Path(config.invocation_params.dir).resolve()).as_posix()
    except ValueError:
        return str(path)


@pytest.fixture
def image_baseline(request):
    """image_baseline(image, name=None, *, key=None, **tolerance): compare `image` with
    its stored baselines; fails with the differences, the images and the command that
    updates the baseline. Returns the ImageDiff (None where a baseline was written)."""
    item = request.node

    def check(image, name=None, *, key=None, **tolerance):
        __tracebackhide__ = True
        with _counted(item, "baseline", name):
            return check_baseline(item, image, name, key=key, **tolerance)

    return check


# --- The reference as the oracle --------------------------------------------------------------


def ambiguity_overlay(comparison):
    """(H, W, 3): the reference's colour dimmed, its ambiguous pixels in cyan and the
    pixels that fail outside the ambiguous mask (any stage) in red."""
    import numpy as np

    from shaderlab.comparison import _mismatch_masks, picture

    a, b = comparison.frame, comparison.reference
    amb = b.ambiguous if b.ambiguous is not None else np.zeros(b.shape, bool)
    image = (picture(b).astype(np.uint16) * 2 // 5).astype(np.uint8)
    masks = _mismatch_masks(a, b, comparison.depth_tolerance)
    failing = np.zeros(b.shape, bool)
    for stage in ("coverage", "triangle_id", "depth"):
        if masks[stage] is not None:
            failing |= masks[stage]
    if "color" not in comparison.unchecked:
        diff = np.abs(a.color.astype(np.int16) - b.color.astype(np.int16))
        failing |= (diff > np.broadcast_to(comparison.color_tolerance, diff.shape)).any(axis=2)
    image[amb] = (0, 230, 255)
    image[failing & ~amb] = (255, 0, 0)
    return image


def check_frames(
    item,
    frame,
    reference_frame,
    *,
    name: str = "reference",
    depth_tolerance: int | None = None,
    color_tolerance=0,
    bias_tolerance=None,
):
    """Compare a GPU frame with its reference stage by stage for `item`; record it and
    fail with the stage report when it differs."""
    __tracebackhide__ = True
    from shaderlab import reference
    from shaderlab.comparison import picture

    state = _state(item.config)
    try:
        comparison = reference.compare(
            frame,
            reference_frame,
            depth_tolerance=depth_tolerance,
            color_tolerance=color_tolerance,
            bias_tolerance=bias_tolerance,
        )
    except ValueError as exc:  # frames of different sizes: the caller's mistake, raised at their call
        raise ValueError(f"{item.nodeid}: {exc}") from None
    try:
        env = state.key()
        key_slug, key_text = env.slug, env.describe()
    except RuntimeError as exc:
        key_slug, key_text = "none", str(exc)
    name = _unique_name(item, bl.safe_name(name), "reference")
    metrics = {
        k: v
        for k, v in vars(comparison).items()  # the counts and maxima: JSON-ready values only
        if isinstance(v, (int, float, str, bool)) or v is None
    }
    record = {
        "nodeid": item.nodeid,
        "name": name,
        "kind": "reference",
        "key": key_slug,
        "key_description": key_text,
        "tolerance": _reference_tolerance(comparison),
        "status": "passed" if comparison.passed else "failed",
        "summary": comparison.summary(),
        "metrics": {
            **metrics,
            "first_failure": comparison.first_failure,
            "unchecked": list(comparison.unchecked),
            "ambiguous_fraction": comparison.ambiguous_fraction,
            "bias": list(comparison.bias),
            "bias_tolerance": list(comparison.bias_tolerance),
            "bias_ratio": comparison.bias_ratio,
        },
        "baselines": [],
        "written": [],
        "removed": [],
        "update_command": None,
        "add_command": None,
    }
    images = {
        "reference": reference_frame.color if reference_frame.color is not None else picture(reference_frame),
        "gpu": frame.color if frame.color is not None else picture(frame),
    }  # depth in grey without colour
    if not comparison.passed or state.settings.report_passing:
        images.update(diff=comparison.diff_image(), ambiguity=ambiguity_overlay(comparison))
    _record(item, record, images, keep_images=not comparison.passed)
    if not comparison.passed:
        _fail(
            f"shaderlab: GPU and reference differ: {item.nodeid} · {name}\n"
            f"  environment key: {key_slug} ({key_text})\n"
            + "\n".join("  " + line for line in comparison.summary().splitlines())
            + _image_lines(item, record)
        )
    return comparison


def _reference_tolerance(comparison) -> str:
    depth = (
        f"derived per pixel, up to {comparison.depth_tolerance}"
        if comparison.depth_tolerance_derived
        else f"{comparison.depth_tolerance}"
    )
    return (
        f"depth {depth}, colour {comparison._bound_text()}, bias ±{comparison._bias_bound_text()} "
        f"(outside ambiguous pixels)"
    )


def assert_frames_match(
    frame,
    reference_frame,
    *,
    name: str = "reference",
    depth_tolerance: int | None = None,
    color_tolerance=0,
    bias_tolerance=None,
):
    """check_frames for the test running now, from any helper (the project's parity
    tests call it through tests/conftest.py's assert_parity)."""
    __tracebackhide__ = True
    state = _ACTIVE[-1].stash[STATE] if _ACTIVE else None
    if state is None or state.current is None:
        raise RuntimeError(
            "assert_frames_match() works only while a test runs, with shaderlab's pytest "
            "plugin enabled (it is, once shaderlab is installed, unless -p no:shaderlab)"
        )
    with _counted(state.current, "reference", name):
        return check_frames(
            state.current,
            frame,
            reference_frame,
            name=name,
            depth_tolerance=depth_tolerance,
            color_tolerance=color_tolerance,
            bias_tolerance=bias_tolerance,
        )


@pytest.fixture(scope="session")
def shaderlab_renderer(request):
    """The session's gl.Renderer (--shaderlab-backend, else $SHADERLAB_BACKEND, else the
    first backend that works)."""
    return _state(request.config).renderer()


@pytest.fixture
def assert_matches_reference(request):
    """assert_matches_reference(scene, options=None, *, programs=None, name=None,
    depth_tolerance=None, color_tolerance=None, bias_tolerance=None, profile=None): render
    on the GPU (with the user's programs={...} if given) and on the reference, and compare
    stage by stage (the stages the options' outputs allow: RenderOptions(outputs=("color",))
    checks colour alone, and the report says so). The bounds are the policy's
    (comparison.policy_bounds, the same as `shaderlab compare`); a tolerance given here
    replaces the policy's. The profile defaults to the driver's. programs: a relative path
    is taken from the test's file; a replacement the scene does not draw with is an error.
    Returns the Comparison."""
    item = request.node
    state = _state(request.config)

    def check(
        scene,
        options=None,
        *,
        programs=None,
        name=None,
        depth_tolerance=None,
        color_tolerance=None,
        bias_tolerance=None,
        profile=None,
    ):
        __tracebackhide__ = True
        from shaderlab import reference
        from shaderlab.comparison import policy_bounds
        from shaderlab.scene import RenderOptions

        name = name or ("programs" if programs else "reference")
        with _counted(item, "reference", name):
            programs = _resolve_programs(item, programs)
            renderer = state.renderer(programs)
            options = (options or RenderOptions()).with_(profile=profile or renderer.profile)
            gpu = renderer.render(scene, options)
            unused = sorted(set(programs) - renderer.last_programs)
            if unused:
                drawn = ", ".join(sorted(renderer.last_programs)) or "none"
                raise ValueError(
                    f"{item.nodeid}: programs={{...}} replaces {', '.join(map(repr, unused))}, which this scene "
                    f"and these options do not draw with (they use: {drawn}); the file was never compiled. "
                    f"Remove it, or render with the mode it replaces (RenderOptions(shading=...))"
                )
            ref = reference.render(scene, options)
            bounds = policy_bounds(
                scene, options, ref, color=color_tolerance, depth=depth_tolerance, bias=bias_tolerance
            )
            return check_frames(
                item,
                gpu,
                ref,
                name=name,
                depth_tolerance=bounds.depth,
                color_tolerance=bounds.color,
                bias_tolerance=bounds.bias,
            )

    return check


def _resolve_programs(item, programs) -> dict:
    """programs={...} with relative .glsl paths taken from the test's folder; a file that
    is not there is refused naming where it was looked for."""
    from shaderlab.gl.programs import program_path

    resolved = {}
    for key, value in dict(programs or {}).items():
        path = Path(value)
        if path.suffix == ".glsl" or os.sep in str(value) or "/" in str(value):
            path = path if path.is_absolute() else Path(item.path).parent / path
            if not path.is_file():
                raise FileNotFoundError(
                    f"{item.nodeid}: programs={{{key!r}: {str(value)!r}}}: no file {path} "
                    f"(a relative path is taken from the test's folder, {Path(item.path).parent})"
                )
            value = str(path)
        else:
            program_path(value)  # a program of shaders/ by name: refused here, naming those there are
        resolved[key] = value
    return resolved
