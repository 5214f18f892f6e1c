"""Official R2R evaluation (PL, NE, SR, OSR, SPL) plus nDTW, SDTW and CLS.

    from altr.eval import evaluate
    metrics = evaluate(world, records, trajectories)  # {"PL": ..., "SR": ..., ...}

Command line: `python -m altr.eval RESULTS.json --split val_seen [--data-dir DIR]`.
"""

from altr.eval.episodes import EvalEpisode, split_episodes
from altr.eval.metrics import (
    METRIC_KEYS,
    PERCENT_KEYS,
    SUCCESS_DISTANCE,
    aggregate,
    episode_scores,
    evaluate,
)
from altr.eval.results import load_results, match_results, viewpoints_of
from altr.eval.split_eval import evaluate_results_file

__all__ = [
    "METRIC_KEYS",
    "PERCENT_KEYS",
    "SUCCESS_DISTANCE",
    "EvalEpisode",
    "aggregate",
    "episode_scores",
    "evaluate",
    "evaluate_results_file",
    "load_results",
    "match_results",
    "split_episodes",
    "viewpoints_of",
]
