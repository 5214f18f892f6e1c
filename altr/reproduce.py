"""Regenerate the paper's tables and write results/REPORT.md.

    python -m altr.reproduce [--data-dir DIR] [--scale default] [--tables 1,2,3,fig3,4,5,6,fig4] [--out DIR]
                             [--jobs N] [--augmented FILE]

Runs the table scripts registered in `paper_tables.TABLES` in-process, sharing one run cache
(<out>/runs/ unless --cache), so a configuration two tables need is trained once. Each
table writes <out>/<name>/<name>.csv, .md and environment.json; REPORT.md collects them with
our numbers beside the paper's, the ordering checks marked holds / does not hold, the
figures, the environment and the wall time per stage. A table that fails is reported (with
its error) and the others still run; the exit status is then 1.

Stages, in the order a table needs them: the data directory -> pre-training runs (Tables 1
and 3, Figure 3; the CMA+NVS run is the warm start and the ranker) and the speaker, asked of
the cache together before any table (each table module's `independent_runs`) -> the
augmented data the speaker writes, scored by CMA and by the speaker
(paper_tables.augmented_data) -> agent runs (Tables 2, 4-6, Figure 4) -> tables ->
REPORT.md. Every run is cached by the hash of its configuration and every derived file by
what it was made from (an augmented set by its speaker, scores by the set's content and the
scoring run, a subset by its content), so an interrupted reproduction resumes where it
stopped (a run killed mid-way resumes from its last checkpoint), a changed configuration
reruns only what depends on it, and every file is written atomically (no half-written table
after a kill).

--jobs N (default 1) starts N-1 worker processes beside this one. They run the same tables
on the same run cache, into a scratch directory (<out>/.workers/, removed at the end), and
print nothing. Each training run uses one thread, and the tables ask the cache for their
independent runs together (`RunCache.runs`), which trains first the runs no other process
is training: the processes split the training, and N free cores train N runs at once. Runs
are deterministic given their config, so the tables are those of --jobs 1; only the
report's "from cache" column shows which runs another process trained. A worker that fails
costs time, not results: it is reported (exit status, end of its output) and the exit
status stays that of this process's tables. Interrupting this process stops the workers.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib
import multiprocessing
import os
import shlex
import shutil
import signal
import sys
import threading
import time
import traceback
from collections.abc import Callable, Sequence
from multiprocessing.process import BaseProcess
from pathlib import Path
from types import FrameType, ModuleType, TracebackType
from typing import Any

from altr.data import resolve_data_dir
from altr.training.runs import run_identity
from paper_tables import DEFAULT_TABLES, TABLES
from paper_tables.common import (
    RESULTS_DIR,
    TableOptions,
    TableResult,
    add_common_arguments,
    atomic_write_text,
    augmented_argument,
    environment,
    features_spec,
    markdown_table,
    render_markdown,
    resolve_device,
    scale_argument,
)
from paper_tables.run_cache import RunCache, RunRecord

CURVES_DIR = "curves"
WORKERS_DIR = ".workers"  # under --out: the workers' table outputs, removed at the end
WORKER_LOG = "worker.log"
LOG_TAIL_CHARS = 2000  # of a failed worker's output, in the report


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


def parse_args(argv: Sequence[str] | None) -> tuple[TableOptions, list[str], int]:
    """The options, the table keys and the number of processes (--jobs)."""
    parser = argparse.ArgumentParser(prog="python -m altr.reproduce", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    add_common_arguments(parser)
    parser.add_argument("--tables", default=",".join(DEFAULT_TABLES),
                        help=f"comma-separated keys of paper_tables.TABLES ({', '.join(TABLES)}; "
                             "default: the paper's, %(default)s)")
    parser.add_argument("--jobs", type=int, default=1, metavar="N",
                        help="processes that train runs at once (each run uses one thread; this "
                             "one and N-1 workers sharing the run cache; the tables are the same "
                             "for any N; default: %(default)s)")
    args = parser.parse_args(argv)
    try:
        tables = parse_tables(args.tables)
    except ValueError as err:
        parser.error(str(err))
    if args.jobs < 1:
        parser.error(f"--jobs must be at least 1, got {args.jobs}")
    out = (args.out or RESULTS_DIR).resolve()
    options = TableOptions(data_dir=resolve_data_dir(args.data_dir), out=out,
                           cache_dir=(args.cache or out / "runs").resolve(),
                           scale=scale_argument(args.scale, args.data_dir),
                           seed=args.seed, device=resolve_device(args.device),
                           fresh=args.fresh, seeds=args.seeds, augmented=augmented_argument(args.augmented),
                           features=features_spec(args.features))
    return options, tables, args.jobs


@dataclasses.dataclass
class TableOutcome:
    key: str
    result: TableResult | None
    error: str | None
    wall_s: float


def independent_runs(options: TableOptions, tables: Sequence[str], cache: RunCache) -> list[tuple[Any, str]]:
    """The runs of `tables` that depend on no other run (their pre-training runs and the
    speaker), from each table module's `independent_runs`, each key once, the speaker first
    (the longest of them: trained first, it does not leave one process alone at the end)."""
    from altr.speaker.config import SpeakerConfig

    items, keys = [], set()
    for key in tables:
        module = table_module(key)
        if hasattr(module, "independent_runs"):
            for cfg, label in module.independent_runs(options, cache):
                run_key = run_identity(cfg, cache.root)
                if run_key not in keys:
                    keys.add(run_key)
                    items.append((cfg, label))
    return sorted(items, key=lambda item: not isinstance(item[0], SpeakerConfig))


def reproduce(options: TableOptions, tables: Sequence[str], cache: RunCache,
              echo: bool = True) -> list[TableOutcome]:
    """Run `tables` in order, after asking the cache for all their independent runs at once
    (so that --jobs processes split them all, instead of each table's few)."""
    try:
        cache.runs(independent_runs(options, tables, cache))
    except Exception:  # the table that needs the failed run reports it, with the others' numbers
        if echo:
            print(f"training the independent runs failed; the tables retry them:\n{traceback.format_exc()}",
                  flush=True)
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


@dataclasses.dataclass(frozen=True)
class WorkerFailure:
    """A --jobs worker that did not exit with status 0."""

    index: int
    exit_status: int | None  # negative: killed by that signal
    output_tail: str

    def describe(self) -> str:
        status = (f"killed by signal {-self.exit_status}" if self.exit_status is not None and self.exit_status < 0
                  else f"exit status {self.exit_status}")
        return f"worker {self.index} failed ({status}); the end of its output:\n{self.output_tail}"


def _output_tail(log: Path) -> str:
    """The last LOG_TAIL_CHARS of a worker's output, each line as a terminal shows it (a
    progress bar redraws its line with carriage returns)."""
    try:
        text = log.read_bytes().decode(errors="replace")  # not read_text: it turns \r into \n
    except OSError as err:
        return f"(no output: {err})"
    lines = [line.rsplit("\r", 1)[-1] for line in text[-4 * LOG_TAIL_CHARS:].split("\n")]
    return "\n".join(lines).strip("\n")[-LOG_TAIL_CHARS:]


def _stop_with_parent(parent_pid: int) -> None:
    """Have Linux send this process SIGTERM when its parent dies, even by SIGKILL, so that
    no worker trains on for a reproduction that is gone; elsewhere only the parent's own
    cleanup (Workers.__exit__) stops it."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes

    pr_set_pdeathsig = 1  # <linux/prctl.h>
    ctypes.CDLL(None, use_errno=True).prctl(pr_set_pdeathsig, signal.SIGTERM)
    if os.getppid() != parent_pid:  # the parent died before the request took effect
        sys.exit(128 + signal.SIGTERM)


def _worker_main(options: TableOptions, tables: Sequence[str], make_cache: Callable[..., RunCache],
                 fresh_since: float, log: Path, parent_pid: int) -> None:
    """A --jobs worker process: the tables of the reproduction into its scratch `options.out`;
    everything it prints (training progress, failed tables) goes to `log`."""
    _stop_with_parent(parent_pid)
    with log.open("w") as handle:
        for stream in (1, 2):  # stdout, stderr
            os.dup2(handle.fileno(), stream)
    cache = make_cache(options.cache_dir, fresh=options.fresh, fresh_since=fresh_since)
    failed = [o for o in reproduce(options, tables, cache, echo=False) if o.result is None]
    for outcome in failed:
        print(f"table {outcome.key} FAILED:\n{outcome.error}", file=sys.stderr, flush=True)
    sys.exit(1 if failed else 0)


def _terminated(signum: int, frame: FrameType | None) -> None:
    raise SystemExit(128 + signum)  # unwinds through Workers.__exit__, which stops the workers


class Workers:
    """The `count` worker processes of --jobs: started on entering the block; leaving it, by
    an exception or SIGTERM too, stops those still running and removes their scratch
    directory. `wait()` joins them and returns the failures."""

    def __init__(self, options: TableOptions, tables: Sequence[str], count: int,
                 make_cache: Callable[..., RunCache], fresh_since: float):
        self.scratch = options.out / WORKERS_DIR
        self._options, self._tables, self._count = options, list(tables), count
        self._make_cache, self._fresh_since = make_cache, fresh_since
        self._processes: list[BaseProcess] = []
        self._previous_sigterm: Any = None
        self._handling_sigterm = False

    def _log(self, index: int) -> Path:
        return self.scratch / str(index) / WORKER_LOG

    def __enter__(self) -> Workers:
        if self._count == 0:
            return self
        if threading.current_thread() is threading.main_thread():  # only it may set handlers
            self._previous_sigterm = signal.signal(signal.SIGTERM, _terminated)
            self._handling_sigterm = True
        # spawn, not fork: a fresh interpreter, not a copy of this one's torch and threads
        context = multiprocessing.get_context("spawn")
        try:
            for index in range(1, self._count + 1):
                out = self._log(index).parent
                out.mkdir(parents=True, exist_ok=True)
                process = context.Process(
                    target=_worker_main, name=f"altr.reproduce worker {index}",
                    args=(dataclasses.replace(self._options, out=out), self._tables, self._make_cache,
                          self._fresh_since, self._log(index), os.getpid()))
                process.start()
                self._processes.append(process)
        except BaseException:  # __exit__ is not called when __enter__ fails: stop those started
            self.__exit__(None, None, None)
            raise
        return self

    def wait(self) -> list[WorkerFailure]:
        failures = []
        for index, process in enumerate(self._processes, start=1):
            process.join()
            if process.exitcode != 0:
                failures.append(WorkerFailure(index, process.exitcode, _output_tail(self._log(index))))
        return failures

    def __exit__(self, exc_type: type[BaseException] | None, exc: BaseException | None,
                 tb: TracebackType | None) -> None:
        for process in self._processes:
            if process.is_alive():
                process.terminate()
        for process in self._processes:
            process.join(timeout=10)
            if process.is_alive():
                process.kill()
                process.join()
        if self._handling_sigterm:
            previous = self._previous_sigterm  # None: a handler not set from Python
            signal.signal(signal.SIGTERM, signal.SIG_DFL if previous is None else previous)
            self._handling_sigterm = False
        shutil.rmtree(self.scratch, ignore_errors=True)


STAGE_COLUMNS = ["stage", "runs", "trained by this process", "reused (cache or a --jobs worker)", "train wall s here"]
STAGES = (("pretraining", "pre-training"), ("speaker", "speaker"), ("agent", "agents"))


def stage_rows(cache: RunCache, outcomes: Sequence[TableOutcome], total_s: float) -> list[dict]:
    """Runs and training wall time of each stage in this reproduction (runs found in the
    cache cost nothing now); the rest of the time (augmenting and scoring data, evaluating,
    plotting) is the tables' own."""
    first_use: dict[str, RunRecord] = {}
    for record in cache.used:  # a run's first use says whether it was trained here
        first_use.setdefault(record.key, record)
    unique = first_use.values()
    rows, trained_s = [], 0.0
    for kind, name in STAGES:
        records = [r for r in unique if r.kind == kind]
        fresh = [r for r in records if not r.reused]
        trained_s += sum(r.wall_s for r in fresh)
        rows.append({"stage": name, "runs": len(records), "trained by this process": len(fresh),
                     "reused (cache or a --jobs worker)": len(records) - len(fresh),
                     "train wall s here": sum(r.wall_s for r in fresh)})
    rows.append({"stage": "the rest (augmentation, scoring, evaluation, figures, waiting on --jobs workers)",
                 "runs": len(outcomes),
                 "trained by this process": None, "reused (cache or a --jobs worker)": None,
                 "train wall s here": max(total_s - trained_s, 0.0)})
    return rows


def report_markdown(outcomes: Sequence[TableOutcome], options: TableOptions,
                    cache: RunCache, total_s: float, jobs: int = 1,
                    worker_failures: Sequence[WorkerFailure] = (), command: str = "") -> str:
    env = environment(options)
    git = env["git"]
    first_use: dict[str, RunRecord] = {}
    for record in cache.used:  # a run's first use says whether it was trained for this report
        first_use.setdefault(record.key, record)
    used = list(first_use.values())
    revisions = sorted({r.git.get("revision", "?")[:7] + ("+dirty" if r.git.get("dirty") else "") for r in used})
    reused = sum(1 for r in used if r.reused)
    seeds = ", ".join(map(str, options.all_seeds()))
    lines = ["# altr: reproduced tables", "",
             *([f"- command: `{command}`"] if command else []),
             f"- data: `{env['data_dir']}`; scale `{env['scale']}`; seeds {seeds}"
             f"{'; features ' + options.features if options.features else ''}",
             f"- runs: {len(used)}, trained at {', '.join(revisions) or '-'}; {reused} of them found in the run "
             f"cache (trained before this report), {len(used) - reused} trained for it",
             f"- device {env['device']}; torch {env['torch']} ({env['torch_threads']} threads);"
             f" numpy {env['numpy']}; python {env['python']}",
             f"- git {git['revision']}{' (uncommitted changes)' if git['dirty'] else ''}; "
             f"written {env['written_at']}; total wall time {total_s:.0f} s with --jobs {jobs}", ""]
    if worker_failures:
        lines += ["## Workers that failed", "", "They cost time only: this process trained or "
                  "waited for every run of the tables below.", ""]
        for failure in worker_failures:
            lines += ["```", failure.describe(), "```", ""]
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


def main(argv: Sequence[str] | None = None, make_cache: Callable[..., RunCache] = RunCache) -> int:
    """The command line. `make_cache(root, fresh=..., fresh_since=...)` makes the run cache of
    this process and of each worker (tests inject a fake trainer through it; it is pickled
    to the spawned workers)."""
    options, tables, jobs = parse_args(argv)
    session_start = time.time()  # with --fresh, runs recorded since then are this session's
    cache = make_cache(options.cache_dir, fresh=options.fresh, fresh_since=session_start)
    start = time.perf_counter()
    with Workers(options, tables, jobs - 1, make_cache, session_start) as workers:
        outcomes = reproduce(options, tables, cache)
        worker_failures = workers.wait()
    total = time.perf_counter() - start
    for failure in worker_failures:
        print(failure.describe(), file=sys.stderr, flush=True)
    options.out.mkdir(parents=True, exist_ok=True)
    report = options.out / "REPORT.md"
    command = "python -m altr.reproduce " + shlex.join(list(sys.argv[1:] if argv is None else argv))
    atomic_write_text(report, report_markdown(outcomes, options, cache, total, jobs, worker_failures,
                                              command.strip()))
    failed = [o.key for o in outcomes if o.result is None]
    print(f"wrote {report} ({total:.0f} s)" + (f"; FAILED: {', '.join(failed)}" if failed else "")
          + (f"; {len(worker_failures)} of {jobs - 1} workers failed" if worker_failures else ""))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
