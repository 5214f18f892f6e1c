"""One embedded house: layout, viewpoints, navigation graph, objects and what each viewpoint
sees. Built from its own `random.Random` stream, so houses do not depend on each other."""

from __future__ import annotations

import math
import random
import string
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from altr.data.generate.attributes import room_attributes
from altr.data.generate.layout import Layout, LayoutSpec, build_layout
from altr.data.generate.objects import SceneObject, place_objects, visible_objects
from altr.data.generate.viewpoints import (
    Viewpoint,
    build_edges,
    build_visibility,
    place_viewpoints,
    positions,
)

_SCAN_ALPHABET = string.ascii_letters + string.digits


@dataclass
class House:
    scan: str
    layout: Layout
    viewpoints: list[Viewpoint]
    edges: set[tuple[int, int]]
    visible: np.ndarray  # (n, n) bool
    objects: list[SceneObject]
    seen: list[dict[int, dict[int, list[int]]]]  # per viewpoint: object index -> view -> bbox
    room_attributes: list[str]  # per room: how instructions may qualify it ("master"), or ""

    @cached_property
    def object_centres(self) -> np.ndarray:
        """(objects, 3) box centres."""
        return np.array([obj.centre for obj in self.objects], dtype=float).reshape(-1, 3)

    @cached_property
    def viewpoint_positions(self) -> np.ndarray:
        return positions(self.viewpoints)

    @cached_property
    def room_objects(self) -> dict[int, list[int]]:
        """room index -> indices of the objects in it."""
        out: dict[int, list[int]] = {}
        for k, obj in enumerate(self.objects):
            out.setdefault(obj.room, []).append(k)
        return out

    def index(self) -> dict[str, int]:
        return {vp.image_id: i for i, vp in enumerate(self.viewpoints)}

    def positions(self) -> np.ndarray:
        return positions(self.viewpoints)

    def neighbours(self) -> list[set[int]]:
        out: list[set[int]] = [set() for _ in self.viewpoints]
        for a, b in self.edges:
            out[a].add(b)
            out[b].add(a)
        return out

    def room_kind(self, vp_index: int) -> str:
        return self.layout.rooms[self.viewpoints[vp_index].room].kind


def new_scan_id(rng: random.Random) -> str:
    """An 11-character id like Matterport3D's ("17DRP5sb8fy")."""
    return "".join(rng.choice(_SCAN_ALPHABET) for _ in range(11))


def build_house(rng: random.Random, spec: LayoutSpec, scan: str) -> House:
    layout = build_layout(rng, spec)
    points = place_viewpoints(rng, layout)
    edges = build_edges(rng, layout, points)
    visible = build_visibility(layout, points, edges)
    objects = place_objects(rng, layout, points)
    seen = [visible_objects(vp, objects) if vp.included else {} for vp in points]
    # Shuffle the file order: nothing downstream may rely on viewpoints being grouped by room.
    order = list(range(len(points)))
    rng.shuffle(order)
    where = {old: new for new, old in enumerate(order)}
    points = [points[i] for i in order]
    edges = {(min(where[a], where[b]), max(where[a], where[b])) for a, b in edges}
    visible = visible[np.ix_(order, order)]
    seen = [seen[i] for i in order]
    # Drawn last, so the geometry above does not depend on the room vocabulary.
    rooms = room_attributes(rng, [room.kind for room in layout.rooms])
    return House(scan, layout, points, edges, visible, objects, seen, rooms)


def pose_matrix(vp: Viewpoint) -> list[float]:
    """Row-major 4x4 camera-to-world pose: camera x right, y down, z forward (the
    Matterport3D convention), facing heading `vp.yaw` with a small tilt, translation at
    indices 3, 7, 11."""
    yaw = vp.yaw
    forward = np.array([math.sin(yaw), math.cos(yaw), 0.0])
    right = np.array([math.cos(yaw), -math.sin(yaw), 0.0])
    down = np.array([0.0, 0.0, -1.0])
    rot = np.stack([right, down, forward], axis=1)  # columns are the camera axes
    a, b = vp.tilt
    tilt_x = np.array([[1, 0, 0], [0, math.cos(a), -math.sin(a)], [0, math.sin(a), math.cos(a)]])
    tilt_y = np.array([[math.cos(b), 0, math.sin(b)], [0, 1, 0], [-math.sin(b), 0, math.cos(b)]])
    rot = tilt_x @ tilt_y @ rot
    pose = np.eye(4)
    pose[:3, :3] = rot
    pose[:3, 3] = vp.position
    return pose.reshape(-1).tolist()
