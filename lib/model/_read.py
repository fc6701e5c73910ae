"""Strict JSON reading and field validation shared by every document class.

Python's ``json`` accepts ``NaN``/``Infinity``, turns ``1e999`` into ``inf`` and keeps the
last of duplicate keys; each of those is a silent wrong answer for a design document, so
the parser here rejects all of them. Every error names the field path, e.g.
``levels[0].rooms[2].rect: expected x1 > x0, got 3.0 <= 5.0``.
"""
from __future__ import annotations

import json
import math
from typing import Any, Callable, Iterable

SCHEMA_VERSION = 1
MAX_DOCUMENT_BYTES = 8 * 1024 * 1024  # below Voila's 10 MiB websocket message limit
MAX_NESTING = 64


class DocumentError(ValueError):
    """A document that cannot be loaded; ``path`` names the offending field."""

    def __init__(self, path: str, message: str):
        self.path = path
        self.message = message
        super().__init__(f"{path}: {message}" if path else message)


class BadNumber:
    """Stands in for NaN, Infinity or an overflowing literal until a reader names its path."""

    def __init__(self, text: str):
        self.text = text

    def __repr__(self) -> str:
        return self.text


def _reject_constant(name: str) -> BadNumber:
    return BadNumber(f"{name} (not a valid JSON number)")


def _parse_float(text: str):
    value = float(text)
    return value if math.isfinite(value) else BadNumber(f"{text} (overflows to infinity)")


class _Object(dict):
    """A parsed JSON object that remembers the first key it saw twice."""

    duplicate: str | None = None


def _pairs(pairs):
    out = _Object()
    for key, value in pairs:
        if key in out and out.duplicate is None:
            out.duplicate = key
        out[key] = value
    return out


def _first_bad(node, path: str):
    """Path of the first BadNumber or duplicate key anywhere in parsed data."""
    stack = [(node, path)]
    while stack:
        item, where = stack.pop()
        if isinstance(item, BadNumber):
            return where, f"expected a finite number, got {item.text}"
        if isinstance(item, _Object) and item.duplicate is not None:
            key = f"{where}.{item.duplicate}" if where else item.duplicate
            return key, "duplicate key in one JSON object (JSON would silently keep the last)"
        if isinstance(item, dict):
            stack.extend((v, f"{where}.{k}" if where else str(k)) for k, v in reversed(list(item.items())))
        elif isinstance(item, list):
            stack.extend((v, f"{where}[{i}]") for i, v in reversed(list(enumerate(item))))
    return None


def _depth(obj, limit: int) -> int:
    stack = [(obj, 1)]
    deepest = 0
    while stack:
        node, d = stack.pop()
        deepest = max(deepest, d)
        if d > limit:
            return d
        if isinstance(node, dict):
            stack.extend((v, d + 1) for v in node.values())
        elif isinstance(node, list):
            stack.extend((v, d + 1) for v in node)
    return deepest


def parse_json(text: str | bytes, max_bytes: int = MAX_DOCUMENT_BYTES) -> Any:
    """Parse JSON strictly: no NaN/Infinity, no duplicate keys, a size and nesting cap."""
    if isinstance(text, (bytes, bytearray)):
        if len(text) > max_bytes:
            raise DocumentError("", f"file is {len(text)} bytes, over the {max_bytes}-byte limit")
        try:
            text = bytes(text).decode("utf-8-sig")
        except UnicodeDecodeError as exc:
            raise DocumentError("", f"file is not UTF-8 text (byte {exc.start})") from None
    if not isinstance(text, str):
        raise DocumentError("", f"expected JSON text, got {type(text).__name__}")
    text = text.removeprefix("\ufeff")  # a byte-order mark some editors write
    if len(text.encode("utf-8")) > max_bytes:
        raise DocumentError("", f"document is over the {max_bytes}-byte limit")
    if not text.strip():
        raise DocumentError("", "the file is empty")
    try:
        data = json.loads(text, object_pairs_hook=_pairs, parse_constant=_reject_constant,
                          parse_float=_parse_float)
    except DocumentError:
        raise
    except RecursionError:
        raise DocumentError("", "JSON is nested too deeply") from None
    except json.JSONDecodeError as exc:
        # json's "Unterminated string starting at" already ends in "at": say it once
        what = exc.msg[:-3] if exc.msg.endswith(" at") else exc.msg
        raise DocumentError("", f"not valid JSON: {what} at line {exc.lineno} column {exc.colno}") from None
    except ValueError as exc:  # e.g. an integer literal with too many digits
        raise DocumentError("", f"not valid JSON: {exc}") from None
    if _depth(data, MAX_NESTING) > MAX_NESTING:
        raise DocumentError("", f"JSON is nested more than {MAX_NESTING} levels deep")
    bad = _first_bad(data, "")
    if bad is not None:
        raise DocumentError(*bad)
    return data


def dump_json(data: Any) -> str:
    """Strict JSON text (``allow_nan=False``), stable key order as built, 1-space indent."""
    return json.dumps(data, allow_nan=False, indent=1)


def _kind(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, BadNumber):
        return value.text
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, (int, float)):
        return f"{value!r}"
    if isinstance(value, str):
        return f"the string {value!r}" if len(value) < 40 else "a string"
    if isinstance(value, list):
        return f"a list of {len(value)}"
    if isinstance(value, dict):
        return "an object"
    return type(value).__name__


class Fields:
    """Reads one JSON object field by field; ``done()`` rejects unknown keys."""

    def __init__(self, data: Any, path: str, what: str = "an object"):
        if not isinstance(data, dict):
            raise DocumentError(path, f"expected {what}, got {_kind(data)}")
        self.data = data
        self.path = path
        self.seen: set[str] = set()

    def sub(self, key: str) -> str:
        return f"{self.path}.{key}" if self.path else key

    def has(self, key: str) -> bool:
        return key in self.data and self.data[key] is not None

    def get(self, key: str, reader: Callable[[Any, str], Any], default: Any = ...):
        self.seen.add(key)
        if key not in self.data or (self.data[key] is None and default is not ...):
            if default is ...:
                raise DocumentError(self.sub(key), "required field is missing")
            return default
        return reader(self.data[key], self.sub(key))

    def done(self, also_allowed: Iterable[str] = ()) -> None:
        unknown = set(self.data) - self.seen - set(also_allowed)
        if unknown:
            key = sorted(unknown)[0]
            raise DocumentError(self.sub(key), f"unknown field (allowed: {', '.join(sorted(self.seen))})")


def number(value: Any, path: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise DocumentError(path, f"expected a number, got {_kind(value)}")
    value = float(value)
    if not math.isfinite(value):
        raise DocumentError(path, f"expected a finite number, got {value}")
    return value


def positive(value: Any, path: str) -> float:
    value = number(value, path)
    if value <= 0:
        raise DocumentError(path, f"expected a positive size, got {value:g}")
    return value


def nonnegative(value: Any, path: str) -> float:
    value = number(value, path)
    if value < 0:
        raise DocumentError(path, f"expected zero or more, got {value:g}")
    return value


def fraction_open(value: Any, path: str) -> float:
    value = number(value, path)
    if not 0.0 < value < 1.0:
        raise DocumentError(path, f"expected a number between 0 and 1, got {value:g}")
    return value


def integer(value: Any, path: str) -> int:
    if isinstance(value, bool) or not isinstance(value, int):
        if isinstance(value, float) and value.is_integer():
            return int(value)
        raise DocumentError(path, f"expected a whole number, got {_kind(value)}")
    return value


def positive_int(value: Any, path: str) -> int:
    value = integer(value, path)
    if value < 1:
        raise DocumentError(path, f"expected a whole number of at least 1, got {value}")
    return value


def nonnegative_int(value: Any, path: str) -> int:
    value = integer(value, path)
    if value < 0:
        raise DocumentError(path, f"expected a whole number of at least 0, got {value}")
    return value


def string(value: Any, path: str) -> str:
    if not isinstance(value, str):
        raise DocumentError(path, f"expected a string, got {_kind(value)}")
    return value


def identifier(value: Any, path: str) -> str:
    value = string(value, path)
    if not value.strip() or len(value) > 200:
        raise DocumentError(path, "expected a non-empty id of at most 200 characters")
    return value


def boolean(value: Any, path: str) -> bool:
    if not isinstance(value, bool):
        raise DocumentError(path, f"expected true or false, got {_kind(value)}")
    return value


def one_of(*choices: str):
    def read(value: Any, path: str) -> str:
        value = string(value, path)
        if value not in choices:
            raise DocumentError(path, f"expected one of {', '.join(choices)}, got {value!r}")
        return value
    return read


def list_of(reader: Callable[[Any, str], Any], min_len: int = 0, max_len: int | None = None):
    def read(value: Any, path: str) -> tuple:
        if not isinstance(value, list):
            raise DocumentError(path, f"expected a list, got {_kind(value)}")
        if len(value) < min_len:
            raise DocumentError(path, f"expected at least {min_len} items, got {len(value)}")
        if max_len is not None and len(value) > max_len:
            raise DocumentError(path, f"expected at most {max_len} items, got {len(value)}")
        return tuple(reader(item, f"{path}[{i}]") for i, item in enumerate(value))
    return read


def fixed(reader: Callable[[Any, str], Any], n: int, names: str = ""):
    def read(value: Any, path: str) -> tuple:
        if not isinstance(value, list) or len(value) != n:
            what = f"[{names}]" if names else f"{n} items"
            raise DocumentError(path, f"expected {what}, got {_kind(value)}")
        return tuple(reader(item, f"{path}[{i}]") for i, item in enumerate(value))
    return read


def rect(value: Any, path: str) -> tuple[float, float, float, float]:
    """A rectangle ``[x0, y0, x1, y1]`` in metres with x1 > x0 and y1 > y0."""
    x0, y0, x1, y1 = fixed(number, 4, "x0, y0, x1, y1")(value, path)
    if x1 <= x0:
        raise DocumentError(path, f"expected x1 > x0 (a positive width), got x0={x0:g}, x1={x1:g}")
    if y1 <= y0:
        raise DocumentError(path, f"expected y1 > y0 (a positive depth), got y0={y0:g}, y1={y1:g}")
    return (x0, y0, x1, y1)


def size2(value: Any, path: str) -> tuple[float, float]:
    return fixed(positive, 2, "width, height")(value, path)


def point3(value: Any, path: str) -> tuple[float, float, float]:
    return fixed(number, 3, "x, y, z")(value, path)


def header(data: Any, doc_type: str) -> Fields:
    """Check the envelope (``schema`` and optional ``type``) of a top-level document."""
    f = Fields(data, "", f"a {doc_type} document (a JSON object)")
    version = f.get("schema", integer)
    if version > SCHEMA_VERSION:
        raise DocumentError("schema", f"this document uses schema {version}, newer than this version of "
                            f"Archistat understands ({SCHEMA_VERSION}); update Archistat to open it")
    if version < 1:
        raise DocumentError("schema", f"expected schema 1, got {version}")
    kind = f.get("type", string, None)
    if kind is not None and kind != doc_type:
        raise DocumentError("type", f"expected a {doc_type} document, got a {kind!r} document")
    return f


def unique_ids(items: Iterable[tuple[str, str]], seen: dict[str, str] | None = None) -> dict[str, str]:
    """Each (id, path) pair must be new; returns the id → path map."""
    seen = {} if seen is None else seen
    for ident, path in items:
        if ident in seen:
            raise DocumentError(path, f"duplicate id {ident!r} (also used at {seen[ident]})")
        seen[ident] = path
    return seen
