"""Paired statistics of two agent rows: McNemar against the binomial test, the bootstrap
interval and its verdict, and the compare command on results files of the smoke world."""

from __future__ import annotations

import json

import numpy as np
import pytest
from scipy.stats import binomtest

from altr.agents.env import PanoramicEnv
from altr.agents.random_agent import random_trajectories
from altr.data import DataDir, FeatureTable
from altr.eval.compare import main as compare_main
from altr.eval.paired import bootstrap_difference, compare_rows, mcnemar


@pytest.mark.parametrize("a_only,b_only", [(0, 0), (3, 9), (40, 25), (12, 12)])
def test_mcnemar_is_the_exact_binomial_test_on_discordant_pairs(a_only, b_only):
    both, neither = 30, 17
    a = np.array([1] * a_only + [0] * b_only + [1] * both + [0] * neither, dtype=bool)
    b = np.array([0] * a_only + [1] * b_only + [1] * both + [0] * neither, dtype=bool)
    test = mcnemar(a, b)
    assert (test.a_only, test.b_only) == (a_only, b_only)
    expected = binomtest(a_only, a_only + b_only).pvalue if a_only + b_only else 1.0
    assert test.p_value == pytest.approx(expected)


def test_bootstrap_verdicts_follow_the_sign_of_a_clear_difference():
    rng = np.random.Generator(np.random.PCG64(1))
    base = rng.random(2000)
    better = bootstrap_difference(base + 0.1, base)
    assert better.low > 0 and better.verdict() == "holds" and better.mean == pytest.approx(0.1)
    assert bootstrap_difference(base, base + 0.1).verdict() == "fails"
    noise = bootstrap_difference(base + rng.normal(0, 0.5, 2000), base)
    assert noise.low < noise.mean < noise.high
    same = bootstrap_difference(base, rng.permutation(base))
    assert same.verdict() == "inconclusive" and bootstrap_difference(base, base, seed=3) == bootstrap_difference(base, base, seed=3)
    with pytest.raises(ValueError, match="one length"):
        bootstrap_difference(base, base[:10])


def test_compare_rows_averages_seeds_per_episode_and_refuses_other_episodes():
    def seed(success):
        s = np.asarray(success, dtype=float)
        return {"success": s, "spl": s * 0.5}
    result = compare_rows([seed([1, 1, 0, 1]), seed([1, 0, 0, 1])], [seed([0, 0, 0, 1]), seed([0, 0, 0, 1])])
    assert result["a"]["SR"] == [75.0, 50.0] and result["b"]["SR_mean"] == 25.0
    assert result["SR_difference"]["mean"] == pytest.approx(37.5)
    assert result["SPL_difference"]["mean"] == pytest.approx(18.75)
    assert [m["a_only"] for m in result["mcnemar_per_seed"]] == [2, 1]
    with pytest.raises(ValueError, match="different episode counts"):
        compare_rows([seed([1, 0])], [seed([1, 0, 1])])


def test_compare_command_scores_results_files_of_each_run(smoke_data_dir, tmp_path, capsys):
    data = DataDir(smoke_data_dir)
    instr = data.instructions("val_seen")
    table = FeatureTable(data.features("objects"), data.world, sorted(data.scans("val_seen")), 64)
    env = PanoramicEnv(data.world, table, max_steps=10)
    runs = []
    for s in range(3):
        run = tmp_path / f"random-seed{s}"
        run.mkdir()
        (run / "results_val_seen.json").write_text(json.dumps(random_trajectories(env, instr, seed=s)))
        runs.append(run)
    # The shortest path as row A: it succeeds on every episode
    oracle = tmp_path / "oracle"
    oracle.mkdir()
    (oracle / "results_val_seen.json").write_text(json.dumps(
        [{"instr_id": i.instr_id, "trajectory": [[v, 0.0, 0.0] for v in i.path]} for i in instr]))
    out = tmp_path / "cmp.json"
    assert compare_main(["--a", str(oracle), "--b", *map(str, runs), "--split", "val_seen", "--data-dir",
                         str(smoke_data_dir), "--claim", "the shortest path beats a random walk", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    result = json.loads(out.read_text())
    assert result["a"]["SR"] == [100.0] and result["b"]["seeds"] == 3 and result["verdict"] == "holds"
    assert "**holds**" in text and "the shortest path beats a random walk" in text
    assert compare_main(["--a", str(tmp_path / "missing"), "--b", str(runs[0]), "--split", "val_seen",
                         "--data-dir", str(smoke_data_dir)]) == 1
    assert "no results file of split 'val_seen'" in capsys.readouterr().err
