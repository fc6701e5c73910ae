"""Every document writes the same JSON through the one document base as it did before it.

``model_roundtrip_sha256.json`` holds, for each file in ``examples/**.json`` (and for a project
made of one example per tool, and an assembly that keeps its generator), the SHA-256 of the
example as read and of ``load + to_json`` as the per-class ``to_json`` wrote it before the
envelope moved into ``lib/model/_document.py`` (computed with that code, commit 4a54319). The
new code must write the same bytes.

If an example is changed on purpose, its input digest no longer matches and the test says so;
write the digests again with the code of the day (``python tests/foundation/test_model_document_base.py``).
"""
from __future__ import annotations

import hashlib
import json
import math
import pathlib
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
DIGESTS = pathlib.Path(__file__).with_name("model_roundtrip_sha256.json")
PROJECT_PARTS = {"building": "examples/buildings/01_house_one_storey.json",
                 "program": "examples/programs/02_two_bedroom_flat.json",
                 "layout": "examples/exercises/solutions/P1.json",
                 "assembly": "examples/assemblies/01_t_shape.json",
                 "irregular": "examples/exercises/solutions/I2.json"}
PROJECT_KEY = "project of " + ", ".join(PROJECT_PARTS.values())
GENERATED = "examples/assemblies/01_t_shape.json"
GENERATED_KEY = GENERATED + " with a generator"   # no example keeps one; its field sits mid-document


def generated_assembly(root: pathlib.Path):
    """The T-shape example as if a generator had made it (every kind of parameter value)."""
    from dataclasses import replace
    from lib.model import Assembly
    from lib.model.assembly import Generator
    a = Assembly.from_json((root / GENERATED).read_text(encoding="utf-8"))
    return replace(a, generator=Generator("t", (("bar_left_m", 1.5), ("blocks", 3), ("shape", "pointed"),
                                                ("mirrored", True))))


def _sha(text: str) -> str:
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def written(root: pathlib.Path) -> dict[str, dict[str, str]]:
    """``{example path: {"input": sha, "output": sha}}`` with the ``lib`` found at ``root``."""
    from lib.model import Project, load_document
    out = {}
    for path in sorted((root / "examples").rglob("*.json")):
        text = path.read_text(encoding="utf-8")
        out[path.relative_to(root).as_posix()] = {"input": _sha(text), "output": _sha(load_document(text).to_json())}
    parts = {k: load_document((root / p).read_text(encoding="utf-8")) for k, p in PROJECT_PARTS.items()}
    out[PROJECT_KEY] = {"input": "", "output": _sha(Project.of(parts, name="all five").to_json())}
    out[GENERATED_KEY] = {"input": "", "output": _sha(generated_assembly(root).to_json())}
    return out


EXPECTED = json.loads(DIGESTS.read_text(encoding="utf-8"))


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_example_writes_the_bytes_it_wrote_before(name):
    from lib.model import Project, load_document
    want = EXPECTED[name]
    if name == PROJECT_KEY:
        parts = {k: load_document((ROOT / p).read_text(encoding="utf-8")) for k, p in PROJECT_PARTS.items()}
        text = Project.of(parts, name="all five").to_json()
    elif name == GENERATED_KEY:
        text = generated_assembly(ROOT).to_json()
        assert type(generated_assembly(ROOT)).from_json(text).to_json() == text
    else:
        source = (ROOT / name).read_text(encoding="utf-8")
        assert _sha(source) == want["input"], (f"{name} changed since its expected output was written; "
                                               "write the digests again if that was on purpose")
        text = load_document(source).to_json()
    assert _sha(text) == want["output"]


def test_every_example_is_covered():
    found = {p.relative_to(ROOT).as_posix() for p in (ROOT / "examples").rglob("*.json")}
    assert found <= set(EXPECTED), f"examples without an expected output: {sorted(found - set(EXPECTED))}"


def test_every_document_class_inherits_the_one_envelope():
    """to_json / from_json are defined once (the base), not per class."""
    from lib.model import DOCUMENT_TYPES, Document
    for name, cls in DOCUMENT_TYPES.items():
        assert issubclass(cls, Document), name
        assert "to_json" not in vars(cls) and "from_json" not in vars(cls), cls.__name__
        assert cls.to_json is Document.to_json


def test_the_envelope_is_strict_json():
    """A NaN that slipped past the readers (set on a frozen object by force) is refused when written."""
    from lib.model import Building, DocumentError
    b = Building.from_json((ROOT / "examples/buildings/01_house_one_storey.json").read_text())
    object.__setattr__(b.materials, "C_col_kN", math.nan)
    with pytest.raises(ValueError, match="JSON"):
        b.to_json()
    head = json.loads(Building.from_json((ROOT / "examples/buildings/01_house_one_storey.json").read_text()).to_json())
    assert list(head)[:2] == ["schema", "type"] and head["schema"] == 1 and head["type"] == "building"
    with pytest.raises(DocumentError, match="expected a building document, got a 'program' document"):
        Building.from_json('{"schema": 1, "type": "program", "levels": []}')
    with pytest.raises(DocumentError, match="NaN"):
        Building.from_json('{"schema": 1, "levels": [{"id": "L0", "height_m": NaN, "boundary": [0, 0, 1, 1]}]}')


if __name__ == "__main__":
    sys.path.insert(0, str(ROOT))
    DIGESTS.write_text(json.dumps(written(ROOT), indent=1, sort_keys=True) + "\n", encoding="utf-8")
    print(f"wrote {DIGESTS}")
