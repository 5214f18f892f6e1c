"""docs/measured-times.md is what paper_tables.measured_times makes of the releases."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

import paper_tables.measured_times as measured
import paper_tables.timed_job as timed_job
from altr.agents.config import AgentConfig
from altr.paths import REPO_ROOT


def test_the_committed_table_is_current():
    assert measured.main(["--check"]) == 0


def test_each_release_gives_its_minutes_and_machine_and_kinds_are_summarised(tmp_path):
    for name, wall, machine in (("rcm-seed0", 600, {"cpu": "Some CPU", "cpu_count": 2, "torch_threads": 1}),
                                ("rcm-seed1", 1800, None), ("rcm-seed2", None, None)):
        run = tmp_path / "study" / name
        run.mkdir(parents=True)
        record = {"git_revision": "0123456789", "step": 3000, "command": "python -m altr.agents train | x",
                  **({"wall_s": wall} if wall else {}), **({"machine": machine} if machine else {})}
        (run / "release.json").write_text(json.dumps(record))
        # seed 1 started from another preset with overrides that add up to `real`: it is a `real` run
        config = AgentConfig.preset("real", agent="rcm").to_dict() | {"scale": "real_quick" if name == "rcm-seed1" else "real"}
        if name == "rcm-seed2":
            config["max_steps"] = 10
        (run / "config.json").write_text(json.dumps(config))
    text = measured.build(tmp_path)
    assert "| rcm agent real, 3000 steps | 2 | 20 | 10-30 |" in text
    assert "| rcm agent real, 3000 steps | `real` | 10 | 0123456 | Some CPU, 2 cores, 1 thread(s) | `python -m altr.agents train \\| x` |" in text
    assert "[study/rcm-seed1](results/study/rcm-seed1/) | rcm agent real, 3000 steps | `real` | 30 |" in text
    assert "[study/rcm-seed2](results/study/rcm-seed2/) | rcm agent real, 3000 steps | `real` + `max_steps=10` | - | 0123456 | - |" in text


def test_a_timed_job_is_recorded_once_per_command_and_listed(tmp_path):
    jobs = tmp_path / "jobs.json"
    assert timed_job.main(["--jobs", str(jobs), "--note", "first", "--", "true"]) == 0
    assert timed_job.main(["--jobs", str(jobs), "--note", "again", "--", "true"]) == 0
    assert timed_job.main(["--jobs", str(jobs), "--", "false"]) == 1  # a failure leaves no record
    records = timed_job.read_jobs(jobs)
    assert [(r["command"], r["note"]) for r in records] == [("true", "again")]
    assert records[0]["machine"]["cpu_count"] >= 1 and records[0]["wall_s"] >= 0
    text = measured.build(tmp_path)
    assert "## Whole jobs" in text
    assert f"| `true` | 0.0 | {records[0]['revision'][:7]}" in text and "| again |" in text


def test_a_malformed_job_file_is_refused_before_the_job_runs(tmp_path):
    jobs = tmp_path / "jobs.json"
    jobs.write_text('{"command": "make run"}')
    marker = tmp_path / "ran"
    with pytest.raises(ValueError, match="jobs.json: expected a list"):
        timed_job.main(["--jobs", str(jobs), "--", "touch", str(marker)])
    assert not marker.exists()


def test_the_timer_runs_without_the_venv():
    """`make run` starts it with the system's python3, before anything is installed: nothing
    outside the standard library may be imported on its way."""
    code = ("import sys, paper_tables.timed_job; "
            "bad = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'numpy', 'altr_core')); "
            "print(bad); sys.exit(bool(bad))")
    done = subprocess.run([sys.executable, "-c", code], cwd=REPO_ROOT, capture_output=True, text=True)
    assert done.returncode == 0, done.stdout + done.stderr


def test_the_runs_of_a_report_are_counted_once_and_grouped_by_kind(tmp_path):
    runs = [{"key": "a", "label": "cma/PS/seed0", "wall_s": 100, "git": {"revision": "abcdef0123"}},
            {"key": "b", "label": "rcm/warm-none/seed0", "wall_s": 60},
            {"key": "c", "label": "rcm/aug-top-1pct/seed0", "wall_s": 20},
            {"key": "d", "label": "ablation/full model/seed0", "wall_s": 30}]
    for table, listed in (("table1", runs), ("table3", runs[:1])):  # run "a" is read by two tables
        (tmp_path / "report" / table).mkdir(parents=True)
        (tmp_path / "report" / table / "environment.json").write_text(json.dumps({"scale": "default", "runs": listed}))
    text = measured.build(tmp_path)
    assert "| [report](results/report/) | `default` | pre-training | 1 | 100 | 100-100 | abcdef0 |" in text
    assert "| `default` | rcm agent | 1 | 60 |" in text
    assert "| `default` | rcm agent, Table 2 (augmented subset) | 1 | 20 |" in text
    assert "| `default` | pre-training, ablation | 1 | 30 |" in text


def test_the_readme_sentence_on_the_two_commands_comes_from_the_records():
    assert "Neither command is timed yet" in measured.readme_job_times([])
    jobs = [{"command": "make test", "wall_s": 690, "revision": "0123456789", "note": "fresh clone",
             "machine": {"cpu": "Some CPU", "cpu_count": 2}},
            {"command": "make bench", "wall_s": 60}]  # not one of the README's commands
    sentence = measured.readme_job_times(jobs)
    assert sentence.startswith("Measured: `make test` took 12 minutes at revision 0123456 on Some CPU with 2 cores (fresh clone)")
    assert "make bench" not in sentence and "make run" not in sentence
