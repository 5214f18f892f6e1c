"""Table 1: CMA pre-training on the 7 combinations of PS / PR / RW training negatives, AUC on
validation pairs whose negatives are PR and RW only.

    python -m paper_tables.table1_negative_mining [--data-dir DIR] [--scale default] ...

The paper prints one AUC column (validation unseen); we report validation seen and unseen.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from paper_tables.common import (
    TableOptions,
    TableResult,
    as_percent,
    check_ordering,
    parse_table_options,
    write_table,
)
from paper_tables.paper_numbers import TABLE1_ROWS, TABLE1_VAL_UNSEEN_AUC
from paper_tables.run_cache import RunCache, run_entry

NAME = "table1"
TITLE = "Table 1: negative-mining strategies (CMA training, AUC on PR+RW validation negatives)"
COLUMNS = ["negatives", "PS", "PR", "RW", "paper_val_unseen", "ours_val_seen",
           "ours_val_unseen", "run_key", "wall_s"]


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


def build_rows(records: dict[tuple[str, ...], Any]) -> tuple[list[dict], dict]:
    rows, ours = [], {"val_seen": {}, "val_unseen": {}}
    for negatives in TABLE1_ROWS:
        record = records[negatives]
        name = row_name(negatives)
        seen = as_percent(record.val_auc["val_seen"], f"{name} val_seen")
        unseen = as_percent(record.val_auc["val_unseen"], f"{name} val_unseen")
        ours["val_seen"][name], ours["val_unseen"][name] = seen, unseen
        rows.append({"negatives": name, "PS": "ps" in negatives, "PR": "pr" in negatives,
                     "RW": "rw" in negatives,
                     "paper_val_unseen": TABLE1_VAL_UNSEEN_AUC[frozenset(negatives)],
                     "ours_val_seen": seen, "ours_val_unseen": unseen,
                     "run_key": record.key, "wall_s": record.wall_s})
    return rows, ours


def run(options: TableOptions, cache: RunCache) -> TableResult:
    start = time.perf_counter()
    records = {negatives: cache.pretrain(options, ("cma",), negatives,
                                         label=f"cma/{row_name(negatives)}")
               for negatives in TABLE1_ROWS}
    rows, ours = build_rows(records)
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows, checks=table1_checks(ours),
        notes=["AUC in %, validation negatives PR and RW only; the paper's column is "
               "validation unseen (its all-negatives row equals Table 3's CMA val unseen).",
               f"scale={options.scale}, seed={options.seed}, data={options.data_dir}"],
        runs=[run_entry(r) for r in records.values()],
        wall_s=time.perf_counter() - start)
    return write_table(result, options)


def main(argv: Sequence[str] | None = None) -> TableResult:
    options = parse_table_options(argv, NAME, "paper_tables.table1_negative_mining", TITLE)
    result = run(options, RunCache(options.cache_dir, fresh=options.fresh))
    print(result.markdown())
    print(f"wrote {result.files['csv']}, {result.files['markdown']}")
    return result


if __name__ == "__main__":
    main()
