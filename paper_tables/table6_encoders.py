"""Table 6: the RCM agent with neither, the visual only, the language only or both encoders
warm-started from the CMA+NVS pre-training run; val seen / unseen PL, NE, SR, SPL.

    python -m paper_tables.table6_encoders [--data-dir DIR] [--scale default] [--seeds 0,1]
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from paper_tables.agent_runs import (
    AgentRow,
    agent_row_runs,
    full_rate_warm_start,
    markdown_view,
    metric_cells,
    metric_columns,
    per_seed_metric,
    pretraining_request,
    pretraining_run,
    scale_note,
)
from paper_tables.cli import table_main
from paper_tables.common import (
    TableOptions,
    TableResult,
    check_ordering,
    seed_verdicts,
    write_table,
)
from paper_tables.paper_numbers import TABLE6_ENCODER_ABLATION
from paper_tables.run_cache import RunCache, RunRecord, run_entry

NAME = "table6"
TITLE = "Table 6: RCM with the visual and / or language encoder warm-started from CMA+NVS"
# (row name, AgentConfig.warm_start, paper key (image, language))
ROWS = (("neither", "none", (False, False)), ("visual only", "visual", (True, False)),
        ("language only", "language", (False, True)), ("both", "both", (True, True)))
# Ours, not the paper's: both encoders warm-started but trained at the new layers' rate.
FULL_RATE = "both, encoders at lr"
# Table 5's rows (and Table 4's) first, so an interrupted run has the headline comparison.
TRAINING_ORDER = ("neither", "both", FULL_RATE, "visual only", "language only")
KEY_COLUMNS = ["encoders warm-started"]
COLUMNS = ["encoders warm-started", *metric_columns(), "n_seeds", "run_keys", "wall_s"]
CLAIM = "both encoders beat either alone (SPL)"
CLAIM_PAIRS = (("both", "visual only"), ("both", "language only"))


def table6_checks(ours: dict[str, float]) -> list:
    paper = {name: TABLE6_ENCODER_ABLATION[key]["val_unseen"]["SPL"] for name, _, key in ROWS}
    return [check_ordering(CLAIM, "val_unseen", CLAIM_PAIRS, paper, ours),
            check_ordering("both beat neither (SPL)", "val_unseen", (("both", "neither"),), paper, ours)]


def row_records(options: TableOptions, cache: RunCache, names: Sequence[str]) -> dict[str, list[RunRecord]]:
    """The agent runs (one per seed) of the named rows, trained in TRAINING_ORDER and
    returned in the order of `names`."""
    source = pretraining_run(options, cache, "CMA+NVS")
    warm_of = {name: warm for name, warm, _ in ROWS}
    rows: dict[str, AgentRow] = {}
    for name in sorted(names, key=TRAINING_ORDER.index):
        if name == FULL_RATE:
            rows[name] = AgentRow("rcm", "both", source, "rcm/warm-CMA+NVS-full-rate", full_rate_warm_start(options))
            continue
        warm = warm_of[name]
        label = "rcm/warm-none" if warm == "none" else f"rcm/warm-CMA+NVS{'' if warm == 'both' else '-' + warm}"
        rows[name] = AgentRow("rcm", warm, None if warm == "none" else source, label)
    records = agent_row_runs(options, cache, rows)
    return {name: records[name] for name in names}


def metric_rows(records: dict[str, list[RunRecord]]) -> list[dict[str, Any]]:
    """One row of `metric_cells` per named row, with the paper's numbers where it has the row."""
    paper_key = {name: key for name, _, key in ROWS}
    return [{"encoders warm-started": name,
             **metric_cells(runs, TABLE6_ENCODER_ABLATION[paper_key[name]] if name in paper_key else None),
             "n_seeds": len(runs), "run_keys": " ".join(r.key for r in runs),
             "wall_s": sum(r.wall_s for r in runs)} for name, runs in records.items()]


def independent_runs(options: TableOptions, cache: RunCache) -> list[tuple[Any, str]]:
    """The runs this table needs that depend on no other run (see altr.reproduce)."""
    return [pretraining_request(options, cache, "CMA+NVS")]


def run(options: TableOptions, cache: RunCache) -> TableResult:
    start = time.perf_counter()
    records = row_records(options, cache, [*(r[0] for r in ROWS), FULL_RATE])
    rows = metric_rows(records)
    ours = {row["encoders warm-started"]: row["ours_val_unseen_SPL"] for row in rows}
    per_seed = per_seed_metric(records, "val_unseen", "SPL")
    full_rate_verdict = seed_verdicts(((FULL_RATE, "neither"),), per_seed)
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows, checks=table6_checks(ours),
        notes=["Warm-started encoders come from the CMA+NVS pre-training run (Table 3's) and train at "
               "AgentConfig.lr_pretrained; the rest at lr. 'neither' and 'both' are the RCM rows of Table 5.",
               f"Claims judged on the mean val-unseen SPL; per seed: {CLAIM}: "
               f"{seed_verdicts(CLAIM_PAIRS, per_seed)}; both beat neither: "
               f"{seed_verdicts((('both', 'neither'),), per_seed)}.",
               f"'{FULL_RATE}' is our control, not a paper row: both encoders warm-started and trained at "
               f"the new layers' rate lr instead of lr_pretrained; it beats 'neither' in {full_rate_verdict}.",
               scale_note(options)],
        runs=[run_entry(r) for rs in records.values() for r in rs], wall_s=time.perf_counter() - start,
        **markdown_view(rows, KEY_COLUMNS))
    return write_table(result, options)


def main(argv: Sequence[str] | None = None) -> TableResult:
    return table_main(argv, NAME, "paper_tables.table6_encoders", TITLE, run)


if __name__ == "__main__":
    main()
