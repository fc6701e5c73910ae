"""Writes the foundation example buildings 01-03: `PYTHONPATH=. python examples/buildings/make_examples.py`."""
from lib.model import Building, Level, Materials, Opening, Projection, Room, Stair, Void

def save(b, name):
    open(f"examples/buildings/{name}", "w").write(b.to_json() + "\n")

# 01: a one-storey house, 12 x 9 m, a bay window projection
house = Building(name="One-storey house", materials=Materials(), levels=(Level(
    id="L0", height_m=3.0, boundary=(0.0, 0.0, 12.0, 9.0),
    projections=(Projection("P1", (4.0, 9.0, 8.0, 10.2)),),
    rooms=(Room("R1", (0.0, 0.0, 7.0, 5.0), "Living"), Room("R2", (7.0, 0.0, 12.0, 5.0), "Kitchen"),
           Room("R3", (0.0, 5.0, 4.0, 9.0), "Bedroom"), Room("R4", (4.0, 5.0, 8.0, 10.2), "Bedroom"),
           Room("R5", (8.0, 5.0, 12.0, 9.0), "Bath")),
    openings=(Opening("D1", "door", "boundary", "south", 2.5, 1.0, 2.1),
              Opening("W1", "window", "boundary", "south", 8.5, 1.5, 1.2, 0.9),
              Opening("W2", "window", "boundary", "west", 6.0, 1.2, 1.2, 0.9),
              Opening("W3", "window", "P1", "north", 1.2, 1.6, 1.2, 0.9),
              Opening("W4", "window", "boundary", "east", 6.2, 1.0, 1.2, 0.9)),
),))
save(house, "01_house_one_storey.json")

# 02: a two-storey house with a stair and the void above it. Sized so every rule of the
# Structure tool holds: rooms under 8 m, a straight stair long enough for its storey at a
# constant slope, the void above it leaving 2 m of head-room, segments 0 or > 0.8 m apart.
from lib.solvers.structural.rules import headroom_rect

s1 = Stair("S1", (6.0, 1.0, 7.2, 6.85), "+y", 0.5)
g = Level(id="L0", height_m=2.9, boundary=(0.0, 0.0, 10.0, 7.9),
          rooms=(Room("G1", (0.0, 0.0, 6.0, 4.5), "Living"), Room("G2", (0.0, 4.5, 6.0, 7.9), "Kitchen"),
                 Room("G3", (6.0, 0.0, 10.0, 7.9), "Hall")),
          stairs=(s1,),
          openings=(Opening("GD1", "door", "boundary", "south", 8.0, 1.0, 2.1),
                    Opening("GW1", "window", "boundary", "south", 2.0, 2.0, 1.4, 0.8),
                    Opening("GW2", "window", "boundary", "north", 2.0, 1.5, 1.2, 0.9)))
u = Level(id="L1", height_m=2.8, boundary=(0.0, 0.0, 10.0, 7.9),
          rooms=(Room("U1", (0.0, 0.0, 6.0, 4.5), "Bedroom"), Room("U2", (0.0, 4.5, 6.0, 7.9), "Bedroom"),
                 Room("U3", (7.2, 3.5, 10.0, 7.9), "Bedroom"), Room("U4", (7.2, 0.0, 10.0, 3.5), "Bath"),
                 Room("U5", (6.0, 0.0, 7.2, 7.9), "Landing")),
          voids=(Void("V1", headroom_rect(s1, g.height_m)),),
          openings=(Opening("UW1", "window", "boundary", "south", 1.5, 1.5, 1.2, 0.9),
                    Opening("UW2", "window", "boundary", "north", 1.5, 1.5, 1.2, 0.9),
                    Opening("UW3", "window", "boundary", "east", 4.5, 1.5, 1.2, 0.9)))
save(Building(name="Two-storey house", levels=(g, u)), "02_house_two_storey.json")

# 03: a four-storey block of four flats around a stair core on every floor (after the
# paper's building D), 18 x 12 m, storeys of 3 m.
levels = []
for i in range(4):
    stair = Stair(f"S{i}", (7.5, 1.0, 8.7, 7.0), "+y", 0.5)
    stairs = (stair,) if i < 3 else ()
    voids = (Void(f"V{i}", headroom_rect(Stair("x", (7.5, 1.0, 8.7, 7.0), "+y", 0.5), 3.0)),) if i > 0 else ()
    levels.append(Level(
        id=f"L{i}", height_m=3.0, boundary=(0.0, 0.0, 18.0, 12.0),
        projections=(Projection(f"P{i}a", (2.0, -1.2, 5.5, 0.0)), Projection(f"P{i}b", (12.5, -1.2, 16.0, 0.0))),
        rooms=(Room(f"A{i}", (0.0, 0.0, 7.5, 6.0), "Flat A living"), Room(f"B{i}", (10.5, 0.0, 18.0, 6.0), "Flat B living"),
               Room(f"C{i}", (0.0, 6.0, 7.5, 12.0), "Flat A bedrooms"), Room(f"D{i}", (10.5, 6.0, 18.0, 12.0), "Flat B bedrooms"),
               Room(f"H{i}", (7.5, 0.0, 10.5, 7.9), "Stair hall"), Room(f"K{i}", (7.5, 7.9, 10.5, 12.0), "Lobby")),
        stairs=stairs, voids=voids,
        openings=tuple(Opening(f"W{i}{k}", "window", "boundary", "north", o, 1.5, 1.4, 0.9)
                       for k, o in enumerate((2.0, 5.0, 11.5, 14.5))) +
                 ((Opening(f"E{i}", "door", "boundary", "south", 9.0, 1.2, 2.2),) if i == 0 else ())))
save(Building(name="Four-storey block", levels=tuple(levels)), "03_block_four_storey.json")
