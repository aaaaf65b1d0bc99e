"""Registry records name their reference twin (shaderlab/registry.py): a built-in record by
the name of a function in the reference module its section names, a record registered at
run time by that name or by the callable itself. The reference resolves them here."""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType


def twin(field: Callable | str | None, module: ModuleType) -> Callable | None:
    """A record's reference twin: `field` itself if it is callable (or None), else the
    function of that name in `module`; a name the module lacks is an error naming both."""
    if field is None or callable(field):
        return field
    found = getattr(module, field, None)
    if not callable(found):
        raise LookupError(
            f"{module.__name__} has no function {field!r}: a registry record names it as its reference twin"
        )
    return found
