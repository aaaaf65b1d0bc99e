"""Where baseline images live: one folder per environment key, then per test module, then
per test, holding one PNG per named image and its accepted alternatives.

    <root>/<key>/<module>/<test>/<name>.png       the first accepted baseline
    <root>/<key>/<module>/<test>/<name>@2.png     another one (as many as needed)

The environment key names what changes pixels: the driver family (llvmpipe, softpipe, or
the vendor of a hardware driver), the conventions profile the driver follows, its
subpixel precision and its GL_RENDERER string. By default <root> is `baselines` beside
each test module and <module> is the module's name; a configured root holds every
module's folder under its path relative to the rootdir.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass
from pathlib import Path

KEY_FIELDS = ("family", "profile", "subpixel_bits", "renderer")
ALTERNATIVE = re.compile(r"^(?P<name>.+)@(?P<n>[0-9]+)\.png$")
_UNSAFE = re.compile(r"[^A-Za-z0-9_.,=+\-\[\]]")


def safe_name(text: str, limit: int = 100, readable: str | None = None) -> str:
    """`text` as a file name that is the same on every OS, and that no other text shares,
    even on a case-insensitive file system: `readable` (default `text`) with characters
    other than letters, digits and _.,=+-[] made '_'; where that is not `text` itself, or
    holds a capital letter, or is long, a hash of `text` follows a '~'. So a name without
    '~' is its text, lowercase; names with one differ in their hashes ('Test' and 'test',
    'x::y' and 'x.y' never share a folder)."""
    shown = text if readable is None else readable
    safe = _UNSAFE.sub("_", shown).strip(".") or "_"
    if safe != text or safe != safe.lower() or len(safe) > limit:
        safe = f"{safe[:limit]}~{hashlib.sha1(text.encode()).hexdigest()[:8]}"
    return safe


def _slug(text: str) -> str:
    return re.sub(r"[^a-z0-9.]+", "-", text.lower()).strip("-.") or "unknown"


@dataclass(frozen=True)
class EnvironmentKey:
    """What changes pixels, from a GL context's description (gl.context.ContextInfo)."""

    family: str
    profile: str
    subpixel_bits: int
    renderer: str
    fields: tuple = KEY_FIELDS

    @classmethod
    def of(cls, info, fields=KEY_FIELDS) -> EnvironmentKey:
        from shaderlab import conventions
        from shaderlab.gl.context import SOFTWARE_RENDERERS

        renderer = info.renderer.lower()
        family = next((s for s in SOFTWARE_RENDERERS if s in renderer), None)
        if family is None:
            family = _slug(info.vendor.split()[0] if info.vendor.split() else info.vendor)
        return cls(
            family=family,
            profile=conventions.profile_for_renderer(info.renderer).name,
            subpixel_bits=int(info.subpixel_bits),
            renderer=info.renderer,
            fields=tuple(fields),
        )

    @property
    def slug(self) -> str:
        """The folder name, e.g. llvmpipe_profile-llvmpipe_sub8_llvmpipe-llvm-15.0.6-256-bits."""
        parts = {
            "family": _slug(self.family),
            "profile": f"profile-{_slug(self.profile)}",
            "subpixel_bits": f"sub{self.subpixel_bits}",
            "renderer": _slug(self.renderer),
        }
        return "_".join(parts[f] for f in KEY_FIELDS if f in self.fields)

    def describe(self) -> str:
        parts = {
            "family": f"driver {self.family}",
            "profile": f"profile {self.profile}",
            "subpixel_bits": f"{self.subpixel_bits} subpixel bits",
            "renderer": f"GL_RENDERER {self.renderer!r}",
        }
        return ", ".join(parts[f] for f in KEY_FIELDS if f in self.fields)

    def as_dict(self) -> dict:
        return {
            "slug": self.slug,
            "family": self.family,
            "profile": self.profile,
            "subpixel_bits": self.subpixel_bits,
            "renderer": self.renderer,
            "fields": list(self.fields),
        }


def check_key_fields(fields, where: str) -> tuple:
    if isinstance(fields, str) or not fields or any(f not in KEY_FIELDS for f in fields):
        raise ValueError(f"{where}: key must be a non-empty list of {', '.join(KEY_FIELDS)}; got {fields!r}")
    return tuple(f for f in KEY_FIELDS if f in fields)


@dataclass(frozen=True)
class Layout:
    """The folders: `root` None means `baselines` beside each test module; `rootdir` is
    pytest's, against which a configured root's module paths are taken."""

    rootdir: Path
    root: Path | None = None

    def _bases(self, module: Path) -> tuple:
        """(baseline root, the folder module names are relative to) for a test module."""
        if self.root is None:
            return module.parent / "baselines", module.parent
        return self.root, self.rootdir

    def key_dir(self, module: Path, key: str) -> Path:
        return self._bases(module)[0] / key

    def module_dir(self, module: Path, key: str) -> Path:
        root, base = self._bases(module)
        try:
            relative = module.with_suffix("").relative_to(base)
        except ValueError:  # a module outside the rootdir: keep it apart by its full path
            relative = Path(safe_name(module.with_suffix("").as_posix()))
        return root / key / relative

    def test_dir(self, module: Path, test: str, key: str) -> Path:
        """`test` is the part of the node id after the module: Class::test_name[param]."""
        return self.module_dir(module, key) / safe_name(test, readable=test.replace("::", "."))

    def module_of(self, module_dir: Path, key_dir: Path, module_hint: Path) -> Path:
        """The test module a module folder under `key_dir` belongs to (it may no longer exist)."""
        _, base = self._bases(module_hint)
        return (base / module_dir.relative_to(key_dir)).with_suffix(".py")


def accepted(test_dir: Path, name: str) -> list:
    """The accepted baselines of image `name`: name.png first, then name@2.png, ... in
    numeric order."""
    if not test_dir.is_dir():
        return []
    found = []
    for path in test_dir.iterdir():
        m = ALTERNATIVE.match(path.name)
        if path.name == f"{name}.png":
            found.append((1, path))
        elif m and m["name"] == name:
            found.append((int(m["n"]), path))
    return [p for _, p in sorted(found)]


def next_alternative(test_dir: Path, name: str) -> Path:
    matches = (ALTERNATIVE.match(p.name) for p in accepted(test_dir, name))
    numbers = [1] + [int(m["n"]) for m in matches if m]
    return test_dir / f"{name}@{max(numbers) + 1}.png"


def unused(layout: Layout, key: str, modules: dict, tests: dict, used: set) -> list:
    """Baselines under `key` that this run shows nobody uses.

    modules: {test module path: True when it was collected in full (no node-id
    selection, no -k/-m deselection)}; tests: {test folder: True when that test ran and
    passed}; used: the baseline files the comparisons read or wrote.

    A file is unused when its test passed without touching it, or when no collected test
    owns its folder and its module was collected in full or no longer exists. Baselines
    of tests that failed, were skipped or were not selected are never reported, and
    neither are other keys' (another driver's baselines are not this run's to judge)."""
    used = {Path(p).resolve() for p in used}
    key_dirs = {layout.key_dir(module, key): module for module in modules}
    found = set()
    for key_dir, module in key_dirs.items():
        if not key_dir.is_dir():
            continue
        for png in key_dir.rglob("*.png"):
            test_dir = png.parent
            if png.resolve() in used or test_dir.parent == key_dir:
                continue  # used, or not in a test's folder: not ours to judge
            if test_dir in tests:
                if tests[test_dir]:
                    found.add(png)
                continue
            owner = layout.module_of(test_dir.parent, key_dir, module)
            if not owner.exists() or modules.get(owner, False):
                found.add(png)
    return sorted(found)
