"""Table 4: the published R2R leaderboard (test split, single run, no beam search) beside our
ALTR agent (RCM warm-started from CMA+NVS, trained on R2R train plus the augmented data, and
on R2R train alone) and our RCM without pre-training on val unseen, and our test-split
submission file.

    python -m paper_tables.table4_leaderboard [--data-dir DIR] [--scale default]

Our agents are scored on val unseen only: the test split has no goals, so no test score is
computed here. The submission file (official results format) is what the leaderboard takes.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Sequence
from typing import Any

from paper_tables.agent_runs import (
    METRICS,
    AgentRow,
    agent_row_runs,
    agent_scale,
    baseline_and_altr_rows,
    pretraining_request,
    pretraining_run,
    scale_note,
)
from paper_tables.augmented_data import AugmentedSet, augmented_set, speaker_request, training_file
from paper_tables.cli import table_main
from paper_tables.common import (
    TableOptions,
    TableResult,
    check_ordering,
    write_table,
)
from paper_tables.paper_numbers import TABLE4_TEST, TABLE5_TASK_ABLATION
from paper_tables.run_cache import RunCache, RunRecord, run_entry

NAME = "table4"
TITLE = "Table 4: the R2R leaderboard (paper, test) beside our agents (val unseen)"
COLUMNS = ["agent", "source", "split", *METRICS]
SUBMISSION_NAME = "altr_test_submission.json"
RANDOM_SEED = 0
# Our floor, named for what it does (the leaderboard's "Random" is a different agent).
RANDOM_WALK = "Random walk (ours)"
ALTR_ROW = "ALTR, R2R train + augmented (ours)"


def random_agent_row(options: TableOptions) -> dict[str, Any]:
    """Our seeded random agent on val unseen, through the same environment (and step limit)
    and evaluator as the trained agents."""
    from altr.agents.config import AgentConfig
    from altr.agents.env import PanoramicEnv
    from altr.agents.random_agent import random_trajectories
    from altr.data import DataDir, FeatureTable
    from altr.eval import evaluate

    data = DataDir(options.data_dir)
    instructions = data.instructions("val_unseen")
    table = FeatureTable(data.features("objects"), data.world, sorted(data.scans("val_unseen")), 1024)
    env = PanoramicEnv(data.world, table, max_steps=AgentConfig.preset(agent_scale(options)).max_steps)
    trajectories = random_trajectories(env, instructions, seed=RANDOM_SEED)
    metrics = evaluate(data.world, instructions, [t["trajectory"] for t in trajectories])
    return {"agent": RANDOM_WALK, "source": "ours", "split": "val_unseen", **{m: metrics[m] for m in METRICS}}


def write_submission(record: RunRecord, options: TableOptions) -> Any:
    """Greedy decoding of the test split by the ALTR run, in the official results format."""
    from altr.agents.evaluate import evaluate_split

    path = options.out / SUBMISSION_NAME
    evaluate_split(record.run_dir, "test", options.data_dir, path, device=options.device)
    return path


def human_repeats(options: TableOptions, aug: AugmentedSet) -> int:
    """How many times R2R train enters ALTR's epoch beside the augmented pairs: as many whole
    copies as the augmented set holds, so that about half of every batch is human-written (one
    copy beside the real scale's 160 k pairs would be 8%)."""
    from altr.data import DataDir

    return max(1, len(aug.records) // len(DataDir(options.data_dir).instructions("train")))


def leaderboard_runs(options: TableOptions, cache: RunCache) -> tuple[TableOptions, dict[str, RunRecord]]:
    """RCM without pre-training, ALTR on R2R train and ALTR as the paper trains it (RCM
    warm-started from CMA+NVS, on R2R train plus the augmented set, ours or --augmented), one
    run each at the first agent seed, asked of the cache together so that `--jobs` processes
    train them side by side; and the options they were made with."""
    source = pretraining_run(options, cache, "CMA+NVS")
    aug = augmented_set(options, cache)
    single = dataclasses.replace(options, seeds=())
    rows = {**baseline_and_altr_rows(source),
            "altr_aug": AgentRow("rcm", "both", source, "rcm/warm-CMA+NVS/train+aug",
                                 {"train_data": ("train", str(training_file(cache, aug))),
                                  "train_data_repeats": (human_repeats(options, aug), 1)})}
    return single, {name: runs[0] for name, runs in agent_row_runs(single, cache, rows).items()}


def independent_runs(options: TableOptions, cache: RunCache) -> list[tuple[Any, str]]:
    """The runs this table needs that depend on no other run (see altr.reproduce)."""
    return [speaker_request(options), pretraining_request(options, cache, "CMA+NVS")]


def run(options: TableOptions, cache: RunCache) -> TableResult:
    start = time.perf_counter()
    first, runs = leaderboard_runs(options, cache)
    baseline, altr, altr_aug = runs["baseline"], runs["altr"], runs["altr_aug"]
    rows: list[dict[str, Any]] = [{"agent": name, "source": "paper", "split": "test", **values}
                                  for name, values in TABLE4_TEST.items()]
    rows.append(random_agent_row(options))
    for name, record in (("RCM, no pre-training (ours)", baseline), ("ALTR, R2R train only (ours)", altr),
                         (ALTR_ROW, altr_aug)):
        rows.append({"agent": name, "source": "ours", "split": "val_unseen",
                     **{m: record.metric("val_unseen", m) for m in METRICS}})
    submission = write_submission(altr_aug, options)
    paper = {"ALTR": TABLE5_TASK_ABLATION[("rcm", True, True)]["val_unseen"]["SPL"],
             "RCM": TABLE5_TASK_ABLATION[("rcm", False, False)]["val_unseen"]["SPL"]}
    ours = {"ALTR": altr_aug.metric("val_unseen", "SPL"), "RCM": baseline.metric("val_unseen", "SPL")}
    spl = {name: r.metric("val_unseen", "SPL") for name, r in (("train", altr), ("train+aug", altr_aug))}
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows,
        checks=[check_ordering("ALTR (train + augmented) beats RCM without pre-training (SPL; paper: Table 5's "
                               "val-unseen rows)", "val_unseen", (("ALTR", "RCM"),), paper, ours)],
        notes=["Paper rows: the R2R test leaderboard as printed in the paper. Our rows: val unseen, "
               "one run each (seed --seed); the test split has no goals, so we give no test score.",
               f"Our test submission (greedy, one trajectory per instruction): `{submission.name}` "
               "beside this table; submit it to the R2R leaderboard for a test score.",
               f"'{RANDOM_WALK}' takes STOP or one of the candidates uniformly at random at every step, so it "
               "often stops at once: it is not the official Random agent (a random heading, then five steps "
               "forward), which scores SR 15.6 / SPL 14.4 on the real val unseen (REFERENCE.md).",
               f"'{ALTR_ROW}' is the paper's ALTR: RCM warm-started from CMA+NVS, trained on R2R train plus "
               f"the augmented set of Table 2, R2R train {altr_aug.config['train_data_repeats'][0]} times in each epoch so that about "
               "half of every batch is human-written (the submission is its). The augmented data moves ALTR's val-unseen "
               f"SPL from {spl['train']:.1f} (train only) to {spl['train+aug']:.1f}. Our RCM baseline is trained "
               "on R2R train only.",
               scale_note(first)],
        runs=[run_entry(r) for r in (baseline, altr, altr_aug)], wall_s=time.perf_counter() - start)
    result = write_table(result, options)
    result.files["submission"] = submission
    return result


def main(argv: Sequence[str] | None = None) -> TableResult:
    return table_main(argv, NAME, "paper_tables.table4_leaderboard", TITLE, run)


if __name__ == "__main__":
    main()
