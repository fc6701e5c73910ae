"""The ``Program`` document: the room program that both layout tools read.

A program lists rooms with target areas (m²) and which rooms must connect; the Precast
tool (Liu et al. 2013) also reads the outline, storeys, the precast panel library and
the cost weights, and the Irregular tool (Hua 2016) reads template sizes and the image
scale. Rooms are referred to by ``name`` (unique); ``id`` defaults to the name.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional

from ._document import Document
from ._read import (DocumentError, Fields, fixed, identifier, list_of, nonnegative_int, positive, positive_int, size2,
                    string, unique_ids)

ROOM_KINDS = ("living", "dining", "kitchen", "bedroom", "study", "bath", "toilet", "laundry", "storage",
              "hall", "entry", "porch", "stair", "balcony", "office", "meeting", "room")

# The words people write for the kinds the layout tools rank (lower case, single spaces).
KIND_SYNONYMS = {
    "living": ("lounge", "living room", "livingroom", "sitting room", "family room", "family", "salon",
               "day room", "common room"),
    "dining": ("dining room", "diningroom", "eating", "dinette"),
    "kitchen": ("kitchenette", "cooking", "galley"),
    "bedroom": ("bed", "bed room", "master bedroom", "master", "guest room", "guestroom", "guest bedroom",
                "sleeping", "sleeping room", "nursery", "kids room", "children's room", "childrens room", "dormitory"),
    "study": ("library", "den", "work room", "workroom", "home office", "studio"),
    "bath": ("bathroom", "bath room", "shower", "shower room", "ensuite", "en suite", "washroom", "wet room"),
    "toilet": ("wc", "w c", "lavatory", "loo", "restroom", "powder room", "toilets", "water closet"),
    "laundry": ("utility", "utility room", "laundry room", "wash room"),
    "storage": ("store", "storeroom", "store room", "closet", "pantry", "cupboard", "wardrobe", "box room",
                "depot", "archive", "walk in closet"),
    "hall": ("corridor", "hallway", "passage", "passageway", "circulation", "landing", "gallery"),
    "entry": ("entrance", "foyer", "lobby", "vestibule", "entrance hall", "reception", "mudroom", "mud room"),
    "porch": ("veranda", "verandah", "stoop"),
    "stair": ("stairs", "staircase", "stairwell", "stair well", "stairway"),
    "balcony": ("terrace", "loggia", "deck"),
    "office": ("workspace", "work space", "open office", "open plan office", "cubicle"),
    "meeting": ("meeting room", "conference", "conference room", "boardroom", "board room", "seminar room"),
    "room": ("other", "plain", "generic", "space", "multipurpose", "multi purpose", ""),
}
_KIND_OF_WORD = {w: k for k, words in KIND_SYNONYMS.items() for w in (k, *words)}


def room_kind(word: str) -> tuple[str, bool]:
    """The ranked kind a program's word names, and whether the word was recognised.

    Case, spaces, hyphens, underscores, trailing digits and a plural ``s`` are ignored;
    a word the tools do not know is a plain ``"room"``.

    Examples
    --------
    >>> room_kind("Bathroom"), room_kind("WC"), room_kind("living_room"), room_kind("Bedroom 2")
    (('bath', True), ('toilet', True), ('living', True), ('bedroom', True))
    >>> room_kind("gym")
    ('room', False)
    """
    w = " ".join(word.lower().replace("-", " ").replace("_", " ").replace(".", " ").split())
    w = w.rstrip("0123456789 ")
    for cand in (w, w[:-1] if w.endswith("s") else None):
        if cand is not None and cand in _KIND_OF_WORD:
            return _KIND_OF_WORD[cand], True
    return "room", False


@dataclass(frozen=True)
class ProgramRoom:
    """A room of the program.

    ``kind`` is one of ``ROOM_KINDS``, the kinds the tools rank (windows, entrances, the
    aspect term, stairs). A program may use other words: ``from_dict`` reads synonyms
    (``"bathroom"``, ``"wc"``, ``"corridor"``, ``"lounge"``, ``"bed"``, …) as their kind and
    any other word as a plain ``"room"``, and keeps the word as written in ``kind_word``, so
    the file saves back as it was and :meth:`Program.kind_notes` can say what was read.
    """

    name: str
    area_m2: float
    kind: str = "room"
    storey: int = 0
    width_m: Optional[float] = None
    depth_m: Optional[float] = None
    id: str = ""
    kind_word: str = ""

    def __post_init__(self):
        if not self.id:
            object.__setattr__(self, "id", self.name)
        if self.kind not in ROOM_KINDS:  # a word given in code: read it as in a file
            word = self.kind
            object.__setattr__(self, "kind", room_kind(word)[0])
            object.__setattr__(self, "kind_word", self.kind_word or word)

    def to_dict(self) -> dict:
        word = self.kind_word if self.kind_word and room_kind(self.kind_word)[0] == self.kind else ""
        return {"id": self.id, "name": self.name, "kind": word or self.kind, "area_m2": self.area_m2,
                "storey": self.storey, "width_m": self.width_m, "depth_m": self.depth_m}

    @property
    def kind_note(self) -> str:
        """A plain sentence saying how a word that is not a ranked kind was read ("" if none)."""
        if not self.kind_word:
            return ""
        kind, known = room_kind(self.kind_word)
        if kind != self.kind:  # the kind was changed after reading: the word no longer applies
            return ""
        if known:
            return f"{self.name}: “{self.kind_word}” is read as the kind {kind}"
        return (f"{self.name}: “{self.kind_word}” is not a kind the layout tools rank; it is laid out as a plain "
                f"room (kinds: {', '.join(ROOM_KINDS)})")

    @classmethod
    def from_dict(cls, data, path: str) -> "ProgramRoom":
        f = Fields(data, path)
        word = f.get("kind", string, "room")
        kind = word if word in ROOM_KINDS else room_kind(word)[0]
        out = cls(name=f.get("name", identifier), area_m2=f.get("area_m2", positive), kind=kind,
                  storey=f.get("storey", nonnegative_int, 0), width_m=f.get("width_m", positive, None),
                  depth_m=f.get("depth_m", positive, None), id=f.get("id", identifier, ""),
                  kind_word="" if word in ROOM_KINDS else word)
        f.done()
        return out


@dataclass(frozen=True)
class Weights:
    """λ weights of the Precast proxy cost (Liu et al. 2013, eq. 1)."""

    area: float = 1.0
    aspect: float = 1.0
    boundary: float = 1.0
    precast: float = 1.0

    def to_dict(self) -> dict:
        return {"area": self.area, "aspect": self.aspect, "boundary": self.boundary, "precast": self.precast}

    @classmethod
    def from_dict(cls, data, path: str = "weights") -> "Weights":
        f = Fields(data, path)
        from ._read import nonnegative
        out = cls(*(f.get(k, nonnegative, 1.0) for k in ("area", "aspect", "boundary", "precast")))
        f.done()
        return out


def _pair(value, path):
    return fixed(identifier, 2, "name, name")(value, path)


@dataclass(frozen=True)
class Program(Document, type_name="program"):
    rooms: tuple[ProgramRoom, ...]
    adjacency: tuple[tuple[str, str], ...] = ()
    outline_m: Optional[tuple[float, float]] = None
    storeys: int = 1
    panels_m: tuple[float, ...] = (0.6, 0.9, 1.2)
    wall_thickness_m: float = 0.2
    door_m: tuple[float, float] = (0.9, 2.1)
    window_m: tuple[float, float] = (1.2, 1.2)
    scale_m_per_px: float = 0.05
    weights: Weights = field(default_factory=Weights)
    name: str = ""

    def kind_notes(self) -> tuple[str, ...]:
        """How each room kind that is not one of ``ROOM_KINDS`` was read, one sentence each."""
        return tuple(n for n in (r.kind_note for r in self.rooms) if n)

    def room(self, name: str) -> ProgramRoom:
        for r in self.rooms:
            if r.name == name:
                return r
        raise KeyError(name)

    @property
    def __data__(self) -> dict:
        return {"name": self.name,
                "outline_m": list(self.outline_m) if self.outline_m else None, "storeys": self.storeys,
                "rooms": [r.to_dict() for r in self.rooms], "adjacency": [list(p) for p in self.adjacency],
                "panels_m": list(self.panels_m), "wall_thickness_m": self.wall_thickness_m,
                "door_m": list(self.door_m), "window_m": list(self.window_m),
                "scale_m_per_px": self.scale_m_per_px, "weights": self.weights.to_dict()}

    @classmethod
    def __from_data__(cls, f: Fields) -> "Program":
        d = cls.__dataclass_fields__
        return cls(rooms=f.get("rooms", list_of(ProgramRoom.from_dict, min_len=1)),
                   adjacency=f.get("adjacency", list_of(_pair), ()),
                   outline_m=f.get("outline_m", size2, None),
                   storeys=f.get("storeys", positive_int, 1),
                   panels_m=f.get("panels_m", list_of(positive, min_len=1), d["panels_m"].default),
                   wall_thickness_m=f.get("wall_thickness_m", positive, d["wall_thickness_m"].default),
                   door_m=f.get("door_m", size2, d["door_m"].default),
                   window_m=f.get("window_m", size2, d["window_m"].default),
                   scale_m_per_px=f.get("scale_m_per_px", positive, d["scale_m_per_px"].default),
                   weights=f.get("weights", Weights.from_dict, Weights()),
                   name=f.get("name", string, ""))

    def _check(self) -> None:
        unique_ids((r.name, f"rooms[{i}].name") for i, r in enumerate(self.rooms))
        unique_ids((r.id, f"rooms[{i}].id") for i, r in enumerate(self.rooms))
        names = {r.name for r in self.rooms}
        seen_pairs: dict[frozenset, int] = {}
        for i, (a, b) in enumerate(self.adjacency):
            for j, n in enumerate((a, b)):
                if n not in names:
                    raise DocumentError(f"adjacency[{i}][{j}]", f"no room named {n!r} in rooms")
            if a == b:
                raise DocumentError(f"adjacency[{i}]", f"a room cannot connect to itself ({a!r})")
            key = frozenset((a, b))
            if key in seen_pairs:
                raise DocumentError(f"adjacency[{i}]", f"connection {a!r}–{b!r} is listed twice "
                                    f"(also adjacency[{seen_pairs[key]}])")
            seen_pairs[key] = i
        for i, r in enumerate(self.rooms):
            if r.storey >= self.storeys:
                raise DocumentError(f"rooms[{i}].storey", f"storey {r.storey} does not exist "
                                    f"(the program has {self.storeys}; storeys count from 0)")
