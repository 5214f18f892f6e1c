"""What there is to say about a path: the moves an instruction describes, in order.

A path is cut into moves: a new move starts at the first step, wherever the agent turns by
60 degrees or more, where it enters another room and where it starts on the stairs; a
straight step in the same room extends the current move. Each move knows its turn (relative
to the agent's heading: the record's start heading for the first move, the previous step's
direction afterwards), the rooms it leaves and enters, stairs, its length, and its landmarks:
objects seen along it, in order. A landmark on one side knows its ordinal (the second door on
your left: how many objects of its name were seen on that side so far, in walking order) and a
neighbour in its room ("the lamp near the window"); a move knows which kind of object it passes
several of ("walk past two doors"). The stop knows the final room and the object nearest to it.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np

from altr.data.generate.catalogue import GENERIC_OBJECTS
from altr.data.generate.house import House

TURN_THRESHOLD = math.radians(60)
_GENERIC = {kind.name for kind in GENERIC_OBJECTS} | {"door", "rug"}
# Too small or overhead to steer by.
NOT_LANDMARKS = {"light", "light#switch", "toilet#paper", "chandelier", "bottle", "pillow", "stair", "vent",
                 "soap#dispenser", "detergent", "projector", "candle", "kettle", "toaster", "telephone"}
NEAR_RANGE = 1.5  # metres between a landmark and the neighbour that describes it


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
    ordinal: int = 0  # k-th object of this name seen on this side along the path (0: ahead / unknown)
    near: str = ""  # name of the closest other object in its room within NEAR_RANGE, or ""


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
    length: float = 0.0  # metres walked
    passed: tuple[str, int] | None = None  # (name, how many) of the kind passed most often, if >= 2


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
    """The most telling object seen from `vp`: room-specific before generic, then nearest
    (distance over salience); never a name already used on this route."""
    best = None
    for k in house.seen[vp]:
        obj = house.objects[k]
        if obj.name in used or obj.name in NOT_LANDMARKS:
            continue
        centre = np.asarray(obj.centre)
        side = _side(wrap(heading_to(at, centre) - heading))
        if side is None:
            continue
        key = (obj.name in _GENERIC, float(np.linalg.norm(centre[:2] - at[:2])) / obj.salience, k)
        if best is None or key < best[0]:
            best = (key, Landmark(k, obj.name, side, obj.attribute))
    return None if best is None else best[1]


def _near(house: House, k: int) -> str:
    obj = house.objects[k]
    centres = house.object_centres
    best = None
    for j in house.room_objects[obj.room]:
        other = house.objects[j]
        if j == k or other.name == obj.name or other.name in NOT_LANDMARKS:
            continue
        d = float(np.hypot(*(centres[j, :2] - centres[k, :2])))
        if d <= NEAR_RANGE and (best is None or (d, j) < best[0]):
            best = ((d, j), other.name)
    return "" if best is None else best[1]


def _countable(name: str) -> bool:
    return not name.endswith("s") and name not in NOT_LANDMARKS


def describe(house: House, path: list[int], start_heading: float) -> Route:
    pos = house.viewpoint_positions
    centres = house.object_centres
    rooms = [house.viewpoints[i].room for i in path]
    headings = [heading_to(pos[a], pos[b]) for a, b in zip(path, path[1:], strict=False)]
    moves: list[Move] = []
    used: set[str] = set()
    # (name, side) -> objects of that name seen on that side so far, in walking order.
    encountered: dict[tuple[str, str], list[int]] = {}
    passed_in_move: dict[int, set[int]] = {}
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
            assert current is not None  # step 0 always starts a move
            current.last_step = step
            current.room_to = rooms[step + 1]
            current.stairs = current.stairs or stairs
        current.length += float(np.linalg.norm(pos[b] - pos[a]))
        seen = [k for k in house.seen[b] if house.objects[k].name not in NOT_LANDMARKS]
        beside = []
        if seen:
            rel = centres[seen, :2] - pos[a][:2]
            along = rel @ np.array([math.sin(headings[step]), math.cos(headings[step])])
            bearing = np.arctan2(rel[:, 0], rel[:, 1]) - headings[step]
            for k, ahead, angle in zip(seen, along.tolist(), bearing.tolist(), strict=True):
                side = _side(wrap(angle))
                if side in ("left", "right"):
                    beside.append((ahead, k, side))
        for _, k, side in sorted(beside):
            seen_here = encountered.setdefault((house.objects[k].name, side), [])
            if k not in seen_here:
                seen_here.append(k)
            passed_in_move.setdefault(len(moves) - 1, set()).add(k)
        if len(current.landmarks) < 2 and stairs is None and current.stairs is None:
            landmark = _landmark(house, b, pos[a], headings[step], used)
            if landmark is not None:
                landmark.near = _near(house, landmark.obj)
                order = encountered.get((landmark.name, landmark.side), [])
                landmark.ordinal = order.index(landmark.obj) + 1 if landmark.obj in order else 0
                current.landmarks.append(landmark)
                used.add(landmark.name)
    for m, move in enumerate(moves):
        counts = Counter(house.objects[k].name for k in passed_in_move.get(m, ()))
        common = [(n, name) for name, n in counts.items() if n >= 2 and _countable(name)]
        if common:
            n, name = max(common)
            move.passed = (name, n)
    goal = path[-1]
    stop_landmark = None
    nearest = sorted((k for k in house.seen[goal] if house.objects[k].name not in NOT_LANDMARKS), key=lambda k: (
        house.objects[k].name in _GENERIC,
        float(np.linalg.norm(np.asarray(house.objects[k].centre)[:2] - pos[goal][:2])), k))
    if nearest:
        k = nearest[0]
        stop_landmark = Landmark(k, house.objects[k].name, "ahead", house.objects[k].attribute,
                                 near=_near(house, k))
    stop = Stop(rooms[-1], house.viewpoints[goal].kind == "door", stop_landmark)
    return Route(moves, stop)
