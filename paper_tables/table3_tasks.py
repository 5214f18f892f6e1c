"""Table 3: AUC (validation PR + RW negatives) after pre-training on CMA, NVS and CMA+NVS,
all three negative kinds in training.

    python -m paper_tables.table3_tasks [--data-dir DIR] [--scale default] ...
"""

from __future__ import annotations

import inspect
import time
from collections.abc import Sequence
from typing import Any

from paper_tables.common import (
    TableOptions,
    TableResult,
    as_percent,
    chain,
    check_ordering,
    parse_table_options,
    write_table,
)
from paper_tables.paper_numbers import TABLE3_AUC
from paper_tables.run_cache import RunCache, run_entry

NAME = "table3"
TITLE = "Table 3: pre-training tasks (AUC on PR+RW validation negatives)"
COLUMNS = ["training", "paper_val_seen", "ours_val_seen", "paper_val_unseen",
           "ours_val_unseen", "score", "run_key", "wall_s"]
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


def build_rows(records: dict[tuple[str, ...], Any]) -> tuple[list[dict], dict]:
    rows, ours = [], {"val_seen": {}, "val_unseen": {}}
    for tasks in ROWS:
        record, name = records[tasks], row_name(tasks)
        seen = as_percent(record.val_auc["val_seen"], f"{name} val_seen")
        unseen = as_percent(record.val_auc["val_unseen"], f"{name} val_unseen")
        ours["val_seen"][name], ours["val_unseen"][name] = seen, unseen
        rows.append({"training": name, "paper_val_seen": TABLE3_AUC[tasks]["val_seen"],
                     "ours_val_seen": seen, "paper_val_unseen": TABLE3_AUC[tasks]["val_unseen"],
                     "ours_val_unseen": unseen, "score": record.summary.get("score_kind"),
                     "run_key": record.key,
                     "wall_s": record.wall_s})
    return rows, ours


def run(options: TableOptions, cache: RunCache) -> TableResult:
    start = time.perf_counter()
    records = {tasks: cache.pretrain(options, tasks, ALL_NEGATIVES,
                                     label=f"{row_name(tasks).lower()}/PS+PR+RW")
               for tasks in ROWS}
    rows, ours = build_rows(records)
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows, checks=table3_checks(ours),
        notes=["AUC in %; training negatives PS+PR+RW, validation negatives PR and RW only. "
               "The CMA row is the same run as Table 1's all-negatives row.",
               nvs_scoring_note(),
               f"scale={options.scale}, seed={options.seed}, data={options.data_dir}"],
        runs=[run_entry(r) for r in records.values()],
        wall_s=time.perf_counter() - start)
    return write_table(result, options)


def main(argv: Sequence[str] | None = None) -> TableResult:
    options = parse_table_options(argv, NAME, "paper_tables.table3_tasks", TITLE)
    result = run(options, RunCache(options.cache_dir, fresh=options.fresh))
    print(result.markdown())
    print(f"wrote {result.files['csv']}, {result.files['markdown']}")
    return result


if __name__ == "__main__":
    main()
