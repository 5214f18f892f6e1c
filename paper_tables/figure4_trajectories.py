"""Figure 4: top-down views of val-unseen episodes: the reference path, the path of the RCM
agent without pre-training and the path of ALTR (RCM warm-started from CMA+NVS).

    python -m paper_tables.figure4_trajectories [--data-dir DIR] [--scale default] [--examples 4]
    python -m paper_tables.figure4_trajectories released BASELINE_RUN ALTR_RUN --data-dir real --out DIR

The graph is drawn from the viewpoint positions (x, y) of the house's connectivity file,
only the floors the episode walks on and only around its paths; the instruction is the
caption. Which episodes: the paper shows ones where ALTR succeeds and the baseline does not;
we take one episode of each outcome class in turn (ALTR succeeds and the baseline fails, the
reverse, both succeed), the first of each in file order, so the choice is fixed by the data
and the two runs, never by hand, and the figure does not show one side only. The figure's
title and the table count the four outcomes over all of val unseen, which is what the
anecdotes stand for. `released` draws the figure from two runs' committed results files.
"""

from __future__ import annotations

import json
import math
import sys
import textwrap
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from paper_tables.agent_runs import baseline_and_altr, pretraining_request, scale_note
from paper_tables.cli import table_main
from paper_tables.common import (
    OrderingCheck,
    TableOptions,
    TableResult,
    atomic_write_text,
    write_csv,
    write_table,
)
from paper_tables.run_cache import RunCache, RunRecord, run_entry

NAME = "figure4"
TITLE = "Figure 4: val-unseen trajectories, RCM without pre-training vs ALTR"
COLUMNS = ["outcome", "episodes", "share"]
EXAMPLE_COLUMNS = ["panel", "instr_id", "scan", "outcome", "baseline_NE", "altr_NE", "instruction"]
OUTCOMES = ("ALTR only", "both", "baseline only", "neither")  # which agent(s) stop within 3 m
DEFAULT_EXAMPLES = 4
SPLIT = "val_unseen"
COLOURS = {"reference": "#2b2b2b", "baseline": "#d62728", "altr": "#1f77b4"}
DPI = 100


def results_of(record: RunRecord, split: str = SPLIT) -> dict[str, list[str]]:
    """instr_id -> viewpoints of the run's results file for `split` (written by the trainer)."""
    from altr.agents.trainer import results_file_name
    from altr.eval import load_results

    path = record.run_dir / results_file_name(split)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: the agent run has no {split} results file (trained before runs wrote "
                                "one? retrain with --fresh)")
    return load_results(path)


def outcome(baseline_success: bool, altr_success: bool) -> str:
    if altr_success and not baseline_success:
        return "ALTR only"
    if altr_success and baseline_success:
        return "both"
    if baseline_success:
        return "baseline only"
    return "neither"


PANEL_CLASSES = ("ALTR only", "baseline only", "both")  # the outcomes that compare the two agents


def choose_examples(outcomes: Sequence[str], n: int, paths: Sequence[object] | None = None) -> list[int]:
    """Indices of the episodes to draw, by rule: one of each of PANEL_CLASSES in turn (ALTR
    succeeds and the baseline fails, the reverse, both succeed), file order within each,
    then "neither" once those run out; one instruction per path (`paths[i]` is episode i's
    path) before any path is drawn twice: R2R has three instructions per path, and three
    panels of one path show one route."""
    group = list(paths) if paths is not None else list(range(len(outcomes)))
    chosen: list[int] = []
    shown: set[object] = set()

    def take(kind: str, distinct: bool) -> bool:
        for i, o in enumerate(outcomes):
            if o == kind and i not in chosen and not (distinct and group[i] in shown):
                chosen.append(i)
                shown.add(group[i])
                return True
        return False

    for kinds in (PANEL_CLASSES, ("neither",)):
        for distinct in (True, False):
            progress = True
            while progress and len(chosen) < n:
                progress = False
                for kind in kinds:
                    if len(chosen) < n and take(kind, distinct):
                        progress = True
    return chosen


FLOOR_MARGIN = 1.5  # metres above / below the episode's viewpoints that still count as its floor(s)
VIEW_MARGIN = 4.0  # metres of graph shown around the episode's paths


def draw_episode(ax: Any, world: Any, scan: str, paths: dict[str, list[str]], caption: str, title: str) -> None:
    import numpy as np

    positions = world.positions(scan)
    on_paths = positions[np.concatenate([world.indices_of(scan, p) for p in paths.values()])]
    # Only the floors the episode walks on (houses have several), and only around its paths.
    low, high = on_paths[:, 2].min() - FLOOR_MARGIN, on_paths[:, 2].max() + FLOOR_MARGIN
    shown = (positions[:, 2] >= low) & (positions[:, 2] <= high)
    for a, b in world.edges(scan):
        if shown[a] and shown[b]:
            ax.plot(positions[[a, b], 0], positions[[a, b], 1], color="#cccccc", lw=0.6, zorder=1)
    ax.scatter(positions[shown, 0], positions[shown, 1], s=4, color="#999999", zorder=2)
    ax.set_xlim(on_paths[:, 0].min() - VIEW_MARGIN, on_paths[:, 0].max() + VIEW_MARGIN)
    ax.set_ylim(on_paths[:, 1].min() - VIEW_MARGIN, on_paths[:, 1].max() + VIEW_MARGIN)
    offsets = {"reference": 0.0, "baseline": 0.12, "altr": -0.12}  # so overlapping paths stay visible
    labels = {"reference": "reference", "baseline": "no pre-training", "altr": "ALTR"}
    for name, path in paths.items():
        xy = positions[world.indices_of(scan, path)][:, :2] + offsets[name]
        ax.plot(xy[:, 0], xy[:, 1], color=COLOURS[name], lw=2.2 if name == "reference" else 1.6,
                ls="-" if name == "reference" else "--", marker="o", ms=3, label=labels[name], zorder=3)
        if name != "reference":  # where the agent stopped: a path may double back over itself
            ax.scatter([xy[-1, 0]], [xy[-1, 1]], marker="X", s=70, color=COLOURS[name], edgecolors="white",
                       linewidths=0.6, zorder=5, label=f"{labels[name]} stopped")
    start = positions[world.index_of(scan, paths["reference"][0])]
    goal = positions[world.index_of(scan, paths["reference"][-1])]
    ax.scatter([start[0]], [start[1]], marker="s", s=50, color="#2ca02c", zorder=4, label="start")
    ax.scatter([goal[0]], [goal[1]], marker="*", s=120, color="#ff7f0e", zorder=4, label="goal")
    ax.set_aspect("equal", adjustable="box")
    ax.set_xticks([])
    ax.set_yticks([])
    ax.set_title(title, fontsize=9)
    ax.set_xlabel("\n".join(textwrap.wrap(caption, 70)[:6]), fontsize=7)


def plot(world: Any, episodes: Sequence[dict[str, Any]], path: Path, counts: dict[str, int] | None = None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cols = min(2, len(episodes))
    rows = math.ceil(len(episodes) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(6.5 * cols, 6.0 * rows), squeeze=False)
    for ax, episode in zip(axes.flat, episodes, strict=False):
        draw_episode(ax, world, episode["scan"], episode["paths"], episode["instruction"],
                     f"({episode['panel']}) {episode['instr_id']}: {episode['outcome']}")
    for ax in list(axes.flat)[len(episodes):]:
        ax.axis("off")
    axes.flat[0].legend(loc="best", fontsize=7)
    if counts:  # what the panels stand for: every episode of the split by outcome
        total = sum(counts.values())
        fig.suptitle(f"{SPLIT}, {total} episodes: " + ", ".join(f"{kind} {counts[kind]}" for kind in OUTCOMES)
                     + " (panels: one of each of the first three in turn)", fontsize=10)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI)
    plt.close(fig)
    return path


def independent_runs(options: TableOptions, cache: RunCache) -> list[tuple[Any, str]]:
    """The runs this table needs that depend on no other run (see altr.reproduce)."""
    return [pretraining_request(options, cache, "CMA+NVS")]


def outcome_figure(data: Any, ours: dict[str, dict[str, list[str]]], out: Path,
                   n_examples: int = DEFAULT_EXAMPLES) -> dict[str, Any]:
    """The outcomes of `ours` ("baseline" and "altr": instr_id -> viewpoints) over the
    SPLIT instructions of `data` (an altr.data.DataDir) both hold, the panels chosen by rule,
    and the files: figure4.png, figure4_examples.csv / .json in `out`."""
    import altr_core

    instructions = [i for i in data.instructions(SPLIT) if all(i.instr_id in r for r in ours.values())]
    if not instructions:
        raise ValueError(f"the two agent runs share no {SPLIT} instruction in their results files")
    success = {}
    for name, results in ours.items():
        scores = altr_core.episode_metrics(data.world, [i.scan for i in instructions],
                                           [results[i.instr_id] for i in instructions], [list(i.path) for i in instructions])
        success[name] = [bool(s) for s in scores["success"]]
        success[f"{name}_ne"] = list(scores["nav_error"])
    outcomes = [outcome(b, a) for b, a in zip(success["baseline"], success["altr"], strict=True)]
    counts = {kind: outcomes.count(kind) for kind in OUTCOMES}
    examples = []
    for panel, index in zip("abcdefgh", choose_examples(outcomes, n_examples, [i.path_id for i in instructions]), strict=False):
        ins = instructions[index]
        examples.append({"panel": panel, "instr_id": ins.instr_id, "scan": ins.scan, "outcome": outcomes[index],
                         "baseline_NE": float(success["baseline_ne"][index]), "altr_NE": float(success["altr_ne"][index]),
                         "instruction": ins.text,
                         "paths": {"reference": list(ins.path), "baseline": ours["baseline"][ins.instr_id],
                                   "altr": ours["altr"][ins.instr_id]}})
    out.mkdir(parents=True, exist_ok=True)
    png = plot(data.world, examples, out / f"{NAME}.png", counts)
    write_csv(out / f"{NAME}_examples.csv", EXAMPLE_COLUMNS, [{k: e[k] for k in EXAMPLE_COLUMNS} for e in examples])
    atomic_write_text(out / f"{NAME}_examples.json", json.dumps(examples, indent=1))
    return {"episodes": len(outcomes), "counts": counts, "examples": examples, "png": png}


def outcome_rows(counts: dict[str, int]) -> list[dict[str, Any]]:
    """The figure's table (COLUMNS): episodes and share of each outcome."""
    total = sum(counts.values())
    return [{"outcome": kind, "episodes": counts[kind], "share": 100.0 * counts[kind] / total} for kind in OUTCOMES]


def run(options: TableOptions, cache: RunCache, n_examples: int = DEFAULT_EXAMPLES) -> TableResult:
    from altr.data import DataDir

    start = time.perf_counter()
    first, baseline, altr = baseline_and_altr(options, cache)
    data = DataDir(options.data_dir)
    figure = outcome_figure(data, {"baseline": results_of(baseline), "altr": results_of(altr)}, options.out, n_examples)
    counts, examples, png = figure["counts"], figure["examples"], figure["png"]
    rows = outcome_rows(counts)
    margin = float(counts["ALTR only"] - counts["baseline only"])
    check = OrderingCheck(claim="ALTR reaches goals the baseline misses more often than the reverse",
                          split=SPLIT, paper_holds=True, ours_holds=margin > 0, paper_margin=float("nan"),
                          ours_margin=margin, margin_format="+.0f")
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows, checks=[check],
        notes=[f"Outcomes over the {figure['episodes']} {SPLIT} instructions both runs validated on (success: "
               "stopping within 3 m of the goal); "
               "the paper's Figure 4 is qualitative, so its side of the check is a reading of the figure.",
               f"Panels ({', '.join(e['panel'] + ': ' + e['instr_id'] for e in examples)}) chosen by rule: one "
               f"of each of {', '.join(PANEL_CLASSES)} in turn, file order within, one instruction per path first; "
               f"`{png.name}`, `{NAME}_examples.csv`.",
               scale_note(first)],
        runs=[run_entry(r) for r in (baseline, altr)], wall_s=time.perf_counter() - start)
    result = write_table(result, options)
    result.files["figure"] = png
    return result


def released_main(argv: Sequence[str]) -> dict[str, Any]:
    """`released BASELINE_RUN ALTR_RUN`: the figure from two runs' committed val-unseen
    results files (released runs or run directories), without training anything."""
    import argparse

    from altr.data import DataDir
    from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
    from altr.eval import load_results

    parser = argparse.ArgumentParser(prog="python -m paper_tables.figure4_trajectories released",
                                     description=released_main.__doc__)
    parser.add_argument("baseline", type=Path, help="the agent without pre-training (its results_val_unseen.json)")
    parser.add_argument("altr", type=Path, help="the warm-started agent")
    parser.add_argument("--data-dir", type=data_dir_argument, default="real", help=f"{DATA_DIR_HELP} (default: real)")
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--examples", type=int, default=DEFAULT_EXAMPLES)
    args = parser.parse_args(argv)
    ours = {}
    for name, run_dir in (("baseline", args.baseline), ("altr", args.altr)):
        path = run_dir / f"results_{SPLIT}.json"
        if not path.is_file():
            parser.error(f"{path}: no {SPLIT} results file")
        ours[name] = load_results(path)
    figure = outcome_figure(DataDir(resolve_data_dir(args.data_dir)), ours, args.out, args.examples)
    # The counts of the figure's title, as the table writes them (paper_tables.redraw reads them)
    write_csv(args.out / f"{NAME}.csv", COLUMNS, outcome_rows(figure["counts"]))
    print(f"{figure['episodes']} {SPLIT} episodes: " + ", ".join(f"{k} {v}" for k, v in figure["counts"].items()))
    print(f"wrote {figure['png']}")
    return figure


def main(argv: Sequence[str] | None = None) -> Any:
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["released"]:
        return released_main(argv[1:])
    return table_main(argv, NAME, "paper_tables.figure4_trajectories", TITLE, run)


if __name__ == "__main__":
    main()
