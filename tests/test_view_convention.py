"""The agent-relative view convention (altr.data.orientation) on hand-made paths, with the
heading convention of REFERENCE.md: heading from +y, clockwise (towards +x)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_graph import write_scan

import altr_core
from altr.data.orientation import PathGeometry, relative_view_orientations, view_orientations
from altr.pretrain.batches import Group, hashed_heading

# v0 -> v1 goes north (+y, heading 0), v1 -> v2 east (+x, heading 90 deg), v2 -> v3 south
# (heading 180 deg) and 1 m up over 2 m (elevation atan(1/2)).
POSITIONS = {"v0": (0.0, 0.0, 0.0), "v1": (0.0, 2.0, 0.0), "v2": (2.0, 2.0, 0.0), "v3": (2.0, 0.0, 1.0)}
PATH = ["v0", "v1", "v2", "v3"]


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("ell")
    names = list(POSITIONS)
    records = []
    for i, name in enumerate(names):
        x, y, z = POSITIONS[name]
        links = [abs(i - j) == 1 for j in range(len(names))]
        records.append({"image_id": name, "pose": [1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, z, 0, 0, 0, 1],
                        "included": True, "visible": links, "unobstructed": links, "height": 1.5})
    write_scan(tmp, "ell", records)
    return altr_core.load_world(tmp)


def test_arrival_heading_is_the_start_heading_then_each_move(world):
    geometry = PathGeometry(world)
    arrival = geometry.arrival_headings("ell", PATH, start_heading=math.pi / 2)
    np.testing.assert_allclose(arrival, [math.pi / 2, 0.0, math.pi / 2, math.pi], atol=1e-12)


def test_view_orientations_are_relative_to_the_arrival_heading(world):
    views, _ = PathGeometry(world).inputs("ell", PATH, start_heading=math.pi / 2)
    assert views.shape == (4, 36, 4)
    # step 0 faces east (90 deg): view 15 (heading 90, horizon) is straight ahead,
    # view 12 (heading 0) is 90 deg to the left (sin of the relative heading -1).
    np.testing.assert_allclose(views[0, 15], [0.0, 1.0, 0.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(views[0, 12], [-1.0, 0.0, 0.0, 1.0], atol=1e-6)
    # step 3 arrives facing south: view 18 (heading 180) is ahead, view 12 behind
    np.testing.assert_allclose(views[3, 18], [0.0, 1.0, 0.0, 1.0], atol=1e-6)
    np.testing.assert_allclose(views[3, 12, :2], [0.0, -1.0], atol=1e-6)
    # elevations are not relative: the bottom row looks 30 deg down at every step
    np.testing.assert_allclose(views[:, :12, 2], -0.5, atol=1e-6)


def test_next_move_input_is_the_turn_relative_to_the_arrival_heading(world):
    _, moves = PathGeometry(world, move_input="next").inputs("ell", PATH, start_heading=math.pi / 2)
    up = math.sin(math.atan2(1.0, 2.0))
    np.testing.assert_allclose(moves, [
        [-1.0, 0.0, 0.0, 0.0],  # facing east, goes north: a left turn (negative sin)
        [1.0, 0.0, 0.0, 0.0],   # arrived facing north, goes east: right
        [1.0, 0.0, up, 0.0],    # arrived facing east, goes south and up: right
        [0.0, 0.0, 0.0, 1.0],   # no move after the last viewpoint
    ], atol=1e-6)


def test_previous_move_input_is_the_next_input_shifted(world):
    _, nxt = PathGeometry(world, move_input="next").inputs("ell", PATH, 0.3)
    _, prev = PathGeometry(world, move_input="previous").inputs("ell", PATH, 0.3)
    np.testing.assert_allclose(prev[1:], nxt[:-1])
    np.testing.assert_allclose(prev[0], [0.0, 0.0, 0.0, 1.0])
    _, none = PathGeometry(world, move_input="none").inputs("ell", PATH, 0.3)
    assert not none.any()


def test_absolute_frame_ignores_the_heading(world):
    views, _ = PathGeometry(world, frame="absolute").inputs("ell", PATH, 1.234)
    np.testing.assert_allclose(views, np.broadcast_to(view_orientations(), (4, 36, 4)))
    np.testing.assert_allclose(relative_view_orientations(np.zeros(1))[0], view_orientations(), atol=1e-6)


def test_unknown_viewpoint_and_convention_are_named(world):
    with pytest.raises(KeyError, match="nowhere"):
        PathGeometry(world).inputs("ell", ["v0", "nowhere"], 0.0)
    with pytest.raises(ValueError, match="view frame"):
        PathGeometry(world, frame="house")


def test_negatives_from_elsewhere_get_a_fixed_uniform_heading():
    group = Group(key="7_0", scan="s", token_ids=(1,), paths=(("a", "b", "c"), ("a", "x", "c"), ("d", "b", "c")),
                  kinds=("pos", "pr", "ps"), heading=1.0)
    assert group.start_heading(group.paths[0]) == 1.0
    assert group.start_heading(group.paths[1]) == 1.0  # same start: the positive's heading
    other = group.start_heading(group.paths[2])
    assert other == hashed_heading("7_0", ("d", "b", "c")) and 0.0 <= other < 2 * math.pi
    headings = np.array([hashed_heading(str(i), ("p",)) for i in range(4000)])
    # roughly uniform: each quarter of the circle holds about a quarter of the headings
    counts = np.histogram(headings, bins=4, range=(0, 2 * math.pi))[0]
    assert (np.abs(counts - 1000) < 120).all()
