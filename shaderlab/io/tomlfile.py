"""TOML files as scene files and batch manifests use them: one reader, and the checks of
their tables, each naming the file, the table and the fix. `error` is the caller's exception
class (SceneFileError, ManifestError), so that each kind of file fails in its own words."""

from __future__ import annotations

import os
import tomllib


def read_toml(path, what: str, error: type[Exception]) -> dict:
    """The tables of the TOML file `path`; FileNotFoundError naming `what` when it is not
    a file, `error` naming the file for bad TOML or bad UTF-8."""
    path = os.fspath(path)
    if not os.path.isfile(path):
        raise FileNotFoundError(f"{what} not found: {path}")
    try:
        with open(path, "rb") as f:
            return tomllib.load(f)
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise error(f"{path}: not a UTF-8 text file ({exc.reason} at byte {exc.start})") from None


def check_keys(table: dict, allowed: set, where: str, error: type[Exception], strings: set = frozenset()) -> None:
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
