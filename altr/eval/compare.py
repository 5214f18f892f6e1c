"""`python -m altr.eval.compare --a RUN [RUN ...] --b RUN [RUN ...] --split val_unseen
[--data-dir real] [--claim TEXT] [--json FILE]`: is row A (one run directory per seed) better
than row B on the same split? Each run directory holds `results_<split>.json` in the official
format (what a finished or released agent run leaves); the episodes are the split's, in file
order, so every run is scored on the same ones. Prints a markdown summary (per-seed SR/SPL,
mean and sd, McNemar per seed pair, the bootstrap 95% interval of the SPL and SR differences
and the verdict, see altr.eval.paired) and writes the numbers as JSON with --json."""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

import altr_core
from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
from altr.eval.episodes import split_episodes
from altr.eval.metrics import episode_scores
from altr.eval.paired import compare_rows
from altr.eval.results import load_results, match_results


def results_file(run: str | Path, split: str) -> Path:
    path = Path(run)
    candidate = path / f"results_{split}.json" if path.is_dir() else path
    if not candidate.is_file():
        raise FileNotFoundError(f"{candidate}: no results file of split {split!r} (a finished agent run has one)")
    return candidate


def score_runs(runs: Sequence[str | Path], split: str, data_dir: Path, world=None) -> list[dict]:
    """Per-episode scores of each run's results file on `split` (episodes in file order)."""
    episodes = split_episodes(data_dir, split)
    if world is None:
        world = altr_core.load_world(Path(data_dir) / "connectivity", sorted({e.scan for e in episodes}))
    scored = []
    for run in runs:
        path = results_file(run, split)
        trajectories = match_results(episodes, load_results(path), split=split)
        scored.append(episode_scores(world, episodes, trajectories))
    return scored


def compare_runs(runs_a: Sequence[str | Path], runs_b: Sequence[str | Path], split: str, data_dir: Path,
                 claim: str = "A beats B") -> dict:
    episodes = split_episodes(data_dir, split)
    world = altr_core.load_world(Path(data_dir) / "connectivity", sorted({e.scan for e in episodes}))
    out = compare_rows(score_runs(runs_a, split, data_dir, world), score_runs(runs_b, split, data_dir, world))
    out.update(claim=claim, split=split, runs_a=[str(r) for r in runs_a], runs_b=[str(r) for r in runs_b],
               verdict=out["SPL_difference"]["verdict"])
    return out


def markdown(result: dict) -> str:
    spl, sr = result["SPL_difference"], result["SR_difference"]
    lines = [f"**{result['claim']}** ({result['split']}, {result['episodes']} episodes): **{result['verdict']}** "
             f"(SPL difference {spl['mean']:+.1f}, 95% interval [{spl['low']:+.1f}, {spl['high']:+.1f}]; "
             f"SR {sr['mean']:+.1f} [{sr['low']:+.1f}, {sr['high']:+.1f}])", "",
             "| row | seeds | SR per seed | SPL per seed | SR mean ± sd | SPL mean ± sd |", "|---|---|---|---|---|---|"]
    for name in ("a", "b"):
        row = result[name]
        lines.append(f"| {name.upper()} | {row['seeds']} | {', '.join(f'{v:.1f}' for v in row['SR'])} | "
                     f"{', '.join(f'{v:.1f}' for v in row['SPL'])} | {row['SR_mean']:.1f} ± {row['SR_sd']:.1f} | "
                     f"{row['SPL_mean']:.1f} ± {row['SPL_sd']:.1f} |")
    tests = "; ".join(f"seed pair {k}: A only {m['a_only']}, B only {m['b_only']}, p = {m['p_value']:.3g}"
                      for k, m in enumerate(result["mcnemar_per_seed"]))
    lines += ["", f"McNemar on success ({tests})."]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m altr.eval.compare", description=__doc__.split("\n\n")[0])
    parser.add_argument("--a", nargs="+", required=True, help="row A: one run directory (or results file) per seed")
    parser.add_argument("--b", nargs="+", required=True, help="row B, seeds in the same order as A's")
    parser.add_argument("--split", default="val_unseen")
    parser.add_argument("--data-dir", type=data_dir_argument, default="real", help=f"{DATA_DIR_HELP} (default: real)")
    parser.add_argument("--claim", default="A beats B")
    parser.add_argument("--json", type=Path, help="write the numbers here")
    args = parser.parse_args(argv)
    try:
        result = compare_runs(args.a, args.b, args.split, resolve_data_dir(args.data_dir), args.claim)
    except (KeyError, ValueError, OSError) as err:
        print(f"altr.eval.compare: error: {err}", file=sys.stderr)
        return 1
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    print(markdown(result))
    return 0


if __name__ == "__main__":
    sys.exit(main())
