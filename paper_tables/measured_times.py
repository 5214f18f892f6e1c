"""`docs/measured-times.md`: the wall time of every whole job that `paper_tables.timed_job`
recorded (docs/results/jobs.json: `make run`, `make test`), of the runs inside each committed
reproduction (its tables' environment.json), and of every released run under docs/results/,
read from its release.json (the command, the revision that trained it, the machine where the
release recorded one, the minutes), with a summary per kind of run. The docs
point here instead of restating times, so a time is written down once, by the run that took it;
the README's sentence on its two commands (between its `job times` markers) is written from
the same records.

    python -m paper_tables.measured_times [--check]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path
from typing import Any

from altr.agents.config import AgentConfig
from altr.agents.release import short_revision
from altr.paths import REPO_ROOT
from altr.pretrain.config import PretrainConfig
from altr.training.config import RunConfig
from paper_tables.generated import with_marked, write_or_check
from paper_tables.timed_job import JOBS_NAME, read_jobs

RESULTS = REPO_ROOT / "docs" / "results"
TARGET = REPO_ROOT / "docs" / "measured-times.md"
README = REPO_ROOT / "README.md"
README_JOBS = ("make run", "make test")  # the README's two commands, between its `job times` markers


def machine_cell(record: dict[str, Any]) -> str:
    machine = record.get("machine")
    if not machine:
        return "-"
    return f"{machine.get('cpu', '?')}, {machine.get('cpu_count', '?')} cores, {machine.get('torch_threads', '?')} thread(s)"


def nearest_preset(record: dict[str, Any], config: dict[str, Any]) -> tuple[str, dict[str, Any]] | None:
    """RunConfig.nearest_preset of the release's config (a pre-training's is in its
    release.json, an agent's beside it); None for a release without one."""
    if "val_auc" in record:
        cfg: RunConfig | None = PretrainConfig.from_dict(record["config"]) if record.get("config") else None
    else:
        cfg = AgentConfig.from_dict(config) if config else None
    return cfg.nearest_preset() if cfg else None


def run_kind(record: dict[str, Any], config: dict[str, Any], preset: tuple[str, dict[str, Any]] | None) -> str:
    """What a release is, as the summary groups it: the program, the agent, the scale the run
    is nearest (`preset`, not the label it was started from), the steps."""
    scale = preset[0] if preset else "?"
    if "val_auc" in record:  # a pre-training release
        return f"pre-training {scale}, {record.get('config', {}).get('steps', '?')} steps"
    return f"{config.get('agent', '?')} agent {scale}, {record.get('step', '?')} steps"


def preset_cell(preset: tuple[str, dict[str, Any]] | None) -> str:
    """The run as its nearest preset and the fields that differ from it."""
    if preset is None:
        return "-"
    scale, differs = preset
    return f"`{scale}`" + (" + " + ", ".join(f"`{k}={v}`" for k, v in differs.items()) if differs else "")


def rows(results: Path = RESULTS) -> list[dict[str, Any]]:
    out = []
    for path in sorted(results.glob("*/*/release.json")):
        record = json.loads(path.read_text())
        config_path = path.parent / "config.json"
        config = json.loads(config_path.read_text()) if config_path.is_file() else {}
        preset = nearest_preset(record, config)
        out.append({"run": f"{path.parent.parent.name}/{path.parent.name}", "kind": run_kind(record, config, preset),
                    "preset": preset_cell(preset),
                    "minutes": record["wall_s"] / 60 if record.get("wall_s") else None,
                    "revision": short_revision(record.get("git_revision")), "machine": machine_cell(record),
                    "command": record.get("command", "-")})
    return out


def job_lines(jobs: list[dict[str, Any]]) -> list[str]:
    """The "Whole jobs" section: one row per recorded command."""
    lines = ["## Whole jobs", "",
             "Recorded by `python3 -m paper_tables.timed_job -- COMMAND` (the latest successful run of each command; "
             "\"under\" names the environment variables that were set).", "",
             "| job | minutes | revision | machine | under | finished | how |", "|---|---|---|---|---|---|---|"]
    if not jobs:
        return lines[:2] + ["No job recorded.", ""]
    for job in jobs:
        machine = job.get("machine", {})
        under = ", ".join(f"{k}={v}" for k, v in job.get("conditions", {}).items()) or "-"
        lines.append(f"| `{job['command']}` | {job['wall_s'] / 60:.1f} | {short_revision(job.get('revision'))} | "
                     f"{machine.get('cpu', '?')}, {machine.get('cpu_count', '?')} cores | {under} | "
                     f"{job.get('finished_at', '?')[:10]} | {job.get('note') or '-'} |")
    return lines + [""]


PRETRAINING_TASKS = {"cma", "nvs", "cma+nvs"}


def report_run_kind(label: str) -> str:
    """A run of a table's environment.json by its label ("cma/PS/seed0", "ablation/full model/seed0",
    "rcm/warm-none/seed0", "rcm/aug-top-1pct/seed0"): pre-training, a Table 2 agent (on an
    augmented subset) or an agent."""
    program, _, rest = label.partition("/")
    if program == "ablation":  # paper_tables.ablation_pretrain's variants
        return "pre-training, ablation"
    if program in PRETRAINING_TASKS:
        return "pre-training"
    return f"{program} agent, Table 2 (augmented subset)" if rest.startswith("aug-") else f"{program} agent"


def report_run_lines(results: Path) -> list[str]:
    """The "Runs inside the reports" section: the runs that each committed reproduction's
    tables list in their environment.json (each run once, however many tables read it),
    summarised by kind."""
    groups: dict[tuple[str, str, str], dict[str, Any]] = {}
    for path in sorted(results.glob("*/*/environment.json")):
        environment = json.loads(path.read_text())
        folder = path.parent.parent.name
        for run in environment.get("runs", []):
            if not run.get("wall_s") or not run.get("label"):
                continue
            group = groups.setdefault((folder, str(environment.get("scale", "?")), report_run_kind(run["label"])),
                                      {"times": {}, "revisions": set()})
            group["times"][run.get("key", run["label"])] = run["wall_s"]
            group["revisions"].add(short_revision((run.get("git") or {}).get("revision")))
    lines = ["## Runs inside the reports", "",
             "The runs that a reproduction's tables read (`python -m altr.reproduce`), from each table's "
             "environment.json: each run once, however many tables read it.", "",
             "| report | scale | kind | runs | median (s) | range (s) | trained at |", "|---|---|---|---|---|---|---|"]
    for (folder, scale, kind), group in sorted(groups.items()):
        times = list(group["times"].values())
        lines.append(f"| [{folder}](results/{folder}/) | `{scale}` | {kind} | {len(times)} | "
                     f"{statistics.median(times):.0f} | {min(times):.0f}-{max(times):.0f} | "
                     f"{', '.join(sorted(group['revisions']))} |")
    return lines + [""]


def readme_job_times(jobs: list[dict[str, Any]]) -> str:
    """The README's sentence on what its two commands take, from the recorded jobs."""
    timed = {job["command"]: job for job in jobs if job["command"] in README_JOBS}
    if not timed:
        return "Neither command is timed yet ([measured times](docs/measured-times.md#whole-jobs))."
    parts = []
    for command in README_JOBS:
        if command in timed:
            job = timed[command]
            machine = job.get("machine", {})
            note = f" ({job['note']})" if job.get("note") else ""
            parts.append(f"`{command}` took {job['wall_s'] / 60:.0f} minutes at revision "
                         f"{short_revision(job.get('revision'))} on {machine.get('cpu', '?')} with "
                         f"{machine.get('cpu_count', '?')} cores{note}")
    return "Measured: " + "; ".join(parts) + ". Every recorded job: [measured times](docs/measured-times.md#whole-jobs)."


def build(results: Path = RESULTS) -> str:
    table = rows(results)
    kinds: dict[str, list[float]] = {}
    for row in table:
        if row["minutes"] is not None:
            kinds.setdefault(row["kind"], []).append(row["minutes"])
    lines = ["# Measured wall times", "",
             "Generated by `python -m paper_tables.measured_times` from docs/results/jobs.json (whole jobs), the "
             "environment.json of each committed reproduction's tables (the runs they read) and the release.json of "
             "every released run under docs/results/ (its `wall_s`: the run's training and final evaluation, from "
             "start to release). A run "
             "timed while another shared the cores takes up to twice as long as one alone; the machine is named "
             "where the release recorded it.", "",
             *job_lines(read_jobs(results / JOBS_NAME)),
             *report_run_lines(results),
             "## By kind of run", "", "| kind | runs | median (min) | range (min) |", "|---|---|---|---|"]
    for kind, times in sorted(kinds.items()):
        lines.append(f"| {kind} | {len(times)} | {statistics.median(times):.0f} | "
                     f"{min(times):.0f}-{max(times):.0f} |")
    lines += ["", "## Every run", "",
              "A run's kind names the preset it is nearest, whatever `--scale` its command started from; "
              "\"is\" adds the fields in which it differs from that preset (RunConfig.nearest_preset).", "",
              "| run | kind | is | minutes | trained at | machine | command |",
              "|---|---|---|---|---|---|---|"]
    for row in table:
        minutes = "-" if row["minutes"] is None else f"{row['minutes']:.0f}"
        command = row["command"].replace("|", "\\|")
        lines.append(f"| [{row['run']}](results/{row['run']}/) | {row['kind']} | {row['preset']} | {minutes} | "
                     f"{row['revision']} | {row['machine']} | `{command}` |")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_tables.measured_times", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when docs/measured-times.md or the README's job times are not current")
    args = parser.parse_args(argv)
    command = "python -m paper_tables.measured_times"
    readme = with_marked(README.read_text(), "job times", readme_job_times(read_jobs(RESULTS / JOBS_NAME)), README)
    statuses = [write_or_check(TARGET, build(), command, check=args.check),
                write_or_check(README, readme, command, check=args.check)]
    return max(statuses)

if __name__ == "__main__":
    sys.exit(main())
