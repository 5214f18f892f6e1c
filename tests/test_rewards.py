"""Per-step distance rewards (paper Eq. 14): telescoping identity, the final indicator with
`<=`, padding, and errors."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.strategies import walks

import altr_core


def test_step_rewards_telescope_and_end_with_the_success_indicator(real_world):
    @settings(max_examples=150, deadline=None)
    @given(batch=st.lists(walks(real_world), min_size=1, max_size=6))
    def check(batch):
        scans, trajectories, goals = map(list, zip(*batch, strict=True))
        rewards = altr_core.step_rewards(real_world, scans, trajectories, goals)
        assert rewards.dtype == np.float64
        assert rewards.shape == (len(batch), max(len(t) for t in trajectories))
        for row, (scan, walk, goal) in zip(rewards, batch, strict=True):
            d = real_world.distances(scan)
            g = real_world.index_of(scan, goal)
            path = real_world.indices_of(scan, walk)
            steps = row[: len(walk) - 1]
            np.testing.assert_allclose(steps, d[path[:-1], g] - d[path[1:], g], atol=1e-12)
            assert steps.sum() == pytest.approx(d[path[0], g] - d[path[-1], g], abs=1e-9)
            assert row[len(walk) - 1] == (1.0 if d[path[-1], g] < 3.0 else 0.0)
            assert (row[len(walk) :] == 0).all()

    check()


def test_final_indicator_is_the_official_strict_threshold(real_world):
    scan = real_world.scans[0]
    ids = real_world.viewpoints(scan)
    a, b = real_world.edges(scan)[0]
    length = real_world.path_length(scan, [ids[a], ids[b]])
    at = altr_core.step_rewards(real_world, [scan], [[ids[a]]], [ids[b]], success_distance=length)
    above = altr_core.step_rewards(
        real_world, [scan], [[ids[a]]], [ids[b]], success_distance=np.nextafter(length, np.inf)
    )
    assert at.tolist() == [[0.0]] and above.tolist() == [[1.0]]  # success is d < threshold, as SR
    # the default threshold is 3 m
    default = altr_core.step_rewards(real_world, [scan], [[ids[b], ids[a]]], [ids[b]])
    assert default[0, 0] == pytest.approx(-length)
    assert default[0, 1] == (1.0 if length < 3.0 else 0.0)


def test_reward_errors_name_the_trajectory(real_world):
    scan = real_world.scans[0]
    ids = real_world.viewpoints(scan)
    d = real_world.distances(scan)
    far = int(np.argmax(np.where(np.isfinite(d[0]), d[0], -1)))
    with pytest.raises(
        ValueError, match=rf"trajectory 1: scan '{scan}': '{ids[0]}' -> '{ids[far]}' is not an edge"
    ):
        altr_core.step_rewards(
            real_world, [scan, scan], [[ids[0]], [ids[0], ids[far]]], [ids[0]] * 2
        )
    with pytest.raises(ValueError, match="trajectory 0: empty trajectory"):
        altr_core.step_rewards(real_world, [scan], [[]], [ids[0]])
    with pytest.raises(KeyError, match="nowhere"):
        altr_core.step_rewards(real_world, [scan], [[ids[0]]], ["nowhere"])
    with pytest.raises(ValueError, match="same length"):
        altr_core.step_rewards(real_world, [scan], [[ids[0]], [ids[0]]], [ids[0]])
    with pytest.raises(ValueError, match="success_distance"):
        altr_core.step_rewards(
            real_world, [scan], [[ids[0]]], [ids[0]], success_distance=float("nan")
        )
    assert altr_core.step_rewards(real_world, [], [], []).shape == (0, 0)
