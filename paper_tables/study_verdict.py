"""A study's verdicts (paper_tables.study): for every comparison of its manifest, the final
val-unseen SPL difference with the hierarchical interval (seeds, then episodes), the
episode-only interval, P(A > B) over seed pairs and the verdict (altr.eval.paired); where the
comparison asks for curves, the crossover step and the mean val-unseen SPL over the run
(altr.eval.learning_curves); per row, the encoders' state at the start and the end
(release.json's encoder_diagnostics) and the train-subset SR. Writes VERDICT.md,
verdict.json and curves.png into the study folder."""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import numpy as np

from altr.agents.release import read_release, same_features
from altr.data.locate import resolve_data_dir
from altr.eval.compare import compare_runs
from altr.eval.learning_curves import (
    crossover_interval,
    curve_matrix,
    mean_over_run,
    mean_over_run_difference,
    read_curves,
)
from altr.paths import REPO_ROOT
from paper_tables.generated import with_marked
from paper_tables.study import Row, Study
from paper_tables.transfer_verdict import _mean_sd as mean_sd

CURVE_SPLIT, CURVE_METRIC = "val_unseen", "SPL"


def _mean_sd(values: list[float]) -> str:
    return mean_sd(values) if values else "-"


def row_record(study: Study, row: Row) -> dict[str, Any]:
    releases = [read_release(path) for _, path in study.released(row)]
    metric = lambda key: [r["val_metrics"][key] for r in releases if key in r.get("val_metrics", {})]  # noqa: E731
    record: dict[str, Any] = {"seeds": [s for s, _ in study.released(row)], "label": row.label}
    if row.kind == "pretrain":
        unseen = [(r.get("diagnostics") or {}).get("val_unseen", {}) for r in releases]
        record["val_unseen_auc"] = [(r.get("val_auc") or {}).get("val_unseen") for r in releases]
        record["val_unseen_auc_vs_ps"] = [u.get("auc_by_kind", {}).get("ps") for u in unseen]
        record["val_unseen_auc_swapped"] = [u.get("shuffled_instruction_auc") for u in unseen]
        return record
    for split in ("val_seen", "val_unseen"):
        for key in ("SR", "SPL"):
            record[f"{split}/{key}"] = metric(f"{split}/{key}")
    record["train_subset/SR"] = [r["train_subset"]["SR"] for r in releases if "train_subset" in r]
    for moment in ("start", "end"):
        diagnostics = [r["encoder_diagnostics"][moment]["saturation"] for r in releases if "encoder_diagnostics" in r]
        record[f"diagnostics_{moment}"] = {k: float(np.mean([d[k] for d in diagnostics])) for k in (diagnostics[0] if diagnostics else {})}
    return record


def compare(study: Study, data_dir: Path) -> list[dict[str, Any]]:
    out = []
    for c in study.comparisons:
        row_a, row_b = study.rows[c.a], study.rows[c.b]
        runs_a, runs_b = [p for _, p in study.released(row_a)], [p for _, p in study.released(row_b)]
        if not runs_a or not runs_b:
            out.append({"claim": c.claim, "a": c.a, "b": c.b, "missing": True})
            continue
        same_features(runs_a, runs_b)
        result = compare_runs(runs_a, runs_b, "val_unseen", data_dir, c.claim)
        result.update(a_row=c.a, b_row=c.b, paper=c.paper, runs_a=[p.name for p in runs_a],
                      runs_b=[p.name for p in runs_b])
        if c.curves:
            names = [p.name for p in runs_a + runs_b]
            steps, warm = curve_matrix(read_curves(runs_a), CURVE_SPLIT, CURVE_METRIC, names[: len(runs_a)])
            steps_b, cold = curve_matrix(read_curves(runs_b), CURVE_SPLIT, CURVE_METRIC, names[len(runs_a):])
            if not np.array_equal(steps, steps_b):
                raise ValueError(f"{c.a} and {c.b}: their curves were evaluated at different steps")
            result["crossover"] = crossover_interval(steps, warm, cold)
            result["mean_over_run"] = mean_over_run_difference(steps, warm, cold).to_dict()
            result["mean_over_run"]["until_step"] = int(steps[-1])
        out.append(result)
    return out


def choose(study: Study, rows: dict[str, dict]) -> list[dict[str, Any]]:
    """Each selection of the manifest: the candidates' mean `metric` on `split` over their
    released seeds (those of `seeds` only, where it names some), and the chosen row (None
    while no candidate is released)."""
    out = []
    for sel in study.selections:
        key = f"{sel.split}/{sel.metric}"
        scores = {}
        for name in sel.among:
            record = rows.get(name, {})
            values = [v for s, v in zip(record.get("seeds", []), record.get(key, []), strict=True) if not sel.seeds or s in sel.seeds]
            if values:
                scores[name] = (float(np.mean(values)), len(values))
        chosen = max(scores, key=lambda n: scores[n][0]) if scores else None
        out.append({"name": sel.name, "split": sel.split, "metric": sel.metric, "chosen": chosen,
                    "candidates": {n: {"mean": m, "seeds": k} for n, (m, k) in scores.items()},
                    **({"only_seeds": list(sel.seeds)} if sel.seeds else {})})
    return out


def _crossover_cell(crossover: dict) -> str:
    if crossover["step"] is None:
        return f"none: A leads at the end ({crossover['still_leading']:.0%} of resamples)"
    interval = "" if crossover["low"] is None else f" [{crossover['low']:.0f}, {crossover['high']:.0f}]"
    return f"{crossover['step']:.0f}{interval}"


def _shown(folder: Path) -> str:
    """The study folder as the command would name it: relative to the repository when inside it."""
    resolved = folder.resolve()
    return str(resolved.relative_to(REPO_ROOT)) if resolved.is_relative_to(REPO_ROOT) else str(folder)


def markdown(study: Study, rows: dict[str, dict], results: list[dict], chosen: list[dict]) -> str:
    interval = lambda d: f"{d['mean']:+.1f} [{d['low']:+.1f}, {d['high']:+.1f}]"  # noqa: E731
    lines = [f"# {study.title}: verdicts", "",
             f"Generated by `python -m paper_tables.study verdict --study {_shown(study.folder)}` from "
             "the releases of this folder and its manifest (study.json). Real R2R data, greedy decoding, one trajectory "
             "per instruction. A claim holds when the 95% interval of the val-unseen SPL difference A - B, resampling "
             "training seeds within each row and then episodes (paired), lies above zero, fails when it lies below "
             "zero, and is inconclusive otherwise (altr.eval.paired). P(A > B): the share of seed pairs in which A's SPL "
             "beats B's. Learning curves: val-unseen SPL on the fixed 500-instruction subset (altr.agents.curve), every "
             "250 steps; the crossover is the step from which B's seed-mean curve stays at or above A's, the mean over "
             "the run the curve's average over steps 0 to the end (intervals resample seeds).", "",
             *[f"{n}" for n in study.notes], *([""] if study.notes else []),
             "## Rows (val seen chooses, val unseen judges)", "",
             "| row | what | seeds | val seen SR / SPL | val unseen SR / SPL | train subset SR | visual gates above 3, "
             "start / end | language gates above 3, start / end |", "|---|---|---|---|---|---|---|---|"]
    for name, r in rows.items():
        if study.rows[name].kind == "pretrain":
            auc = lambda key, r=r: ", ".join(f"{100 * a:.1f}" for a in r[key] if a is not None) or "-"  # noqa: E731
            lines.append(f"| {name} | {r['label']} | {len(r['seeds'])} | pre-training; val-unseen AUC (PR + RW) "
                         f"{auc('val_unseen_auc')}, against PS {auc('val_unseen_auc_vs_ps')}, instructions swapped "
                         f"{auc('val_unseen_auc_swapped')} | | | | |")
            continue
        share = lambda moment, enc, r=r: (f"{100 * r[f'diagnostics_{moment}'][f'{enc}/gates_above_3']:.1f}%"  # noqa: E731
                                          if f"{enc}/gates_above_3" in r[f"diagnostics_{moment}"] else "-")
        lines.append(f"| {name} | {r['label']} | {len(r['seeds'])} | {_mean_sd(r['val_seen/SR'])} / "
                     f"{_mean_sd(r['val_seen/SPL'])} | {_mean_sd(r['val_unseen/SR'])} / {_mean_sd(r['val_unseen/SPL'])} "
                     f"| {_mean_sd(r['train_subset/SR'])} | {share('start', 'visual')} / {share('end', 'visual')} | "
                     f"{share('start', 'language')} / {share('end', 'language')} |")
    for c in chosen:
        split = c["split"].replace("_", " ")
        ranked = sorted(c["candidates"].items(), key=lambda kv: -kv[1]["mean"])
        scores = "; ".join(f"{n} {v['mean']:.1f} ({v['seeds']} seed{'s' if v['seeds'] > 1 else ''})" for n, v in ranked)
        over = (f"seed{'s' if len(c['only_seeds']) > 1 else ''} {', '.join(map(str, c['only_seeds']))} only"
                if c.get("only_seeds") else "mean over released seeds")
        lines += ["", f"Chosen on {split} {c['metric']} ({over}), {c['name']}: "
                  f"**{c['chosen'] or 'none yet'}**" + (f"; {scores}." if scores else ".")]
    lines += ["", "## Claims (val unseen, every instruction)", "",
              "| claim | seeds (A, B) | SPL A - B [95%, seeds and episodes] | episodes only | P(A > B) | "
              "SR A - B [95%] | verdict | the paper |", "|---|---|---|---|---|---|---|---|"]
    for r in results:
        if r.get("missing"):
            lines.append(f"| {r['claim']} | - | not yet run | | | | | |")
            continue
        lines.append(f"| {r['claim']} | {r['a']['seeds']}, {r['b']['seeds']} | {interval(r['SPL_difference'])} | "
                     f"[{r['SPL_episodes_only']['low']:+.1f}, {r['SPL_episodes_only']['high']:+.1f}] | "
                     f"{r['SPL_P_improvement']:.2f} | {interval(r['SR_difference'])} | **{r['verdict']}** | "
                     f"{r['paper'] or '-'} |")
    curved = [r for r in results if "crossover" in r]
    if curved:
        lines += ["", "## Learning curves (val-unseen SPL on the curve subset; [curves.png](curves.png))", "",
                  "| A against B | seeds (A, B) | crossover step [95%] | mean SPL over the run, A - B [95%] |",
                  "|---|---|---|---|"]
        for r in curved:
            lines.append(f"| {r['a_row']} against {r['b_row']} | {r['a']['seeds']}, {r['b']['seeds']} | "
                         f"{_crossover_cell(r['crossover'])} | {interval(r['mean_over_run'])} (steps 0-"
                         f"{r['mean_over_run']['until_step']}) |")
    return "\n".join(lines) + "\n"


def plot_curves(study: Study, results: list[dict], out: Path) -> Path | None:
    """Val-unseen SPL against step, one panel per training budget (the rows' last curve step),
    so that rows of different budgets never share a colour or an axis: each agent row with
    curves as its seed mean and min-max band (rows of one seed thinner), each crossover of a
    compared pair marked on the first row's colour."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    by_budget: dict[int, dict[str, tuple[np.ndarray, np.ndarray]]] = {}
    for row in study.rows.values():
        releases = [p for _, p in study.released(row)]
        if row.kind == "agent" and releases and all((p / "curve.csv").is_file() for p in releases):
            steps, values = curve_matrix(read_curves(releases), CURVE_SPLIT, CURVE_METRIC)
            by_budget.setdefault(int(steps[-1]), {})[row.name] = (steps, values)
    if not by_budget:
        return None
    budgets = sorted(by_budget)
    # A longer budget gets a wider panel, by the square root of its length: wide enough to read
    # its crossovers, narrow enough to leave the short budget's crowded start readable
    ratios = [(budget / budgets[0]) ** 0.5 for budget in budgets]
    fig, axes = plt.subplots(1, len(budgets), figsize=(6.5 + 4.0 * (len(budgets) - 1), 5.5), sharey=True,
                             squeeze=False, gridspec_kw={"width_ratios": ratios})
    cycle = plt.rcParams["axes.prop_cycle"].by_key()["color"]
    for ax, budget in zip(axes[0], budgets, strict=True):
        curved = by_budget[budget]
        colours = dict(zip(curved, cycle * (len(curved) // len(cycle) + 1), strict=False))
        for name, (steps, values) in curved.items():
            mean = values.mean(axis=0)
            area = float(mean_over_run(steps, values).mean())
            seeds = f"{len(values)} seed{'s' if len(values) > 1 else ''}"
            several = len(values) > 1
            ax.plot(steps, mean, color=colours[name], linewidth=1.8 if several else 0.9, alpha=1.0 if several else 0.7,
                    label=f"{name} ({seeds}; mean over run {area:.1f})")
            if several:
                ax.fill_between(steps, values.min(axis=0), values.max(axis=0), color=colours[name], alpha=0.15)
        for r in results:
            step = (r.get("crossover") or {}).get("step")
            if step is not None and r["a_row"] in colours:
                ax.axvline(step, color=colours[r["a_row"]], linestyle="--", linewidth=1)
        ax.set_title(f"{budget:,} steps", fontsize=10)
        ax.set_xlabel("training step")
        ax.legend(fontsize=6.5, loc="lower right")
        ax.grid(alpha=0.3)
    axes[0][0].set_ylabel(f"{CURVE_SPLIT} {CURVE_METRIC} (500 fixed instructions)")
    fig.suptitle(f"{study.title}: learning curves (dashed: where the compared row overtakes)", fontsize=11)
    fig.tight_layout()
    fig.savefig(out, dpi=110, metadata={"Software": None})
    plt.close(fig)
    return out


RESULTS_DOC = REPO_ROOT / "docs" / "results.md"


def write_verdict(study: Study, *, check: bool = False) -> int:
    """VERDICT.md, verdict.json and curves.png of the study, and (when the manifest names a
    `summary_marker`) its rows and claims in docs/results.md; `check`: compare, write nothing."""
    data_dir = resolve_data_dir(study.data)
    rows = {name: row_record(study, row) for name, row in study.rows.items() if study.released(row)}
    results = compare(study, data_dir)
    chosen = choose(study, rows)
    text = markdown(study, rows, results, chosen)
    numbers = json.dumps({"rows": rows, "selections": chosen, "comparisons": results}, indent=1)
    target = study.folder / "VERDICT.md"
    outputs = [(target, text), (study.folder / "verdict.json", numbers)]
    if study.summary_marker:
        summary = text[text.index("## Rows"):].replace("## ", "#### ").strip()
        outputs.append((RESULTS_DOC, with_marked(RESULTS_DOC.read_text(), f"{study.summary_marker} table", summary, RESULTS_DOC)))
    if check:
        stale = [p for p, new in outputs if not p.is_file() or p.read_text() != new]
        for path in stale:
            print(f"{path}: differs from what the releases give now; rerun `python -m paper_tables.study verdict`",
                  file=sys.stderr)
        return 1 if stale else 0
    for path, new in outputs:
        path.write_text(new)
    plot_curves(study, results, study.folder / "curves.png")
    print(text)
    return 0
