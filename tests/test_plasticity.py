"""Why a warm start loses, the instruments: the learning curve of an agent run (fixed subsets,
step 0 to the last, curve.csv and its release), the encoder diagnostics (a step-by-step LSTM
that is the module itself, saturation that rises with the weights), the plasticity controls
(what each does to the warm tensors and their rates), and the statistics that compare rows
(hierarchical interval, P(A > B), crossover, mean over the run)."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from altr.agents.config import AgentConfig
from altr.agents.curve import CURVE_NAME, curve_subset, read_curve
from altr.agents.diagnostics import language_saturation
from altr.agents.plasticity import apply_warm_init, relative_rates
from altr.agents.trainer import AgentTask, train
from altr.eval.learning_curves import (
    crossover_interval,
    crossover_step,
    mean_over_run,
    mean_over_run_difference,
)
from altr.eval.paired import (
    bootstrap_difference,
    hierarchical_difference,
    probability_of_improvement,
)
from altr.models import LanguageEncoder, LanguageEncoderConfig
from altr.training import Distributed
from tests.test_agents import fake_encoders, smoke_cfg


def test_the_curve_subset_is_the_same_whatever_the_run():
    items = list(range(1000))
    picked = curve_subset(items, 50)
    assert picked == curve_subset(items, 50) and len(set(picked)) == 50 and picked == sorted(picked)
    assert curve_subset(items[:30], 50) == items[:30]


@pytest.fixture(scope="module")
def curve_run(smoke_data_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("curve")
    return train(smoke_cfg(smoke_data_dir, out, val_splits=("val_seen", "val_unseen"), curve_instructions=12,
                           eval_every=20, steps=50))


def test_a_curve_run_scores_every_split_from_step_0_to_the_last(curve_run):
    rows = read_curve(curve_run.out_dir / CURVE_NAME)
    assert sorted({r["step"] for r in rows}) == [0, 20, 40, 50]
    assert {r["split"] for r in rows} == {"train", "val_seen", "val_unseen"}
    for row in rows:
        assert 0 <= row["SR"] <= 100 and 0 <= row["SPL"] <= row["SR"] + 1e-9
        assert 0 <= row["visual/gates_above_3"] <= 1 and row["language/lstm_norm"] > 0
    start = [r for r in rows if r["step"] == 0]
    end = [r for r in rows if r["step"] == 50]
    assert start[0]["language/lstm_norm"] != end[0]["language/lstm_norm"]  # training moved the weights
    # the final evaluation still decodes the whole splits, not the curve subset
    assert set(curve_run.val_metrics) >= {"val_seen/SR", "val_unseen/SPL"}


def test_the_release_keeps_the_curve_the_features_and_the_diagnostics(curve_run, tmp_path):
    from altr.agents.release import release_run

    out = release_run(curve_run.out_dir, tmp_path / "release", "python -m altr.agents train ...")
    record = json.loads((out / "release.json").read_text())
    assert (out / CURVE_NAME).read_text() == (curve_run.out_dir / CURVE_NAME).read_text()
    assert len(record["features"]["digest"]) == 64
    assert record["encoder_diagnostics"]["start"]["step"] == 0 and record["encoder_diagnostics"]["end"]["step"] == 50
    final_train = [r for r in read_curve(out / CURVE_NAME) if r["step"] == 50 and r["split"] == "train"][0]
    assert record["train_subset"]["SR"] == pytest.approx(final_train["SR"])


def test_curve_settings_leave_what_the_agent_learns_alone(smoke_data_dir, tmp_path):
    """An evaluation decodes greedily without gradients and the loop reseeds every step, so a
    run with a curve ends with the weights of the same run without one."""
    from altr.training.checkpoint import state_digest

    plain = train(smoke_cfg(smoke_data_dir, tmp_path / "plain", steps=30, val_max_instructions=4))
    curved = train(smoke_cfg(smoke_data_dir, tmp_path / "curved", steps=30, val_max_instructions=4,
                             curve_instructions=6, eval_every=10))
    digest = lambda run: state_digest(torch.load(run.out_dir / "checkpoint.pt", weights_only=False)["model"])  # noqa: E731
    assert digest(plain) == digest(curved)


def test_the_step_by_step_lstm_is_the_encoder_and_saturation_grows_with_the_weights():
    encoder = LanguageEncoder(LanguageEncoderConfig(vocab_size=30, embed_dim=8, hidden=6, layers=2, out_dim=5),
                              generator=torch.Generator().manual_seed(0))

    class Holder(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.language = encoder

    model = Holder()
    tokens = torch.randint(1, 30, (4, 7), generator=torch.Generator().manual_seed(1))
    lengths = torch.tensor([7, 3, 5, 1])
    small = language_saturation(model, tokens, lengths)  # raises if the recomputation disagrees
    with torch.no_grad():
        for param in encoder.lstm.parameters():
            param.mul_(8.0)
    large = language_saturation(model, tokens, lengths)
    assert large["gates_above_3"] > small["gates_above_3"] and large["cell_tanh_above_0.95"] > small["cell_tanh_above_0.95"]
    with torch.no_grad():
        encoder.lstm.weight_hh_l1_reverse.add_(1.0)  # a recomputation that skipped this tensor would miss it
    language_saturation(model, tokens, lengths)


def _warm_task(smoke_data_dir, tmp_path, recipe: str, **extra) -> AgentTask:
    fake_encoders(smoke_data_dir, tmp_path / "pre")
    cfg = smoke_cfg(smoke_data_dir, tmp_path / recipe, warm_start="both", pretrained=str(tmp_path / "pre"),
                    warm_recipe=recipe, val_max_instructions=2, **extra)
    task = AgentTask(AgentConfig.from_dict(cfg.to_dict()), Distributed("cpu"))
    task.build(None)
    return task


def test_norm_matched_gives_each_warm_tensor_its_fresh_norm_and_keeps_its_direction(smoke_data_dir, tmp_path):
    as_pretrained = _warm_task(smoke_data_dir, tmp_path, "same-lr")
    matched = _warm_task(smoke_data_dir, tmp_path, "norm-matched")
    fresh = as_pretrained.model  # its encoders are the pre-trained ones; build a fresh reference
    from altr.agents.trainer import navigator_with
    from altr.data import view_orientations

    reference = dict(navigator_with(matched.cfg, matched.model.cfg.language, matched.model.cfg.visual,
                                    view_orientations(), None).named_parameters())
    for name, param in matched.model.named_parameters():
        original = dict(fresh.named_parameters())[name]
        if name.startswith(("language.lstm", "visual.cells")):
            assert float(param.detach().norm()) == pytest.approx(float(reference[name].detach().norm()), rel=1e-5)
            cosine = torch.nn.functional.cosine_similarity(param.flatten(), original.flatten(), dim=0)
            assert float(cosine) == pytest.approx(1.0, abs=1e-5)


def test_shrink_perturb_and_relative_rates_follow_their_formulas():
    warm, fresh = torch.nn.Linear(4, 3), torch.nn.Linear(4, 3)
    model, reference = torch.nn.ModuleDict({"language": warm}), torch.nn.ModuleDict({"language": fresh})
    before = {k: v.detach().clone() for k, v in model.named_parameters()}
    rates = relative_rates(model, reference, language=True, visual=False)
    assert rates["language.weight"] == pytest.approx(float(before["language.weight"].norm() / fresh.weight.norm()))
    apply_warm_init(model, reference, "shrink-perturb", language=True, visual=False, shrink_lambda=0.4, perturb_sigma=0.1)
    torch.testing.assert_close(warm.weight.detach(), 0.4 * before["language.weight"] + 0.1 * fresh.weight.detach())
    with pytest.raises(ValueError, match="warm_init must be one of"):
        apply_warm_init(model, reference, "rescale", language=True, visual=False)


def test_relative_lr_gives_each_warm_tensor_its_own_rate(smoke_data_dir, tmp_path):
    task = _warm_task(smoke_data_dir, tmp_path, "relative-lr")
    warm_groups = task.optimizer.param_groups[1:]
    assert len(warm_groups) == len(list(task.model.language.parameters())) + len(list(task.model.visual.parameters()))
    factors = task.rate_factors
    names = [n for n, p in task.model.named_parameters() if n.startswith(("language.", "visual."))]
    for name, group in zip(names, warm_groups, strict=True):
        assert group["lr"] == pytest.approx(task.cfg.lr_pretrained * factors[name])
    assert len({round(g["lr"], 12) for g in warm_groups}) > 1


def test_plasticity_fields_need_a_warm_start():
    with pytest.raises(ValueError, match="act on warm-started encoders"):
        AgentConfig.preset("smoke", warm_init="norm-matched")
    with pytest.raises(ValueError, match="warm_init must be one of"):
        AgentConfig.preset("smoke", warm_start="both", pretrained="p", warm_init="rescaled")


def test_the_hierarchical_interval_is_the_episode_one_for_one_seed_and_wider_with_spread_seeds():
    rng = np.random.default_rng(0)
    a, b = 100.0 * (rng.random((1, 400)) < 0.5), 100.0 * (rng.random((1, 400)) < 0.4)
    one = hierarchical_difference(a, b)
    episodes = bootstrap_difference(a[0], b[0])
    assert (one.low, one.high) == pytest.approx((episodes.low, episodes.high))
    scores = rng.normal(50.0, 20.0, (1, 4000))
    spread_a = scores + np.array([[-10.0], [0.0], [10.0]])  # three seeds far apart: their spread must show
    spread_b = np.repeat(scores, 3, axis=0)
    wide = hierarchical_difference(spread_a, spread_b)
    fixed = bootstrap_difference(spread_a.mean(0), spread_b.mean(0))
    assert wide.high - wide.low > 2 * (fixed.high - fixed.low) and wide.low < 0 < wide.high
    assert probability_of_improvement([3.0, 1.0], [2.0, 2.0, 1.0]) == pytest.approx(3.5 / 6)  # 3 > 2, 2, 1; 1 ties 1


def test_the_crossover_is_where_the_cold_curve_overtakes_for_good():
    steps = np.array([0.0, 250.0, 500.0, 750.0])
    warm = np.array([10.0, 20.0, 25.0, 26.0])
    cold = np.array([5.0, 15.0, 27.0, 30.0])
    assert crossover_step(steps, warm, cold) == pytest.approx(250 + 250 * 5 / 7)
    assert crossover_step(steps, cold, warm) is None  # the first row still leads at the end
    assert crossover_step(steps, warm - 20, cold) == 0.0
    interval = crossover_interval(steps, np.stack([warm, warm + 1]), np.stack([cold, cold + 1]))
    assert interval["low"] <= interval["step"] <= interval["high"] and interval["still_leading"] == 0.0
    assert mean_over_run(steps, np.array([[0.0, 10.0, 10.0, 10.0]]))[0] == pytest.approx((5 * 250 + 2 * 2500) / 750)
    diff = mean_over_run_difference(steps, np.stack([warm, warm]), np.stack([cold, cold]))
    assert diff.mean == pytest.approx(float(mean_over_run(steps, warm[None])[0] - mean_over_run(steps, cold[None])[0]))
