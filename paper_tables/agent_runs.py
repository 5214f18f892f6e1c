"""What the agent tables (4, 5, 6 and Figure 4) share: the pre-training runs an agent warm
starts from, the agent runs themselves (through the run cache), and their metric rows.

Seeds: the pre-training runs are trained once, at `--seed` (the paper warm starts from one
CMA+NVS model); `--seeds` repeats the *agent* runs, which is where the claims of Tables 5
and 6 are judged (so `--seed 0 --seeds 1` trains agent seed 1 on pre-training seed 0). Scales: each pre-training scale has an agent scale
(AGENT_SCALE); warm start is always from the pre-training run of the same table options,
so Table 5's CMA+NVS rows and Table 6's reuse Table 3's CMA+NVS run.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from typing import Any

from paper_tables.common import SPLITS, TableOptions, mean_and_spread
from paper_tables.run_cache import RunCache, RunRecord

ALL_NEGATIVES = ("ps", "pr", "rw")
# Pre-training tasks of each warm-start source, named as the paper's Table 5 rows.
PRETRAININGS: dict[str, tuple[str, ...]] = {"CMA": ("cma",), "NVS": ("nvs",), "CMA+NVS": ("cma", "nvs")}
AGENT_NAMES = {"sf": "Speaker-Follower", "rcm": "RCM"}
PAPER_AGENT_KEYS = {"sf": "speaker_follower", "rcm": "rcm"}
METRICS = ("PL", "NE", "SR", "SPL")
# altr.pretrain scale -> altr.agents scale of the agents trained on its encoders.
AGENT_SCALE = {"smoke": "smoke", "default": "default", "real_quick": "real_quick", "real": "real",
               "paper": "paper"}


def agent_scale(options: TableOptions) -> str:
    if options.scale not in AGENT_SCALE:
        raise ValueError(f"no agent scale for pre-training scale {options.scale!r} (known: {sorted(AGENT_SCALE)})")
    return AGENT_SCALE[options.scale]


def pretraining_run(options: TableOptions, cache: RunCache, name: str) -> RunRecord:
    """The pre-training run of one warm-start source ("CMA", "NVS" or "CMA+NVS"), all three
    negative kinds, at `options.seed`: the same run as Table 3's row of that name."""
    return cache.run(*pretraining_request(options, cache, name))


def pretraining_request(options: TableOptions, cache: RunCache, name: str) -> tuple[Any, str]:
    """(config, label) of `pretraining_run`, for asking the cache for several runs at once."""
    tasks = PRETRAININGS[name]
    return (cache.row_config(dataclasses.replace(options, seeds=()), tasks, ALL_NEGATIVES),
            f"{'+'.join(tasks)}/PS+PR+RW/seed{options.seed}")


def warm_start_requests(options: TableOptions, cache: RunCache) -> list[tuple[Any, str]]:
    """The pre-training runs that the agent tables warm-start from (`independent_runs` of a
    table, see altr.reproduce)."""
    return [pretraining_request(options, cache, name) for name in PRETRAININGS]


def agent_config(options: TableOptions, agent: str, warm_start: str, pretrained: RunRecord | None, seed: int,
                 **overrides: Any):
    """The AgentConfig of one table cell (`overrides`: other fields, e.g. an ablation's)."""
    from altr.agents.config import AgentConfig

    if (warm_start == "none") != (pretrained is None):
        raise ValueError("agent_config: a pre-training run is needed exactly when warm starting")
    return AgentConfig.preset(agent_scale(options), agent=agent, warm_start=warm_start,
                              pretrained=str(pretrained.run_dir) if pretrained else "",
                              data_dir=str(options.data_dir), out_dir=str(options.cache_dir / "pending"),
                              seed=seed, device=options.device, **{**options.feature_overrides(), **overrides})


@dataclasses.dataclass(frozen=True)
class AgentRow:
    """The runs of one table row: an `agent_config` per seed of the table options."""

    agent: str
    warm_start: str
    pretrained: RunRecord | None
    label: str
    overrides: Mapping[str, Any] = dataclasses.field(default_factory=dict)


def agent_row_runs(options: TableOptions, cache: RunCache, rows: Mapping[str, AgentRow]) -> dict[str, list[RunRecord]]:
    """{row name: [agent run per seed]}, the runs of all rows asked of the cache at once, so
    that processes sharing the cache (`altr.reproduce --jobs`) split them."""
    return cache.runs_per_row({name: [(agent_config(options, row.agent, row.warm_start, row.pretrained, seed,
                                                    **row.overrides), f"{row.label}/seed{seed}")
                                      for seed in options.all_seeds()]
                               for name, row in rows.items()})


def agent_runs(options: TableOptions, cache: RunCache, agent: str, warm_start: str,
               pretrained: RunRecord | None, label: str, **overrides: Any) -> list[RunRecord]:
    """One agent run per seed of the table options, through the cache."""
    return agent_row_runs(options, cache, {label: AgentRow(agent, warm_start, pretrained, label, overrides)})[label]


def full_rate_warm_start(options: TableOptions) -> dict[str, Any]:
    """Overrides that train warm-started encoders at the new layers' rate (`lr`), not at
    `lr_pretrained`: our control, not a paper row, separating the initialisation from the
    lower rate the paper gives pre-trained weights."""
    from altr.agents.config import AgentConfig

    return {"lr_pretrained": AgentConfig.preset(agent_scale(options)).lr}


def metric_columns(splits: Sequence[str] = SPLITS) -> list[str]:
    """paper_<split>_<metric>, ours_<split>_<metric> (mean over seeds), plus the SPL sd."""
    columns = []
    for split in splits:
        for metric in METRICS:
            columns += [f"paper_{split}_{metric}", f"ours_{split}_{metric}"]
        columns += [f"ours_{split}_SPL_sd", f"ours_{split}_swapped_SR"]
    return columns


def metric_cells(runs: Sequence[RunRecord], paper: Mapping[str, Mapping[str, float]] | None,
                 splits: Sequence[str] = SPLITS) -> dict[str, Any]:
    """The metric cells of one row: the paper's (None where it has none) beside our mean
    over the row's runs, and the sample sd of SPL."""
    cells: dict[str, Any] = {}
    for split in splits:
        for metric in METRICS:
            cells[f"paper_{split}_{metric}"] = paper[split][metric] if paper else None
            cells[f"ours_{split}_{metric}"] = mean_and_spread([r.metric(split, metric) for r in runs])[0]
        cells[f"ours_{split}_SPL_sd"] = mean_and_spread([r.metric(split, "SPL") for r in runs])[1]
        # the control: each instruction swapped for one of another path of the same house (nan
        # for a run evaluated before the control existed)
        cells[f"ours_{split}_swapped_SR"] = mean_and_spread([r.metric(split, "swapped_SR") for r in runs])[0]
    return cells


def per_seed_metric(rows: Mapping[str, Sequence[RunRecord]], split: str, metric: str) -> list[dict[str, float]]:
    """[{row name: metric} for each seed] for `seed_verdicts`."""
    n = len(next(iter(rows.values())))
    return [{name: runs[i].metric(split, metric) for name, runs in rows.items()} for i in range(n)]


def scale_note(options: TableOptions) -> str:
    from altr.data.locate import data_dir_label

    return (f"pre-training scale {options.scale} (seed {options.seed}), agent scale "
            f"{agent_scale(options)}, agent seeds {list(options.all_seeds())}, data={data_dir_label(options.data_dir)}; "
            "greedy decoding, one trajectory per instruction, SR/SPL in %, PL/NE in metres")


SPLIT_SHORT = {"val_seen": "seen", "val_unseen": "unseen"}


def markdown_metric_columns(splits: Sequence[str] = SPLITS) -> list[str]:
    return [f"{SPLIT_SHORT[split]} {metric}" for split in splits for metric in METRICS] + ["unseen swapped SR"]


def markdown_metric_cells(row: Mapping[str, Any], splits: Sequence[str] = SPLITS) -> dict[str, str]:
    """"ours (paper)" per split and metric, from a row of `metric_cells`; SPL also shows the
    sd over seeds when there are several."""
    cells = {}
    for split in splits:
        for metric in METRICS:
            ours, paper = row[f"ours_{split}_{metric}"], row.get(f"paper_{split}_{metric}")
            text = f"{ours:.1f}"
            if metric == "SPL" and row.get("n_seeds", 1) > 1:
                text += f" ± {row[f'ours_{split}_SPL_sd']:.1f}"
            cells[f"{SPLIT_SHORT[split]} {metric}"] = text + (f" ({paper:.1f})" if paper is not None else "")
    swapped = row.get("ours_val_unseen_swapped_SR")
    cells["unseen swapped SR"] = "-" if swapped is None or math.isnan(swapped) else f"{swapped:.1f}"
    return cells


def markdown_view(rows: Sequence[Mapping[str, Any]], key_columns: Sequence[str]) -> dict[str, Any]:
    """TableResult's markdown_columns / markdown_rows for rows of `metric_cells`."""
    return {"markdown_columns": [*key_columns, *markdown_metric_columns(), "n_seeds"],
            "markdown_rows": [{**{k: row[k] for k in key_columns}, **markdown_metric_cells(row),
                               "n_seeds": row["n_seeds"]} for row in rows]}


def baseline_and_altr(options: TableOptions, cache: RunCache) -> tuple[TableOptions, RunRecord, RunRecord]:
    """RCM without pre-training and ALTR (RCM warm-started from CMA+NVS), one run each at
    the first agent seed (the leaderboard and Figure 4 show single runs), and the options
    they were made with (for the notes)."""
    single = dataclasses.replace(options, seeds=())
    runs = agent_row_runs(single, cache, baseline_and_altr_rows(pretraining_run(options, cache, "CMA+NVS")))
    return single, runs["baseline"][0], runs["altr"][0]


def baseline_and_altr_rows(cma_nvs: RunRecord) -> dict[str, AgentRow]:
    """The rows of `baseline_and_altr`, for a table that asks for more runs beside them."""
    return {"baseline": AgentRow("rcm", "none", None, "rcm/warm-none"),
            "altr": AgentRow("rcm", "both", cma_nvs, "rcm/warm-CMA+NVS")}
