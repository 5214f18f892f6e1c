"""Floor plans of the embedded houses.

Every storey is a corridor running along +x with rooms on both sides (each with a door to the
corridor, some with doors to their neighbour), an optional room at the corridor's west end
(the entryway and a porch outside it on the ground floor) and, at the east end, a stairwell
shared by all storeys. The stair flights alternate direction (a switchback), so consecutive
storeys are linked by one flight each. Coordinates: metres, z up, +y "north".
"""

from __future__ import annotations

import random
from dataclasses import dataclass, field

from altr.data.generate.catalogue import (
    END_ROOMS_UPPER,
    GROUND_POOL,
    GROUND_REQUIRED,
    ROOM_KINDS,
    UPPER_POOL,
    UPPER_REQUIRED,
)

STAIRWELL_WIDTH = 3.0
# Stair flights start/end this far beyond the corridor's walls (inside the stairwell).
FLIGHT_OVERHANG = 1.3
CAMERA_HEIGHT = 1.5


@dataclass
class Room:
    index: int
    kind: str  # key of catalogue.ROOM_KINDS
    floor: int
    x0: float
    y0: float
    x1: float
    y1: float
    z: float  # floor height of the storey

    @property
    def centre(self) -> tuple[float, float]:
        return (self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2

    def contains(self, x: float, y: float, margin: float = 0.0) -> bool:
        return (self.x0 + margin <= x <= self.x1 - margin) and (self.y0 + margin <= y <= self.y1 - margin)


@dataclass
class Door:
    rooms: tuple[int, int]
    floor: int
    x: float
    y: float
    open_plan: bool = False  # a wide opening rather than a door: no doorway viewpoint


@dataclass
class Flight:
    """A stair flight from storey `floor` to `floor + 1` at x = `x`, from y0 (bottom) to y1."""

    floor: int
    x: float
    y0: float
    y1: float


@dataclass
class Layout:
    floors: int
    floor_height: float
    corridor_width: float
    x_end: float  # east end of every corridor; the stairwell lies in [x_end, x_end + 3]
    rooms: list[Room] = field(default_factory=list)
    doors: list[Door] = field(default_factory=list)
    flights: list[Flight] = field(default_factory=list)
    corridor: dict[int, int] = field(default_factory=dict)  # floor -> room index
    stairwell: dict[int, int] = field(default_factory=dict)  # floor -> room index

    def add_room(self, kind: str, floor: int, x0: float, y0: float, x1: float, y1: float) -> Room:
        room = Room(len(self.rooms), kind, floor, x0, y0, x1, y1, floor * self.floor_height)
        self.rooms.append(room)
        return room


@dataclass(frozen=True)
class LayoutSpec:
    floors: tuple[int, ...]  # choices for the number of storeys
    rooms_per_side: tuple[int, int]  # inclusive range
    depth: tuple[float, float] = (3.6, 5.5)


_DAY_ROOMS = {"kitchen", "dining", "living", "family"}
_ENSUITE = {("bedroom", "bathroom"), ("bedroom", "closet"), ("bedroom", "toilet")}


def _side_kinds(rng: random.Random, floor: int, count: int) -> list[str]:
    required, pool = (GROUND_REQUIRED, GROUND_POOL) if floor == 0 else (UPPER_REQUIRED, UPPER_POOL)
    kinds = list(required) if floor <= 1 else [rng.choice(required)]
    while len(kinds) < count:
        kinds.append(rng.choice(pool))
    rng.shuffle(kinds)
    return kinds


def _neighbour_door_probability(a: str, b: str) -> float:
    if a in _DAY_ROOMS and b in _DAY_ROOMS:
        return 0.7
    if (a, b) in _ENSUITE or (b, a) in _ENSUITE:
        return 0.6
    return 0.15


def build_layout(rng: random.Random, spec: LayoutSpec) -> Layout:
    floors = rng.choice(spec.floors)
    width = rng.uniform(1.8, 2.4)
    layout = Layout(floors, rng.uniform(2.9, 3.3), width, x_end=0.0)
    # Room kinds and widths first: the longest side of any storey fixes where corridors end.
    plans = []
    for floor in range(floors):
        n_south = rng.randint(*spec.rooms_per_side)
        n_north = rng.randint(*spec.rooms_per_side)
        kinds = _side_kinds(rng, floor, n_south + n_north)
        sides = []
        for kinds_side in (kinds[:n_south], kinds[n_south:]):
            widths = [rng.uniform(*ROOM_KINDS[k].width) for k in kinds_side]
            sides.append((kinds_side, widths, rng.uniform(*spec.depth)))
        plans.append(sides)
    x_end = max(sum(widths) for sides in plans for _, widths, _ in sides)
    layout.x_end = x_end
    for floor, sides in enumerate(plans):
        _build_storey(rng, layout, floor, sides)
    _build_stairwell(layout)
    return layout


def _build_storey(rng: random.Random, layout: Layout, floor: int, sides) -> None:
    width, x_end = layout.corridor_width, layout.x_end
    x_start = x_end - max(sum(widths) for _, widths, _ in sides)
    corridor = layout.add_room("hallway", floor, x_start, 0.0, x_end, width)
    layout.corridor[floor] = corridor.index
    for side, (kinds, widths, depth) in enumerate(sides):
        y0, y1 = (-depth, 0.0) if side == 0 else (width, width + depth)
        wall_y = 0.0 if side == 0 else width
        x = x_end - sum(widths)
        previous: Room | None = None
        for kind, room_width in zip(kinds, widths, strict=True):
            room = layout.add_room(kind, floor, x, y0, x + room_width, y1)
            door_x = rng.uniform(x + 0.7, x + room_width - 0.7)
            layout.doors.append(Door((corridor.index, room.index), floor, door_x, wall_y))
            if previous is not None and rng.random() < _neighbour_door_probability(previous.kind, kind):
                open_plan = previous.kind in _DAY_ROOMS and kind in _DAY_ROOMS and rng.random() < 0.5
                door_y = rng.uniform(min(y0, y1) + 0.8, max(y0, y1) - 0.8)
                layout.doors.append(Door((previous.index, room.index), floor, x, door_y, open_plan))
            previous = room
            x += room_width
    # West end: the entryway with a porch outside it downstairs, sometimes a room upstairs.
    depth_s, depth_n = sides[0][2], sides[1][2]
    y_lo, y_hi = -min(depth_s, 2.5), width + min(depth_n, 2.5)
    mid_y = width / 2 + rng.uniform(-0.3, 0.3)
    if floor == 0:
        entry_w = rng.uniform(*ROOM_KINDS["entryway"].width)
        entry = layout.add_room("entryway", floor, x_start - entry_w, y_lo, x_start, y_hi)
        layout.doors.append(Door((corridor.index, entry.index), floor, x_start, mid_y, open_plan=True))
        porch_w = rng.uniform(*ROOM_KINDS["porch"].width)
        porch = layout.add_room("porch", floor, entry.x0 - porch_w, y_lo, entry.x0, y_hi)
        layout.doors.append(Door((entry.index, porch.index), floor, entry.x0, width / 2 + rng.uniform(-0.5, 0.5)))
    elif rng.random() < 0.6:
        kind = rng.choice(END_ROOMS_UPPER)
        end_w = rng.uniform(*ROOM_KINDS[kind].width)
        end = layout.add_room(kind, floor, x_start - end_w, y_lo, x_start, y_hi)
        layout.doors.append(Door((corridor.index, end.index), floor, x_start, mid_y))


def _build_stairwell(layout: Layout) -> None:
    width, x_end = layout.corridor_width, layout.x_end
    for floor in range(layout.floors):
        well = layout.add_room(
            "stairs", floor, x_end, -FLIGHT_OVERHANG - 0.6, x_end + STAIRWELL_WIDTH, width + FLIGHT_OVERHANG + 0.6
        )
        layout.stairwell[floor] = well.index
        corridor = layout.corridor[floor]
        layout.doors.append(Door((corridor, well.index), floor, x_end, width / 2, open_plan=True))
    lo, hi = -FLIGHT_OVERHANG, width + FLIGHT_OVERHANG
    for floor in range(layout.floors - 1):
        # Switchback: even flights climb northwards on the west side, odd ones southwards.
        if floor % 2 == 0:
            layout.flights.append(Flight(floor, x_end + 0.75, lo, hi))
        else:
            layout.flights.append(Flight(floor, x_end + STAIRWELL_WIDTH - 0.75, hi, lo))
