"""The documentation's examples run, its map of the tree names what is there, and the site builds.

Every ```python, ```bash, ```sh and ```console block of README.md and docs/*.md is one
test case, id `docs/shadows.md:42` (the line of its opening fence): a python block runs as
a script in a fresh interpreter, a shell block with `bash -e` (console blocks: their `$ `
lines), each in a temporary directory of its own with this interpreter's bin first on PATH,
within TIMEOUT seconds. HTML comments on the line before a fence say how:

    <!-- not run: REASON -->   the block cannot run in a test (it installs packages, needs a
                               display, takes minutes); a skipped case whose reason is REASON
    <!-- file: NAME -->        a python block that is a file (a test module, a script): it is
                               written as NAME into the directory of the other blocks of the
                               same page that name it (NAME, or its module name), and its own
                               case checks that it compiles and that one of them does
    <!-- exit status: N -->    the block is expected to end with status N (a check that fails)

The blocks run SHADERLAB_DOCS_JOBS at a time (default: 2, or 1 under pytest-xdist), started
when the first of them is reached, so their processes overlap; each case reports its own.
Blocks alike (the same code, the same files beside them: README's examples are copies of
the manual's) run once, and each of their cases reports that run.
"""

from __future__ import annotations

import ast
import fnmatch
import importlib.util
import os
import re
import signal
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
RUNNABLE = {"python": "python", "py": "python", "bash": "shell", "sh": "shell", "console": "console"}
TIMEOUT = 120
"""Seconds one block may run (each is meant to take a few)."""

FENCE = re.compile(r"^(?P<indent> *)(?P<fence>`{3,}|~{3,})\s*(?P<lang>[\w+-]*)")
MARKER = re.compile(r"^\s*<!--\s*(?P<kind>not run|file|exit status)\b\s*(?P<colon>:?)\s*(?P<value>.*?)\s*-->\s*$")
ANY_MARKER = re.compile(r"<!--\s*(not run|file|exit status)\b")


@dataclass(frozen=True)
class Block:
    page: Path
    line: int  # 1-based line of the opening fence
    lang: str  # the info string's first word
    code: str
    not_run: str | None = None  # the reason, "" when the marker gives none
    file: str | None = None
    exit_status: int = 0

    @property
    def id(self) -> str:
        return f"{self.page.relative_to(ROOT).as_posix()}:{self.line}"

    @property
    def kind(self) -> str | None:
        return RUNNABLE.get(self.lang)


def parse(page: Path) -> tuple[list[Block], list[str]]:
    """The fenced blocks of a page (nested fences inside a longer fence are content), and
    the problems with its markers: one that is not on the line right before a fence of a
    runnable block, a not-run marker without a reason, a bad value."""
    lines = page.read_text(encoding="utf-8").splitlines()
    rel = page.relative_to(ROOT).as_posix()
    blocks, problems, i = [], [], 0
    attached = set()
    while i < len(lines):
        m = FENCE.match(lines[i])
        if not m:
            i += 1
            continue
        indent, fence, lang = len(m["indent"]), m["fence"], m["lang"].lower()
        body, j = [], i + 1
        while j < len(lines) and not re.match(rf"^ *{re.escape(fence[0])}{{{len(fence)},}}\s*$", lines[j]):
            body.append(lines[j][indent:] if lines[j][:indent].strip() == "" else lines[j])
            j += 1
        fields = {}
        k = i - 1
        while k >= 0 and MARKER.match(lines[k]):
            mk = MARKER.match(lines[k])
            attached.add(k)
            where = f"{rel}:{k + 1}"
            if RUNNABLE.get(lang) is None:
                problems.append(
                    f"{where}: a {mk['kind']!r} marker before a block that is not run anyway "
                    f"(```{lang or '(no language)'})"
                )
            if mk["kind"] == "not run":
                if not mk["colon"] or not mk["value"]:
                    problems.append(f"{where}: 'not run' without a reason (<!-- not run: REASON -->)")
                fields["not_run"] = mk["value"]
            elif mk["kind"] == "file":
                if lang not in ("python", "py") or not re.fullmatch(r"[\w.-]+\.py", mk["value"]):
                    problems.append(f"{where}: 'file: NAME.py' names a python block's file, got {mk['value']!r}")
                fields["file"] = mk["value"]
            elif not mk["value"].isdigit():
                problems.append(f"{where}: 'exit status: N' needs a number, got {mk['value']!r}")
            else:
                fields["exit_status"] = int(mk["value"])
            k -= 1
        blocks.append(Block(page, i + 1, lang, "\n".join(body) + "\n", **fields))
        i = j + 1
    for n, line in enumerate(lines):
        if ANY_MARKER.search(line) and n not in attached:
            problems.append(
                f"{rel}:{n + 1}: a marker that is not on the line right before a code fence: {line.strip()}"
            )
    return blocks, problems


ALL = [b for page in PAGES for b in parse(page)[0] if b.kind]


def why_not_run(block: Block) -> str | None:
    return None if block.not_run is None else f"not run: {block.not_run}"


def command(block: Block) -> list[str]:
    if block.kind == "python":
        return [sys.executable, "_docs_example.py"]
    code = block.code
    if block.kind == "console":
        code = "\n".join(line[2:] for line in code.splitlines() if line.startswith("$ ")) + "\n"
    return ["bash", "-e", "-o", "pipefail", "-c", code]


def run(block: Block, directory: Path) -> tuple[int | None, str]:
    """Run the block in `directory`: (exit status, or None on a timeout; the output)."""
    directory.mkdir(parents=True, exist_ok=True)
    for name, code in files(block):
        (directory / name).write_text(code)
    if block.kind == "python":
        (directory / "_docs_example.py").write_text(block.code)
    env = dict(os.environ, PATH=os.path.dirname(sys.executable) + os.pathsep + os.environ.get("PATH", ""))
    env.pop("PYTEST_ADDOPTS", None)
    env.pop("PYTEST_XDIST_WORKER", None)
    process = subprocess.Popen(
        command(block),
        cwd=directory,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        text=True,
        start_new_session=True,
    )
    try:
        output, _ = process.communicate(timeout=TIMEOUT)
        return process.returncode, output
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)
        output, _ = process.communicate()
        return None, output


def files(block: Block) -> tuple:
    """The file blocks written beside `block`: those of its page that it names (the file,
    or the module it is)."""
    return tuple(
        (b.file, b.code)
        for b in ALL
        if b.page == block.page
        and b.file
        and b is not block
        and re.search(rf"\b{re.escape(Path(b.file).stem)}\b", block.code)
    )


def same(block: Block) -> tuple:
    """What decides a block's outcome: two blocks alike in this run once."""
    return block.kind, block.code, block.exit_status, files(block)


def jobs() -> int:
    if os.environ.get("SHADERLAB_DOCS_JOBS"):
        return max(1, int(os.environ["SHADERLAB_DOCS_JOBS"]))
    return 1 if os.environ.get("PYTEST_XDIST_WORKER") else 2


@pytest.fixture(scope="module")
def runs(request, tmp_path_factory):
    """block id -> a future of run(block): the selected runnable blocks, started together."""
    selected = [
        item.callspec.params["block"]
        for item in request.session.items
        if getattr(item, "originalname", None) == "test_example_runs" and item.module.__name__ == __name__
    ]
    pool = ThreadPoolExecutor(max_workers=jobs())
    futures, by_key = {}, {}
    for block in selected:
        if why_not_run(block) is None and not block.file:
            if same(block) not in by_key:  # README's examples repeat the manual's: run each once
                directory = tmp_path_factory.mktemp(re.sub(r"\W+", "_", block.id))
                by_key[same(block)] = pool.submit(run, block, directory)
            futures[block.id] = by_key[same(block)]
    yield futures
    pool.shutdown(wait=True, cancel_futures=True)


@pytest.mark.parametrize("block", ALL, ids=[b.id for b in ALL])
def test_example_runs(block, runs, tmp_path):
    reason = why_not_run(block)
    if reason:
        pytest.skip(reason)
    if block.file:
        compile(block.code, f"{block.id} ({block.file})", "exec")
        users = [b.id for b in ALL if (block.file, block.code) in files(b) and not b.file]
        assert users, f"{block.id}: the file {block.file} is used by no other block of {block.page.name}"
        return
    status, output = runs[block.id].result() if block.id in runs else run(block, tmp_path)
    numbered = "\n".join(f"{block.line + n:5}  {line}" for n, line in enumerate(block.code.splitlines(), 1))
    if status is None:
        pytest.fail(f"{block.id} ran past {TIMEOUT} s:\n{numbered}\n--- output ---\n{output[-4000:]}", pytrace=False)
    if status != block.exit_status:
        pytest.fail(
            f"{block.id} ended with exit status {status}, expected {block.exit_status}:\n{numbered}\n"
            f"--- output ---\n{output[-4000:]}",
            pytrace=False,
        )


def test_markers_say_why_and_sit_on_runnable_blocks():
    """Every marker is on the line right before a runnable block's fence, every not-run
    marker gives its reason; and how many blocks are not run, of how many."""
    problems = [p for page in PAGES for p in parse(page)[1]]
    assert not problems, "\n".join(problems)
    not_run = [b for b in ALL if b.not_run is not None]
    print(
        f"\n{len(ALL)} code blocks in {len(PAGES)} pages: {len(not_run)} not run, "
        f"{sum(1 for b in ALL if b.file)} files, {len(ALL) - len(not_run) - sum(1 for b in ALL if b.file)} run"
    )
    for b in not_run:
        print(f"  {b.id}: {b.not_run}")
    assert len(not_run) <= len(ALL) // 4, (
        f"{len(not_run)} of {len(ALL)} blocks are marked not run: an example that cannot run should be the exception"
    )


def test_readme_links_resolve():
    """README.md's relative links (the manual's pages, pictures, files) point at files."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    targets = re.findall(r"\]\((?!https?://|#|mailto:)([^)\s#]+)(?:#[^)]*)?\)", text)
    assert targets
    missing = [t for t in targets if not (ROOT / t).exists()]
    assert not missing, f"README.md links to files that do not exist: {missing}"


def test_readme_is_a_front_door():
    """README.md stays a front door (issue 24: at most about 250 lines); the manual holds the rest."""
    lines = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    assert len(lines) <= 250, f"README.md has {len(lines)} lines: move detail into a page of docs/"


FIGURE = re.compile(r"(?<![\w.])\d[\d,]*(?:\.\d+)?\s?(?:%|×|ms\b|s\b|[KMG]i?B\b|fps\b)")
"""A measured figure in prose: a percentage, a ratio, a time, a size."""


def test_readme_figures_name_the_script_that_prints_them():
    """Each paragraph of README.md (outside code blocks) that quotes a measured figure names
    the benchmarks/ script that prints it, and that script exists: a figure no script
    prints cannot be checked again, and goes stale unseen."""
    text = re.sub(r"^```.*?^```", "", (ROOT / "README.md").read_text(encoding="utf-8"), flags=re.S | re.M)
    unsourced, missing = [], []
    for paragraph in text.split("\n\n"):
        figures = FIGURE.findall(paragraph)
        scripts = re.findall(r"benchmarks/[\w-]+\.py", paragraph)
        if figures and not scripts:
            unsourced.append(f"{figures}: {paragraph.strip()[:120]}...")
        missing += [s for s in scripts if not (ROOT / s).is_file()]
    assert not unsourced, "README.md quotes figures without the script that prints them:\n" + "\n".join(unsourced)
    assert not missing, f"README.md names benchmark scripts that do not exist: {missing}"


ALIAS = "sys.modules[__name__] ="
"""What an old deep path kept for old imports holds (reference/scene.py and its kind): the
module is elsewhere, so a table that names it as a home is stale."""


def split_row(line: str) -> list[str]:
    """A markdown table row's cells; a | inside a code span is text, as Python-Markdown reads it."""
    cells, cell, code = [], "", False
    for ch in line.strip().strip("|"):
        if ch == "`":
            code = not code
        if ch == "|" and not code:
            cells.append(cell.strip())
            cell = ""
        else:
            cell += ch
    return [*cells, cell.strip()]


def where_things_live() -> list[tuple[str, str, list[Path]]]:
    """(row, cell, the folders its names are relative to) for every cell of the tables of
    docs/ARCHITECTURE.md's "Where things live": the folders its column's header names, the
    ones its row's first cell names (`cli/`), those named earlier in the cell (`io/`:
    `files.py`), and the repository's root."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    section = text.split("\n## Where things live\n", 1)[1].split("\n## ", 1)[0]
    cells, header = [], None
    for line in section.splitlines():
        if not line.startswith("|"):
            header = None
            continue
        row = split_row(line)
        if header is None:
            header = [[ROOT / f for f in re.findall(r"[\w]+/", cell)] for cell in row]
            continue
        if set(line) <= set("|- "):
            continue
        firsts = [b / f for b in header[0] for f in re.findall(r"`([\w/]+/)`", row[0])]
        for n, cell in enumerate(row):
            bases = [*header[n], *(firsts if n else []), ROOT]
            for token in re.findall(r"`([^`]+)`", cell):
                if token.endswith("/"):
                    bases += [b / token for b in list(bases)]
            cells.append((row[0], cell, bases))
    return cells


def defines(path: Path, dotted: list[str]) -> bool:
    """Whether the module at `path` defines dotted[0] at its top level, dotted[1] in that
    class, and so on (placeholders such as <mode> match any name)."""
    body = ast.parse(path.read_text(encoding="utf-8")).body
    for name in dotted:
        found = None
        for node in body:
            if isinstance(node, ast.ClassDef | ast.FunctionDef):
                names = [node.name]
            elif isinstance(node, ast.Assign):
                names = [t.id for t in node.targets if isinstance(t, ast.Name)]
            elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
                names = [node.target.id]
            else:
                continue
            if any(fnmatch.fnmatch(n, re.sub(r"<\w+>", "*", name)) for n in names):
                found = node
        if found is None:
            return False
        body = found.body if isinstance(found, ast.ClassDef) else []
    return True


def misnamed(token: str, bases: list[Path]) -> str | None:
    """Why a name of the table is wrong, or None. A path (ending in .py, .glsl or /) must be
    a file or folder under one of `bases`, and not an alias; `module.name` must be defined
    there (`render.Renderer.profile_named`: a method of that class); a capitalised name
    (`RasterState`, `MAX_PIXELS`) must be defined in a module directly in one of them.
    Anything else (a command, GL's own glPointSize) is not the project's to check."""
    if re.fullmatch(r"[\w<>./-]+(\.py|\.glsl|/)", token):
        pattern = re.sub(r"<\w+>|\b[A-Z]+\b", "*", token)
        found = [p for b in bases for p in b.glob(pattern)]
        if not found:
            return "no such file or folder"
        if all(p.suffix == ".py" and ALIAS in p.read_text(encoding="utf-8") for p in found):
            return "an alias kept for old imports: name the module where it lives"
        return None
    if re.fullmatch(r"[A-Za-z_][\w<>]*(\.[A-Za-z_][\w<>]*)+", token):
        module, *dotted = token.split(".")
        files = [b / f"{module}.py" for b in bases if (b / f"{module}.py").is_file()]
        if not files:
            return f"no module {module}.py"
        if not any(defines(f, dotted) for f in files if ALIAS not in f.read_text(encoding="utf-8")):
            return f"{'.'.join(dotted)} is not defined in {module}.py"
        return None
    if re.fullmatch(r"[A-Z]\w*", token):
        if not any(defines(f, [token]) for b in bases if b.is_dir() for f in b.glob("*.py")):
            return "defined in no module of this column"
    return None


def test_where_things_live_names_what_is_there():
    """Every file, folder and name of ARCHITECTURE.md's "Where things live" exists where its
    column says, so the map cannot keep a module that moved (conventions.py under
    reference/, where only its alias is) or miss a rename."""
    cells = where_things_live()
    assert len(cells) > 60, f"found only {len(cells)} cells: has the section's heading or layout changed?"
    wrong = [
        f"{row}: `{token}`: {why}"
        for row, cell, bases in cells
        for token in re.findall(r"`([^`]+)`", cell)
        if (why := misnamed(token, bases))
    ]
    assert not wrong, "docs/ARCHITECTURE.md's Where things live names what is not there:\n" + "\n".join(wrong)


def modules(folder: Path) -> set[str]:
    """The module and package names directly in `folder`, leaving out __init__ and the
    aliases that keep old imports working."""
    names = {f.stem for f in folder.glob("*.py") if f.stem != "__init__" and ALIAS not in f.read_text(encoding="utf-8")}
    return names | {d.name for d in folder.iterdir() if (d / "__init__.py").is_file()}


def test_the_house_names_every_module():
    """ARCHITECTURE.md's picture of the three floors names every module where it lives: the
    gl box gl/'s, the reference box reference/'s, the model and application rows the rest
    of shaderlab/'s, and nothing that is not there."""
    text = (ROOT / "docs" / "ARCHITECTURE.md").read_text(encoding="utf-8")
    picture = text.split("\n## The house: three floors\n", 1)[1].split("```", 2)[1]
    boxes: dict[str, set] = {"gl": set(), "reference": set()}
    words = set()  # outside the boxes: the model's and the applications' rows
    for line in picture.splitlines():
        cells = line.split("│")
        if len(cells) == 5:  # label │ gl box │ between │ reference box │
            boxes["gl"] |= set(re.findall(r"\b\w+\b", cells[1]))
            boxes["reference"] |= set(re.findall(r"\b\w+\b", cells[3]))
        else:
            words |= set(re.findall(r"\b\w+\b", line))
    headings = {"gl", "shaderlab", "shaders", "GLSL", "reference"}
    for twin, names in boxes.items():
        assert names - headings == modules(ROOT / twin), f"the {twin} box names {sorted(names - headings)}"
    missing = modules(ROOT / "shaderlab") - words
    assert not missing, f"ARCHITECTURE.md's picture leaves out shaderlab/'s {sorted(missing)}"


def readme_commands() -> list[Block]:
    """The shell blocks of README.md's "Two commands" section."""
    text = (ROOT / "README.md").read_text(encoding="utf-8").splitlines()
    start = text.index("## Two commands") + 1
    end = next(n for n in range(start, len(text)) if text[n].startswith("## "))
    return [b for b in parse(ROOT / "README.md")[0] if b.kind == "shell" and start < b.line <= end]


def test_readme_commands_are_what_ci_runs():
    """README's two commands (the demo, the tests) are lines .ci/run runs as written, and
    the Debian packages README asks for are among those .ci/run installs."""
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    ci_lines = {line.strip() for line in ci.splitlines() if not line.strip().startswith("#")}  # run, not quoted
    ci_packages = set(re.search(r"apt-get install ([^\n]*(?:\\\n[^\n]*)*)", ci)[1].replace("\\", " ").split())
    blocks = readme_commands()
    assert len(blocks) == 2, f"README's Two commands section has {len(blocks)} shell blocks, expected 2"
    assert "shaderlab demo" in blocks[0].code and "pytest" in blocks[1].code
    for block in blocks:
        for line in filter(None, map(str.strip, block.code.splitlines())):
            if line.startswith("sudo apt-get install"):
                asked = {w for w in line.split()[3:] if not w.startswith("-")}
                assert asked <= ci_packages, f"{block.id}: .ci/run does not install {sorted(asked - ci_packages)}"
            else:
                assert line in ci_lines, f"{block.id}: .ci/run does not run README's command as written: {line}"


def test_every_page_is_in_the_nav():
    yaml = pytest.importorskip("yaml")
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text())

    def pages(nav):
        for entry in nav:
            value = next(iter(entry.values())) if isinstance(entry, dict) else entry
            yield from pages(value) if isinstance(value, list) else [value]

    listed = set(pages(config["nav"]))
    on_disk = {p.name for p in (ROOT / "docs").glob("*.md")}
    assert on_disk - listed == set(), f"docs pages missing from mkdocs.yml's nav: {sorted(on_disk - listed)}"
    assert listed - on_disk == set(), f"nav entries without a page: {sorted(listed - on_disk)}"


def test_the_api_page_documents_modules_where_they_live():
    """Every `::: NAME` of docs/api.md is a module under its own name: mkdocstrings reads the
    source statically, so an old deep path kept as an alias (shaderlab.reference.scene is
    shaderlab.scene) would render its one-line docstring and none of the API, and still build."""
    names = re.findall(r"^::: *([\w.]+)", (ROOT / "docs" / "api.md").read_text(encoding="utf-8"), re.M)
    assert names
    moved = {}
    for name in names:
        module = importlib.import_module(name)
        if module.__name__ != name:
            moved[name] = module.__name__
    assert not moved, f"docs/api.md documents aliases; name the modules themselves: {moved}"


def test_examples_import_modules_not_their_old_aliases():
    """The examples import each module by the name it lives under: the old deep paths
    (shaderlab.reference.scene, .conventions, ...) still work as aliases of the moved
    modules, so an example written against them would run, and teach the old layout."""
    aliased = []
    for block in ALL:
        for name in re.findall(r"^\s*(?:from|import)\s+(shaderlab[\w.]*)", block.code, re.M):
            module = importlib.import_module(name)
            if module.__name__ != name:
                aliased.append(f"{block.id}: {name} is {module.__name__}")
    assert not aliased, "examples import old aliases:\n" + "\n".join(aliased)


def test_the_site_builds_strict(tmp_path):
    """`mkdocs build --strict`, as .ci/run does: a broken link, a page outside the nav or an
    API reference that names a missing module fails."""
    for module, extra in (("mkdocs", "docs"), ("material", "docs"), ("mkdocstrings_handlers.python", "docs")):
        if importlib.util.find_spec(module.split(".")[0]) is None or importlib.util.find_spec(module) is None:
            pytest.skip(f"{module} is not installed (pip install -e '.[{extra}]')")
    result = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "-q", "-d", str(tmp_path / "site")],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=300,
        env=dict(os.environ, NO_MKDOCS_2_WARNING="1"),
    )
    assert result.returncode == 0, result.stdout + result.stderr
    assert (tmp_path / "site" / "index.html").is_file()
