"""`altr_core.mine_negatives` on the 4,675 real R2R train paths (paper setting 4 PS / 3 RW /
3 PR, 5 m): every guarantee, no shortfall that exhaustive search could fill, thread-count
independence, and agreement in counts with the pure-Python reference."""

from __future__ import annotations

import json

import pytest
from support.mining_checks import shortfalls, violations

import altr_core
from altr.bench.reference_mining import TablesCache, mine_negatives_reference


@pytest.fixture(scope="module")
def train_positives(real_data_dir):
    records = json.loads((real_data_dir / "R2R" / "R2R_train.json").read_text())
    return [(r["scan"], r["path"]) for r in records]


@pytest.fixture(scope="module")
def tables(real_world):
    return TablesCache(real_world)


@pytest.fixture(scope="module")
def mined(real_world, train_positives):
    return altr_core.mine_negatives(real_world, train_positives, seed=0, threads=2)


def test_train_negatives_meet_every_guarantee(real_world, train_positives, mined, tables):
    assert len(train_positives) == 4675
    assert violations(real_world, train_positives, mined, tables=tables) == []


def test_train_counts_fall_short_only_where_nothing_else_exists(
        real_world, train_positives, mined, tables):
    assert shortfalls(real_world, train_positives, mined, tables=tables) == []
    # the real graphs are generous: almost every path gets all ten
    arrays = altr_core.mine_negatives_arrays(real_world, train_positives, seed=0)
    full = (arrays.counts == [4, 3, 3]).all(axis=1).mean()
    assert full > 0.95, full
    assert arrays.paths == [path for _, _, path in mined]


def test_thread_count_does_not_change_train_negatives(real_world, train_positives, mined):
    assert altr_core.mine_negatives(real_world, train_positives, seed=0, threads=1) == mined


def test_reference_agrees_on_counts_for_a_sample_of_scans(real_world, train_positives, tables):
    # Whole scans, so path substitution sees the same candidates in both implementations.
    scans = sorted({scan for scan, _ in train_positives})[:8]
    batch = [p for p in train_positives if p[0] in scans]
    rust = altr_core.mine_negatives(real_world, batch, seed=3)
    python = mine_negatives_reference(real_world, batch, seed=3)
    assert violations(real_world, batch, python, tables=tables) == []
    assert [(i, k) for i, k, _ in python] == [(i, k) for i, k, _ in rust]


@pytest.mark.slow
def test_reference_agrees_on_counts_for_all_train_paths(
        real_world, train_positives, mined, tables):
    python = mine_negatives_reference(real_world, train_positives, seed=0)
    assert violations(real_world, train_positives, python, tables=tables) == []
    assert [(i, k) for i, k, _ in python] == [(i, k) for i, k, _ in mined]
