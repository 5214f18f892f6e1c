"""`python -m altr.bench train`: the time accounting over a training history."""

from __future__ import annotations

import pytest

from altr.bench.train import history_totals, report


def test_history_totals_turn_per_step_means_into_totals():
    # Entries are per-step means over their window: steps 1-10, then 11-20 (log_every 10).
    history = [{"step": 10, "loss": 2.0, "pairs_per_s": 100.0, "data_s": 0.05, "model_s": 0.05},
               {"step": 20, "loss": 1.0, "pairs_per_s": 400.0, "data_s": 0.1, "model_s": 0.2}]
    totals = history_totals(history)
    assert totals["data_s"] == pytest.approx(1.5) and totals["model_s"] == pytest.approx(2.5)
    assert totals["data_share"] == pytest.approx(1.5 / 4.0)
    # 100 pairs/s for 1 s and 400 pairs/s for 3 s: 1300 pairs in 4 s.
    assert totals["pairs_per_s"] == pytest.approx(1300.0 / 4.0)
    assert totals["steps"] == 20
    with pytest.raises(ValueError, match="does not follow"):
        history_totals(history[::-1])


def test_history_totals_rejects_an_untimed_history():
    with pytest.raises(ValueError, match="empty"):
        history_totals([])
    with pytest.raises(ValueError, match="no recorded time"):
        history_totals([{"step": 1, "loss": 1.0, "pairs_per_s": 1.0, "data_s": 0.0,
                         "model_s": 0.0}])


def test_report_prints_throughput_and_the_mining_share():
    bench = {"config": {"scale": "smoke", "steps": 5, "batch_instructions": 8,
                        "device": "cpu", "data_dir": "/w"},
             "train_wall_s": 3.0, "pairs_per_s": 250.0, "data_s": 0.2, "model_s": 1.8,
             "data_share": 0.1, "mining_s": 0.05, "instructions": 300.0,
             "negatives": 3000.0, "model_epoch_s": 67.5,
             "mining_share_of_epoch": 0.05 / 67.55}
    text = report(bench)
    assert "250.0 pairs/s" in text and "0.07 % of an epoch" in text
