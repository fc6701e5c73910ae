"""Moved to :mod:`lib.views.plan` (the Structure tab's pure view); kept for old imports."""
from lib.views.plan import (MIN_SIZE_M, OPENING_DEFAULTS, RECT_KINDS, add_beam, add_column_at,  # noqa: F401
                            add_level, add_opening_at, add_rect_element, element_rect, envelope_sides,
                            hit_element, move_element, plan_items, remove_level, resize_element, set_rect,
                            slide_opening)
from lib.interaction import Hit, distance_to_segment, hit_test, move_rect, resize_rect, snap  # noqa: F401
