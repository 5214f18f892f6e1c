"""Time a whole job (`make run`, `make test`) and record it in docs/results/jobs.json, from
which `python -m paper_tables.measured_times` writes docs/measured-times.md's "Whole jobs"
table: the docs point there instead of restating a job's minutes.

    python3 -m paper_tables.timed_job [--note TEXT] [--jobs FILE] -- make run

The command runs in the checkout with its output passed through, and the timer exits with its
status. A job that succeeds replaces the record of the same command: its minutes, the revision
(with "+dirty" for local changes), the CPU and core count, when it finished, the note (how it
was started: a fresh clone, an empty cache) and the environment variables that change what the
job does. A failed job is not recorded: its time measures nothing.

The standard library only: the timer starts before `make run` has installed the venv.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

from altr.origin import cpu_model, git_revision, revision_label
from altr.paths import REPO_ROOT

JOBS_NAME = "jobs.json"  # under docs/results/, where paper_tables.measured_times reads it
JOBS = REPO_ROOT / "docs" / "results" / JOBS_NAME
# The variables under which the same command does other work: CI turns the real-data tests from
# skips into failures, ALTR_CACHE decides whether the embedded world is generated anew.
CONDITION_VARIABLES = ("CI", "ALTR_CACHE", "ALTR_DATA", "TEST_WORKERS")


def read_jobs(path: Path = JOBS) -> list[dict[str, Any]]:
    """The recorded jobs, in the order they were first recorded; [] when there is no file."""
    if not path.is_file():
        return []
    try:
        jobs = json.loads(path.read_text())
    except json.JSONDecodeError as err:
        raise ValueError(f"{path}: not JSON ({err})") from err
    if not isinstance(jobs, list) or not all(isinstance(j, dict) and "command" in j for j in jobs):
        raise ValueError(f"{path}: expected a list of job records, each with a 'command'")
    return jobs


def record_job(jobs: list[dict[str, Any]], record: dict[str, Any]) -> list[dict[str, Any]]:
    """`jobs` with `record` in place of the earlier record of its command (or appended)."""
    commands = [job["command"] for job in jobs]
    if record["command"] in commands:
        return [record if job["command"] == record["command"] else job for job in jobs]
    return [*jobs, record]


def conditions(environ: dict[str, str]) -> dict[str, str]:
    """The CONDITION_VARIABLES that are set. ALTR_CACHE is a path on the timing machine: the
    record says only whether the directory was empty when the job started."""
    out = {}
    for name in CONDITION_VARIABLES:
        if name not in environ:
            continue
        if name == "ALTR_CACHE":
            cache = Path(environ[name])
            out[name] = "empty" if not cache.exists() or not any(cache.iterdir()) else "populated"
        elif name == "ALTR_DATA":
            out[name] = "set"
        else:
            out[name] = environ[name]
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python3 -m paper_tables.timed_job", description=__doc__.split("\n\n")[0])
    parser.add_argument("--note", default="", help="how the job was started (a fresh clone, an empty cache)")
    parser.add_argument("--jobs", type=Path, default=JOBS, help="the record file (default docs/results/jobs.json)")
    parser.add_argument("command", nargs=argparse.REMAINDER, help="the job, after --")
    args = parser.parse_args(argv)
    command = args.command[1:] if args.command[:1] == ["--"] else args.command
    if not command:
        parser.error("no command to time (put it after --)")
    jobs = read_jobs(args.jobs)  # a malformed record file fails before the job runs, not after
    started_under = conditions(dict(os.environ))
    revision = revision_label(git_revision())
    start = time.monotonic()
    try:
        status = subprocess.run(command, cwd=REPO_ROOT).returncode
    except FileNotFoundError:
        print(f"timed_job: {command[0]!r} not found", file=sys.stderr)
        return 127
    wall_s = time.monotonic() - start
    if status != 0:
        print(f"timed_job: {' '.join(command)} exited {status} after {wall_s / 60:.1f} min; not recorded",
              file=sys.stderr)
        return status
    record = {"command": " ".join(command), "wall_s": round(wall_s, 1), "revision": revision,
              "machine": {"cpu": cpu_model(), "cpu_count": os.cpu_count()},
              "finished_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"), "conditions": started_under, "note": args.note}
    args.jobs.parent.mkdir(parents=True, exist_ok=True)
    args.jobs.write_text(json.dumps(record_job(jobs, record), indent=2) + "\n")
    print(f"timed_job: {record['command']} took {wall_s / 60:.1f} min; recorded in {args.jobs}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
