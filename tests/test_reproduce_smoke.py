"""The whole reproduction at the smoke scale, end to end with the real trainers: every table
and figure of the paper is written and well formed, and REPORT.md collects them. This is
what a new user's `make run` does, on the tiny world and the smallest budgets."""

from __future__ import annotations

import csv
import json

import matplotlib.image
import pytest

from altr import reproduce
from paper_tables import DEFAULT_TABLES

# The files every table writes, besides the figures and extras listed per table.
EXTRA_FILES = {"table2": ["table2_quality.csv"], "table4": ["altr_test_submission.json"],
               "figure3": ["figure3.png", "figure3_alignment_all.npy"], "figure4": ["figure4.png"]}


@pytest.mark.slow
def test_smoke_reproduction_writes_every_table_and_figure(smoke_data_dir, smoke_run_cache, tmp_path):
    out = tmp_path / "results"
    status = reproduce.main(["--data-dir", str(smoke_data_dir), "--scale", "smoke", "--out", str(out), "--jobs", "2",
                             "--cache", str(smoke_run_cache)])
    assert status == 0
    report = (out / "REPORT.md").read_text()
    assert "FAILED" not in report and "Workers that failed" not in report
    names = [reproduce.table_module(key).NAME for key in DEFAULT_TABLES]
    assert len(names) == 8, "Tables 1-6 and Figures 3-4"
    for key, name in zip(DEFAULT_TABLES, names, strict=True):
        table_dir = out / name
        with (table_dir / f"{name}.csv").open() as handle:
            rows = list(csv.DictReader(handle))
        assert rows, f"{name}.csv has rows"
        markdown = (table_dir / f"{name}.md").read_text()
        title = markdown.splitlines()[0].lstrip("# ")
        assert title in report, f"REPORT.md has {name}"
        env = json.loads((table_dir / "environment.json").read_text())
        assert env["table"] == name and env["scale"] == "smoke"
        for extra in EXTRA_FILES.get(name, []):
            path = table_dir / extra
            assert path.is_file() and path.stat().st_size > 0, f"{key}: {extra}"
            if path.suffix == ".png":
                assert matplotlib.image.imread(path).ndim == 3
                assert f"]({name}/{extra})" in report, f"{extra} is embedded in REPORT.md"
            if path.suffix == ".json":
                assert json.loads(path.read_text())
    for section in ("## Orderings at a glance", "## Wall time per stage", "## Pre-training runs",
                    "## Speaker runs", "## Agent runs"):
        assert section in report
