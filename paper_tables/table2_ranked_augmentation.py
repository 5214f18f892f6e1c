"""Table 2: does the CMA model rank augmented data by quality? RCM trained only on the pairs
it scores highest against only those it scores lowest (no human instructions, as the
paper), with the controls that make the ranking mean something: a random subset of the same
size, and the speaker's own length-normalised log-probability as the ranker.

    python -m paper_tables.table2_ranked_augmentation [--data-dir DIR] [--scale default] [--seeds 0,1]

Pipeline (cached stage by stage, paper_tables.augmented_data): the speaker, the augmented set
it writes (or --augmented FILE), the CMA score of every pair under the CMA+NVS pre-training
run (the model ALTR warm-starts from; the paper ranks with its CMA model), the subsets, one RCM
run per subset and seed (no warm start, so only the data differs between rows).

Subset sizes: the paper's 1% and 2% of Fried et al.'s 178 k pairs are 1,780 and 3,560 pairs,
an eighth and a quarter of R2R train's 14,039 instructions. On the real data our set has
160 k pairs (1.1% and 2.2% of it); the generated worlds have smaller train sets and augmented sets, so the
subsets keep the paper's number of pairs scaled by the train-set size rather than its
percentage, and the table says which share of our set that is.

Where the data holds pairs of known quality (the embedded world's R2R_aug.json, whose
corruptions are recorded), the table also reports the Spearman rank correlation of each
ranker with that quality (table2_quality.csv).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

import numpy as np

from paper_tables.agent_runs import (
    AgentRow,
    agent_row_runs,
    markdown_view,
    metric_cells,
    metric_columns,
    per_seed_metric,
    pretraining_request,
    pretraining_run,
    scale_note,
)
from paper_tables.augmented_data import (
    AugmentedSet,
    augmented_set,
    cma_scores,
    file_digest,
    ranked_indices,
    speaker_request,
    speaker_scale,
    speaker_scores,
    subset_file,
)
from paper_tables.cli import table_main
from paper_tables.common import (
    TableOptions,
    TableResult,
    check_ordering,
    markdown_table,
    mean_and_spread,
    seed_verdicts,
    write_csv,
    write_table,
)
from paper_tables.paper_numbers import TABLE2_AGENT_ON_RANKED_AUG
from paper_tables.run_cache import RunCache, RunRecord, run_entry

NAME = "table2"
TITLE = "Table 2: RCM trained only on the top / bottom of the augmented data as ranked by CMA"
PAPER_AUGMENTED_PAIRS = 178_000  # Fried et al.'s augmented set
R2R_TRAIN_INSTRUCTIONS = 14_039
PERCENTS = (1, 2)  # of the paper's augmented set
STRATEGIES = ("top", "bottom", "random", "speaker top")
RANDOM_SUBSET_SEED = 0
# Agent steps on a subset, per speaker scale (None: the agent preset's). A few thousand
# pairs are seen many times over by a full run; the real scale's 2,000 steps are 36 epochs
# of the 1% subset (18 of the 2%) and cost about a third of a full run.
AGENT_STEPS: dict[str, int | None] = {"smoke": None, "default": 250, "real_quick": 600, "real": 2000,
                                      "paper": None}
KEY_COLUMNS = ["size", "strategy", "pairs", "share of our set %"]
COLUMNS = [*KEY_COLUMNS, *metric_columns(), "n_seeds"]
QUALITY_COLUMNS = ["ranker", "spearman_vs_quality", "top_mean_quality", "bottom_mean_quality", "pairs"]


def subset_sizes(n_train_instructions: int, n_augmented: int) -> dict[int, int]:
    """{percent: pairs}: the paper's pair counts, scaled by our train set's size, checked to
    leave the top and bottom subsets disjoint."""
    sizes = {}
    for percent in PERCENTS:
        n = round(percent / 100 * PAPER_AUGMENTED_PAIRS * n_train_instructions / R2R_TRAIN_INSTRUCTIONS)
        if n < 1 or 2 * n > n_augmented:
            raise ValueError(f"Table 2: a {percent}% subset needs {n} pairs for top and for bottom, but the "
                             f"augmented set has {n_augmented}")
        sizes[percent] = n
    return sizes


def subsets(order_cma: np.ndarray, order_speaker: np.ndarray, n: int, n_total: int) -> dict[str, np.ndarray]:
    """Indices of each strategy's subset of n pairs (sorted, so a subset's file depends only on
    which pairs it holds)."""
    rng = np.random.Generator(np.random.PCG64(RANDOM_SUBSET_SEED))
    chosen = {"top": order_cma[:n], "bottom": order_cma[n_total - n:], "random": rng.permutation(n_total)[:n],
              "speaker top": order_speaker[:n]}
    return {name: np.sort(indices) for name, indices in chosen.items()}


def spearman(a: np.ndarray, b: np.ndarray) -> float:
    from scipy.stats import spearmanr

    return float(spearmanr(a, b).statistic)


def quality_rows(options: TableOptions, cache: RunCache, aug: AugmentedSet, model: RunRecord,
                 n: int) -> list[dict[str, Any]]:
    """Each ranker against the recorded quality of the data dir's R2R_aug.json pairs; [] when
    the data has no such split (the real data)."""
    from altr.data import DataDir

    data = DataDir(options.data_dir)
    if "aug" not in data.split_names():
        return []
    known = data.split("aug")
    if any(r.quality is None for r in known):
        return []
    graded = AugmentedSet(data.split_path("aug"), known, file_digest(data.split_path("aug")), aug.speaker,
                          generated=False)
    if len(known) < 2 * n:
        n = len(known) // 2
    quality = np.array([r.quality for r in known])
    speaker = speaker_scores(options, cache, graded)
    rankers = {"CMA score": cma_scores(options, cache, graded, model), "speaker log-prob per word": speaker.per_word,
               "speaker log-prob (total)": speaker.total}
    rows = []
    for name, scores in rankers.items():
        order = ranked_indices(scores)
        rows.append({"ranker": name, "spearman_vs_quality": spearman(scores, quality),
                     "top_mean_quality": float(quality[order[:n]].mean()),
                     "bottom_mean_quality": float(quality[order[-n:]].mean()), "pairs": len(known)})
    return rows


def independent_runs(options: TableOptions, cache: RunCache) -> list[tuple[Any, str]]:
    """The runs this table needs that depend on no other run (see altr.reproduce)."""
    return [speaker_request(options), pretraining_request(options, cache, "CMA+NVS")]


def run(options: TableOptions, cache: RunCache) -> TableResult:
    from altr.data import DataDir

    start = time.perf_counter()
    source = pretraining_run(options, cache, "CMA+NVS")
    aug = augmented_set(options, cache)
    cma = cma_scores(options, cache, aug, source)
    speaker = speaker_scores(options, cache, aug)
    order_cma, order_speaker = ranked_indices(cma), ranked_indices(speaker.per_word)
    n_train = len(DataDir(options.data_dir).instructions("train"))
    sizes = subset_sizes(n_train, len(aug))
    steps = AGENT_STEPS[speaker_scale(options)]
    overrides = {"steps": steps} if steps is not None else {}
    wanted: dict[str, AgentRow] = {}
    for percent, n in sizes.items():
        for strategy, indices in subsets(order_cma, order_speaker, n, len(aug)).items():
            path = subset_file(cache, aug, indices.tolist())
            wanted[f"{percent}/{strategy}"] = AgentRow("rcm", "none", None,
                                                       f"rcm/aug-{strategy.replace(' ', '-')}-{percent}pct",
                                                       {"train_data": (str(path),), **overrides})
    records = agent_row_runs(options, cache, wanted)  # asked at once: --jobs workers split them
    rows: list[dict[str, Any]] = []
    for name, runs in records.items():
        percent, strategy = int(name.split("/")[0]), name.split("/")[1]
        rows.append({"size": f"{percent}%", "strategy": strategy, "pairs": sizes[percent],
                     "share of our set %": 100 * sizes[percent] / len(aug),
                     **metric_cells(runs, TABLE2_AGENT_ON_RANKED_AUG.get((percent, strategy))), "n_seeds": len(runs)})
    checks, notes = [], []
    for percent in sizes:
        pair = (("top", "bottom"),)
        paper = {s: TABLE2_AGENT_ON_RANKED_AUG[(percent, s)]["val_unseen"]["SPL"] for s in ("top", "bottom")}
        ours = {s: mean_and_spread([r.metric("val_unseen", "SPL") for r in records[f"{percent}/{s}"]])[0]
                for s in STRATEGIES}
        checks.append(check_ordering(f"CMA's top {percent}% beats its bottom {percent}% (SPL)", "val_unseen", pair,
                                     paper, ours))
        per_seed = per_seed_metric({s: records[f"{percent}/{s}"] for s in STRATEGIES}, "val_unseen", "SPL")
        notes.append(f"{percent}% (val-unseen SPL): top {ours['top']:.1f}, bottom {ours['bottom']:.1f}, random "
                     f"{ours['random']:.1f}, speaker top {ours['speaker top']:.1f}; top beats bottom in "
                     f"{seed_verdicts(pair, per_seed)}, top beats random in "
                     f"{seed_verdicts((('top', 'random'),), per_seed)}, top beats the speaker's top in "
                     f"{seed_verdicts((('top', 'speaker top'),), per_seed)}.")
    origin = ("written by our speaker" if aug.generated else "the user's file (--augmented)")
    notes += [f"Augmented set: {len(aug)} pairs, {origin} ({aug.path.name}); scored by the CMA+NVS run "
              f"{source.key} (its CMA score) and by the speaker {aug.speaker.key}. Spearman between the two "
              f"rankers over the set: {spearman(cma, speaker.per_word):+.2f}.",
              f"Subsets: {', '.join(f'{p}% = {n} pairs' for p, n in sizes.items())} (the paper's pair counts scaled "
              f"by our {n_train} train instructions against R2R's {R2R_TRAIN_INSTRUCTIONS}); 'random' is a "
              f"uniform subset (seed {RANDOM_SUBSET_SEED}), 'speaker top' the pairs with the highest per-word "
              "log-probability under the speaker. The paper's numbers (in brackets) are for 1,780 / 3,560 pairs.",
              f"RCM without warm start, trained on the subset only for "
              f"{steps if steps is not None else 'the preset'} steps. " + scale_note(options)]
    quality = quality_rows(options, cache, aug, source, min(sizes.values()))
    files: dict[str, Any] = {}
    if quality:
        notes.append("Pairs of known quality (R2R_aug.json of the generated world, quality = share of faithful "
                     "segments): Spearman of each ranker with the quality, and the mean quality of its top / "
                     "bottom pairs:\n\n" + indent(markdown_table(QUALITY_COLUMNS, [
                         {k: f"{v:+.3f}" if k == "spearman_vs_quality" else f"{v:.3f}" if isinstance(v, float) else v
                          for k, v in row.items()} for row in quality])))
    else:
        notes.append("This data holds no augmented pairs of known quality, so no rank correlation with the truth "
                     "is reported.")
    result = TableResult(name=NAME, title=TITLE, columns=COLUMNS, rows=rows, checks=checks, notes=notes,
                         runs=[run_entry(r) for rs in records.values() for r in rs],
                         wall_s=time.perf_counter() - start,
                         **markdown_view(rows, KEY_COLUMNS))
    result = write_table(result, options)
    if quality:
        files["quality"] = options.out / f"{NAME}_quality.csv"
        write_csv(files["quality"], QUALITY_COLUMNS, quality)
    result.files.update(files)
    return result


def indent(text: str) -> str:
    return "\n".join("  " + line for line in text.splitlines())


def main(argv: Sequence[str] | None = None) -> TableResult:
    return table_main(argv, NAME, "paper_tables.table2_ranked_augmentation", TITLE, run)


if __name__ == "__main__":
    main()

