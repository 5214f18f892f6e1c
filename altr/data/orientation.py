"""The 36 panoramic views of R2R and their orientation features.

View index = 12 * elevation_level + heading_index, with elevation levels -30, 0, +30 degrees
(0-11 look down, 12-23 the horizon, 24-35 up) and heading_index k meaning k * 30 degrees,
clockwise from +y (REFERENCE.md). Every feature store in `altr.data.features` returns its
(36, D) arrays in this order.
"""

from __future__ import annotations

import math

import numpy as np

N_VIEWS = 36
N_HEADINGS = 12
HEADING_STEP = math.radians(30.0)
ELEVATION_STEP = math.radians(30.0)


def view_heading_elevation(view_index: int) -> tuple[float, float]:
    """(heading, elevation) in radians of one of the 36 views."""
    if not 0 <= view_index < N_VIEWS:
        raise IndexError(f"view index {view_index} is outside 0..{N_VIEWS - 1}")
    level, heading_index = divmod(view_index, N_HEADINGS)
    return heading_index * HEADING_STEP, (level - 1) * ELEVATION_STEP


def view_orientations() -> np.ndarray:
    """(36, 4) float32 rows [sin heading, cos heading, sin elevation, cos elevation], the
    orientation feature of the paper, in view-index order."""
    out = np.empty((N_VIEWS, 4), dtype=np.float64)
    for view in range(N_VIEWS):
        heading, elevation = view_heading_elevation(view)
        out[view] = (math.sin(heading), math.cos(heading), math.sin(elevation), math.cos(elevation))
    return out.astype(np.float32)


# --------------------------------------------------------------------------------------------
# The agent-relative view convention shared by pre-training, the agents and the speaker.
#
# At step t of a path the agent stands on viewpoint t facing its *arrival heading*: the heading
# of the move into t (from t - 1), and for t = 0 the R2R item's `heading`. Every orientation
# input is relative to it: view k's feature carries [sin(h_k - a_t), cos(h_k - a_t), sin e_k,
# cos e_k] with h_k = k * 30 degrees (house frame) and a_t the arrival heading. This is the
# convention of Fried et al. (2018) and of every R2R agent: "turn left" means the same thing
# wherever the house's +y axis points.

VIEW_HEADINGS = np.array([view_heading_elevation(v)[0] for v in range(N_VIEWS)])
VIEW_ELEVATIONS = np.array([view_heading_elevation(v)[1] for v in range(N_VIEWS)])
VIEW_FRAMES = ("arrival", "absolute")
MOVE_INPUTS = ("next", "previous", "none")
MOVE_DIM = 4


def move_heading_elevation(source: np.ndarray, target: np.ndarray) -> tuple[float, float]:
    """Heading (from +y, clockwise) and elevation of the move between two pose translations
    (x, y, z), as REFERENCE.md defines them."""
    dx, dy, dz = (float(target[i] - source[i]) for i in range(3))
    return math.atan2(dx, dy), math.atan2(dz, math.hypot(dx, dy))


def relative_view_orientations(arrival_headings: np.ndarray) -> np.ndarray:
    """(L, 36, 4) float32 orientation features of the 36 views at L steps, relative to each
    step's arrival heading (radians)."""
    arrival = np.asarray(arrival_headings, dtype=np.float64).reshape(-1, 1)
    relative = VIEW_HEADINGS[None, :] - arrival
    out = np.empty((arrival.shape[0], N_VIEWS, 4), dtype=np.float64)
    out[..., 0] = np.sin(relative)
    out[..., 1] = np.cos(relative)
    out[..., 2] = np.sin(VIEW_ELEVATIONS)[None, :]
    out[..., 3] = np.cos(VIEW_ELEVATIONS)[None, :]
    return out.astype(np.float32)


class PathGeometry:
    """Headings along paths of a `World` (per-scan pose tables cached on first use), under one
    view convention: `frame` and `move_input` (see `orientation_inputs`).

    `inputs(scan, path, start_heading)` is the one function that turns a path into what a
    model sees about direction: per-step view orientations (36, 4) and the move input (4,) of
    each step."""

    def __init__(self, world, frame: str = "arrival", move_input: str = "next"):
        if frame not in VIEW_FRAMES:
            raise ValueError(f"view frame must be one of {VIEW_FRAMES}, got {frame!r}")
        if move_input not in MOVE_INPUTS:
            raise ValueError(f"move input must be one of {MOVE_INPUTS}, got {move_input!r}")
        self.world = world
        self.frame = frame
        self.move_input = move_input
        self._scans: dict[str, tuple[dict[str, int], np.ndarray]] = {}

    def inputs(self, scan: str, path, start_heading: float) -> tuple[np.ndarray, np.ndarray]:
        """`orientation_inputs` under this geometry's convention."""
        return self.orientation_inputs(scan, path, start_heading, frame=self.frame, move_input=self.move_input)

    def _scan(self, scan: str) -> tuple[dict[str, int], np.ndarray]:
        if scan not in self._scans:
            index = {vp: i for i, vp in enumerate(self.world.viewpoints(scan))}
            self._scans[scan] = (index, np.asarray(self.world.positions(scan), dtype=np.float64))
        return self._scans[scan]

    def positions(self, scan: str, path) -> np.ndarray:
        index, positions = self._scan(scan)
        try:
            return positions[[index[vp] for vp in path]]
        except KeyError as err:
            raise KeyError(f"viewpoint {err.args[0]!r} is not in scan {scan!r}") from None

    def moves(self, scan: str, path) -> list[tuple[float, float]]:
        """(heading, elevation) of each of the len(path) - 1 moves."""
        pos = self.positions(scan, path)
        return [move_heading_elevation(pos[t], pos[t + 1]) for t in range(len(path) - 1)]

    def arrival_headings(self, scan: str, path, start_heading: float) -> np.ndarray:
        """(L,) heading on arrival at each viewpoint: start_heading, then each move's heading."""
        return np.array([start_heading, *(h for h, _ in self.moves(scan, path))], dtype=np.float64)

    def orientation_inputs(
        self, scan: str, path, start_heading: float, *, frame: str = "arrival", move_input: str = "next"
    ) -> tuple[np.ndarray, np.ndarray]:
        """(L, 36, 4) view orientations and (L, 4) move inputs of a path.

        frame "arrival": views relative to the arrival heading (the package's convention);
        "absolute": house-frame headings (the ablation; no direction of travel is visible).
        move_input "next": at step t, [sin d, cos d, sin e, 0] of the move t -> t + 1 with d its
        heading relative to the arrival heading at t (the turn the path takes there) and e its
        elevation; the last step (no move) is [0, 0, 0, 1]. "previous": the move t - 1 -> t
        relative to the arrival heading at t - 1, and [0, 0, 0, 1] at t = 0. "none": zeros."""
        if frame not in VIEW_FRAMES:
            raise ValueError(f"view frame must be one of {VIEW_FRAMES}, got {frame!r}")
        if move_input not in MOVE_INPUTS:
            raise ValueError(f"move input must be one of {MOVE_INPUTS}, got {move_input!r}")
        length = len(path)
        moves = self.moves(scan, path) if length > 1 else []
        arrival = np.array([start_heading, *(h for h, _ in moves)], dtype=np.float64)
        if frame == "arrival":
            views = relative_view_orientations(arrival)
        else:
            views = np.broadcast_to(view_orientations(), (length, N_VIEWS, 4)).copy()
        move = np.zeros((length, MOVE_DIM), dtype=np.float32)
        if move_input == "none":
            return views, move
        turns = [(h - arrival[t], e) for t, (h, e) in enumerate(moves)]  # turn at t for move t -> t+1
        rows = [(math.sin(d), math.cos(d), math.sin(e), 0.0) for d, e in turns]
        end = (0.0, 0.0, 0.0, 1.0)
        move[:] = [*rows, end] if move_input == "next" else [end, *rows]
        return views, move
