"""Objects in the houses and what each panorama view sees of them (the REVERIE BBox files).

An object is an axis-aligned box. From a viewpoint it is listed when its centre lies within
3 m of the camera and in a room the viewpoint sees into; it is listed in every view whose
heading/elevation bin (REFERENCE.md: index = 12 * elevation level + heading index) contains
the direction of some point of the box, with the box's projection into that view (640 x 480,
60 degree vertical field of view, like the Matterport3D simulator) as `bbox2d`.
"""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import Any

import numpy as np

from altr.data.generate.attributes import object_attribute
from altr.data.generate.catalogue import GENERIC_OBJECTS, ROOM_KINDS, ObjectKind
from altr.data.generate.layout import Layout, Room
from altr.data.generate.viewpoints import Viewpoint

VISIBLE_RANGE = 3.0
IMAGE_W, IMAGE_H = 640, 480
VFOV = math.radians(60.0)
FOCAL = (IMAGE_H / 2) / math.tan(VFOV / 2)
BIN = math.pi / 6  # the core's VIEW_STEP
_REPEATED = {"dining#chair": (2, 4), "bar#stool": (2, 3), "pillow": (1, 3), "light": (1, 2)}


@dataclass
class SceneObject:
    object_id: str
    name: str
    room: int
    centre: tuple[float, float, float]
    size: tuple[float, float, float]  # extent along x, y, z
    attribute: str = ""  # this instance's colour / material / size ("large wooden"), or ""
    salience: float = 1.0  # how eye-catching it is: landmarks are chosen by distance / salience

    def lattice(self, per_axis: int = 3) -> np.ndarray:
        """Points spread over the box (corners, edge and face centres, centre): (per_axis^3, 3)."""
        steps = np.linspace(-0.5, 0.5, per_axis)
        grid = np.stack(np.meshgrid(steps, steps, steps, indexing="ij"), axis=-1).reshape(-1, 3)
        return np.asarray(self.centre) + grid * np.asarray(self.size)


def round_half_away(x: np.ndarray) -> np.ndarray:
    """Round to the nearest integer, halves away from zero, like Rust's f64::round (the core's
    view_index); np.round would send 0.5 to 0 and 2.5 to 2 (halves to even)."""
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


def view_index_of(heading: np.ndarray, elevation: np.ndarray) -> np.ndarray:
    """View index (0..35) of headings (from +y, clockwise) and elevations in radians, by the
    REFERENCE.md rule (heading index = round(heading / 30 deg) mod 12, level =
    clip(round(elevation / 30 deg) + 1, 0, 2)), computed as the Rust core's view_index does:
    heading first brought into [0, 2 pi), halves rounded away from zero, so the two agree at
    exact 15 degree boundaries."""
    heading = np.where(heading < 0, heading + 2 * math.pi, heading)
    heading = np.where(heading >= 2 * math.pi, heading - 2 * math.pi, heading)
    level = np.clip(round_half_away(elevation / BIN) + 1, 0, 2).astype(np.int64)
    heading_index = np.mod(round_half_away(heading / BIN), 12).astype(np.int64)
    return 12 * level + heading_index


def view_bins(directions: np.ndarray) -> np.ndarray:
    """View index (0..35) of each direction vector (..., 3)."""
    dx, dy, dz = directions[..., 0], directions[..., 1], directions[..., 2]
    return view_index_of(np.arctan2(dx, dy), np.arctan2(dz, np.hypot(dx, dy)))


def project(points: np.ndarray, view: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel coordinates (u, v) of camera-relative points in `view`, and which lie in front."""
    heading = (view % 12) * BIN
    elevation = (view // 12 - 1) * BIN
    forward = np.array([math.sin(heading) * math.cos(elevation), math.cos(heading) * math.cos(elevation),
                        math.sin(elevation)])
    right = np.array([math.cos(heading), -math.sin(heading), 0.0])
    up = np.cross(right, forward)
    depth = points @ forward
    front = depth > 0.05
    safe = np.where(front, depth, 1.0)
    u = IMAGE_W / 2 + FOCAL * (points @ right) / safe
    v = IMAGE_H / 2 - FOCAL * (points @ up) / safe
    return np.stack([u, v], axis=-1), front


def bbox_in_view(points: np.ndarray, view: int) -> list[int] | None:
    """[x, y, w, h] of the points' projection clipped to the image, or None when nothing of
    it falls inside."""
    uv, front = project(points, view)
    if not front.any():
        return None
    uv = uv[front]
    x0, y0 = np.clip(uv.min(axis=0), 0, [IMAGE_W, IMAGE_H])
    x1, y1 = np.clip(uv.max(axis=0), 0, [IMAGE_W, IMAGE_H])
    x0, y0, x1, y1 = math.floor(x0), math.floor(y0), math.ceil(x1), math.ceil(y1)
    if x1 - x0 < 1 or y1 - y0 < 1:
        return None
    return [int(x0), int(y0), int(x1 - x0), int(y1 - y0)]


def object_views(camera: np.ndarray, obj: SceneObject) -> dict[int, list[int]]:
    """view index -> bbox2d for one object seen from a camera position (sorted by view)."""
    rel = obj.lattice() - camera
    views: dict[int, list[int]] = {}
    for view in sorted(set(view_bins(rel).tolist())):
        box = bbox_in_view(rel, view)
        if box is not None:
            views[view] = box
    return views


def visible_objects(vp: Viewpoint, objects: list[SceneObject]) -> dict[int, dict[int, list[int]]]:
    """object index -> {view: bbox} for the objects a viewpoint lists."""
    camera = np.array(vp.position)
    out: dict[int, dict[int, list[int]]] = {}
    for k, obj in enumerate(objects):
        if obj.room not in vp.sees:
            continue
        if float(np.linalg.norm(np.asarray(obj.centre) - camera)) > VISIBLE_RANGE:
            continue
        views = object_views(camera, obj)
        if views:
            out[k] = views
    return out


def place_objects(rng: random.Random, layout: Layout, points: list[Viewpoint]) -> list[SceneObject]:
    objects: list[SceneObject] = []
    next_id = rng.randint(0, 40)
    for room in layout.rooms:
        kind = ROOM_KINDS[room.kind]
        chosen = list(kind.required)
        chosen += rng.sample(list(kind.optional), rng.randint(1, min(4, len(kind.optional))))
        chosen += rng.sample(list(GENERIC_OBJECTS), rng.randint(1, 3))
        room_points = [(vp.x, vp.y) for vp in points if room.index in vp.sees]
        if room.kind == "stairs":
            chosen = [c for c in chosen if c.name != "stair#railing"]
            objects.extend(_stair_objects(layout, room))
        for spec in chosen:
            low, high = _REPEATED.get(spec.name, (1, 1))
            for _ in range(rng.randint(low, high)):
                placed = _place(rng, room, spec, room_points)
                if placed is not None:
                    attribute = object_attribute(rng, spec.name)
                    salience = rng.uniform(0.4, 1.6)
                    centre, size = placed
                    objects.append(SceneObject(str(next_id), spec.name, room.index, centre, size, attribute, salience))
                    next_id += rng.randint(1, 3)
    for k, obj in enumerate(objects):
        if obj.object_id == "":
            objects[k] = SceneObject(str(next_id), obj.name, obj.room, obj.centre, obj.size, obj.attribute,
                                     obj.salience)
            next_id += rng.randint(1, 3)
    return objects


def _stair_objects(layout: Layout, room: Room) -> list[SceneObject]:
    """The flights leaving this storey's stairwell upwards, as 'stair' boxes (ids assigned
    by the caller)."""
    out = []
    for flight in layout.flights:
        if flight.floor != room.floor:
            continue
        run = abs(flight.y1 - flight.y0)
        centre = (flight.x, (flight.y0 + flight.y1) / 2, room.z + layout.floor_height / 2)
        out.append(SceneObject("", "stair", room.index, centre, (1.0, run, layout.floor_height)))
    return out


def _place(rng: random.Random, room: Room, spec: ObjectKind, room_points) -> tuple[Any, Any] | None:
    """Centre and size of one object in the room, clear of every viewpoint (so no camera
    stands inside furniture); None when 20 tries find no room for it."""
    w, d, h = spec.size
    for _ in range(20):
        if spec.placement in ("centre", "ceiling"):
            if rng.random() < 0.5:
                w, d = d, w
            if room.x1 - room.x0 < w + 0.4 or room.y1 - room.y0 < d + 0.4:
                return None
            cx = rng.uniform(room.x0 + 0.2 + w / 2, room.x1 - 0.2 - w / 2)
            cy = rng.uniform(room.y0 + 0.2 + d / 2, room.y1 - 0.2 - d / 2)
            sx, sy = w, d
        else:
            wall = rng.randrange(4)
            along_x = wall in (0, 1)  # south / north walls run along x
            length = (room.x1 - room.x0) if along_x else (room.y1 - room.y0)
            if length < w + 0.2:
                continue
            t = rng.uniform(0.1 + w / 2, length - 0.1 - w / 2)
            if along_x:
                cx = room.x0 + t
                cy = room.y0 + d / 2 if wall == 0 else room.y1 - d / 2
                sx, sy = w, d
            else:
                cy = room.y0 + t
                cx = room.x0 + d / 2 if wall == 2 else room.x1 - d / 2
                sx, sy = d, w
        clearance = 0.0 if spec.placement == "ceiling" else 0.4
        if all(not (abs(px - cx) < sx / 2 + clearance and abs(py - cy) < sy / 2 + clearance)
               for px, py in room_points):
            base = spec.base if spec.placement in ("mounted", "ceiling") else 0.0
            return (cx, cy, room.z + base + h / 2), (sx, sy, h)
    return None
