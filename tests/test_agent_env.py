"""The panoramic environment: teacher actions reach the goal along shortest paths, relative
headings on hand-made graphs, Eq. 14 rewards and metrics agree with the core."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_candidates import star_world

import altr_core
from altr.agents.env import STOP, Episode, PanoramicEnv
from altr.eval import evaluate


class ZeroTable:
    """A FeatureTable stand-in: view v of viewpoint i has feature value 100 * i + v."""

    def __init__(self, world, dim: int = 2):
        self.dim = dim
        keys = [(s, vp) for s in world.scans for vp in world.viewpoints(s)]
        self.index = {k: i for i, k in enumerate(keys)}
        self.array = np.zeros((len(keys), 36, dim), dtype=np.float32)
        for (scan, vp), i in self.index.items():
            self.array[i] = (100 * world.index_of(scan, vp) + np.arange(36))[:, None]


def reachable_pairs(world, scans, per_scan, rng):
    out = []
    for scan in scans:
        ids, d = world.viewpoints(scan), world.distances(scan)
        for a, b in rng.integers(0, len(ids), size=(per_scan, 2)):
            if np.isfinite(d[a, b]):
                out.append((scan, ids[a], ids[b]))
    return out


def test_teacher_reaches_the_goal_along_a_shortest_path(real_world):
    rng = np.random.default_rng(3)
    pairs = reachable_pairs(real_world, real_world.scans[::3], 3, rng)
    episodes = [Episode(f"{i}_0", s, a, float(rng.uniform(0, 2 * math.pi)), g) for i, (s, a, g) in enumerate(pairs)]
    env = PanoramicEnv(real_world, ZeroTable(real_world), max_steps=40)
    obs = env.reset(episodes)
    while not env.done:
        obs = env.step(obs.teacher)
    assert env.stopped.all()
    for (scan, start, goal), path in zip(pairs, env.paths, strict=True):
        assert path[0] == start and path[-1] == goal
        d = real_world.distances(scan)
        assert real_world.path_length(scan, path) == pytest.approx(
            d[real_world.index_of(scan, start), real_world.index_of(scan, goal)], rel=1e-9, abs=1e-9)
    # the agent's heading is the direction of its last move, its views relative to it
    b = next(i for i, p in enumerate(env.paths) if len(p) > 1)
    scan, path = pairs[b][0], env.paths[b]
    last = [n for n in real_world.navigable(scan, path[-2]) if n.viewpoint == path[-1]][0]
    assert env.heading[b] == pytest.approx(last.heading)
    expect = np.array([math.sin(-last.heading), math.cos(-last.heading)])
    np.testing.assert_allclose(obs.orientations[b, 12, :2], expect, atol=1e-6)  # view 12 looks at heading 0


def test_observations_on_a_hand_made_star(tmp_path):
    world = star_world(tmp_path)
    env = PanoramicEnv(world, ZeroTable(world), max_steps=3)
    obs = env.reset([Episode("1_0", "star", "v0", math.pi / 2, "v4"), Episode("2_0", "star", "v1", 0.0, "v1")])
    assert obs.candidate_mask.tolist() == [[True] * 4, [True, False, False, False]]
    # facing +x: v1 (+y) lies 90 deg to the left, v2 ahead, v4 behind
    np.testing.assert_allclose(obs.candidate_orientation[0, :, 0], [-1, 0, 1, 0], atol=1e-9)
    np.testing.assert_allclose(obs.candidate_orientation[0, :, 1], [0, 1, 0, -1], atol=1e-9)
    np.testing.assert_allclose(obs.candidate_orientation[0, 2, 2], math.sin(math.pi / 4))
    assert obs.candidate_view[0].tolist() == [12, 15, 30, 21] and obs.candidate_view[1].tolist() == [18, 0, 0, 0]
    assert obs.teacher.tolist() == [3, STOP]
    assert obs.features[0, 5, 0] == 5 and obs.features[1, 5, 0] == 105  # viewpoint index 0 and 1
    obs = env.step(np.array([1, STOP]))  # v0 -> v2 (east); the other agent stops at its goal
    assert obs.active.tolist() == [True, False] and env.paths == [["v0", "v2"], ["v1"]]
    assert env.heading[0] == pytest.approx(math.pi / 2)
    np.testing.assert_allclose(obs.candidate_orientation[0, 0, :2], [0, -1], atol=1e-9)  # v0 lies behind
    with pytest.raises(ValueError, match=r"agent 0 \(1_0\) chose action 2"):
        env.step(np.array([2, STOP]))
    with pytest.raises(ValueError, match="expected 2 actions"):
        env.step(np.array([0]))
    env.step(np.array([0, 0]))  # back to v0; the stopped agent's action is ignored
    obs = env.step(np.array([3, 0]))  # v0 -> v4: third move, the step limit ends the episode
    assert env.done and env.paths[0] == ["v0", "v2", "v0", "v4"] and not env.stopped[0]
    with pytest.raises(RuntimeError, match="every episode"):
        env.step(np.array([STOP, STOP]))


def test_rewards_and_metrics_agree_with_the_core(real_world):
    rng = np.random.default_rng(5)
    pairs = reachable_pairs(real_world, real_world.scans[:20], 2, rng)
    episodes = [Episode(f"{i}_0", s, a, 0.0, g) for i, (s, a, g) in enumerate(pairs)]
    env = PanoramicEnv(real_world, ZeroTable(real_world), max_steps=6)
    obs = env.reset(episodes)
    while not env.done:  # a random agent: STOP with probability 0.2, else a random candidate
        counts = obs.candidate_mask.sum(1)
        actions = np.where((rng.random(len(counts)) < 0.2) | (counts == 0), STOP,
                           (rng.random(len(counts)) * np.maximum(counts, 1)).astype(np.int64))
        obs = env.step(actions)
    rewards = env.rewards()
    assert env.stopped.any() and (~env.stopped).any()
    for b, (scan, _, goal) in enumerate(pairs):
        d = real_world.distances(scan)
        g = real_world.index_of(scan, goal)
        dist = [d[real_world.index_of(scan, vp), g] for vp in env.paths[b]]
        moves = [dist[t] - dist[t + 1] for t in range(len(dist) - 1)]
        final = 1.0 if dist[-1] < 3.0 else 0.0
        want = moves + [final] if env.stopped[b] else moves[:-1] + [moves[-1] + final]
        np.testing.assert_allclose(rewards[b, : env.n_actions[b]], want, atol=1e-12)
        assert (rewards[b, env.n_actions[b]:] == 0).all()
    core = altr_core.step_rewards(real_world, env.scans, env.paths, env.goals)
    np.testing.assert_allclose(rewards.sum(1), core.sum(1), atol=1e-12)  # returns keep every term
    results = env.trajectories()
    assert [r["instr_id"] for r in results] == [e.instr_id for e in episodes]
    assert all(len(step) == 3 for r in results for step in r["trajectory"])
    references = [real_world.shortest_path(s, a, g) for s, a, g in pairs]
    records = [{"scan": s, "path": ref} for (s, _, _), ref in zip(pairs, references, strict=True)]
    metrics = evaluate(real_world, records, [r["trajectory"] for r in results])
    # by hand from the distance matrix and the edge lengths: success is NE < 3 m, PL the walked metres
    errors = [real_world.distances(s)[real_world.index_of(s, p[-1]), real_world.index_of(s, g)]
              for (s, _, g), p in zip(pairs, env.paths, strict=True)]
    lengths = [sum(real_world.distances(s)[real_world.index_of(s, u), real_world.index_of(s, v)]
                   for u, v in zip(p, p[1:], strict=False)) for (s, _, _), p in zip(pairs, env.paths, strict=True)]
    assert metrics["SR"] == pytest.approx(100 * float(np.mean(np.asarray(errors) < 3.0)))
    assert metrics["NE"] == pytest.approx(float(np.mean(errors)))
    assert metrics["PL"] == pytest.approx(float(np.mean(lengths)))


def test_reset_rejects_bad_episodes(tmp_path):
    world = star_world(tmp_path)
    env = PanoramicEnv(world, ZeroTable(world))
    with pytest.raises(KeyError, match="episode 7_0.*'nowhere'"):
        env.reset([Episode("7_0", "star", "nowhere", 0.0, "v1")])
    with pytest.raises(ValueError, match="every episode has a goal or none"):
        env.reset([Episode("1_0", "star", "v0", 0.0, "v1"), Episode("2_0", "star", "v0", 0.0, None)])
    env.reset([Episode("1_0", "star", "v0", 0.0, None)])
    with pytest.raises(ValueError, match="rewards need goals"):
        env.rewards()
    with pytest.raises(ValueError, match="max_steps"):
        PanoramicEnv(world, ZeroTable(world), max_steps=0)


def test_success_is_the_distance_to_the_goal(tmp_path):
    world = star_world(tmp_path)
    env = PanoramicEnv(world, ZeroTable(world))
    env.reset([Episode("1_0", "star", "v1", 0.0, "v4"), Episode("2_0", "star", "v2", 0.0, "v2")])
    np.testing.assert_allclose(env.final_distances(), [4.0, 0.0])
    assert env.success().tolist() == [False, True]


def test_the_benchmarks_python_lookup_equals_the_native_one(real_world):
    from altr.bench.agents import PythonCandidatesEnv

    rng = np.random.default_rng(11)
    scans = [s for s in real_world.scans[::4] for _ in range(3)]
    vps = [real_world.viewpoints(s)[int(rng.integers(len(real_world.viewpoints(s))))] for s in scans]
    headings = rng.uniform(0, 2 * math.pi, len(scans)).tolist()
    native = real_world.candidates(scans, vps, headings)
    python = PythonCandidatesEnv(real_world, ZeroTable(real_world)).candidates(scans, vps, headings)
    for key in ("index", "view_index", "mask"):
        np.testing.assert_array_equal(getattr(python, key), getattr(native, key))
    for key in ("heading", "absolute_heading", "elevation", "distance"):
        np.testing.assert_allclose(getattr(python, key), getattr(native, key), atol=1e-9)
