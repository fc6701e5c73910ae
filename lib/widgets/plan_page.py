"""The Plan tab: the plan editor with the app's document contract (the Structure page builds on it).

The page is its editor (:class:`lib.widgets.plan_editor.PlanEditor`, a page on the page base):
its one state is a :class:`lib.views.plan.PlanState`, changed by ``commit`` and drawn by
``render``. This module adds what the shell asks of a tab: Open, New, the examples, the project
part, the exports. Exports draw :func:`lib.views.plan_scene.scene` of the state, so the PNG and SVG
show what the canvas shows, in the colouring shown.
"""
from __future__ import annotations

import importlib
import pathlib
import re
from typing import Optional

from lib.model import Building, Level, Materials
from lib.views import plan_scene as S
from lib.views.draw import to_png, to_svg
from lib.widgets.plan_editor import PlanEditor

EXAMPLES_DIR = pathlib.Path(__file__).resolve().parents[2] / "examples" / "buildings"
DEFAULT_EXAMPLE = EXAMPLES_DIR / "02_house_two_storey.json"
# what lib.exchange.MIME says, for when it cannot be imported to ask
EXPORT_MIME = {"dxf": "image/vnd.dxf", "ifc": "application/x-step"}


def blank_building() -> Building:
    """A new plan: one 10 m × 8 m storey of 3 m. Its one slab spans 8 m, the most a slab spans
    (§4.2), so a new plan is stable until the user makes it otherwise; the 12 m × 9 m plan New
    used to give had a 9 m slab and opened as "1 element unstable"."""
    return Building(name="New building", materials=Materials(),
                    levels=(Level(id="L0", height_m=3.0, boundary=(0.0, 0.0, 10.0, 8.0)),))


def load_building(path) -> Building:
    return Building.from_json(pathlib.Path(path).read_bytes())


def _slug(text: str, default: str) -> str:
    s = re.sub(r"[^A-Za-z0-9]+", "_", text or "").strip("_").lower()
    return s or default


class PlanPage(PlanEditor):
    """Plan editor tab for ``Building`` documents.

    Parameters
    ----------
    app : shell
        The app shell.
    building : Building, optional
        The plan to start with (default: the two-storey house example).
    """

    title = "Plan"
    document_types = ("building",)
    project_keys = ("building",)

    def __init__(self, app, building: Optional[Building] = None):
        super().__init__(app, building if building is not None else load_building(DEFAULT_EXAMPLE))

    @property
    def editor(self) -> "PlanPage":
        """The plan editor of this tab, which is the page itself (``App.editor`` reads it)."""
        return self

    # ---- Page contract ----------------------------------------------------------------------
    def set_document(self, doc, label: str = "") -> None:
        if not isinstance(doc, Building):
            raise ValueError(f"the {self.title} tab opens building documents, not {type(doc).__name__} documents")
        self.set_building(doc, label or f"Opened {doc.name or 'the building'}")

    def document(self):
        return self.building

    def new_document(self):
        return blank_building()

    def examples(self):
        return [(p.stem.split("_", 1)[-1].replace("_", " "), str(p)) for p in sorted(EXAMPLES_DIR.glob("*.json"))]

    def project_parts(self) -> dict:
        return {"building": self.building}

    def set_project_parts(self, parts: dict) -> None:
        if parts.get("building") is not None:
            # a project file opened and the work kept in the browser both come here: the words
            # of the step (Undo says them again) fit both
            self.set_document(parts["building"], "Opened the project's plan")

    def exports(self) -> list:
        """DXF (CAD) and IFC (BIM) of the plan through ``lib.exchange`` (imported lazily; none when
        it is not installed). The file is made when asked for, from the document shown then; the
        DXF draws the structural grid when the tab shows it."""
        try:
            exchange = importlib.import_module("lib.exchange")
        except ImportError:
            return []
        building = self.building
        mime = dict(EXPORT_MIME, **getattr(exchange, "MIME", {}))

        def name(fmt: str) -> str:
            if hasattr(exchange, "filename_for"):
                return exchange.filename_for(building, fmt)
            return f"{_slug(building.name, 'building')}.{fmt}"

        def dxf() -> bytes:
            return exchange.export(self.building, "dxf", structure=self.state.view.show_grid)

        def ifc() -> bytes:
            return exchange.export(self.building, "ifc")

        return [("DXF (CAD)", name("dxf"), mime["dxf"], dxf), ("IFC (BIM)", name("ifc"), mime["ifc"], ifc)]

    def _scene(self):
        s = self.state
        v = self.view
        wall_px = max(2.0, s.building.materials.wall_thickness_m * v.transform.scale_px_per_m * 0.5)
        return S.scene(s.building, s.result, s.view, wall_px), v.transform, v.width_px, v.height_px

    def svg(self) -> str:
        return to_svg(*self._scene())

    def png(self) -> bytes:
        return to_png(*self._scene())
