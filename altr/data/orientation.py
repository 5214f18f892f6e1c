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
