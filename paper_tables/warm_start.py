"""ALTR's headline comparison on its own: RCM without pre-training against RCM with both
encoders warm-started from CMA+NVS, once per seed (Table 6's "neither" and "both" rows, the
same cached runs). Not a paper table: it is the part of Tables 5 and 6 that a real-data run
can afford over several seeds, and it is what `--tables ws` asks for.

    python -m paper_tables.warm_start [--data-dir DIR] [--scale default] [--seeds 0,1]
"""

from __future__ import annotations

import time
from collections.abc import Sequence

from paper_tables.agent_runs import markdown_view, per_seed_metric, scale_note
from paper_tables.cli import table_main
from paper_tables.common import (
    TableOptions,
    TableResult,
    check_ordering,
    seed_verdicts,
    write_table,
)
from paper_tables.paper_numbers import TABLE6_ENCODER_ABLATION
from paper_tables.run_cache import RunCache, run_entry
from paper_tables.table6_encoders import COLUMNS, KEY_COLUMNS, metric_rows, row_records

NAME = "warm_start"
TITLE = "RCM without pre-training vs warm-started from CMA+NVS (ALTR), per seed"
ROW_NAMES = ("neither", "both")
CLAIM = "CMA+NVS warm start beats no pre-training (SPL)"


def run(options: TableOptions, cache: RunCache) -> TableResult:
    start = time.perf_counter()
    records = row_records(options, cache, ROW_NAMES)
    rows = metric_rows(records)
    ours = {row["encoders warm-started"]: row["ours_val_unseen_SPL"] for row in rows}
    paper = {"neither": TABLE6_ENCODER_ABLATION[(False, False)]["val_unseen"]["SPL"],
             "both": TABLE6_ENCODER_ABLATION[(True, True)]["val_unseen"]["SPL"]}
    per_seed = per_seed_metric(records, "val_unseen", "SPL")
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows,
        checks=[check_ordering(CLAIM, "val_unseen", (("both", "neither"),), paper, ours)],
        notes=["'neither' and 'both' are Table 6's rows (and Table 5's RCM none / CMA+NVS rows); the warm-started "
               "encoders train at AgentConfig.lr_pretrained, the rest at lr.",
               f"Judged on the mean val-unseen SPL; per seed it holds in "
               f"{seed_verdicts((('both', 'neither'),), per_seed)}.",
               scale_note(options)],
        runs=[run_entry(r) for rs in records.values() for r in rs], wall_s=time.perf_counter() - start,
        **markdown_view(rows, KEY_COLUMNS))
    return write_table(result, options)


def main(argv: Sequence[str] | None = None) -> TableResult:
    return table_main(argv, NAME, "paper_tables.warm_start", TITLE, run)


if __name__ == "__main__":
    main()
