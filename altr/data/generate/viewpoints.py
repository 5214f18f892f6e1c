"""Viewpoints of a house and its navigation graph.

Viewpoints sit on a jittered grid inside every room (1.5-2.6 m apart), along the corridor, in
every doorway, on every stair flight and in the stairwell hall. Edges ("unobstructed") join
neighbours in the same room (a relative-neighbourhood graph plus some diagonals, which gives
R2R's mean degree of about 4), doorways to the closest viewpoints on both sides, and the
stair flights in a chain. A few viewpoints are excluded (`included: false`), as in
Matterport3D.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass

import numpy as np

from altr.data.generate.layout import CAMERA_HEIGHT, Layout, Room

MAX_EDGE = 3.4  # metres; longer same-room pairs are never joined
DIAGONAL_PROBABILITY = 0.95


@dataclass
class Viewpoint:
    image_id: str
    x: float
    y: float
    z: float  # camera height in the world (floor + CAMERA_HEIGHT on level ground)
    height: float  # camera height above the floor below it
    room: int  # the region it is labelled with (index into Layout.rooms)
    sees: tuple[int, ...]  # rooms whose objects it can see (doorways see both sides)
    floor: int
    kind: str  # "room", "door", "flight", "hall"
    included: bool = True
    yaw: float = 0.0  # heading the camera of the pose faces (irrelevant to navigation)
    tilt: tuple[float, float] = (0.0, 0.0)

    @property
    def position(self) -> tuple[float, float, float]:
        return (self.x, self.y, self.z)


def new_image_id(rng: random.Random) -> str:
    return f"{rng.getrandbits(128):032x}"


def _grid(rng: random.Random, lo: float, hi: float, margin: float) -> list[float]:
    span = hi - lo - 2 * margin
    spacing = rng.uniform(1.9, 2.4)
    count = max(1, round(span / spacing) + 1) if span > 0.4 else 1
    if count == 1:
        return [(lo + hi) / 2]
    return [lo + margin + span * k / (count - 1) for k in range(count)]


def place_viewpoints(rng: random.Random, layout: Layout) -> list[Viewpoint]:
    points: list[Viewpoint] = []

    def add(x, y, room: Room, kind: str, sees=None, ground=None, floor=None):
        # The tripod height varies a little from scan to scan, as in Matterport3D.
        height = CAMERA_HEIGHT + rng.uniform(-0.06, 0.08)
        ground = room.z if ground is None else ground
        points.append(
            Viewpoint(
                new_image_id(rng), x, y, ground + height, height, room.index,
                tuple(sees) if sees else (room.index,), room.floor if floor is None else floor, kind,
            )
        )

    for room in layout.rooms:
        if room.kind == "stairs":
            continue
        if room.kind == "hallway":
            y = (room.y0 + room.y1) / 2
            for x in _grid(rng, room.x0, room.x1, 0.7):
                add(x + rng.uniform(-0.2, 0.2), y + rng.uniform(-0.15, 0.15), room, "room")
            continue
        for x in _grid(rng, room.x0, room.x1, 0.75):
            for y in _grid(rng, room.y0, room.y1, 0.75):
                add(x + rng.uniform(-0.2, 0.2), y + rng.uniform(-0.2, 0.2), room, "room")
    for door in layout.doors:
        if door.open_plan:
            continue
        a, b = (layout.rooms[i] for i in door.rooms)
        # A doorway is labelled with the room it opens, rarely with the corridor (as in MP3D).
        label = b if (a.kind == "hallway" and rng.random() < 0.75) else rng.choice((a, b))
        add(door.x, door.y, label, "door", sees=door.rooms)
    for well_index in layout.stairwell.values():
        well = layout.rooms[well_index]
        add(layout.x_end + 1.5 + rng.uniform(-0.15, 0.15), layout.corridor_width / 2, well, "hall")
    for flight in layout.flights:
        bottom, top = layout.rooms[layout.stairwell[flight.floor]], layout.rooms[layout.stairwell[flight.floor + 1]]
        steps = 3
        for k in range(steps + 1):
            t = k / steps
            y = flight.y0 + (flight.y1 - flight.y0) * t
            floor_z = bottom.z + (top.z - bottom.z) * t
            on = bottom if k == 0 else top if k == steps else bottom
            add(flight.x, y, on, "flight", sees=(bottom.index, top.index), ground=floor_z, floor=on.floor)
    for vp in points:
        vp.yaw = rng.uniform(0, 2 * math.pi)
        vp.tilt = (rng.gauss(0, 0.008), rng.gauss(0, 0.008))
    _exclude_some(rng, layout, points)
    return points


def _exclude_some(rng: random.Random, layout: Layout, points: list[Viewpoint]) -> None:
    """Add a couple of excluded viewpoints (Matterport3D has 2% of them): they are in the
    files, have no edges and must be ignored by every consumer."""
    for _ in range(rng.choice((0, 1, 1, 2))):
        room = rng.choice([r for r in layout.rooms if r.kind not in ("stairs", "hallway")])
        x, y = rng.uniform(room.x0 + 0.3, room.x1 - 0.3), rng.uniform(room.y0 + 0.3, room.y1 - 0.3)
        points.append(Viewpoint(new_image_id(rng), x, y, room.z + CAMERA_HEIGHT, CAMERA_HEIGHT, room.index,
                                (room.index,), room.floor, "room", included=False,
                                yaw=rng.uniform(0, 2 * math.pi)))


def positions(points: list[Viewpoint]) -> np.ndarray:
    return np.array([vp.position for vp in points], dtype=np.float64)


def build_edges(rng: random.Random, layout: Layout, points: list[Viewpoint]) -> set[tuple[int, int]]:
    """Undirected edges (i < j) over included viewpoints."""
    pos = positions(points)
    dist = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=-1)
    edges: set[tuple[int, int]] = set()

    def join(i: int, j: int) -> None:
        edges.add((min(i, j), max(i, j)))

    included = [i for i, vp in enumerate(points) if vp.included]
    by_room: dict[int, list[int]] = {}
    for i in included:
        if points[i].kind == "room":
            by_room.setdefault(points[i].room, []).append(i)
    for members in by_room.values():
        for a_pos, a in enumerate(members):
            for b in members[a_pos + 1:]:
                d = dist[a, b]
                if d > MAX_EDGE:
                    continue
                # Relative neighbourhood: no third point closer to both ends.
                blocked = any(max(dist[a, c], dist[b, c]) < d for c in members if c not in (a, b))
                if not blocked or rng.random() < DIAGONAL_PROBABILITY:
                    join(a, b)
    for i in included:
        vp = points[i]
        if vp.kind != "door":
            continue
        for room_index in vp.sees:
            members = sorted(by_room.get(room_index, []), key=lambda j: (dist[i, j], j))
            if not members:
                continue
            join(i, members[0])
            for j in members[1:3]:
                if dist[i, j] <= 3.0 and rng.random() < 0.8:
                    join(i, j)
    for door in layout.doors:
        if door.open_plan:
            _join_opening(door, pos, by_room, join)
    _join_stairs(layout, points, dist, by_room, join)
    _connect_components(points, dist, edges)
    return edges


def _join_opening(door, pos, by_room, join) -> None:
    """A wide opening joins the two closest viewpoints across it, and a second pair."""
    side_a, side_b = (by_room.get(r, []) for r in door.rooms)
    if not side_a or not side_b:
        return
    at = np.array([door.x, door.y])
    pairs = sorted(
        (float(np.linalg.norm(pos[a, :2] - at) + np.linalg.norm(pos[b, :2] - at)), a, b)
        for a in side_a for b in side_b
    )
    join(pairs[0][1], pairs[0][2])
    for _, a, b in pairs[1:]:
        if a != pairs[0][1] and b != pairs[0][2] and np.linalg.norm(pos[a] - pos[b]) <= 3.2:
            join(a, b)
            break


def _join_stairs(layout, points, dist, by_room, join) -> None:
    halls = {vp.floor: i for i, vp in enumerate(points) if vp.kind == "hall"}
    for floor, hall in halls.items():
        corridor = sorted(by_room[layout.corridor[floor]], key=lambda j: (dist[hall, j], j))
        join(hall, corridor[0])
    flight_points: list[list[int]] = []
    current: list[int] = []
    for i, vp in enumerate(points):
        if vp.kind == "flight":
            current.append(i)
            if len(current) == 4:
                flight_points.append(current)
                current = []
    for chain in flight_points:
        for a, b in zip(chain, chain[1:], strict=False):
            join(a, b)
        join(chain[0], halls[points[chain[0]].floor])
        join(chain[-1], halls[points[chain[-1]].floor])


def _connect_components(points, dist, edges: set[tuple[int, int]]) -> None:
    """Safety net: join any component left apart (a room whose doorway grid missed) to its
    nearest neighbour on the same storey, so that every house graph is connected."""
    included = [i for i, vp in enumerate(points) if vp.included]
    while True:
        parent = {i: i for i in included}

        def find(i: int, parent=parent) -> int:
            while parent[i] != i:
                parent[i] = parent[parent[i]]
                i = parent[i]
            return i

        for a, b in edges:
            parent[find(a)] = find(b)
        roots = {find(i) for i in included}
        if len(roots) <= 1:
            return
        root = find(included[0])
        inside = [i for i in included if find(i) == root]
        outside = [i for i in included if find(i) != root]
        best = min(((dist[a, b], a, b) for a in inside for b in outside
                    if points[a].floor == points[b].floor), default=None)
        if best is None:
            best = min((dist[a, b], a, b) for a in inside for b in outside)
        edges.add((min(best[1], best[2]), max(best[1], best[2])))


def build_visibility(layout: Layout, points: list[Viewpoint], edges: set[tuple[int, int]]) -> np.ndarray:
    """`visible[i, j]`: j can be seen from i: an edge, a shared room, or a room next door
    (through a door or opening) within 6 m. Symmetric, false on the diagonal."""
    n = len(points)
    pos = positions(points)
    dist = np.linalg.norm(pos[:, None, :] - pos[None, :, :], axis=-1)
    adjacent: set[tuple[int, int]] = set()
    for door in layout.doors:
        a, b = door.rooms
        adjacent.update({(a, b), (b, a)})
    for floor in range(layout.floors - 1):
        a, b = layout.stairwell[floor], layout.stairwell[floor + 1]
        adjacent.update({(a, b), (b, a)})
    visible = np.zeros((n, n), dtype=bool)
    for i in range(n):
        if not points[i].included:
            continue
        for j in range(i + 1, n):
            if not points[j].included:
                continue
            si, sj = set(points[i].sees), set(points[j].sees)
            if si & sj or (dist[i, j] < 6.0 and any((a, b) in adjacent for a in si for b in sj)):
                visible[i, j] = visible[j, i] = True
    for a, b in edges:
        visible[a, b] = visible[b, a] = True
    return visible
