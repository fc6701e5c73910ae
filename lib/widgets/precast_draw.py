"""The Precast tab's drawing moved to :mod:`lib.views.precast` (pure, drawn by :mod:`lib.views.draw`).

Kept as a re-export so older notebooks that import the geometry helpers from here still run;
there is no SVG writer or colour converter here any more.
"""
from lib.views.precast import KIND_COLOURS, iso_walls, isometric, panel_strips, room_colour  # noqa: F401
