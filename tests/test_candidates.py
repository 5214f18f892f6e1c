"""`World.candidates` (batched, padded candidates) against `World.navigable`, on every real
scan and on hand-made graphs; bad input is a clear error."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_graph import write_scan

import altr_core


def wrap(angle: float) -> float:
    """angle wrapped to (-pi, pi]."""
    d = math.fmod(angle, 2 * math.pi)
    if d > math.pi:
        d -= 2 * math.pi
    if d <= -math.pi:
        d += 2 * math.pi
    return d


def check_against_navigable(world: altr_core.World, scans: list[str], vps: list[str], headings: list[float]):
    c = world.candidates(scans, vps, headings)
    assert c.index.shape == c.mask.shape == c.heading.shape == c.view_index.shape
    assert c.index.dtype == np.int64 and c.mask.dtype == np.bool_ and c.heading.dtype == np.float64
    assert len(c) == len(scans)
    width = max((len(world.navigable(s, v)) for s, v in zip(scans, vps, strict=True)), default=0)
    assert c.mask.shape == (len(scans), width)
    for b, (scan, vp, heading) in enumerate(zip(scans, vps, headings, strict=True)):
        nav = world.navigable(scan, vp)
        k = len(nav)
        assert c.mask[b, :k].all() and not c.mask[b, k:].any()
        assert c.index[b, :k].tolist() == [d.index for d in nav]
        assert (c.index[b, k:] == -1).all() and (c.view_index[b, k:] == -1).all()
        assert c.view_index[b, :k].tolist() == [d.view_index for d in nav]
        np.testing.assert_array_equal(c.distance[b, :k], [d.distance for d in nav])
        np.testing.assert_array_equal(c.elevation[b, :k], [d.elevation for d in nav])
        np.testing.assert_array_equal(c.absolute_heading[b, :k], [d.heading for d in nav])
        want = [wrap(d.heading - heading) for d in nav]
        np.testing.assert_allclose(c.heading[b, :k], want, atol=1e-12)
        assert ((c.heading[b, :k] > -math.pi) & (c.heading[b, :k] <= math.pi)).all()


def test_candidates_equal_navigable_on_every_real_scan(real_world):
    rng = np.random.default_rng(0)
    scans, vps, headings = [], [], []
    for scan in real_world.scans:
        ids = real_world.viewpoints(scan)
        for i in rng.choice(len(ids), size=min(8, len(ids)), replace=False):
            scans.append(scan)
            vps.append(ids[i])
            headings.append(float(rng.uniform(-2 * math.pi, 4 * math.pi)))
    check_against_navigable(real_world, scans, vps, headings)


def star_world(tmp_path) -> altr_core.World:
    """v0 at the origin; v1 at +y (heading 0), v2 at +x (90 deg), v3 at -y and 2 m up, v4 at
    -x (270 deg); v5 is isolated."""
    xyz = [(0, 0, 0), (0, 2, 0), (2, 0, 0), (0, -2, 2), (-2, 0, 0), (9, 9, 0)]
    records = []
    for i, (x, y, z) in enumerate(xyz):
        records.append({"image_id": f"v{i}", "pose": [1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, z, 0, 0, 0, 1],
                        "included": True, "visible": [False] * 6,
                        "unobstructed": [(i == 0) != (j == 0) and 5 not in (i, j) for j in range(6)],
                        "height": 1.5})
    write_scan(tmp_path, "star", records)
    return altr_core.load_world(tmp_path)


def test_relative_headings_on_a_hand_made_star(tmp_path):
    world = star_world(tmp_path)
    c = world.candidates(["star"] * 3, ["v0", "v0", "v1"], [math.radians(90), math.radians(-170), 0.0])
    deg = np.degrees(c.heading)
    # facing +x: +y is 90 deg to the left, +x ahead, -y to the right, -x behind (+180, never -180)
    np.testing.assert_allclose(deg[0], [-90, 0, 90, 180], atol=1e-9)
    # facing -170 deg (= 190): -y (180) is 10 deg to the left, -x (270) 80 deg to the right
    np.testing.assert_allclose(deg[1], [170, -100, -10, 80], atol=1e-9)
    assert c.index[2].tolist() == [0, -1, -1, -1] and c.mask[2].tolist() == [True, False, False, False]
    np.testing.assert_allclose(deg[2, 0], 180.0)  # from v1 the centre lies behind
    assert c.view_index[0].tolist() == [12, 15, 30, 21]
    check_against_navigable(world, ["star"] * 6, [f"v{i}" for i in range(6)], [0.3] * 6)


def test_isolated_viewpoints_and_empty_batches(tmp_path):
    world = star_world(tmp_path)
    c = world.candidates(["star"], ["v5"], [0.0])
    assert c.mask.shape == (1, 0)
    assert world.candidates([], [], []).mask.shape == (0, 0)
    assert "batch=1" in repr(c)


def test_bad_input_names_the_culprit(tmp_path):
    world = star_world(tmp_path)
    with pytest.raises(KeyError, match="agent 1.*unknown viewpoint 'nope' in scan 'star'"):
        world.candidates(["star", "star"], ["v0", "nope"], [0.0, 0.0])
    with pytest.raises(KeyError, match="agent 0.*unknown scan 'other'"):
        world.candidates(["other"], ["v0"], [0.0])
    with pytest.raises(ValueError, match="same length, got 2, 1 and 2"):
        world.candidates(["star", "star"], ["v0"], [0.0, 0.0])
    with pytest.raises(ValueError, match="agent 0.*heading NaN is not finite"):
        world.candidates(["star"], ["v0"], [math.nan])
