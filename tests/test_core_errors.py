"""Bad input of every kind reaches Python as its precise exception with the culprit named:
FileNotFoundError for missing files, ValueError for bad data and bad moves, KeyError for
unknown scans and viewpoints, TypeError for wrong argument types. Never a panic."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

import altr_core


def record(i: int, n: int, **overrides) -> dict:
    item = {
        "image_id": f"v{i}",
        "pose": [1, 0, 0, float(i), 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1],
        "included": True,
        "visible": [True] * n,
        "unobstructed": [abs(i - j) == 1 for j in range(n)],
        "height": 1.5,
    }
    item.update(overrides)
    return item


def write(directory: Path, scan: str, content) -> Path:
    path = directory / f"{scan}_connectivity.json"
    path.write_text(content if isinstance(content, str) else json.dumps(content))
    return path


@pytest.fixture
def line_world(tmp_path) -> altr_core.World:
    write(tmp_path, "line", [record(i, 4) for i in range(4)])
    return altr_core.load_world(tmp_path)


def test_missing_directory_and_files(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere"):
        altr_core.load_world(tmp_path / "nowhere")
    with pytest.raises(ValueError, match=r"no \*_connectivity.json files"):
        altr_core.load_world(tmp_path)
    write(tmp_path, "here", [record(0, 1)])
    with pytest.raises(FileNotFoundError, match="absent_connectivity.json"):
        altr_core.load_world(tmp_path, ["here", "absent"])


@pytest.mark.parametrize("scan", ["../connectivity/here", "sub/here", "", ".."])
def test_scan_ids_that_are_paths_are_refused(tmp_path, scan):
    write(tmp_path, "here", [record(0, 1)])
    with pytest.raises(ValueError, match="not a plain scan name"):
        altr_core.load_world(tmp_path, [scan])


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("[{", "malformed connectivity JSON"),
        ('{"image_id": "v0"}', "malformed connectivity JSON"),
        ([{"image_id": "v0", "pose": [0] * 16, "included": True}], "unobstructed"),
        (
            [record(0, 2), record(1, 2, pose=[0.0] * 12)],
            "viewpoint 'v1' has a pose of 12 numbers, expected 16",
        ),
        (
            [record(0, 2), record(1, 2, unobstructed=[True])],
            "viewpoint 'v1' has 1 unobstructed flags for 2",
        ),
        ([record(0, 2), record(1, 2, image_id="v0")], "viewpoint 'v0' appears twice"),
        ([record(0, 1, pose=[1, 0, 0, "x"] + [0] * 12)], "malformed connectivity JSON"),
    ],
)
def test_malformed_connectivity_names_the_file(tmp_path, content, message):
    path = write(tmp_path, "bad", content)
    with pytest.raises(ValueError) as info:
        altr_core.load_world(tmp_path)
    assert str(path) in str(info.value) and message in str(info.value)


def test_unknown_scan_and_viewpoint(line_world):
    for call in (
        lambda: line_world.viewpoints("nope"),
        lambda: line_world.distances("nope"),
        lambda: line_world.positions("nope"),
        lambda: line_world.navigable("nope", "v0"),
        lambda: line_world.teacher_actions(["nope"], ["v0"], ["v1"]),
        lambda: altr_core.episode_metrics(line_world, ["nope"], [["v0"]], [["v0", "v1"]]),
    ):
        with pytest.raises(KeyError, match="unknown scan 'nope'"):
            call()
    for call in (
        lambda: line_world.index_of("line", "v9"),
        lambda: line_world.shortest_path("line", "v0", "v9"),
        lambda: line_world.navigable("line", "v9"),
        lambda: line_world.path_length("line", ["v0", "v9"]),
        lambda: line_world.is_walk("line", ["v9"]),
        lambda: line_world.next_hops(["line"], ["v9"], ["v0"]),
        lambda: altr_core.episode_metrics(line_world, ["line"], [["v0"]], [["v0", "v9"]]),
    ):
        with pytest.raises(KeyError, match="unknown viewpoint 'v9' in scan 'line'"):
            call()


def test_empty_paths_and_non_edge_moves(line_world):
    with pytest.raises(ValueError, match="scan 'line': empty path"):
        line_world.path_length("line", [])
    for call in (
        lambda: line_world.path_length("line", ["v0", "v2"]),
        lambda: altr_core.episode_metrics(line_world, ["line"], [["v0", "v2"]], [["v0", "v1"]]),
        lambda: altr_core.step_rewards(line_world, ["line"], [["v0", "v2"]], ["v1"]),
    ):
        with pytest.raises(ValueError, match="scan 'line': 'v0' -> 'v2' is not an edge"):
            call()
    with pytest.raises(ValueError, match="empty reference path"):
        altr_core.episode_metrics(line_world, ["line"], [["v0"]], [[]])
    with pytest.raises(ValueError, match="episode 'a': empty trajectory"):
        altr_core.episode_metrics(line_world, ["line"], [[]], [["v0"]], ids=["a"])
    with pytest.raises(ValueError, match="same length"):
        altr_core.episode_metrics(line_world, ["line"], [["v0"]], [["v0"]], ids=["a", "b"])


def test_unreachable_goals(tmp_path):
    items = [record(i, 3) for i in range(3)]
    items[2]["unobstructed"] = [False] * 3
    items[1]["unobstructed"] = [True, False, False]
    write(tmp_path, "split", items)
    world = altr_core.load_world(tmp_path)
    with pytest.raises(ValueError, match="scan 'split': 'v2' is not reachable from 'v0'"):
        world.shortest_path("split", "v0", "v2")
    with pytest.raises(ValueError, match="episode '0': reference path: scan 'split': 'v0' -> 'v2'"):
        altr_core.episode_metrics(world, ["split"], [["v0"]], [["v0", "v2"]])
    with pytest.raises(ValueError, match="'v2' is not reachable from 'v0'"):
        altr_core.step_rewards(world, ["split"], [["v0"]], ["v2"])


def test_wrong_argument_types_are_type_errors(line_world):
    with pytest.raises(TypeError):
        line_world.path_length("line", "v0")  # a string is not a list of ids
    with pytest.raises(TypeError):
        altr_core.episode_metrics(line_world, ["line"], [[0, 1]], [["v0"]])
    with pytest.raises(TypeError):
        altr_core.load_world(42)
