"""Table 5: Speaker-Follower and RCM agents warm-started (both encoders) from pre-training on
nothing, CMA, NVS or CMA+NVS; val seen / unseen PL, NE, SR, SPL.

    python -m paper_tables.table5_agent_pretraining [--data-dir DIR] [--scale default] [--seeds 0,1]
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from paper_tables.agent_runs import (
    AGENT_NAMES,
    PAPER_AGENT_KEYS,
    PRETRAININGS,
    AgentRow,
    agent_row_runs,
    markdown_view,
    metric_cells,
    metric_columns,
    per_seed_metric,
    pretraining_run,
    scale_note,
    warm_start_requests,
)
from paper_tables.cli import table_main
from paper_tables.common import (
    TableOptions,
    TableResult,
    check_ordering,
    seed_verdicts,
    write_table,
)
from paper_tables.paper_numbers import TABLE5_PUBLISHED, TABLE5_TASK_ABLATION
from paper_tables.run_cache import RunCache, RunRecord, run_entry

NAME = "table5"
TITLE = "Table 5: agents warm-started from each pre-training task (val seen / unseen)"
AGENTS = ("sf", "rcm")
SOURCES = ("none", "CMA", "NVS", "CMA+NVS")
KEY_COLUMNS = ["agent", "pre-training"]
COLUMNS = ["agent", "pre-training", *metric_columns(), "n_seeds", "run_keys", "wall_s"]


def paper_row(agent: str, source: str) -> dict:
    return TABLE5_TASK_ABLATION[(PAPER_AGENT_KEYS[agent], "CMA" in source.split("+"), "NVS" in source.split("+"))]


def claim_pairs(agent: str) -> dict[str, tuple[tuple[str, str], ...]]:
    """The paper's two claims per agent, as (better, worse) pairs of row names."""
    return {f"{AGENT_NAMES[agent]}: CMA+NVS warm start beats no pre-training (SPL)": ((f"{agent}/CMA+NVS", f"{agent}/none"),),
            f"{AGENT_NAMES[agent]}: NVS alone does not help (no pre-training beats NVS, SPL; judged strictly)": ((f"{agent}/none", f"{agent}/NVS"),)}


def table5_checks(ours: dict[str, float]) -> list:
    """Judged on val-unseen SPL (means over seeds)."""
    checks = []
    for agent in AGENTS:
        paper = {f"{agent}/{s}": paper_row(agent, s)["val_unseen"]["SPL"] for s in SOURCES}
        for claim, pairs in claim_pairs(agent).items():
            checks.append(check_ordering(claim, "val_unseen", pairs, paper, ours))
    return checks


def train_rows(options: TableOptions, cache: RunCache) -> dict[str, list[RunRecord]]:
    """{"<agent>/<source>": [agent run per seed]} (the pre-training runs first, in the cache)."""
    pretrained = {name: pretraining_run(options, cache, name) for name in PRETRAININGS}
    return agent_row_runs(options, cache, {
        f"{agent}/{source}": AgentRow(agent, "none" if source == "none" else "both", pretrained.get(source),
                                      f"{agent}/warm-{source}")
        for agent in AGENTS for source in SOURCES})


def independent_runs(options: TableOptions, cache: RunCache) -> list[tuple[Any, str]]:
    """The runs this table needs that depend on no other run (see altr.reproduce)."""
    return warm_start_requests(options, cache)


def published_note() -> str:
    """The paper's reference rows: the agents as their own papers report them."""
    def cells(split: dict) -> str:
        return ", ".join(f"{k} {v}" for k, v in split.items() if v is not None)
    names = {"speaker_follower": "Speaker-Follower (Fried et al. 2018)", "rcm": "RCM (Wang et al. 2019)"}
    return "Published reference rows of the paper's Table 5: " + "; ".join(
        f"{names[agent]}: val seen {cells(row['val_seen'])}, val unseen {cells(row['val_unseen'])}"
        for agent, row in TABLE5_PUBLISHED.items()) + "."


def run(options: TableOptions, cache: RunCache) -> TableResult:
    start = time.perf_counter()
    records = train_rows(options, cache)
    rows: list[dict[str, Any]] = []
    for agent in AGENTS:
        for source in SOURCES:
            runs = records[f"{agent}/{source}"]
            rows.append({"agent": AGENT_NAMES[agent], "pre-training": source,
                         **metric_cells(runs, paper_row(agent, source)), "n_seeds": len(runs),
                         "run_keys": " ".join(r.key for r in runs), "wall_s": sum(r.wall_s for r in runs)})
    ours = {name: rows[i]["ours_val_unseen_SPL"] for i, name in enumerate(records)}
    per_seed = per_seed_metric(records, "val_unseen", "SPL")
    verdicts = "; ".join(f"{claim}: {seed_verdicts(pairs, per_seed)}"
                         for agent in AGENTS for claim, pairs in claim_pairs(agent).items())
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows, checks=table5_checks(ours),
        notes=["Warm start loads both encoders (language and visual) from the pre-training run of "
               "that row (all three negative kinds, the run of Table 3); 'none' trains them from scratch.",
               f"Claims judged on the mean val-unseen SPL; per seed: {verdicts}.",
               published_note(),
               scale_note(options)],
        runs=[run_entry(r) for rs in records.values() for r in rs], wall_s=time.perf_counter() - start,
        **markdown_view(rows, KEY_COLUMNS))
    return write_table(result, options)


def main(argv: Sequence[str] | None = None) -> TableResult:
    return table_main(argv, NAME, "paper_tables.table5_agent_pretraining", TITLE, run)


if __name__ == "__main__":
    main()
