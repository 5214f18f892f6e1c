"""Scoring a results file against a split of a data directory (what the CLI does)."""

from __future__ import annotations

from pathlib import Path

import altr_core
from altr.eval.episodes import split_episodes
from altr.eval.metrics import SUCCESS_DISTANCE, aggregate, episode_scores
from altr.eval.results import load_results, match_results


def evaluate_results_file(
    results_path: Path | str,
    split: str,
    data_dir: Path | str,
    *,
    success_distance: float = SUCCESS_DISTANCE,
    world: altr_core.World | None = None,
) -> dict[str, float]:
    """Aggregate metrics of an official results file on `split` of `data_dir` (R2R layout:
    `R2R/R2R_<split>.json`, `connectivity/`). Loads only the scans the split uses unless a
    `world` is given."""
    episodes = split_episodes(data_dir, split)
    results = load_results(results_path)
    trajectories = match_results(episodes, results, split=split)
    if world is None:
        connectivity = Path(data_dir) / "connectivity"
        world = altr_core.load_world(connectivity, sorted({e.scan for e in episodes}))
    return aggregate(
        episode_scores(world, episodes, trajectories, success_distance=success_distance)
    )
