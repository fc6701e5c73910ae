"""Moved: the plan's primitives to :mod:`lib.views.plan`, the drawing backend to
:mod:`lib.views.draw`; kept for old imports."""
from lib.views.draw import (Circle, Point, Poly, Prim, Text, draw_on_canvas, hex_rgb, rect_poly, segment,  # noqa: F401
                            to_png, to_svg)
from lib.views.plan import BEAM, COLUMN, DOOR, ROOM_FILLS, WALL, WINDOW, plan_scene, scene_bounds, stair_prims  # noqa: F401
