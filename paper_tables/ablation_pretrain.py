"""Ablation of the pre-training design on CMA+NVS with all negatives: what each change of
the real-data work bought (agent-relative views, the move input, line-of-sight views over
word-grounded objects, context-free NVS targets, view dropout), each row removing one of
them.

    python -m paper_tables.ablation_pretrain [--data-dir real] [--scale real_quick] ...

Not a table of the paper: it documents our choices. Every row trains at the same scale and
with the same seed (--seed; one seed, not --seeds: six runs per seed is more than the tables'
seed sweep can carry on 2 cores) as the full model, which is Table 3's CMA+NVS run of that
seed; AUC on PR+RW validation negatives, with the diagnostics of altr.pretrain.diagnostics
beside it.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any

from altr.data.locate import data_dir_label
from paper_tables.cli import table_main
from paper_tables.common import (
    TableOptions,
    TableResult,
    as_percent,
    mean_and_spread,
    write_table,
)
from paper_tables.run_cache import RunCache, run_entry

NAME = "ablation"
TITLE = "Pre-training ablation (CMA+NVS, PS+PR+RW; AUC on PR+RW validation negatives)"
COLUMNS = ["variant", "ours_val_seen", "ours_val_unseen", "delta_val_unseen", "unseen_auc_vs_ps",
           "unseen_within_instruction", "unseen_shuffled_instructions", "n_seeds", "run_key", "wall_s"]
TASKS = ("cma", "nvs")
NEGATIVES = ("ps", "pr", "rw")
FULL = "full model"
# (row name, PretrainConfig overrides that undo one design choice)
VARIANTS: tuple[tuple[str, dict[str, Any]], ...] = (
    (FULL, {}),
    ("house-frame views, no move input", {"view_frame": "absolute", "move_input": "none"}),
    ("agent-relative views, no move input", {"move_input": "none"}),
    ("the next move as move input (the old step order)", {"move_input": "next"}),
    ("word-grounded objects of the viewpoint itself instead of line of sight", {"feature_source": "grounded"}),
    ("object-category bag (per-dimension z-scores) instead of line of sight",
     {"feature_source": "objects", "feature_norm": "per_dim"}),
    ("NVS targets pooled with the path's own state", {"nvs_target": "state"}),
    ("no view dropout", {"view_dropout": 0.0}),
)


def variant_records(options: TableOptions, cache: RunCache) -> dict[str, list[Any]]:
    single = dataclasses.replace(options, seeds=())
    return cache.runs_per_row({name: [(cache.row_config(single, TASKS, NEGATIVES, **overrides),
                                       f"ablation/{name}/seed{options.seed}")]
                               for name, overrides in VARIANTS})


def build_rows(records: dict[str, list[Any]]) -> list[dict[str, Any]]:
    def mean(runs, split: str, *path: str) -> float:
        if not path:
            return mean_and_spread([as_percent(r.val_auc[split], split) for r in runs])[0]
        return 100 * mean_and_spread([r.diagnostic(split, *path) for r in runs])[0]

    full_unseen = mean(records[FULL], "val_unseen")
    rows = []
    for name, _ in VARIANTS:
        runs = records[name]
        unseen = mean(runs, "val_unseen")
        rows.append({"variant": name, "ours_val_seen": mean(runs, "val_seen"), "ours_val_unseen": unseen,
                     "delta_val_unseen": unseen - full_unseen,
                     "unseen_auc_vs_ps": mean(runs, "val_unseen", "auc_by_kind", "ps"),
                     "unseen_within_instruction": mean(runs, "val_unseen", "within_instruction_auc"),
                     "unseen_shuffled_instructions": mean(runs, "val_unseen", "shuffled_instruction_auc"),
                     "n_seeds": len(runs), "run_key": " ".join(r.key for r in runs),
                     "wall_s": sum(r.wall_s for r in runs)})
    return rows


def run(options: TableOptions, cache: RunCache) -> TableResult:
    start = time.perf_counter()
    records = variant_records(options, cache)
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=build_rows(records),
        notes=["AUC in %; each row removes one design choice from the full model "
               "(delta_val_unseen: its val-unseen AUC minus the full model's).",
               f"scale={options.scale}, seed={options.seed}, data={data_dir_label(options.data_dir)}"],
        runs=[run_entry(r) for rs in records.values() for r in rs], wall_s=time.perf_counter() - start)
    return write_table(result, options)


def main(argv: Sequence[str] | None = None) -> TableResult:
    return table_main(argv, NAME, "paper_tables.ablation_pretrain", TITLE, run)


if __name__ == "__main__":
    main()
