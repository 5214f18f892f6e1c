"""What there is to say about a path: the moves an instruction describes, in order.

A path is cut into moves: a new move starts at the first step, wherever the agent turns by
60 degrees or more, where it enters another room and where it starts on the stairs; a
straight step in the same room extends the current move. Each move knows its turn (relative
to the agent's heading: the record's start heading for the first move, the previous step's
direction afterwards), the rooms it leaves and enters, stairs, and its landmarks: objects
seen along it, in order. The stop knows the final room and the object nearest to it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from altr.data.generate.catalogue import GENERIC_OBJECTS
from altr.data.generate.house import House

TURN_THRESHOLD = math.radians(60)
_GENERIC = {kind.name for kind in GENERIC_OBJECTS} | {"door", "rug"}
# Too small or overhead to steer by.
NOT_LANDMARKS = {"light", "light#switch", "toilet#paper", "chandelier", "bottle", "pillow", "stair"}


def wrap(angle: float) -> float:
    """Angle in (-pi, pi]."""
    out = math.fmod(angle + math.pi, 2 * math.pi)
    if out <= 0:
        out += 2 * math.pi
    return out - math.pi


def heading_to(a: np.ndarray, b: np.ndarray) -> float:
    """Heading from a to b: from +y, clockwise (REFERENCE.md)."""
    return math.atan2(b[0] - a[0], b[1] - a[1])


@dataclass
class Landmark:
    obj: int  # index into House.objects
    name: str
    side: str  # "left", "right", "ahead"
    attribute: str = ""


@dataclass
class Move:
    first_step: int
    last_step: int
    turn: float  # radians, positive = to the right (clockwise)
    room_from: int
    room_to: int
    stairs: str | None = None  # "up" / "down"
    landmarks: list[Landmark] = field(default_factory=list)
    turn_landmark: Landmark | None = None  # an object at the turning point


@dataclass
class Stop:
    room: int
    at_door: bool
    landmark: Landmark | None


@dataclass
class Route:
    moves: list[Move]
    stop: Stop


def _side(bearing: float) -> str | None:
    if abs(bearing) < math.radians(30):
        return "ahead"
    if abs(bearing) > math.radians(135):
        return None  # behind: not a landmark for this move
    return "right" if bearing > 0 else "left"


def _landmark(house: House, vp: int, at: np.ndarray, heading: float, used: set[str]) -> Landmark | None:
    """The most telling object seen from `vp`: room-specific before generic, then nearest;
    never a name already used on this route."""
    best = None
    for k in house.seen[vp]:
        obj = house.objects[k]
        if obj.name in used or obj.name in NOT_LANDMARKS:
            continue
        centre = np.asarray(obj.centre)
        side = _side(wrap(heading_to(at, centre) - heading))
        if side is None:
            continue
        key = (obj.name in _GENERIC, float(np.linalg.norm(centre[:2] - at[:2])), k)
        if best is None or key < best[0]:
            best = (key, Landmark(k, obj.name, side, obj.attribute))
    return None if best is None else best[1]


def describe(house: House, path: list[int], start_heading: float) -> Route:
    pos = house.positions()
    rooms = [house.viewpoints[i].room for i in path]
    headings = [heading_to(pos[a], pos[b]) for a, b in zip(path, path[1:], strict=False)]
    moves: list[Move] = []
    used: set[str] = set()
    previous = start_heading
    for step, (a, b) in enumerate(zip(path, path[1:], strict=False)):
        turn = wrap(headings[step] - previous)
        previous = headings[step]
        dz = pos[b][2] - pos[a][2]
        stairs = None if abs(dz) < 0.5 else ("up" if dz > 0 else "down")
        new_room = rooms[step + 1] != rooms[step]
        current = moves[-1] if moves else None
        starts = (
            current is None
            or abs(turn) >= TURN_THRESHOLD
            or (stairs is not None and current.stairs is None)
            or (current.room_to != current.room_from and new_room)
        )
        if starts:
            current = Move(step, step, turn, rooms[step], rooms[step + 1], stairs)
            if step > 0 and abs(turn) >= TURN_THRESHOLD:
                current.turn_landmark = _landmark(house, a, pos[a], headings[step - 1], used)
                if current.turn_landmark is not None:
                    used.add(current.turn_landmark.name)
            moves.append(current)
        else:
            current.last_step = step
            current.room_to = rooms[step + 1]
            current.stairs = current.stairs or stairs
        if len(current.landmarks) < 2 and stairs is None and current.stairs is None:
            landmark = _landmark(house, b, pos[a], headings[step], used)
            if landmark is not None:
                current.landmarks.append(landmark)
                used.add(landmark.name)
    goal = path[-1]
    stop_landmark = None
    nearest = sorted((k for k in house.seen[goal] if house.objects[k].name not in NOT_LANDMARKS), key=lambda k: (
        house.objects[k].name in _GENERIC,
        float(np.linalg.norm(np.asarray(house.objects[k].centre)[:2] - pos[goal][:2])), k))
    if nearest:
        k = nearest[0]
        stop_landmark = Landmark(k, house.objects[k].name, "ahead", house.objects[k].attribute)
    stop = Stop(rooms[-1], house.viewpoints[goal].kind == "door", stop_landmark)
    return Route(moves, stop)
