"""Writes look-alikes of Steiner et al. 2016's buildings A-D (Fig. 7, Table 2) as examples 11-14, and 15.

Run from the repository root: ``python examples/buildings/make_structure_examples.py``. The
paper shows the buildings only as figures; these plans follow their descriptions (A: one
floor, only boundary walls, few projections; B and C: one floor, many projections and rooms;
D: four storeys with a stair core and voids) and carry Table 2's constants. Each one passes
the consistency check unchanged; the voids above the stairs are the ones the check generates.
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from lib.model import Building, Level, Materials, Opening, Projection, Room, Stair, apply_preset  # noqa: E402
from lib.solvers.structural import consistency_check  # noqa: E402

HERE = Path(__file__).resolve().parent


def win(i, host, side, offset, width=1.5):
    return Opening(i, "window", host, side, offset, width, 1.3, 0.9)


def door(i, host, side, offset, width=1.0):
    return Opening(i, "door", host, side, offset, width, 2.1, 0.0)


def save(b: Building, name: str) -> None:
    r = consistency_check(b)
    b = r.building
    assert not r.violations, (name, r.violations)
    again = consistency_check(b)
    assert not again.adjusted and not again.violations, (name, again.adjusted, again.violations)
    (HERE / name).write_text(b.to_json() + "\n")
    print(name, "written; generated:", ", ".join(r.adjusted) or "nothing")


# A: one floor whose only load-bearing walls are the boundary, two projections
A = Building(name="Building A (look-alike)", levels=(Level(
    id="A0", height_m=3.0, boundary=(0.0, 0.0, 18.0, 10.0),
    projections=(Projection("AP1", (6.0, 10.0, 11.0, 11.6)), Projection("AP2", (2.0, -1.4, 6.0, 0.0))),
    openings=(door("AD1", "boundary", "south", 6.6, 1.2), win("AW1", "boundary", "south", 14.6),
              win("AW2", "AP1", "north", 1.2, 2.0), win("AW3", "boundary", "east", 5.6, 1.2),
              win("AW4", "boundary", "west", 5.6, 1.2), win("AW5", "AP2", "south", 1.0, 2.0)),
),))
save(apply_preset(A, "A"), "11_building_A.json")

# B: one floor, many projections and rooms around a large open hall
B = Building(name="Building B (look-alike)", levels=(Level(
    id="B0", height_m=3.0, boundary=(0.0, 0.0, 32.0, 18.0),
    projections=(Projection("BP1", (3.0, -1.5, 8.0, 0.0)), Projection("BP2", (13.0, -2.0, 19.0, 0.0)),
                 Projection("BP3", (24.0, -1.5, 29.0, 0.0)), Projection("BP4", (32.0, 4.0, 33.5, 10.0)),
                 Projection("BP5", (-1.5, 9.0, 0.0, 14.0)), Projection("BP6", (10.0, 18.0, 16.0, 19.8)),
                 Projection("BP7", (21.0, 18.0, 26.0, 19.5))),
    rooms=(Room("BR1", (0.0, 12.0, 6.0, 18.0), "Office"), Room("BR2", (6.0, 12.0, 10.0, 18.0), "Office"),
           Room("BR3", (26.0, 12.0, 32.0, 18.0), "Office"), Room("BR4", (26.0, 0.0, 32.0, 6.0), "Store"),
           Room("BR5", (0.0, 0.0, 5.0, 5.0), "Kitchen"), Room("BR6", (10.0, 18.0, 16.0, 19.8), "Bay")),
    openings=(door("BD1", "BP2", "south", 2.0, 2.0), win("BW1", "BP1", "south", 1.5, 2.0),
              win("BW2", "BP3", "south", 1.5, 2.0), win("BW3", "BP4", "east", 2.0, 2.0),
              win("BW4", "BP5", "west", 1.5, 2.0), win("BW5", "BP6", "north", 2.0, 2.0),
              win("BW6", "BP7", "north", 1.5, 2.0), win("BW7", "boundary", "north", 2.0),
              win("BW8", "boundary", "east", 13.0), win("BW9", "boundary", "south", 9.5, 2.0)),
),))
save(apply_preset(B, "B"), "12_building_B.json")

# C: one floor, projections on three sides, rooms along two walls and a living hall
C = Building(name="Building C (look-alike)", levels=(Level(
    id="C0", height_m=3.0, boundary=(0.0, 0.0, 24.0, 15.0),
    projections=(Projection("CP1", (4.0, -1.5, 9.0, 0.0)), Projection("CP2", (15.0, -1.2, 20.0, 0.0)),
                 Projection("CP3", (24.0, 5.0, 25.5, 11.0)), Projection("CP4", (8.0, 15.0, 14.0, 16.5))),
    rooms=(Room("CR1", (0.0, 9.0, 6.0, 15.0), "Bedroom"), Room("CR2", (6.0, 9.0, 8.0, 15.0), "Bath"),
           Room("CR3", (18.0, 9.0, 24.0, 15.0), "Bedroom"), Room("CR4", (18.0, 0.0, 24.0, 5.0), "Kitchen")),
    openings=(door("CD1", "CP1", "south", 1.5, 1.5), win("CW1", "CP2", "south", 1.5, 2.0),
              win("CW2", "CP3", "east", 2.0, 2.0), win("CW3", "CP4", "north", 2.0, 2.0),
              win("CW4", "boundary", "west", 4.0), win("CW5", "boundary", "north", 2.0)),
),))
save(apply_preset(C, "C"), "13_building_C.json")

# D: four storeys, flats around a stair core; rooms differ between floors, so only the walls
# present on every floor carry loads
levels = []
for i in range(4):
    common = (Room(f"D{i}K", (9.0, 4.0, 13.4, 11.0), "Stair core"),
              Room(f"D{i}B", (16.0, 7.0, 23.0, 13.0), "Flat B bedrooms"))
    extra = ((Room(f"D{i}C", (0.0, 7.0, 6.0, 13.0), "Flat A bedrooms"), Room(f"D{i}A", (0.0, 0.0, 7.0, 6.0), "Flat A living"))
             if i % 2 == 0 else
             (Room(f"D{i}E", (16.0, 0.0, 23.0, 6.0), "Flat B living"),))
    stairs = (Stair(f"D{i}S", (9.0, 4.0, 10.2, 10.05), "+y", 0.5),) if i < 3 else ()
    levels.append(Level(
        id=f"D{i}", height_m=3.0, boundary=(0.0, 0.0, 23.0, 13.0),
        projections=(Projection(f"D{i}P1", (2.0, -1.2, 6.0, 0.0)), Projection(f"D{i}P2", (16.0, -1.2, 20.0, 0.0))),
        rooms=common + extra, stairs=stairs,
        openings=(win(f"D{i}W1", "boundary", "north", 2.6), win(f"D{i}W2", "boundary", "north", 17.6),
                  win(f"D{i}W3", f"D{i}P1", "south", 1.0, 2.0), win(f"D{i}W4", f"D{i}P2", "south", 1.0, 2.0)) +
                 ((door(f"D{i}D", "boundary", "south", 10.6, 1.2),) if i == 0 else ())))
save(apply_preset(Building(name="Building D (look-alike)", levels=tuple(levels)), "D"), "14_building_D.json")

# Weak walls (not in the paper): three storeys of 3 x 3 rooms of 5 m with doors between them and
# C_wall 300 kN/m². A wall bears 75 kN/m and each ceiling puts 62.5 kN/m on an inner wall, so the
# floors below the top carry more than their walls bear, and columns in their slabs cannot take
# the walls above off them: the optimizer adds nothing and says which C_wall would do.
weak_levels = []
for s in range(3):
    rooms = tuple(Room(f"W{s}R{i}{j}", (5.0 * i, 5.0 * j, 5.0 * i + 5.0, 5.0 * j + 5.0), "Room")
                  for i in range(3) for j in range(3))
    doors = tuple(door(f"W{s}D{i}{j}", f"W{s}R{i}{j}", "east", 2.0, 0.9) for i in range(2) for j in range(3))
    windows = tuple(win(f"W{s}W{i}", "boundary", "south", 1.75 + 5.0 * i) for i in range(3))
    weak_levels.append(Level(id=f"W{s}", height_m=3.0, boundary=(0.0, 0.0, 15.0, 15.0), rooms=rooms,
                             openings=doors + windows))
save(Building(name="Weak walls (C_wall 300 kN/m²)", levels=tuple(weak_levels),
              materials=Materials(C_col_kN=3000.0, C_wall_kN_m2=300.0)), "15_weak_walls.json")
