"""Precast: interior layouts for precast concrete buildings (Liu, Yang, AlHalawani, Mitra 2013).

A room program (areas, connections, outline, storeys, panel library) becomes a layout of
rectangular rooms (§4), which the designer edits by dragging walls and swapping rooms;
each edit is followed by proxy optimization (§5.2) and regeneration (§5.3), and the walls
are cast with precast panels with as few cut panels as possible (§6).

Modules, by the paper's sections: ``partition`` (§4), ``proxy`` (§5.2), ``regenerate``
(§5.3), ``pipeline`` (§5.1 and the whole pipeline), ``fill`` and ``casting`` (§6), ``layout``
(the layout, its walls and connections, and the export to a ``Building``).

References
----------
H. Liu, Y.-L. Yang, S. AlHalawani, N. J. Mitra. Constraint-aware interior layout
exploration for precast concrete-based buildings. The Visual Computer 29 (2013) 663–673.
doi:10.1007/s00371-013-0825-2
"""
from .casting import CastingResult, cast_layout, segment_types
from .pipeline import (LayoutResult, apply_swap, apply_wall_move, cast_input, find_segment, fit_outline, generate_layout,
                      layout_variations, move_wall, reconnect, recast, run_pipeline, swap_rooms)
from .fill import Fill, Filler, fill_layer, fill_layer_milp, fill_layers_shared_milp
from .layout import WallSegment, layout_to_building, missing_adjacencies, wall_segments
from lib.model.layout import Layout, PlacedRoom
from .partition import initial_layout
from .proxy import ProxyResult, optimize_proxies
from .regenerate import RegenerationResult, regenerate

__all__ = ["CastingResult", "Fill", "Filler", "Layout", "LayoutResult", "PlacedRoom", "ProxyResult",
           "RegenerationResult", "WallSegment", "apply_swap", "apply_wall_move", "cast_input", "cast_layout",
           "fill_layer", "fill_layer_milp", "fill_layers_shared_milp", "find_segment", "fit_outline",
           "generate_layout", "initial_layout", "layout_to_building", "layout_variations", "missing_adjacencies",
           "move_wall", "optimize_proxies", "recast", "reconnect", "regenerate", "run_pipeline", "segment_types",
           "swap_rooms", "wall_segments"]
