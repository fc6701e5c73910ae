"""The ``IrregularDocument``: the Irregular tab's work (Hua 2016) as one document.

It holds the room program, the wall components (when the tab works from walls rather than an
image) and the image the program is laid on, as the image's file name and its PNG bytes in
base64 (``""`` when the tab has no image of its own, e.g. a built-in example). JSON::

    {"schema": 1, "type": "irregular", "program": {...}, "components": {...} | null,
     "image_name": "sketch.png", "image_png_base64": "iVBORw0..."}

The image is only checked to be base64 of a PNG here; decoding it (size limits, pixels) is the
solver's job (``lib.solvers.irregular.images``), which refuses oversized images before decoding.
"""
from __future__ import annotations

import base64
import binascii
from dataclasses import dataclass
from typing import Optional

from ._document import Document
from ._read import DocumentError, Fields, string
from ._sub import sub_document
from .components import ComponentSet
from .program import Program

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _png_base64(value, path: str) -> str:
    text = string(value, path)
    if not text:
        return ""
    try:
        head = base64.b64decode(text[:16], validate=True)
        base64.b64decode(text, validate=True)
    except (binascii.Error, ValueError):
        raise DocumentError(path, "expected a PNG image in base64 (the text is not base64)") from None
    if not head.startswith(PNG_SIGNATURE):
        raise DocumentError(path, "expected a PNG image in base64 (the bytes are not a PNG)")
    return text


@dataclass(frozen=True)
class IrregularDocument(Document, type_name="irregular"):
    """The Irregular tab's program, wall components and image.

    Parameters
    ----------
    program : Program
        Rooms, connections and the image scale ``scale_m_per_px`` (m per pixel).
    components : ComponentSet or None
        Wall components for synthesis from walls (§2.3), or None.
    image_name : str
        The image's file name as the user chose it ("" for none).
    image_png_base64 : str
        The image as PNG bytes in base64, or "".
    """

    program: Program
    components: Optional[ComponentSet] = None
    image_name: str = ""
    image_png_base64: str = ""

    @property
    def name(self) -> str:
        return self.program.name

    def image_png(self) -> bytes:
        return base64.b64decode(self.image_png_base64) if self.image_png_base64 else b""

    @property
    def __data__(self) -> dict:
        return {"program": self.program.to_dict(),
                "components": self.components.to_dict() if self.components is not None else None,
                "image_name": self.image_name, "image_png_base64": self.image_png_base64}

    @classmethod
    def __from_data__(cls, f: Fields) -> "IrregularDocument":
        return cls(program=f.get("program", sub_document(Program.from_dict)),
                   components=f.get("components", sub_document(ComponentSet.from_dict), None),
                   image_name=f.get("image_name", string, ""),
                   image_png_base64=f.get("image_png_base64", _png_base64, ""))
