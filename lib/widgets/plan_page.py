"""The first tab: the plan editor as a page of the app."""
from __future__ import annotations

import pathlib
from typing import Optional

from lib.model import Building, Level, Materials
from lib.render import plan_scene, to_png, to_svg
from lib.widgets.page import Page
from lib.widgets.plan_editor import PlanEditor

EXAMPLES_DIR = pathlib.Path(__file__).resolve().parents[2] / "examples" / "buildings"
DEFAULT_EXAMPLE = EXAMPLES_DIR / "02_house_two_storey.json"


def blank_building() -> Building:
    return Building(name="New building", materials=Materials(),
                    levels=(Level(id="L0", height_m=3.0, boundary=(0.0, 0.0, 12.0, 9.0)),))


def load_building(path) -> Building:
    return Building.from_json(pathlib.Path(path).read_bytes())


class PlanPage(Page):
    """Plan editor tab for ``Building`` documents."""

    title = "Plan"
    document_types = ("building",)

    def __init__(self, app, editor: Optional[PlanEditor] = None):
        super().__init__(app)
        self.editor = editor or PlanEditor(load_building(DEFAULT_EXAMPLE), app.status, app.error,
                                           on_change=lambda _e: self.changed())
        self.widget = self.editor.widget

    def set_document(self, doc) -> None:
        if not isinstance(doc, Building):
            raise ValueError("the plan editor opens building documents")
        self.editor.set_building(doc)

    def document(self):
        return self.editor.building

    def new_document(self):
        return blank_building()

    def examples(self):
        return [(p.stem.split("_", 1)[-1].replace("_", " "), str(p)) for p in sorted(EXAMPLES_DIR.glob("*.json"))]

    def overlay_prims(self) -> list:
        """Primitives drawn over the plan in exports (a subclass adds its analysis)."""
        return []

    def _scene(self):
        ed = self.editor
        prims = list(plan_scene(ed.building, ed.level_index)) + list(self.overlay_prims())
        return prims, ed.view.transform, ed.view.width_px, ed.view.height_px

    def svg(self) -> str:
        return to_svg(*self._scene())

    def png(self) -> bytes:
        return to_png(*self._scene())
