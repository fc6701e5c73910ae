"""Reading a whole document nested inside another (a layout's program, a project's parts)."""
from __future__ import annotations

from typing import Any, Callable

from ._read import DocumentError


def sub_document(from_dict: Callable[[Any], Any]) -> Callable[[Any, str], Any]:
    """A field reader that runs a document's ``from_dict`` and prefixes its error paths.

    A building inside a project that names ``levels[0].height_m`` is reported as
    ``building.levels[0].height_m``, so a field path always leads from the file's top.
    """
    def read(value: Any, path: str):
        try:
            return from_dict(value)
        except DocumentError as exc:
            inner = exc.path
            where = path if not inner else f"{path}{inner}" if inner.startswith("[") else f"{path}.{inner}"
            raise DocumentError(where, exc.message) from None
    return read
