"""The envelope every top-level document shares, written once (as COMPAS's ``Data`` does).

A document is a frozen dataclass that inherits :class:`Document` and names its type tag in the
class statement. It writes its own fields in ``__data__`` and reads them in ``__from_data__``;
the base adds and checks the envelope (``schema`` and ``type`` first, in that order) and turns
the result into strict JSON and back::

    @dataclass(frozen=True)
    class Program(Document, type_name="program"):
        rooms: tuple[ProgramRoom, ...]

        @property
        def __data__(self) -> dict:
            return {"rooms": [r.to_dict() for r in self.rooms]}

        @classmethod
        def __from_data__(cls, f: Fields) -> "Program":
            return cls(rooms=f.get("rooms", list_of(ProgramRoom.from_dict, min_len=1)))

This is COMPAS's ``__data__`` / ``__from_data__`` pair and its ``"dtype"`` envelope
(``compas/data/data.py``), with Archistat's ``schema`` and ``type`` in place of ``dtype``.
"""
from __future__ import annotations

from typing import Any, ClassVar

from ._read import SCHEMA_VERSION, Fields, dump_json, header, parse_json


class Document:
    """Base of the documents a file holds (Building, Program, Layout, Assembly, …).

    Subclasses provide
    ------------------
    type_name : str
        The ``"type"`` tag, given in the class statement: ``class Building(Document, type_name="building")``.
    __data__ : property -> dict
        The document's fields as plain JSON data, in file order, without the envelope.
    __from_data__ : classmethod (fields) -> Document
        Reads every field from a :class:`~lib.model._read.Fields` (the envelope already checked).
    _check : method
        Checks that span fields (unique ids, references), run once every field is read and no
        unknown field is left; raises ``DocumentError``. Optional.
    """

    type_name: ClassVar[str]

    def __init_subclass__(cls, type_name: str | None = None, **kwargs):
        super().__init_subclass__(**kwargs)
        if type_name is not None:
            cls.type_name = type_name

    @property
    def __data__(self) -> dict:
        raise NotImplementedError(f"{type(self).__name__} does not say how it is written")

    @classmethod
    def __from_data__(cls, fields: Fields) -> "Document":
        raise NotImplementedError(f"{cls.__name__} does not say how it is read")

    def _check(self) -> None:
        """Checks across fields; none by default."""

    def to_dict(self) -> dict:
        """Plain JSON data: ``{"schema": 1, "type": <type_name>, …fields}``."""
        return {"schema": SCHEMA_VERSION, "type": self.type_name, **self.__data__}

    def to_json(self) -> str:
        """Strict JSON text (a NaN or infinity raises ``ValueError`` rather than being written)."""
        return dump_json(self.to_dict())

    @classmethod
    def from_dict(cls, data: Any) -> "Document":
        """Read parsed JSON data; raises ``DocumentError`` naming the field path."""
        fields = header(data, cls.type_name)
        out = cls.__from_data__(fields)
        fields.done()
        out._check()
        return out

    @classmethod
    def from_json(cls, text: str | bytes) -> "Document":
        """Read JSON text strictly (no NaN, duplicate keys or oversized input); raises ``DocumentError``."""
        return cls.from_dict(parse_json(text))
