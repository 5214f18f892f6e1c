"""Navigation metrics: the REFERENCE.md numbers on the simulator's eval fixtures, per-episode
agreement with a plain Python implementation of the official semantics on random walks, and
the Python API (`altr.eval.evaluate`)."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from support.strategies import episodes

import altr_core
from altr.eval import (
    METRIC_KEYS,
    EvalEpisode,
    episode_scores,
    evaluate,
    evaluate_results_file,
    split_episodes,
)

# REFERENCE.md, val_seen, strict success: (key, value, decimals)
REFERENCE = {
    "stop": [("PL", 0.00, 2), ("SR", 0.0, 1)],
    "shortest": [("PL", 10.19, 2), ("NE", 0.00, 2), ("SR", 100.0, 1), ("SPL", 100.0, 1)],
    "random": [
        ("PL", 9.64, 2),
        ("NE", 9.46, 2),
        ("SR", 15.6, 1),
        ("OSR", 21.1, 1),
        ("SPL", 14.4, 1),
    ],
}


@pytest.mark.parametrize("agent", sorted(REFERENCE))
def test_eval_fixtures_reproduce_the_reference_numbers(real_data_dir, real_world, agent):
    fixture = real_data_dir / "eval_fixtures" / f"val_seen_{agent}_agent.json"
    metrics = evaluate_results_file(fixture, "val_seen", real_data_dir, world=real_world)
    assert list(metrics) == list(METRIC_KEYS)
    for key, value, decimals in REFERENCE[agent]:
        assert round(metrics[key], decimals) == pytest.approx(value), (key, metrics[key])
    assert 0 <= metrics["SDTW"] <= metrics["nDTW"] <= 100
    assert metrics["SDTW"] <= metrics["SR"] and metrics["SPL"] <= metrics["SR"]


def python_episode(world, scan, trajectory, reference):
    """Official R2R semantics (and r4r nDTW / CLS over the repeat-collapsed path), in Python."""
    d = world.distances(scan)
    index = {v: i for i, v in enumerate(world.viewpoints(scan))}
    positions = world.positions(scan)
    p, r = [index[v] for v in trajectory], [index[v] for v in reference]

    def length(nodes):
        return sum(
            float(np.linalg.norm(positions[a] - positions[b]))
            for a, b in zip(nodes, nodes[1:], strict=False)
            if a != b
        )

    goal = r[-1]
    pl, ne, sp = length(p), d[p[-1], goal], d[r[0], goal]
    success = ne < 3.0
    path = [v for k, v in enumerate(p) if k == 0 or v != p[k - 1]]
    dtw = np.full((len(path) + 1, len(r) + 1), np.inf)
    dtw[0, 0] = 0
    for i in range(1, len(path) + 1):
        for j in range(1, len(r) + 1):
            dtw[i, j] = d[path[i - 1], r[j - 1]] + min(
                dtw[i - 1, j], dtw[i, j - 1], dtw[i - 1, j - 1]
            )
    ndtw = math.exp(-dtw[-1, -1] / (3.0 * len(r)))
    pc = np.mean([math.exp(-min(d[u, v] for v in path) / 3.0) for u in r])
    epl = pc * length(r)
    ls = epl / (epl + abs(epl - pl)) if epl + abs(epl - pl) > 0 else 1.0
    return {
        "path_length": pl,
        "nav_error": ne,
        "oracle_error": min(d[v, goal] for v in p),
        "shortest_distance": sp,
        "success": success,
        "oracle_success": min(d[v, goal] for v in p) < 3.0,
        "spl": (sp / max(pl, sp) if sp > 0 else float(pl == 0)) if success else 0.0,
        "ndtw": ndtw,
        "sdtw": ndtw if success else 0.0,
        "cls": pc * ls,
    }


def test_per_episode_metrics_match_python(real_world):
    @settings(max_examples=60, deadline=None)
    @given(batch=st.lists(episodes(real_world), min_size=1, max_size=8))
    def check(batch):
        scans, walks, refs = map(list, zip(*batch, strict=True))
        got = altr_core.episode_metrics(real_world, scans, walks, refs)
        for i, (scan, walk, ref) in enumerate(batch):
            want = python_episode(real_world, scan, walk, ref)
            for key, value in want.items():
                assert got[key][i] == pytest.approx(value, rel=1e-9, abs=1e-12), (key, i)
        assert got["success"].dtype == np.bool_ and got["spl"].dtype == np.float64

    check()


def test_success_is_strict_at_the_threshold(real_world):
    scan = real_world.scans[0]
    ids = real_world.viewpoints(scan)
    a, b = real_world.edges(scan)[0]
    length = real_world.path_length(scan, [ids[a], ids[b]])
    # stop at the start, one edge from the goal: NE == length exactly
    at = altr_core.episode_metrics(
        real_world, [scan], [[ids[a]]], [[ids[a], ids[b]]], success_distance=length
    )
    assert at["nav_error"][0] == length
    assert not at["success"][0] and at["sdtw"][0] == 0.0 and not at["oracle_success"][0]
    above = altr_core.episode_metrics(
        real_world,
        [scan],
        [[ids[a]]],
        [[ids[a], ids[b]]],
        success_distance=np.nextafter(length, 10),
    )
    assert above["success"][0] and above["spl"][0] == 1.0


def test_evaluate_accepts_records_and_both_trajectory_forms(real_data_dir, real_world):
    episodes_ = split_episodes(real_data_dir, "val_seen")[:40]
    shortest = [real_world.shortest_path(e.scan, e.path[0], e.path[-1]) for e in episodes_]
    as_ids = evaluate(real_world, episodes_, shortest)
    as_triples = evaluate(real_world, episodes_, [[[v, 0.0, 0.0] for v in p] for p in shortest])
    as_dicts = evaluate(real_world, [{"scan": e.scan, "path": e.path} for e in episodes_], shortest)
    assert as_ids == as_triples == as_dicts
    assert as_ids["SR"] == 100.0 and as_ids["NE"] == 0.0
    scores = episode_scores(real_world, episodes_, shortest)
    assert set(scores) >= {"path_length", "nav_error", "success", "spl", "ndtw", "sdtw", "cls"}
    assert json.dumps(as_ids)


def test_evaluate_errors_name_the_instruction(real_world):
    scan = real_world.scans[0]
    ids = real_world.viewpoints(scan)
    d = real_world.distances(scan)
    far = int(np.argmax(np.where(np.isfinite(d[0]), d[0], -1)))
    record = EvalEpisode("17_2", scan, [ids[0], ids[far]])
    with pytest.raises(
        ValueError,
        match=rf"episode '17_2': scan '{scan}': '{ids[0]}' -> '{ids[far]}' is not an edge",
    ):
        evaluate(real_world, [record], [[ids[0], ids[far]]])
    with pytest.raises(ValueError, match="episode '17_2': .*starts at"):
        evaluate(real_world, [record], [[ids[far]]])
    with pytest.raises(
        ValueError, match=r"episode '17_2' step 0: expected \[viewpoint, heading, elevation\]"
    ):
        evaluate(real_world, [record], [[[ids[0], 0.0]]])
    with pytest.raises(ValueError, match="episode '17_2': empty trajectory"):
        evaluate(real_world, [record], [[]])
    with pytest.raises(KeyError, match="episode '17_2'.*'ghost'"):
        evaluate(real_world, [record], [[ids[0], "ghost"]])
    with pytest.raises(ValueError, match="align"):
        evaluate(real_world, [record, record], [[ids[0]]])
    with pytest.raises(ValueError, match="no episodes"):
        evaluate(real_world, [], [])


def test_results_do_not_depend_on_the_thread_count(real_data_dir):
    import os
    import subprocess
    import sys

    fixture = real_data_dir / "eval_fixtures" / "val_seen_random_agent.json"
    script = (
        "import json, sys, altr_core\n"
        "from altr_core._native import _bench_all_pairs_checksum\n"
        "from altr.eval import evaluate_results_file\n"
        "w = altr_core.load_world(sys.argv[1] + '/connectivity')\n"
        "m = evaluate_results_file(sys.argv[2], 'val_seen', sys.argv[1], world=w)\n"
        "print(json.dumps([m, _bench_all_pairs_checksum(w), w.distances(w.scans[5]).tolist()]))\n"
    )
    outputs = []
    for threads in ("1", "2"):
        env = dict(os.environ, RAYON_NUM_THREADS=threads)
        done = subprocess.run(
            [sys.executable, "-c", script, str(real_data_dir), str(fixture)],
            capture_output=True,
            text=True,
            check=True,
            env=env,
        )
        outputs.append(done.stdout)
    assert outputs[0] == outputs[1]
