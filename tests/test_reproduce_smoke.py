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

SPLITS = ("val_seen", "val_unseen")
AGENT_METRICS = ("PL", "NE", "SR", "SPL")


def csv_rows(path) -> list[dict[str, str]]:
    with path.open() as handle:
        return list(csv.DictReader(handle))


def cached_run(cache, key: str) -> dict:
    return json.loads((cache / key / "run.json").read_text())


def mean(values) -> float:
    return sum(values) / len(values)


def rescored(cache, key: str, split: str, data) -> dict[str, float]:
    """An agent run's metrics on `split`, scored again from the trajectories its results file
    holds (the instructions it validated on: the split's first val_max_instructions)."""
    from altr.eval import evaluate

    results = {item["instr_id"]: item["trajectory"]
               for item in json.loads((cache / key / f"results_{split}.json").read_text())}
    instructions = [i for i in data.instructions(split) if i.instr_id in results]
    assert len(instructions) == len(results), f"{key}: results for instructions not in {split}"
    return evaluate(data.world, instructions, [results[i.instr_id] for i in instructions])


def check_tables_hold_the_runs_numbers(out, cache, data_dir) -> set[str]:
    """Each table's numbers are its runs' records (means over a row's seeds), and each agent
    run's record is the score of the trajectories it wrote; returns the keys of the runs."""
    from altr.data import DataDir

    data, keys_seen, rescored_runs = DataDir(data_dir), set(), set()
    for name in ("table1", "table3"):  # pre-training: AUC in %
        for row in csv_rows(out / name / f"{name}.csv"):
            keys = row["run_key"].split()
            runs = [cached_run(cache, key) for key in keys]
            assert len(runs) == int(row["n_seeds"])
            for split in SPLITS:
                assert float(row[f"ours_{split}"]) == pytest.approx(100 * mean([r["val_auc"][split] for r in runs]))
            keys_seen.update(keys)
    for name in ("table5", "table6"):  # agents
        for row in csv_rows(out / name / f"{name}.csv"):
            keys = row["run_keys"].split()
            runs = [cached_run(cache, key) for key in keys]
            for split in SPLITS:
                for metric in AGENT_METRICS:
                    ours = mean([r["val_metrics"][f"{split}/{metric}"] for r in runs])
                    assert float(row[f"ours_{split}_{metric}"]) == pytest.approx(ours), (name, keys, split, metric)
            for key, run in zip(keys, runs, strict=True):
                if key in rescored_runs:  # Table 6 shares two rows' runs with Table 5
                    continue
                for split in SPLITS:
                    again = rescored(cache, key, split, data)
                    for metric in AGENT_METRICS:
                        assert run["val_metrics"][f"{split}/{metric}"] == pytest.approx(again[metric]), (key, split, metric)
                rescored_runs.add(key)
            keys_seen.update(keys)
    return keys_seen


def check_extra_files(out, data_dir, report: str) -> None:
    """The files besides each table's CSV hold what the table says they hold."""
    import numpy as np

    from altr.data import DataDir
    from paper_tables.figure3_alignment import diagonality

    quality = csv_rows(out / "table2" / "table2_quality.csv")
    assert quality and all(-1.0 <= float(r["spearman_vs_quality"]) <= 1.0 for r in quality)
    test = {i.instr_id: i for i in DataDir(data_dir).instructions("test")}
    submission = json.loads((out / "table4" / "altr_test_submission.json").read_text())
    assert {item["instr_id"] for item in submission} == set(test), "one trajectory per test instruction"
    for item in submission:
        assert item["trajectory"][0][0] == test[item["instr_id"]].path[0], "it starts where the instruction does"
        assert all(len(step) == 3 for step in item["trajectory"]), "[viewpoint, heading, elevation]"
    matrix = np.load(out / "figure3" / "figure3_alignment_all.npy")
    shown = {r["model"]: float(r["diagonality_shown_pair"]) for r in csv_rows(out / "figure3" / "figure3.csv")}
    assert np.isfinite(matrix).all() and diagonality(matrix) == pytest.approx(shown["all"]), "the matrix drawn"
    for name in ("figure3", "figure4"):
        image = matplotlib.image.imread(out / name / f"{name}.png")
        assert image.ndim == 3 and image.shape[0] > 100 and image.std() > 0, f"{name}.png is drawn"
        assert f"]({name}/{name}.png)" in report, f"{name}.png is embedded in REPORT.md"


def report_table(report: str, heading: str) -> list[dict[str, str]]:
    """The rows of the markdown table under `heading` in REPORT.md."""
    lines = report.split(heading + "\n", 1)[1].lstrip("\n").splitlines()
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = []
    for line in lines[2:]:
        if not line.startswith("|"):
            break
        rows.append(dict(zip(header, (c.strip() for c in line.strip("|").split("|")), strict=True)))
    return rows


@pytest.mark.slow
def test_smoke_reproduction_writes_every_table_and_figure(smoke_data_dir, smoke_run_cache, tmp_path):
    out = tmp_path / "results"
    status = reproduce.main(["--data-dir", str(smoke_data_dir), "--scale", "smoke", "--out", str(out), "--jobs", "2",
                             "--cache", str(smoke_run_cache)])
    assert status == 0
    report = (out / "REPORT.md").read_text()
    assert "FAILED" not in report and "Workers that failed" not in report
    where = []
    for key in DEFAULT_TABLES:
        name = reproduce.table_module(key).NAME
        table_dir = out / name
        assert csv_rows(table_dir / f"{name}.csv"), f"{name}.csv has rows"
        markdown = (table_dir / f"{name}.md").read_text()
        assert markdown in report, f"REPORT.md has {name} as written, numbers and all"
        where.append(report.index(markdown))
        env = json.loads((table_dir / "environment.json").read_text())
        assert env["table"] == name and env["scale"] == "smoke"
    assert where == sorted(where), "REPORT.md has the tables in the paper's order"
    assert len(check_tables_hold_the_runs_numbers(out, smoke_run_cache, smoke_data_dir)) >= 8
    check_extra_files(out, smoke_data_dir, report)
    for section in ("## Orderings at a glance", "## Wall time per stage", "## Pre-training runs",
                    "## Speaker runs", "## Agent runs"):
        assert section in report
    for row in report_table(report, "## Agent runs"):  # its numbers are the runs' own
        metrics = cached_run(smoke_run_cache, row["key"])["val_metrics"]
        assert row["unseen SR"] == f"{metrics['val_unseen/SR']:.1f}" and row["unseen SPL"] == f"{metrics['val_unseen/SPL']:.1f}"
