"""The paper's main claim, judged over seeds on the real data: does a CMA+NVS warm start make
a better agent? Reads released runs (altr.agents release) named
`<agent>-<warm>-<recipe>-seed<k>` in `docs/results/real-transfer/` and the cold baselines
(`<agent>-seed<k>` of `docs/results/real-agents-line-of-sight/`), pairs every warm-started row
with the cold row of its agent episode by episode on val unseen (altr.eval.paired), and
writes VERDICT.md and verdict.json beside the runs, the summary table of docs/results.md
(between its `<!-- transfer table -->` markers) and the README's verdict rows
(paper_tables.readme_verdict, between its `<!-- verdict table -->` markers).

    python -m paper_tables.transfer_verdict [--data-dir real] [--check]

`--check` rewrites nothing and exits 1 when the committed VERDICT.md, verdict.json, summary
table or README rows differ from what the runs give now (the test does this). Recipes are compared on val seen (the split that
chooses); the verdict is read on val unseen.
"""

from __future__ import annotations

import argparse
import json
import re
import sys
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path

from altr.agents.release import read_release, same_features, short_revision
from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
from altr.eval.compare import compare_runs
from altr.paths import REPO_ROOT
from paper_tables.agent_runs import PAPER_AGENT_KEYS
from paper_tables.paper_numbers import TABLE5_TASK_ABLATION, TABLE6_ENCODER_ABLATION
from paper_tables.readme_verdict import README as README_PATH
from paper_tables.readme_verdict import readme_with_verdicts

TRANSFER_DIR = REPO_ROOT / "docs" / "results" / "real-transfer"
BASELINE_DIR = REPO_ROOT / "docs" / "results" / "real-agents-line-of-sight"
BASELINE_NAME = re.compile(r"^(?P<agent>rcm|sf)-seed(?P<seed>\d+)$")
# (row A, row B, claim): every warm-started row against its agent's cold baseline, and the
# paper's recipe against the cold agent at the paper recipe's rate (the rate apart).
RATE_CONTROL = {"rcm-both-paper": "rcm-none-lr1e-4"}
# Recipes that are split-lr with one change, set against split-lr to isolate that change.
ADDS_TO_SPLIT_LR = {"with-projections": "the pre-trained CMA projections apart",
                    "freeze-then-tune": "the frozen first third apart"}
# A row with one training change is named as the row without it plus a suffix, and is set
# against that row. "-aug": trained on R2R train and the speaker's augmented pairs (Table 4's
# ALTR); "-agent-dropout": the warm-started visual encoder drops views at the cold agent's rate
# (warm_view_dropout="agent").
AUGMENTED = "-aug"
SUFFIXES = {AUGMENTED: ("the augmented pairs apart", ", on R2R train + the speaker's augmented pairs (Table 4)"),
            "-agent-dropout": ("the view dropout apart: the cold agent's 0.1 against pre-training's 0.3",
                               ", views dropped at the cold agent's rate (0.1, not pre-training's 0.3)")}
# Warm starts from a CMA+NVS run with one pre-training change, each set against the "both" row
# (the paper's CMA+NVS run) under the same recipe.
NEGATIVES_OF_VARIANT = {"psheavy": "7 PS, 2 RW, 1 PR", "ps9": "9 PS, 1 RW, no PR"}  # per positive
VARIANTS_OF_BOTH = {warm: f"the pre-training negatives apart: {negatives} per positive against 4, 3, 3"
                    for warm, negatives in NEGATIVES_OF_VARIANT.items()}
# Every CMA+NVS run with changed pre-training, by what changed (the paper's: 4 PS, 3 RW, 3 PR
# negatives per positive, 4,400 steps).
PRETRAINING_OF_VARIANT = {**{warm: f"{negatives} negatives per positive" for warm, negatives in NEGATIVES_OF_VARIANT.items()},
                          "ps9long": f"{NEGATIVES_OF_VARIANT['ps9']} negatives per positive, 6,600 steps"}
# A variant that pushes another one further, set against it too under the same recipe.
PUSHES_FURTHER = {"ps9": ("psheavy", "still more PS negatives, no PR"),
                  "ps9long": ("ps9", "pre-training half as long again: 6,600 steps against 4,400")}
# The rows a "both" row (both encoders from CMA+NVS) is set against, besides the cold agent:
# Table 5 takes away a pre-training task, Table 6 an encoder.
PARTS_OF_BOTH = {"cma": "Table 5: CMA+NVS against CMA alone", "nvs": "Table 5: CMA+NVS against NVS alone",
                 "language": "Table 6: both encoders against the language encoder alone",
                 "visual": "Table 6: both encoders against the visual encoder alone"}
RESULTS_DOC = REPO_ROOT / "docs" / "results.md"
TABLE_START, TABLE_END = "<!-- transfer table -->", "<!-- end transfer table -->"
AGENT_LABELS = {"rcm": "RCM", "sf": "Speaker-Follower"}
RECIPE_LABELS = {"paper": "every parameter at a tenth of the cold rate (the paper's recipe)",
                 "split-lr": "new layers at the cold rate, encoders at a tenth",
                 "same-lr": "every parameter at the cold rate",
                 "freeze-then-tune": "encoders frozen for a third of the run, then at a tenth",
                 "with-projections": "split-lr, the text query from the CMA projections",
                 "lr1e-4": "at 1e-4, the paper recipe's rate",
                 "frozen": "both encoders frozen for the whole run, the new layers at the cold rate (the probe)"}
WARM_LABELS = {"both": "both encoders from CMA+NVS", "language": "the language encoder from CMA+NVS",
               "visual": "the visual encoder from CMA+NVS", "cma": "both encoders from CMA alone",
               "nvs": "both encoders from NVS alone",
               **{warm: f"both encoders from CMA+NVS with {change}" for warm, change in PRETRAINING_OF_VARIANT.items()}}
RUN_NAME = re.compile(rf"^(?P<row>(?P<agent>rcm|sf)-(?P<warm>{'|'.join(['none', *WARM_LABELS])})-(?P<recipe>[a-z0-9.-]+))"
                      r"-seed(?P<seed>\d+)$")


def collect_rows(transfer_dir: Path = TRANSFER_DIR, baseline_dir: Path = BASELINE_DIR) -> dict[str, list[Path]]:
    """Row name -> its run directories in seed order ("<agent>-none" holds the cold baselines)."""
    rows: dict[str, list[tuple[int, Path]]] = defaultdict(list)
    for release in sorted(p.parent for p in baseline_dir.glob("*/release.json")):
        match = BASELINE_NAME.match(release.name)
        if match:
            rows[f"{match['agent']}-none"].append((int(match["seed"]), release))
    for release in sorted(p.parent for p in transfer_dir.glob("*/release.json")):
        match = RUN_NAME.match(release.name)
        if match:
            rows[match["row"]].append((int(match["seed"]), release))
    return {name: [path for _, path in sorted(runs)] for name, runs in sorted(rows.items())}


def comparisons(rows: dict[str, list[Path]]) -> list[tuple[str, str, str]]:
    """Every warm-started row against its agent's cold row; a frozen-encoder probe row
    (recipe "frozen") against the cold agent with its randomly initialised encoders frozen; a
    CMA+NVS row against each part of it (PARTS_OF_BOTH) under the same recipe; a recipe of
    ADDS_TO_SPLIT_LR against split-lr; a CMA+NVS variant (VARIANTS_OF_BOTH) against the
    paper's CMA+NVS run under the same recipe; a row on train + augmented pairs against the same row
    on train alone, and a warm-started one against the cold agent on the same mixture; the
    rate control."""
    out = []
    for name in rows:
        agent, warm, *recipe = name.split("-", 2)
        if warm == "none":
            continue
        if recipe == ["frozen"]:
            if f"{agent}-none-frozen" in rows:
                out.append((name, f"{agent}-none-frozen", f"{name} beats {agent}-none-frozen (the frozen-encoder probe)"))
        elif f"{agent}-none" in rows:
            out.append((name, f"{agent}-none", f"{name} beats {agent}-none"))
    for name in rows:  # CMA+NVS for both encoders against a part of it, under the same recipe
        agent, warm, *recipe = name.split("-", 2)
        for part, table in PARTS_OF_BOTH.items():
            other = "-".join([agent, part, *recipe])
            if warm == "both" and other in rows:
                out.append((name, other, f"{name} beats {other} ({table})"))
    for name in rows:  # a CMA+NVS run with one pre-training change, against the paper's CMA+NVS run
        agent, warm, *recipe = name.split("-", 2)
        other = "-".join([agent, "both", *recipe])
        if warm in VARIANTS_OF_BOTH and other in rows:
            out.append((name, other, f"{name} beats {other} ({VARIANTS_OF_BOTH[warm]})"))
        if warm in PUSHES_FURTHER:
            pushed, apart = PUSHES_FURTHER[warm]
            further = "-".join([agent, pushed, *recipe])
            if further in rows:
                out.append((name, further, f"{name} beats {further} ({apart})"))
    for name in rows:  # a recipe that adds one thing to split-lr, against split-lr
        agent, warm, *recipe = name.split("-", 2)
        base = "-".join([agent, warm, "split-lr"])
        if recipe and recipe[0] in ADDS_TO_SPLIT_LR and base in rows:
            out.append((name, base, f"{name} beats {base} ({ADDS_TO_SPLIT_LR[recipe[0]]})"))
    for name in rows:  # one training change apart (SUFFIXES); the warm start apart on augmented pairs
        for suffix, (apart, _) in SUFFIXES.items():
            base = name.removesuffix(suffix)
            if name.endswith(suffix) and base in rows:
                out.append((name, base, f"{name} beats {base} ({apart})"))
        cold = f"{name.split('-')[0]}-none{AUGMENTED}"
        if name.endswith(AUGMENTED) and name != cold and cold in rows:
            out.append((name, cold, f"{name} beats {cold} (both on train + augmented pairs)"))
    for warm, cold in RATE_CONTROL.items():
        if warm in rows and cold in rows:
            out.append((warm, cold, f"{warm} beats {cold} (both at the paper recipe's rate)"))
    return out


def _seed_metric(runs: Sequence[Path], key: str) -> list[float]:
    return [read_release(r)["val_metrics"][key] for r in runs]


def _mean_sd(values: Sequence[float]) -> str:
    if len(values) == 1:
        return f"{values[0]:.1f}"
    mean = sum(values) / len(values)
    sd = (sum((v - mean) ** 2 for v in values) / (len(values) - 1)) ** 0.5
    return f"{mean:.1f} ± {sd:.1f}"


def build(data_dir: Path, transfer_dir: Path = TRANSFER_DIR, baseline_dir: Path = BASELINE_DIR) -> tuple[str, dict]:
    rows = collect_rows(transfer_dir, baseline_dir)
    for a, b, _ in comparisons(rows):
        same_features(rows[a], rows[b])
    results = [compare_runs(rows[a], rows[b], "val_unseen", data_dir, claim) for a, b, claim in comparisons(rows)]
    for result in results:  # paths relative to the repository, so the file does not depend on the checkout
        for key in ("runs_a", "runs_b"):
            result[key] = [str(Path(p).resolve().relative_to(REPO_ROOT)) for p in result[key]]
    lines = ["# The transfer test on the real data: verdicts", "",
             "Generated by `python -m paper_tables.transfer_verdict` from the released runs of this folder and the "
             "cold baselines of [real-agents-line-of-sight](../real-agents-line-of-sight/). Greedy decoding, one "
             "trajectory per instruction, every val unseen instruction. A claim holds when the hierarchical bootstrap "
             "95% interval of the SPL difference (training seeds resampled within each row, then episodes, paired) "
             "lies above zero, fails when it lies below zero, and is inconclusive otherwise (altr.eval.paired). Beside "
             "it: the interval over episodes alone (seeds fixed), P(A > B), the share of seed pairs in which A's SPL "
             "beats B's (ties half), and McNemar's exact test on success per seed pair.", "",
             "## Rows (val seen chooses, val unseen judges)", "",
             "| row | seeds | val seen SR | val seen SPL | val unseen SR | val unseen SPL | trained at |",
             "|---|---|---|---|---|---|---|"]
    for name, runs in rows.items():
        revisions = sorted({short_revision(read_release(r).get("git_revision")) for r in runs})
        cells = [_mean_sd(_seed_metric(runs, f"{s}/{k}")) for s in ("val_seen", "val_unseen") for k in ("SR", "SPL")]
        lines.append(f"| {name} | {len(runs)} | " + " | ".join(cells) + f" | {', '.join(revisions)} |")
    lines += ["", "## Claims (val unseen)", "",
              "| claim | seeds (A, B) | SPL A - B [95% interval, seeds and episodes] | episodes only | P(A > B) "
              "| SR A - B [95% interval] | McNemar p per seed pair | verdict |", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        spl, sr, episodes_only = r["SPL_difference"], r["SR_difference"], r["SPL_episodes_only"]
        p_values = ", ".join(f"{m['p_value']:.2g}" for m in r["mcnemar_per_seed"])
        lines.append(f"| {r['claim']} | {r['a']['seeds']}, {r['b']['seeds']} | {interval_cell(spl)} | "
                     f"[{episodes_only['low']:+.1f}, {episodes_only['high']:+.1f}] | {r['SPL_P_improvement']:.2f} | "
                     f"{interval_cell(sr)} | {p_values} | **{r['verdict']}** |")
    return "\n".join(lines) + "\n", {"comparisons": results, "rows": {k: [r.name for r in v] for k, v in rows.items()},
                                      "summary": summary_table(rows, results)}


def without_suffixes(name: str) -> tuple[str, list[str]]:
    """The row name without its SUFFIXES, and their labels in the order they were added."""
    labels: list[str] = []
    stripped = True
    while stripped:
        stripped = False
        for suffix, (_, label) in SUFFIXES.items():
            if name.endswith(suffix):
                name, stripped = name.removesuffix(suffix), True
                labels.insert(0, label)
    return name, labels


def row_label(name: str) -> str:
    base, suffix_labels = without_suffixes(name)
    agent, warm, *recipe = base.split("-", 2)
    label = AGENT_LABELS[agent] + (", no pre-training" if warm == "none" else f", warm start: {WARM_LABELS[warm]}")
    label += f": {RECIPE_LABELS.get(recipe[0], recipe[0])}" if recipe else ""
    return label + "".join(suffix_labels)


def paper_row(name: str) -> dict | None:
    """The paper's numbers for the same agent and warm start (Table 5 by pre-training task,
    Table 6 by encoder), or None: the paper has no frozen-encoder probe, and its Table 6 is RCM's."""
    agent, warm, *recipe = without_suffixes(name)[0].split("-", 2)
    if recipe == ["frozen"]:
        return None
    if warm in ("language", "visual"):
        return TABLE6_ENCODER_ABLATION[(warm == "visual", warm == "language")] if agent == "rcm" else None
    if warm in PRETRAINING_OF_VARIANT:
        warm = "both"
    return TABLE5_TASK_ABLATION[(PAPER_AGENT_KEYS[agent], warm in ("cma", "both"), warm in ("nvs", "both"))]


def summary_table(rows: dict[str, list[Path]], results: list[dict]) -> str:
    """The rows with the paper's beside them and the claims, for docs/results.md."""
    lines = ["| row (val seen chooses, val unseen judges) | seeds | val seen SR / SPL | val unseen SR / SPL "
             "| val unseen PL | swapped-instruction SR (unseen) | the paper, same warm start: val unseen SR / SPL / PL |",
             "|---|---|---|---|---|---|---|"]
    for agent in AGENT_LABELS:
        names = sorted((n for n in rows if n.startswith(f"{agent}-")), key=lambda n: (n.split("-")[1] != "none", n))
        for name in names:
            runs = rows[name]
            m = lambda key, runs=runs: _mean_sd(_seed_metric(runs, key))  # noqa: E731
            paper = paper_row(name)
            paper_cell = "-" if paper is None else " / ".join(str(paper["val_unseen"][k]) for k in ("SR", "SPL", "PL"))
            lines.append(f"| {row_label(name)} | {len(runs)} | {m('val_seen/SR')} / {m('val_seen/SPL')} | "
                         f"{m('val_unseen/SR')} / {m('val_unseen/SPL')} | {m('val_unseen/PL')} | "
                         f"{m('val_unseen/swapped_SR')} | {paper_cell} |")
    lines += ["", "| claim (val unseen) | seeds (A, B) | SPL A - B [95% interval, seeds and episodes] | P(A > B) "
              "| SR A - B [95% interval] | verdict |", "|---|---|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r['claim']} | {r['a']['seeds']}, {r['b']['seeds']} | {interval_cell(r['SPL_difference'])} | "
                     f"{r['SPL_P_improvement']:.2f} | {interval_cell(r['SR_difference'])} | **{r['verdict']}** |")
    return "\n".join(lines)


def interval_cell(interval: dict) -> str:
    return f"{interval['mean']:+.1f} [{interval['low']:+.1f}, {interval['high']:+.1f}]"


def with_summary(doc: str, table: str) -> str:
    """`doc` with `table` between its transfer-table markers."""
    if TABLE_START not in doc or TABLE_END not in doc:
        raise ValueError(f"{RESULTS_DOC}: no {TABLE_START} ... {TABLE_END} markers for the transfer table")
    start, end = doc.index(TABLE_START) + len(TABLE_START), doc.index(TABLE_END)
    return doc[:start] + "\n" + table + "\n" + doc[end:]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_tables.transfer_verdict", description=__doc__.split("\n\n")[0])
    parser.add_argument("--data-dir", type=data_dir_argument, default="real", help=f"{DATA_DIR_HELP} (default: real)")
    parser.add_argument("--check", action="store_true", help="compare with the committed VERDICT.md, write nothing")
    args = parser.parse_args(argv)
    text, numbers = build(resolve_data_dir(args.data_dir))
    summary = numbers.pop("summary")
    target = TRANSFER_DIR / "VERDICT.md"
    doc = RESULTS_DOC.read_text()
    verdict_json = TRANSFER_DIR / "verdict.json"
    if args.check:
        readme, readme_now = readme_with_verdicts(verdict_json)
        for path, stale in ((target, not target.is_file() or target.read_text() != text),
                            (verdict_json, json.loads(verdict_json.read_text()) != json.loads(json.dumps(numbers))),
                            (RESULTS_DOC, with_summary(doc, summary) != doc), (README_PATH, readme != readme_now)):
            if stale:
                print(f"{path}: differs from what the released runs give now; rerun "
                      "`python -m paper_tables.transfer_verdict`", file=sys.stderr)
                return 1
        return 0
    TRANSFER_DIR.mkdir(parents=True, exist_ok=True)
    target.write_text(text)
    verdict_json.write_text(json.dumps(numbers, indent=1))
    RESULTS_DOC.write_text(with_summary(doc, summary))
    README_PATH.write_text(readme_with_verdicts(verdict_json)[1])
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
