"""Bad input of every kind reaches Python as its precise exception with the culprit named:
FileNotFoundError for missing files, ValueError for bad data, KeyError for unknown ids,
TypeError for wrong argument types. Never a panic. Four errors have types of their own that
subclass the built-in (UnknownScanError and UnknownViewpointError of KeyError, NotAnEdgeError
and NoPathError of ValueError), so callers can catch them without matching message text."""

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
        (
            [record(0, 2), record(1, 2, pose=[1, 0, 0, 1e200] + [0] * 12)],
            "viewpoints too far apart, the edge lengths overflow",
        ),
        ([record(0, 1, pose=[1, 0, 0, "x"] + [0] * 12)], "malformed connectivity JSON"),
    ],
)
def test_malformed_connectivity_names_the_file(tmp_path, content, message):
    path = write(tmp_path, "bad", content)
    with pytest.raises(ValueError) as info:
        altr_core.load_world(tmp_path)
    assert str(path) in str(info.value) and message in str(info.value)


def raised(call, expected: type[BaseException]) -> BaseException:
    """The exception `call` raises, caught by an `except expected` clause (any other type
    propagates and fails the test)."""
    try:
        call()
    except expected as error:
        return error
    pytest.fail(f"no {expected.__name__} raised")


def test_error_types_subclass_the_builtins_raised_before():
    for typed, builtin in (
        (altr_core.UnknownScanError, KeyError),
        (altr_core.UnknownViewpointError, KeyError),
        (altr_core.NotAnEdgeError, ValueError),
        (altr_core.NoPathError, ValueError),
    ):
        assert issubclass(typed, builtin) and typed is not builtin
        assert typed.__module__ == "altr_core"
        assert typed.__name__ in altr_core.__all__


def test_unknown_scan_and_viewpoint(line_world):
    for call in (
        lambda: line_world.viewpoints("nope"),
        lambda: line_world.distances("nope"),
        lambda: line_world.positions("nope"),
        lambda: line_world.navigable("nope", "v0"),
        lambda: line_world.teacher_actions(["nope"], ["v0"], ["v1"]),
        lambda: altr_core.episode_metrics(line_world, ["nope"], [["v0"]], [["v0", "v1"]]),
        lambda: altr_core.step_rewards(line_world, ["nope"], [["v0"]], ["v1"]),
        lambda: altr_core.mine_negatives(line_world, [("nope", ["v0"])]),
    ):
        with pytest.raises(altr_core.UnknownScanError, match="unknown scan 'nope'"):
            call()
        assert "unknown scan 'nope'" in str(raised(call, KeyError))
    for call in (
        lambda: line_world.index_of("line", "v9"),
        lambda: line_world.shortest_path("line", "v0", "v9"),
        lambda: line_world.navigable("line", "v9"),
        lambda: line_world.path_length("line", ["v0", "v9"]),
        lambda: line_world.is_walk("line", ["v9"]),
        lambda: line_world.next_hops(["line"], ["v9"], ["v0"]),
        lambda: altr_core.episode_metrics(line_world, ["line"], [["v0"]], [["v0", "v9"]]),
        lambda: altr_core.step_rewards(line_world, ["line"], [["v0"]], ["v9"]),
        lambda: altr_core.mine_negatives(line_world, [("line", ["v0", "v9"])]),
    ):
        message = "unknown viewpoint 'v9' in scan 'line'"
        with pytest.raises(altr_core.UnknownViewpointError, match=message):
            call()
        assert message in str(raised(call, KeyError))
    # the two are told apart: an unknown viewpoint is not an unknown scan, and vice versa
    with pytest.raises(altr_core.UnknownViewpointError):
        try:
            line_world.index_of("line", "v9")
        except altr_core.UnknownScanError:
            pytest.fail("an unknown viewpoint raised UnknownScanError")
    assert not issubclass(altr_core.UnknownScanError, altr_core.UnknownViewpointError)


def test_empty_paths_and_non_edge_moves(line_world):
    with pytest.raises(ValueError, match="scan 'line': empty path") as info:
        line_world.path_length("line", [])
    assert type(info.value) is ValueError  # bad input, not a move: no typed error
    jump_second = [("line", ["v0", "v1"]), ("line", ["v0", "v2"])]
    for call in (
        lambda: line_world.path_length("line", ["v0", "v2"]),
        lambda: altr_core.episode_metrics(line_world, ["line"], [["v0", "v2"]], [["v0", "v1"]]),
        lambda: altr_core.step_rewards(line_world, ["line"], [["v0", "v2"]], ["v1"]),
        lambda: altr_core.mine_negatives(line_world, jump_second),
        lambda: altr_core.mine_negatives_arrays(line_world, [("line", ["v0", "v2"])]),
    ):
        message = "scan 'line': 'v0' -> 'v2' is not an edge"
        with pytest.raises(altr_core.NotAnEdgeError, match=message):
            call()
        assert message in str(raised(call, ValueError))
    error = raised(
        lambda: altr_core.mine_negatives(line_world, jump_second), altr_core.NotAnEdgeError
    )
    assert str(error).startswith("positive 1: ")  # the batch item is still named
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
    for call in (
        lambda: world.shortest_path("split", "v0", "v2"),
        lambda: altr_core.step_rewards(world, ["split"], [["v0"]], ["v2"]),
        lambda: world.teacher_actions(["split"], ["v0"], ["v2"]),
        lambda: world.next_hops(["split"], ["v0"], ["v2"]),
    ):
        message = "scan 'split': 'v2' is not reachable from 'v0'"
        with pytest.raises(altr_core.NoPathError, match=message):
            call()
        assert message in str(raised(call, ValueError))
    with pytest.raises(
        altr_core.NotAnEdgeError, match="episode '0': reference path: scan 'split': 'v0' -> 'v2'"
    ):
        altr_core.episode_metrics(world, ["split"], [["v0"]], [["v0", "v2"]])


def test_wrong_argument_types_are_type_errors(line_world):
    with pytest.raises(TypeError):
        line_world.path_length("line", "v0")  # a string is not a list of ids
    with pytest.raises(TypeError):
        altr_core.episode_metrics(line_world, ["line"], [[0, 1]], [["v0"]])
    with pytest.raises(TypeError):
        altr_core.load_world(42)
