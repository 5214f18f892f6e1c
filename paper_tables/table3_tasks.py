"""Table 3: AUC (validation PR + RW negatives) after pre-training on CMA, NVS and CMA+NVS,
all three negative kinds in training.

    python -m paper_tables.table3_tasks [--data-dir DIR] [--scale default] ...
"""

from __future__ import annotations

import dataclasses
import inspect
import time
from collections.abc import Sequence
from typing import Any

from altr.data.locate import data_dir_label
from paper_tables.cli import table_main
from paper_tables.common import (
    TableOptions,
    TableResult,
    add_seed_columns,
    chain,
    check_ordering,
    mean_and_spread,
    per_seed_auc,
    seed_verdicts,
    write_table,
)
from paper_tables.paper_numbers import TABLE3_AUC
from paper_tables.run_cache import RunCache, row_items, run_entry

NAME = "table3"
TITLE = "Table 3: pre-training tasks (AUC on PR+RW validation negatives)"
COLUMNS = ["training", "paper_val_seen", "ours_val_seen", "ours_val_seen_sd", "paper_val_unseen",
           "ours_val_unseen", "ours_val_unseen_sd", "unseen_auc_vs_ps", "unseen_within_instruction",
           "unseen_shuffled_instructions", "n_seeds", "score", "run_key", "wall_s"]
# Diagnostics (altr.pretrain.diagnostics, val unseen, mean over seeds) beside the headline:
# (column, path into the run's diagnostics)
DIAGNOSTIC_COLUMNS = (("unseen_auc_vs_ps", ("auc_by_kind", "ps")),
                      ("unseen_within_instruction", ("within_instruction_auc",)),
                      ("unseen_shuffled_instructions", ("shuffled_instruction_auc",)))
ALL_NEGATIVES = ("ps", "pr", "rw")
ROWS: tuple[tuple[str, ...], ...] = (("cma",), ("nvs",), ("cma", "nvs"))


def row_name(tasks: Sequence[str]) -> str:
    return "+".join(t.upper() for t in tasks)


def table3_checks(ours: dict[str, dict[str, float]]) -> list:
    """The paper's claim CMA+NVS > CMA > NVS, on each validation split."""
    pairs = chain("CMA+NVS", "CMA", "NVS")
    checks = []
    for split in ("val_seen", "val_unseen"):
        paper = {row_name(t): TABLE3_AUC[t][split] for t in ROWS}
        checks.append(check_ordering("CMA+NVS > CMA > NVS", split, pairs, paper, ours[split]))
    return checks


def nvs_scoring_note() -> str:
    """How the NVS-only model scores a pair. It has no trained alignment head, so the trainer
    scores with the NVS head (PretrainConfig.score = "auto"); the note quotes the model's
    docstring of that score rather than paraphrasing it."""
    from altr.models import TwoTowerModel

    doc = " ".join((inspect.getdoc(TwoTowerModel.nvs_path_scores) or "").split())
    if not doc:
        raise RuntimeError("TwoTowerModel.nvs_path_scores has no docstring to quote")
    return ("NVS-only row: no alignment head is trained, so its AUC uses the NVS score "
            f"(TwoTowerModel.nvs_path_scores: \"{doc}\"). That score never reads the "
            "instruction: the row measures whether a path is visually coherent, not whether "
            "it matches its instruction.")


def build_rows(records: dict[tuple[str, ...], list[Any]]) -> tuple[list[dict], dict]:
    """Rows (means and spreads over the seeds of each row) and {split: {row: mean AUC %}}."""
    per_seed = per_seed_auc(records, row_name)
    rows: list = []
    ours: dict[str, dict[str, float]] = {"val_seen": {}, "val_unseen": {}}
    for tasks in ROWS:
        runs, name = records[tasks], row_name(tasks)
        row: dict[str, Any] = {"training": name, "paper_val_seen": TABLE3_AUC[tasks]["val_seen"],
                               "paper_val_unseen": TABLE3_AUC[tasks]["val_unseen"]}
        add_seed_columns(row, name, per_seed, ours)
        for column, path in DIAGNOSTIC_COLUMNS:
            row[column] = 100.0 * mean_and_spread([r.diagnostic("val_unseen", *path) for r in runs])[0]
        row.update(n_seeds=len(runs), score=runs[0].summary.get("score_kind"),
                   run_key=" ".join(r.key for r in runs), wall_s=sum(r.wall_s for r in runs))
        rows.append(row)
    return rows, ours


def row_requests(options: TableOptions, cache: RunCache) -> dict[tuple[str, ...], list[tuple[Any, str]]]:
    """{tasks: [(config, label) per seed]}: the all-negatives run of every row."""
    return {tasks: [(cache.row_config(dataclasses.replace(options, seed=seed), tasks, ALL_NEGATIVES),
                     f"{row_name(tasks).lower()}/PS+PR+RW/seed{seed}") for seed in options.all_seeds()]
            for tasks in ROWS}


def independent_runs(options: TableOptions, cache: RunCache) -> list[tuple[Any, str]]:
    """The runs this table needs that depend on no other run (see altr.reproduce)."""
    return row_items(row_requests(options, cache))


def run(options: TableOptions, cache: RunCache) -> TableResult:
    start = time.perf_counter()
    records = cache.runs_per_row(row_requests(options, cache))
    rows, ours = build_rows(records)
    per_seed = per_seed_auc(records, row_name)
    seeds = options.all_seeds()
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows, checks=table3_checks(ours),
        notes=["AUC in %; training negatives PS+PR+RW, validation negatives PR and RW only. "
               "The CMA row is the same run as Table 1's all-negatives row.",
               f"ours: mean over seeds {list(seeds)} (sd: sample standard deviation); the "
               "orderings are judged on the means. CMA+NVS > CMA > NVS holds in "
               + ", ".join(f"{split} {seed_verdicts(chain('CMA+NVS', 'CMA', 'NVS'), [v[split] for v in per_seed])}"
                           for split in ("val_seen", "val_unseen")) + ".",
               "unseen_auc_vs_ps: positives against PS negatives (other reference paths of the "
               "house), which no score that ignores the instruction can separate; "
               "unseen_within_instruction: each positive ranked among its own PR/RW negatives; "
               "unseen_shuffled_instructions: the PR+RW AUC with every instruction swapped for "
               "another path's (what needs no language). See altr.pretrain.diagnostics.",
               nvs_scoring_note(),
               f"scale={options.scale}, seeds={list(seeds)}, data={data_dir_label(options.data_dir)}"],
        runs=[run_entry(r) for rs in records.values() for r in rs],
        wall_s=time.perf_counter() - start)
    return write_table(result, options)


def main(argv: Sequence[str] | None = None) -> TableResult:
    return table_main(argv, NAME, "paper_tables.table3_tasks", TITLE, run)


if __name__ == "__main__":
    main()
