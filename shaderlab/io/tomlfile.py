"""TOML files as scene files and batch manifests use them: one reader, and the checks of
their tables, each naming the file, the table and the fix. `error` is the caller's exception
class (SceneFileError, ManifestError), so that each kind of file fails in its own words."""

from __future__ import annotations

import os
import re
import tomllib
from collections.abc import Set as AbstractSet

from shaderlab.io.files import read_regular

MAX_TOML_BYTES = 64 << 20
"""The largest scene file or manifest read (64 MiB: a manifest of a million items is less)."""
MAX_TOML_DEPTH = 32
"""How deeply arrays and tables may nest in a TOML file (a scene's deepest, a Bézier
patch's control points, is 5). Python's TOML reader recurses once per level and fails with
a RecursionError past a few hundred, so the depth is checked before it runs."""

_TOKENS = re.compile(
    r'"""(?:[^\\]|\\.)*?"""'  # multi-line basic string
    r"|'''.*?'''"  # multi-line literal string
    r'|"(?:[^"\\\n]|\\.)*"'  # basic string
    r"|'[^'\n]*'"  # literal string
    r"|#[^\n]*"  # comment
    r"|[\[\]{}]",
    re.DOTALL,
)


def nesting(text: str, limit: int = MAX_TOML_DEPTH) -> tuple[int, int] | None:
    """(line, depth) where the brackets of the TOML `text` (arrays, inline tables, table
    headers; strings and comments skipped) first nest more than `limit` deep, or None."""
    depth = 0
    for token in _TOKENS.finditer(text):
        c = token.group()
        if c in "[{":
            depth += 1
            if depth > limit:
                return text.count("\n", 0, token.start()) + 1, depth
        elif c in "]}":
            depth = max(depth - 1, 0)
    return None


def check_depth(data: object, path: str, error: type[Exception], limit: int = MAX_TOML_DEPTH) -> None:
    """Refuse parsed tables nested more than `limit` deep (dotted keys a.b.c... nest
    without brackets), naming the key path; iterative, so no depth exhausts the stack."""
    stack: list[tuple[object, tuple[str | int, ...]]] = [(data, ())]
    while stack:
        value, keys = stack.pop()
        if len(keys) > limit:
            shown = ".".join(str(k) for k in keys[:6])
            raise error(
                f"{path}: {shown}...: tables and arrays nest more than {limit} deep (MAX_TOML_DEPTH); "
                f"a scene or manifest needs at most a few levels"
            )
        if isinstance(value, dict):
            stack.extend((v, keys + (k,)) for k, v in value.items())
        elif isinstance(value, list):
            stack.extend((v, keys + (i,)) for i, v in enumerate(value))


def read_toml(path, what: str, error: type[Exception], max_bytes: int | None = MAX_TOML_BYTES) -> dict:
    """The tables of the TOML file `path`; FileNotFoundError naming `what` when nothing is
    there, `error` naming the file for anything but a regular file of at most max_bytes
    (io.files), bad UTF-8, bad TOML, or nesting deeper than MAX_TOML_DEPTH (with its line)."""
    path = os.fspath(path)
    raw = read_regular(path, what, error, max_bytes)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None
    deep = nesting(text)
    if deep:
        raise error(
            f"{path}:{deep[0]}: arrays and tables nest more than {MAX_TOML_DEPTH} deep here "
            f"(MAX_TOML_DEPTH); a scene or manifest needs at most a few levels"
        )
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None
    except RecursionError:  # the scan above keeps the reader far from this: never a traceback
        raise error(f"{path}: nests too deeply for the TOML reader (over {MAX_TOML_DEPTH} levels)") from None
    check_depth(data, path, error)
    return data


def check_keys(
    table: dict, allowed: AbstractSet[str], where: str, error: type[Exception], strings: AbstractSet[str] = frozenset()
) -> None:
    """Refuse keys of `table` outside `allowed`, listing the allowed ones; the keys in
    `strings` that are present must hold strings."""
    unknown = sorted(set(table) - allowed)
    if unknown:
        raise error(
            f"{where}: unknown key{'s' if len(unknown) > 1 else ''} {', '.join(unknown)}; "
            f"allowed: {', '.join(sorted(allowed))}"
        )
    for key in sorted(strings & set(table)):
        if not isinstance(table[key], str):
            raise error(f"{where}: {key} must be a string, got {table[key]!r}")


def table(data: dict, key: str, where: str, error: type[Exception]) -> dict:
    """data[key] as a table ({} if absent): `[key]` in the file."""
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise error(
            f"{where}: '{key}' must be a table ([{key}] with keys under it), got {type(value).__name__} {value!r}"
        )
    return dict(value)


def tables(data: dict, key: str, where: str, error: type[Exception]) -> list:
    """data[key] as a list of tables ([] if absent): `[[key]]` in the file, once per entry."""
    value = data.get(key, [])
    if isinstance(value, dict):
        raise error(f"{where}: [{key}] is a single table; write [[{key}]] (double brackets), once for each {key}")
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise error(f"{where}: '{key}' must be a list of tables, written [[{key}]] once for each {key}")
    return value
