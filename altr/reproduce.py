"""Regenerate the paper's tables and write results/REPORT.md.

    python -m altr.reproduce [--data-dir DIR] [--scale default] [--tables 1,3,fig3,4,5,6,fig4] [--out DIR]

Runs the table scripts registered in `paper_tables.TABLES` in-process, sharing one run cache
(<out>/runs/ unless --cache), so a configuration two tables need is trained once. Each
table writes <out>/<name>/<name>.csv, .md and environment.json; REPORT.md collects them with
our numbers beside the paper's and the ordering checks. A table that fails is reported (with
its error) and the others still run; the exit status is then 1.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import sys
import time
import traceback
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

from altr.data import resolve_data_dir
from paper_tables import DEFAULT_TABLES, TABLES
from paper_tables.common import (
    RESULTS_DIR,
    TableOptions,
    TableResult,
    add_common_arguments,
    atomic_write_text,
    augmented_argument,
    environment,
    markdown_table,
    render_markdown,
    resolve_device,
)
from paper_tables.run_cache import RunCache, RunRecord

CURVES_DIR = "curves"


def run_curves(record: RunRecord, out_dir: Path) -> Path | None:
    """<out_dir>/<key>.png: the training curves of a run from the scalars.csv beside its
    checkpoint; None for runs trained before runs wrote one."""
    from altr.training import SCALARS_NAME, plot_scalars

    scalars = Path(record.checkpoint).parent / SCALARS_NAME
    if not scalars.is_file():
        return None
    return plot_scalars(scalars, out_dir / f"{record.key}.png", title=f"{record.label} ({record.key})")


def table_module(key: str) -> ModuleType:
    if key not in TABLES:
        raise KeyError(f"unknown table {key!r}; registered: {', '.join(TABLES)}")
    return importlib.import_module(TABLES[key])


def parse_tables(spec: str) -> list[str]:
    keys = [k.strip() for k in spec.split(",") if k.strip()]
    if not keys:
        raise ValueError("--tables: empty list")
    for key in keys:
        if key not in TABLES:
            raise ValueError(f"--tables: unknown table {key!r}; registered: {', '.join(TABLES)}")
    return keys


def parse_args(argv: Sequence[str] | None) -> tuple[TableOptions, list[str]]:
    parser = argparse.ArgumentParser(prog="python -m altr.reproduce", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_arguments(parser)
    parser.add_argument("--tables", default=",".join(DEFAULT_TABLES),
                        help=f"comma-separated keys of paper_tables.TABLES ({', '.join(TABLES)}; "
                             "default: the paper's, %(default)s)")
    args = parser.parse_args(argv)
    try:
        tables = parse_tables(args.tables)
    except ValueError as err:
        parser.error(str(err))
    out = (args.out or RESULTS_DIR).resolve()
    options = TableOptions(data_dir=resolve_data_dir(args.data_dir), out=out,
                           cache_dir=(args.cache or out / "runs").resolve(), scale=args.scale,
                           seed=args.seed, device=resolve_device(args.device),
                           fresh=args.fresh, seeds=args.seeds, augmented=augmented_argument(args.augmented))
    return options, tables


@dataclasses.dataclass
class TableOutcome:
    key: str
    result: TableResult | None
    error: str | None
    wall_s: float


def reproduce(options: TableOptions, tables: Sequence[str], cache: RunCache,
              echo: bool = True) -> list[TableOutcome]:
    outcomes = []
    for key in tables:
        start = time.perf_counter()
        try:
            module = table_module(key)
            table_options = dataclasses.replace(options, out=options.out / module.NAME)
            result, error = module.run(table_options, cache), None
        except Exception:  # one broken table must not hide the others' numbers
            result, error = None, traceback.format_exc()
        outcome = TableOutcome(key, result, error, time.perf_counter() - start)
        outcomes.append(outcome)
        if echo:
            print(render_markdown(result) if result else f"table {key} FAILED:\n{error}",
                  flush=True)
    return outcomes


STAGE_COLUMNS = ["stage", "runs", "trained now", "from cache", "wall s now"]
STAGES = (("pretraining", "pre-training"), ("speaker", "speaker"), ("agent", "agents"))


def stage_rows(cache: RunCache, outcomes: Sequence[TableOutcome], total_s: float) -> list[dict]:
    """Runs and training wall time of each stage in this reproduction (runs found in the
    cache cost nothing now); the rest of the time (augmenting and scoring data, evaluating,
    plotting) is the tables' own."""
    unique = {record.key: record for record in cache.used}.values()
    rows, trained_s = [], 0.0
    for kind, name in STAGES:
        records = [r for r in unique if r.kind == kind]
        fresh = [r for r in records if not r.reused]
        trained_s += sum(r.wall_s for r in fresh)
        rows.append({"stage": name, "runs": len(records), "trained now": len(fresh),
                     "from cache": len(records) - len(fresh), "wall s now": sum(r.wall_s for r in fresh)})
    rows.append({"stage": "tables (augmentation, scoring, evaluation, figures)", "runs": len(outcomes),
                 "trained now": None, "from cache": None, "wall s now": max(total_s - trained_s, 0.0)})
    return rows


def report_markdown(outcomes: Sequence[TableOutcome], options: TableOptions,
                    cache: RunCache, total_s: float) -> str:
    env = environment(options)
    git = env["git"]
    lines = ["# altr: reproduced tables", "",
             f"- data: `{env['data_dir']}`; scale `{env['scale']}`; seed {env['seed']}",
             f"- device {env['device']}; torch {env['torch']} ({env['torch_threads']} threads);"
             f" numpy {env['numpy']}; python {env['python']}",
             f"- git {git['revision']}{' (uncommitted changes)' if git['dirty'] else ''}; "
             f"written {env['written_at']}; total wall time {total_s:.0f} s", ""]
    checks = [(o.key, c) for o in outcomes if o.result for c in o.result.checks]
    if checks:
        lines += ["## Orderings at a glance", "", markdown_table(
            ["table", "claim", "split", "paper", "ours"],
            [{"table": key, "claim": c.claim, "split": c.split, "paper": c.paper_holds,
              "ours": c.ours_holds} for key, c in checks]), ""]
    for outcome in outcomes:
        if outcome.result is None:
            lines += [f"## Table {outcome.key}: FAILED", "", "```", outcome.error or "", "```",
                      ""]
            continue
        files = ", ".join(f"`{p.relative_to(options.out)}`" if p.is_relative_to(options.out)
                          else f"`{p}`" for p in outcome.result.files.values())
        lines += [render_markdown(outcome.result), f"Files: {files}; "
                  f"table wall time {outcome.wall_s:.0f} s.", ""]
        for path in outcome.result.files.values():  # the figures, shown where they are discussed
            if path.suffix == ".png" and path.is_relative_to(options.out):
                lines += [f"![{outcome.key}: {path.stem}]({path.relative_to(options.out)})", ""]
    pretraining, agents, speakers, seen = [], [], [], set()
    for record in cache.used:
        if record.key in seen:
            continue
        seen.add(record.key)
        stale = record.git.get("revision") != git["revision"]
        curve = run_curves(record, options.out / CURVES_DIR)
        row = {"run": record.label, "key": record.key, "train wall s": record.wall_s,
               "from cache": record.reused,
               "trained at git": record.git.get("revision", "?")[:10] + (" (other revision)" if stale else ""),
               "curves": f"[png]({curve.relative_to(options.out)})" if curve else None}
        if record.kind == "agent":
            row.update({"unseen SR": record.metric("val_unseen", "SR"), "unseen SPL": record.metric("val_unseen", "SPL")})
            agents.append(row)
        elif record.kind == "speaker":
            row.update({"unseen BLEU-4": record.metric("val_unseen", "bleu4"),
                        "baseline BLEU-4": record.metric("val_unseen", "baseline_bleu4")})
            speakers.append(row)
        else:
            pretraining.append(row)
    lines += ["## Wall time per stage", "", markdown_table(STAGE_COLUMNS, stage_rows(cache, outcomes, total_s)), ""]
    columns = ["run", "key", "train wall s", "from cache", "trained at git", "curves"]
    if pretraining:
        lines += ["## Pre-training runs", "", markdown_table(columns, pretraining), ""]
    if speakers:
        lines += ["## Speaker runs", "", markdown_table([*columns[:3], "unseen BLEU-4", "baseline BLEU-4", *columns[3:]],
                                                        speakers), ""]
    if agents:
        lines += ["## Agent runs", "", markdown_table([*columns[:3], "unseen SR", "unseen SPL", *columns[3:]], agents), ""]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> int:
    options, tables = parse_args(argv)
    cache = RunCache(options.cache_dir, fresh=options.fresh)
    start = time.perf_counter()
    outcomes = reproduce(options, tables, cache)
    total = time.perf_counter() - start
    options.out.mkdir(parents=True, exist_ok=True)
    report = options.out / "REPORT.md"
    atomic_write_text(report, report_markdown(outcomes, options, cache, total))
    failed = [o.key for o in outcomes if o.result is None]
    print(f"wrote {report} ({total:.0f} s)" + (f"; FAILED: {', '.join(failed)}" if failed
                                               else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
