"""Table 1: CMA pre-training on the 7 combinations of PS / PR / RW training negatives, AUC on
validation pairs whose negatives are PR and RW only.

    python -m paper_tables.table1_negative_mining [--data-dir DIR] [--scale default] ...

The paper prints one AUC column (validation unseen); we report validation seen and unseen.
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
    add_seed_columns,
    check_ordering,
    mean_and_spread,
    per_seed_auc,
    seed_verdicts,
    write_table,
)
from paper_tables.paper_numbers import TABLE1_ROWS, TABLE1_VAL_UNSEEN_AUC
from paper_tables.run_cache import RunCache, row_items, run_entry

NAME = "table1"
TITLE = "Table 1: negative-mining strategies (CMA training, AUC on PR+RW validation negatives)"
COLUMNS = ["negatives", "PS", "PR", "RW", "paper_val_unseen", "ours_val_seen", "ours_val_seen_sd",
           "ours_val_unseen", "ours_val_unseen_sd", "unseen_auc_vs_ps", "unseen_within_instruction",
           "final_loss_cma", "loss_floor_cma", "n_seeds", "run_key", "wall_s"]


def row_name(negatives: Sequence[str]) -> str:
    return "+".join(n.upper() for n in negatives)


def claim_pairs() -> dict[str, list[tuple[str, str]]]:
    """The orderings Table 1 shows, as (better, worse) row-name pairs."""
    singles = [row_name(r) for r in TABLE1_ROWS if len(r) == 1]
    pairs = [r for r in TABLE1_ROWS if len(r) == 2]
    everything = row_name(TABLE1_ROWS[-1])
    return {
        "each pair beats both of its singles":
            [(row_name(p), row_name((s,))) for p in pairs for s in p],
        "all three beat every single": [(everything, s) for s in singles],
        # The paper itself does not hold this one (PS+PR 72.1 > all 72.0); shown so that a
        # reader sees the combined set is not strictly best there either.
        "all three beat every pair": [(everything, row_name(p)) for p in pairs],
    }


def table1_checks(ours: dict[str, dict[str, float]]) -> list:
    """Ordering checks for our {split: {row name: AUC %}} against the paper's column. The
    paper only reports validation unseen, so its verdict is the same for both splits."""
    paper = {row_name(r): TABLE1_VAL_UNSEEN_AUC[frozenset(r)] for r in TABLE1_ROWS}
    return [check_ordering(claim, split, pairs, paper, ours[split])
            for claim, pairs in claim_pairs().items()
            for split in ("val_seen", "val_unseen")]


def build_rows(records: dict[tuple[str, ...], list[Any]]) -> tuple[list[dict], dict]:
    """Rows (means and spreads over each row's seeds) and {split: {row: mean AUC %}}."""
    per_seed = per_seed_auc(records, row_name)
    rows: list = []
    ours: dict[str, dict[str, float]] = {"val_seen": {}, "val_unseen": {}}
    for negatives in TABLE1_ROWS:
        runs, name = records[negatives], row_name(negatives)
        row: dict[str, Any] = {"negatives": name, "PS": "ps" in negatives, "PR": "pr" in negatives,
                               "RW": "rw" in negatives,
                               "paper_val_unseen": TABLE1_VAL_UNSEEN_AUC[frozenset(negatives)]}
        add_seed_columns(row, name, per_seed, ours)
        row["unseen_auc_vs_ps"] = 100 * mean_and_spread([r.diagnostic("val_unseen", "auc_by_kind", "ps")
                                                         for r in runs])[0]
        row["unseen_within_instruction"] = 100 * mean_and_spread(
            [r.diagnostic("val_unseen", "within_instruction_auc") for r in runs])[0]
        for key in ("final_loss_cma", "loss_floor_cma"):
            row[key] = mean_and_spread([r.diagnostic("training", key) for r in runs])[0]
        row.update(n_seeds=len(runs), run_key=" ".join(r.key for r in runs),
                   wall_s=sum(r.wall_s for r in runs))
        rows.append(row)
    return rows, ours


def row_requests(options: TableOptions, cache: RunCache) -> dict[tuple[str, ...], list[tuple[Any, str]]]:
    """{negatives: [(config, label) per seed]}: the CMA run of every row."""
    return {negatives: [(cache.row_config(dataclasses.replace(options, seed=seed), ("cma",), negatives),
                         f"cma/{row_name(negatives)}/seed{seed}") for seed in options.all_seeds()]
            for negatives in TABLE1_ROWS}


def independent_runs(options: TableOptions, cache: RunCache) -> list[tuple[Any, str]]:
    """The runs this table needs that depend on no other run (see altr.reproduce)."""
    return row_items(row_requests(options, cache))


def run(options: TableOptions, cache: RunCache) -> TableResult:
    start = time.perf_counter()
    seeds = options.all_seeds()
    records = cache.runs_per_row(row_requests(options, cache))
    rows, ours = build_rows(records)
    per_seed = per_seed_auc(records, row_name)
    verdicts = [f"\"{claim}\" holds on val unseen in {seed_verdicts(pairs, [v['val_unseen'] for v in per_seed])}"
                for claim, pairs in claim_pairs().items()]
    ps_pr = [("PS+PR", "PS"), ("PS+PR", "PR")]
    verdicts.append("\"PS+PR beats PS and PR alone\" holds on val unseen in "
                    + seed_verdicts(ps_pr, [v["val_unseen"] for v in per_seed]))
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows, checks=table1_checks(ours),
        notes=["AUC in %, validation negatives PR and RW only; the paper's column is "
               "validation unseen (its all-negatives row equals Table 3's CMA val unseen).",
               f"ours: mean over seeds {list(seeds)} (sd: sample standard deviation); orderings "
               "are judged on the means. " + "; ".join(verdicts) + ".",
               "unseen_auc_vs_ps: positives against PS negatives; unseen_within_instruction: "
               "each positive among its own PR/RW negatives; final_loss_cma against "
               "loss_floor_cma, the loss of the best constant predictor (a run at its floor "
               "learned nothing). See altr.pretrain.diagnostics.",
               f"scale={options.scale}, seeds={list(seeds)}, data={data_dir_label(options.data_dir)}"],
        runs=[run_entry(r) for rs in records.values() for r in rs],
        wall_s=time.perf_counter() - start)
    return write_table(result, options)


def main(argv: Sequence[str] | None = None) -> TableResult:
    return table_main(argv, NAME, "paper_tables.table1_negative_mining", TITLE, run)


if __name__ == "__main__":
    main()
