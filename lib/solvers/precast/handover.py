"""A layout handed to the Structure tool: which room would break which of its rules.

The Precast tool's layouts go on to the Structure tool (Steiner et al. 2016), whose rules
(§3.2) the paper of this tool (Liu et al. 2013) does not know: every room shorter than
8 m, parallel walls at least 0.8 m apart, a straight stair at most 1.5 m wide with both
panels at a constant slope and a landing as deep as the stair is wide, a void over every
stair. :func:`structure_issues` runs the Structure tool's consistency check on the
building a layout becomes, without its adjustments, and says in plain words, room by
room, what the Structure tab will find, so the Precast tab can say it before sending.

Choices:

- **Without adjustments** (``fix=False``): a rule the Structure tab would fix by moving an
  element (lengthening a stair into the rooms beside it, shortening a 9 m room) changes
  the plan the designer made here, so it is reported like a rule no fix can settle.
- **Rooms by name**: a Structure element is named by the Precast room it comes from (a
  room's rectangles, the stair in a stair room, the void over it), so the words name what
  the designer sees on this tab.
"""
from __future__ import annotations

from dataclasses import dataclass

from lib.model import Building

STOREY_HEIGHT_M = 3.0   # what LayoutResult.building() and Send to Structure use


@dataclass(frozen=True)
class RuleIssue:
    """One Structure rule one room of the layout breaks: the room's name, the rule, a sentence."""

    room: str
    rule: str
    message: str

    def to_dict(self) -> dict:
        return {"room": self.room, "rule": self.rule, "message": self.message}


RULE_WORDS = {"room_size": "longer than 8 m", "stair": "too short for a straight stair",
              "wall_distance": "walls closer than 0.8 m"}


def issues_summary(issues) -> str:
    """``hall2, living0 longer than 8 m; stair0 too short for a straight stair`` (rooms by rule)."""
    by_rule: dict[str, list] = {}
    for i in issues:
        by_rule.setdefault(i.rule, []).append(i.room)
    return "; ".join(f"{', '.join(sorted(set(rooms)))} {RULE_WORDS.get(rule, 'break the ' + rule.replace('_', ' ') + ' rule')}"
                     for rule, rooms in by_rule.items())


def _room_of(building: Building) -> dict[str, str]:
    """Structure element id → the name of the Precast room it comes from."""
    out: dict[str, str] = {}
    for lv in building.levels:
        for r in lv.rooms:
            out[r.id] = r.name or r.id
        for el in tuple(lv.stairs) + tuple(lv.voids):
            x0, y0, x1, y1 = el.rect
            host = next((r for r in lv.rooms if r.rect[0] <= x0 + 1e-6 and r.rect[1] <= y0 + 1e-6
                         and r.rect[2] >= x1 - 1e-6 and r.rect[3] >= y1 - 1e-6), None)
            out[el.id] = (host.name or host.id) if host is not None else el.id
    return out


def _element(building: Building, eid: str):
    for lv in building.levels:
        for kind in ("rooms", "stairs", "voids"):
            for el in getattr(lv, kind):
                if el.id == eid:
                    return lv, kind, el
    return None, None, None


def structure_issues(building: Building) -> tuple[RuleIssue, ...]:
    """What the Structure tab's rules find in a building made from a Precast layout.

    Parameters
    ----------
    building : Building
        ``LayoutResult.building()`` (rooms named after the layout's rooms).

    Returns
    -------
    tuple of RuleIssue
        One per room and rule, in the rules' order; empty when the layout passes every rule.
    """
    from lib.solvers.structural.rules import RuleParams, consistency_check
    p = RuleParams()
    names = _room_of(building)
    out: list[RuleIssue] = []
    seen: set = set()
    for v in consistency_check(building, fix=False).violations:
        room = names.get(v.element, v.element)
        rule = v.rule
        lv, kind, el = _element(building, v.element)
        if rule in ("stair_width", "stair_length", "stair_distance", "stair_void", "void_size") and el is not None:
            host = next((r for r in lv.rooms if r.name == room), None)
            x0, y0, x1, y1 = host.rect if host is not None else el.rect
            a, b = sorted((x1 - x0, y1 - y0))
            width = el.width_m if kind == "stairs" else min(a, p.max_stair_width_m)
            need = lv.height_m / p.slope + width
            rule = "stair"
            text = (f"{room} is {a:.2f} × {b:.2f} m, too short for a straight stair: {width:.2f} m wide, it needs "
                    f"a run of {need:.2f} m for a {lv.height_m:g} m storey (two flights at {p.riser_m * 100:g}/"
                    f"{p.tread_m * 100:g} cm and a landing as deep as the stair is wide); give {room} a longer shape")
        elif rule == "room_size" and el is not None:
            x0, y0, x1, y1 = el.rect
            text = (f"{room} is {max(x1 - x0, y1 - y0):.2f} m long; the Structure rules want every room shorter "
                    f"than {p.max_room_side_m:g} m (split it, or make it squarer)")
        elif rule in ("wall_distance",):
            text = f"{room} has a wall less than {p.min_distance_m:g} m from a parallel one"
        else:
            text = f"{room}: {v.message}"
        if (room, rule) in seen:
            continue
        seen.add((room, rule))
        out.append(RuleIssue(room, rule, text))
    return tuple(out)
