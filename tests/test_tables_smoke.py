"""Table 3 and Figure 3 end to end on a generated smoke world, with the real trainer, the
real validation AUC and the real alignment matrix. The fast test shrinks the smoke preset
further (a few steps) since it checks the plumbing, not learning; the slow one runs the
table script's command line at the smoke scale."""

from __future__ import annotations

import csv
import dataclasses
import json

import matplotlib.image
import numpy as np
import pytest

from paper_tables import figure3_alignment, table3_tasks
from paper_tables.common import TableOptions
from paper_tables.run_cache import RunCache, pretrain_config


def tiny_config(options, tasks, negatives):
    cfg = pretrain_config(options, tasks, negatives)
    return dataclasses.replace(cfg, steps=6, batch_instructions=4, log_every=2,
                               checkpoint_every=6, val_max_instructions=12, progress=False,
                               text_hidden=8, text_out=8, visual_hidden=8, attn_dim=8,
                               cross_dim=8)


def test_table3_and_figure3_run_end_to_end_and_share_the_cma_run(smoke_data_dir, tmp_path):
    options = TableOptions(data_dir=smoke_data_dir, out=tmp_path / "table3",
                           cache_dir=tmp_path / "runs", scale="smoke", device="cpu")
    cache = RunCache(options.cache_dir, make_config=tiny_config)
    result = table3_tasks.run(options, cache)
    assert not any(r["reused"] for r in result.runs)  # a fresh cache trains every row
    assert [row["training"] for row in result.rows] == ["CMA", "NVS", "CMA+NVS"]
    for row in result.rows:
        for column in ("ours_val_seen", "ours_val_unseen"):
            assert 0.0 <= row[column] <= 100.0
    assert [row["score"] for row in result.rows] == ["cma", "nvs", "cma"]
    with result.files["csv"].open() as handle:
        assert len(list(csv.DictReader(handle))) == 3
    env = json.loads(result.files["environment"].read_text())
    assert len(env["runs"]) == 3 and env["device"] == "cpu"

    fig_options = dataclasses.replace(options, out=tmp_path / "figure3")
    figure = figure3_alignment.run(fig_options, cache, split="val_seen", index=0, n_pairs=3)
    runs = {r["label"]: r for r in figure.runs}
    assert runs["cma/PS+PR+RW"]["reused"] and not runs["cma/PS"]["reused"]
    matrix = np.load(fig_options.out / "figure3_alignment_all.npy")
    assert matrix.ndim == 2 and np.isfinite(matrix).all()
    image = matplotlib.image.imread(figure.files["png"])
    width, height = figure3_alignment.FIGSIZE
    assert image.shape[:2] == (round(height * figure3_alignment.DPI),
                               round(width * figure3_alignment.DPI))
    for row in figure.rows:
        assert -1.0 <= row["diagonality_mean"] <= 1.0 and row["n_pairs"] == 3


@pytest.mark.slow
def test_table3_script_at_smoke_scale_trains_once(smoke_data_dir, smoke_run_cache, tmp_path):
    """On the session's run cache, which the smoke reproduction fills too: each of the
    script's runs is trained once, by whichever process asks first, and read back after."""
    argv = ["--data-dir", str(smoke_data_dir), "--scale", "smoke", "--out",
            str(tmp_path / "out"), "--cache", str(smoke_run_cache), "--device", "cpu"]
    first = table3_tasks.main(argv)
    again = table3_tasks.main(argv)
    assert all(r["reused"] for r in again.runs)
    assert [(r["key"], r["wall_s"]) for r in again.runs] == [(r["key"], r["wall_s"]) for r in first.runs]
    assert [r["ours_val_seen"] for r in again.rows] == [r["ours_val_seen"] for r in first.rows]
