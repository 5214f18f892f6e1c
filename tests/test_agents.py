"""Navigation agents: learning rules on hand-made rollouts, the RCM schedule, warm start,
bit-exact resume, smoke-scale SF and RCM training against the random agent, and the
evaluate command."""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import torch
from support.pinned import assert_pinned

from altr.agents.config import AgentConfig
from altr.agents.env import PanoramicEnv
from altr.agents.losses import discounted_returns, imitation_loss, reinforce_losses
from altr.agents.navigator import move_inputs
from altr.agents.random_agent import random_trajectories
from altr.agents.trainer import AgentTask, rcm_phase, train
from altr.data import DataDir, FeatureTable
from altr.eval import evaluate, evaluate_results_file
from altr.models import (
    LanguageEncoder,
    LanguageEncoderConfig,
    VisualEncoder,
    VisualEncoderConfig,
    save_encoders,
)
from altr.models.sizes import SCALE_SIZES
from altr.training import Distributed, read_checkpoint, weights_digest


def test_discounted_returns_on_a_hand_made_rollout():
    rewards = torch.tensor([[1.0, 2.0, 4.0, 9.0], [3.0, 5.0, 0.0, 0.0]])
    mask = torch.tensor([[True, True, True, False], [True, True, False, False]])
    got = discounted_returns(rewards, mask, 0.5)
    torch.testing.assert_close(got, torch.tensor([[1 + 1 + 1.0, 2 + 2.0, 4.0, 0.0], [5.5, 5.0, 0.0, 0.0]]))
    with pytest.raises(ValueError, match="gamma"):
        discounted_returns(rewards, mask, 1.5)


def test_reinforce_pushes_up_actions_with_positive_advantage():
    logit = torch.zeros(1, 1, 2, requires_grad=True)
    log_p = torch.log_softmax(logit, -1)[..., 0]  # action 0 taken
    parts = reinforce_losses(log_p, torch.zeros(1, 1), torch.tensor([[0.5]]), torch.tensor([[2.0]]),
                             torch.tensor([[True]]))
    parts["policy"].backward()
    assert logit.grad[0, 0, 0] < 0 < logit.grad[0, 0, 1]  # descent raises logit 0
    assert parts["value"].item() == pytest.approx(1.5**2)


def test_imitation_loss_ignores_steps_that_did_not_act():
    logits = torch.tensor([[[0.0, math.log(3.0)], [5.0, -5.0]]])
    loss = imitation_loss(logits, torch.tensor([[1, 1]]), torch.tensor([[True, False]]))
    assert loss.item() == pytest.approx(-math.log(0.75))


def test_move_inputs_follow_the_pretraining_convention():
    orient = np.array([[[0.0, 1.0, 0.5, 0.9], [1.0, 0.0, 0.0, 1.0]]], dtype=np.float32).repeat(2, 0)
    got = move_inputs(np.array([1, -1]), orient)
    np.testing.assert_array_equal(got, [[1, 0, 0, 0], [0, 0, 0, 1]])


def test_rcm_schedule_decays_the_behaviour_cloning_batches():
    cfg = AgentConfig(bc_warmup_steps=2, bc_k0=2.0, bc_k_decay=0.5)
    phases, pg, since = [], 0, 0
    for step in range(9):
        phase = rcm_phase(cfg, step, pg, since)
        phases.append(phase)
        if phase == "pg":
            pg, since = pg + 1, 0
        elif step >= cfg.bc_warmup_steps:
            since += 1
    # warm-up, then K = 2, 1, 0, 0 ... behaviour-cloning batches before each PG batch
    assert phases == ["bc", "bc", "bc", "bc", "pg", "bc", "pg", "pg", "pg"]


def smoke_cfg(smoke_data_dir, out, **overrides) -> AgentConfig:
    overrides.setdefault("val_splits", ("val_unseen",))
    return AgentConfig.preset("smoke", data_dir=str(smoke_data_dir), out_dir=str(out), progress=False, **overrides)


def random_sr(smoke_data_dir, split: str, n: int, max_steps: int) -> float:
    """The random agent's SR on the same instructions, averaged over 3 seeds."""
    data = DataDir(smoke_data_dir)
    instr = data.instructions(split)[:n]
    table = FeatureTable(data.features("objects"), data.world, sorted(data.scans(split)), 1024)
    env = PanoramicEnv(data.world, table, max_steps=max_steps)
    return float(np.mean([evaluate(data.world, instr, [t["trajectory"] for t in random_trajectories(env, instr, seed=s)])["SR"]
                          for s in range(3)]))


BOTH = ("val_seen", "val_unseen")


@pytest.fixture(scope="module")
def sf_run(smoke_data_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("sf")
    return train(smoke_cfg(smoke_data_dir, out, agent="sf", val_splits=BOTH))


@pytest.fixture(scope="module")
def rcm_run(smoke_data_dir, tmp_path_factory):
    out = tmp_path_factory.mktemp("rcm")
    return train(smoke_cfg(smoke_data_dir, out, agent="rcm", val_splits=BOTH))


@pytest.mark.parametrize("agent", ["sf", "rcm"])
def test_the_smoke_runs_train_as_pinned(agent, sf_run, rcm_run):
    assert_pinned(agent, (sf_run if agent == "sf" else rcm_run).out_dir)


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["sf", "rcm"])
def test_smoke_training_beats_the_random_agent(agent, smoke_data_dir, sf_run, rcm_run):
    result = sf_run if agent == "sf" else rcm_run
    cfg = result.config
    # SR over the first 60 instructions of both validation splits, the random agent's the same way
    floor = np.mean([random_sr(smoke_data_dir, split, cfg.val_max_instructions, cfg.max_steps) for split in BOTH])
    trained = np.mean([result.val_metrics[f"{split}/SR"] for split in BOTH])
    assert trained > floor + 2.0, (result.val_metrics, floor)
    assert {"reward", "success", "episodes_per_s", "env_share"} <= set(result.history[-1])
    if agent == "rcm":
        assert 0 < result.history[-1]["pg_fraction"] < 1  # interleaved behaviour cloning and PG


@pytest.mark.slow
def test_evaluate_writes_a_results_file_that_altr_eval_scores(sf_run, smoke_data_dir, tmp_path, capsys):
    from altr.agents.__main__ import main

    results = tmp_path / "val_unseen.json"
    assert main(["evaluate", str(sf_run.out_dir), "--split", "val_unseen", "--data-dir", str(smoke_data_dir),
                 "--results", str(results)]) == 0
    printed = json.loads(capsys.readouterr().out)
    items = json.loads(results.read_text())
    assert len(items) == len(DataDir(smoke_data_dir).instructions("val_unseen"))
    assert all(len(step) == 3 for item in items for step in item["trajectory"])
    assert printed["SR"] == pytest.approx(evaluate_results_file(results, "val_unseen", smoke_data_dir)["SR"])
    # and by hand: success is a last viewpoint within 3 m (geodesic) of the reference goal
    world = DataDir(smoke_data_dir).world
    by_id = {item["instr_id"]: item["trajectory"][-1][0] for item in items}
    hand = [world.distances(i.scan)[world.index_of(i.scan, by_id[i.instr_id]), world.index_of(i.scan, i.path[-1])] < 3.0
            for i in DataDir(smoke_data_dir).instructions("val_unseen")]
    assert printed["SR"] == pytest.approx(100 * float(np.mean(hand)))
    test_file = tmp_path / "test.json"
    assert main(["evaluate", str(sf_run.out_dir), "--split", "test", "--data-dir", str(smoke_data_dir),
                 "--results", str(test_file)]) == 0
    assert "no score" in capsys.readouterr().out
    assert len(json.loads(test_file.read_text())) == len(DataDir(smoke_data_dir).instructions("test"))


@pytest.mark.slow
def test_a_finished_run_leaves_results_files_that_score_as_its_final_metrics(sf_run, smoke_data_dir):
    from altr.agents.trainer import results_file_name
    from altr.eval import METRIC_KEYS

    cfg = sf_run.config
    for split in BOTH:
        results = sf_run.out_dir / results_file_name(split)
        items = json.loads(results.read_text())
        assert len(items) == cfg.val_max_instructions
        ids = {i.instr_id for i in DataDir(smoke_data_dir).instructions(split)[: cfg.val_max_instructions]}
        assert {item["instr_id"] for item in items} == ids
        from altr.eval import evaluate

        instr = DataDir(smoke_data_dir).instructions(split)[: cfg.val_max_instructions]
        by_id = {item["instr_id"]: [step[0] for step in item["trajectory"]] for item in items}
        rescored = evaluate(DataDir(smoke_data_dir).world, instr, [by_id[i.instr_id] for i in instr])
        for key in METRIC_KEYS:
            assert sf_run.val_metrics[f"{split}/{key}"] == pytest.approx(rescored[key]), key


@pytest.mark.parametrize("agent", ["sf", "rcm"])
def test_resume_is_bit_exact(agent, smoke_data_dir, tmp_path, monkeypatch):
    tiny = dict(agent=agent, steps=6, checkpoint_every=3, log_every=3, bc_warmup_steps=2, bc_k0=1.0,
                val_max_instructions=4, batch_size=4)
    whole = train(smoke_cfg(smoke_data_dir, tmp_path / "whole", **tiny))
    from altr.training import TrainingStopped

    with pytest.raises(TrainingStopped):
        train(smoke_cfg(smoke_data_dir, tmp_path / "split", **tiny), stop_at_step=3)
    assert read_checkpoint(tmp_path / "split", "altr-agent/1")["step"] == 3
    # Determinism would make a silent restart from scratch look the same: count the steps
    # the resumed run trains (3 of 6, so it started from the checkpoint).
    steps = []
    original = AgentTask.train_step
    monkeypatch.setattr(AgentTask, "train_step", lambda self: steps.append(self.step) or original(self))
    resumed = train(smoke_cfg(smoke_data_dir, tmp_path / "split", **tiny))
    assert steps == [3, 4, 5]
    timing = {"episodes_per_s", "env_share"}  # wall-clock scalars differ; everything else must not
    # As JSON text: exact floats, and a NaN (no policy episode in a behaviour-cloning window)
    # equals a NaN, which == on floats would refuse.
    strip = lambda history: json.dumps([{k: v for k, v in h.items() if k not in timing} for h in history])  # noqa: E731
    assert strip(resumed.history) == strip(whole.history) and resumed.val_metrics == whole.val_metrics
    a = read_checkpoint(tmp_path / "whole", "altr-agent/1")["model"]
    b = read_checkpoint(tmp_path / "split", "altr-agent/1")["model"]
    assert all(torch.equal(a[k], b[k]) for k in a)
    if agent == "rcm":
        assert any(h["pg_fraction"] > 0 for h in whole.history)


def fake_encoders(smoke_data_dir, directory, feature_dim=None, move_input="previous", **sizes):
    """Randomly initialised towers saved as a pre-training's encoders/, at the smoke scale's
    sizes (altr.models.sizes) unless `sizes` (EncoderSizes names) say otherwise."""
    data = DataDir(smoke_data_dir)
    vocab = data.vocab()
    dim = feature_dim or data.features("objects").dim
    size = {**SCALE_SIZES["smoke"], **sizes}
    gen = torch.Generator().manual_seed(7)
    language = LanguageEncoder(LanguageEncoderConfig(vocab_size=len(vocab), embed_dim=300, hidden=size["text_hidden"],
                                                     layers=size["text_layers"], out_dim=size["text_out"]), generator=gen)
    from altr.data import view_orientations

    visual = VisualEncoder(VisualEncoderConfig(feature_dim=dim, hidden=size["visual_hidden"], layers=size["visual_layers"],
                                               attn_dim=size["attn_dim"], move_dim=4),
                           view_orientations(), generator=gen)
    save_encoders(language, visual, list(vocab.tokens), directory / "encoders", feature_source="objects",
                  move_input=move_input)
    return language, visual


@pytest.mark.parametrize("warm", ["language", "visual", "both"])
def test_warm_start_loads_the_pretrained_encoders(warm, smoke_data_dir, tmp_path):
    language, visual = fake_encoders(smoke_data_dir, tmp_path / "pre")
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", warm_start=warm, pretrained=str(tmp_path / "pre"),
                    val_max_instructions=2)
    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    same_language = weights_digest(task.model.language) == weights_digest(language)
    same_visual = weights_digest(task.model.visual) == weights_digest(visual)
    assert same_language == (warm in ("language", "both")) and same_visual == (warm in ("visual", "both"))
    lrs = sorted(g["lr"] for g in task.optimizer.param_groups)
    assert lrs == [cfg.lr_pretrained, cfg.lr]
    task.train_step()  # the warm-started navigator trains


def test_warm_start_refuses_mismatched_encoders(smoke_data_dir, tmp_path):
    fake_encoders(smoke_data_dir, tmp_path / "pre", feature_dim=3)
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", warm_start="visual", pretrained=str(tmp_path / "pre"))
    with pytest.raises(ValueError, match="visual encoder reads 3-d features"):
        AgentTask(cfg, Distributed("cpu")).build(None)
    with pytest.raises(FileNotFoundError, match="neither a pre-training run"):
        AgentTask(smoke_cfg(smoke_data_dir, tmp_path / "r2", warm_start="both", pretrained=str(tmp_path)),
                  Distributed("cpu")).build(None)
    with pytest.raises(ValueError, match="needs `pretrained`"):
        smoke_cfg(smoke_data_dir, tmp_path, warm_start="both")


def test_warm_start_refuses_an_encoder_pretrained_with_another_move_input(smoke_data_dir, tmp_path):
    fake_encoders(smoke_data_dir, tmp_path / "pre", move_input="next")
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", warm_start="visual", pretrained=str(tmp_path / "pre"))
    with pytest.raises(ValueError, match="pre-trained with move input 'next', this agent uses 'previous'"):
        AgentTask(cfg, Distributed("cpu")).build(None)
    ok = smoke_cfg(smoke_data_dir, tmp_path / "ok", warm_start="visual", pretrained=str(tmp_path / "pre"),
                   move_input="next")
    AgentTask(ok, Distributed("cpu")).build(None)


@pytest.mark.parametrize(("warm", "sizes", "named"), [("language", dict(text_layers=2), "text_layers: this config's 1, "
                                                                     "the pre-trained encoder's 2"),
                                                        ("visual", dict(attn_dim=16), "attn_dim: this config's 32"),
                                                        ("both", dict(text_out=48, visual_hidden=80),
                                                         "text_out: this config's 64, the pre-trained encoder's 48; "
                                                         "visual_hidden: this config's 64")])
def test_warm_start_refuses_encoders_of_other_sizes_naming_the_field(warm, sizes, named, smoke_data_dir, tmp_path):
    fake_encoders(smoke_data_dir, tmp_path / "pre", **sizes)
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", warm_start=warm, pretrained=str(tmp_path / "pre"))
    with pytest.raises(ValueError, match=f"other sizes than this agent \\({named}"):
        AgentTask(cfg, Distributed("cpu")).build(None)
    if warm != "both":  # the tower that is not warm-started is the agent's own: its sizes are free
        other = "visual" if warm == "language" else "language"
        AgentTask(smoke_cfg(smoke_data_dir, tmp_path / "ok", warm_start=other, pretrained=str(tmp_path / "pre")),
                  Distributed("cpu")).build(None)


def test_agent_and_pretraining_presets_share_the_encoder_sizes():
    from altr.models.sizes import ENCODER_FIELDS
    from altr.pretrain.config import PretrainConfig

    for scale in SCALE_SIZES:
        agent, pretraining = AgentConfig.preset(scale), PretrainConfig.preset(scale)
        assert [getattr(agent, f) for f in ENCODER_FIELDS] == [getattr(pretraining, f) for f in ENCODER_FIELDS], scale
        assert agent.embed_dim == pretraining.embed_dim, scale


def test_agent_and_pretraining_presets_share_the_move_input():
    from altr.agents.config import PRESETS as AGENT_PRESETS
    from altr.pretrain.config import PRESETS as PRETRAIN_PRESETS
    from altr.pretrain.config import PretrainConfig

    for scale in AGENT_PRESETS:
        agent = AgentConfig.preset(scale)
        if scale in PRETRAIN_PRESETS:
            assert agent.move_input == PretrainConfig.preset(scale).move_input == "previous", scale


@pytest.mark.parametrize("move_input", ["previous", "next"])
def test_the_navigator_state_is_the_pretraining_recurrence_over_the_visited_path(move_input, smoke_data_dir, tmp_path):
    """Teacher-forced along a path, the navigator's LSTM state before each decision is what
    the visual encoder computes over that path in pre-training (PathGeometry under the same
    move input): with "previous" the state at the decision of step t has read the views of
    t; with "next" (the ablation) the decision at t reads the state of step t - 1."""
    from altr.agents.env import Episode
    from altr.agents.rollout import rollout
    from altr.agents.trainer import encode
    from altr.data.orientation import PathGeometry

    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", move_input=move_input, val_max_instructions=2)
    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    model, data = task.model.eval(), task.agent_data
    assert model.cfg.updates_first == (move_input == "previous")
    instruction = next(i for i in data.data.instructions("train") if len(i.path) >= 4)
    seen: list[torch.Tensor] = []
    act = model.act

    def spy(text, text_mask, state, *args):
        out = act(text, text_mask, state, *args)
        seen.append((out.state if out.state is not None else state)[-1][0][0].detach())
        return out

    model.act = spy  # type: ignore[method-assign]
    tokens, lengths = encode(data.vocab, [instruction.text], cfg.max_tokens)
    with torch.no_grad():
        rollout(model, data.env, [Episode.from_instruction(instruction)], tokens, lengths, "teacher")
    path = [step[0] for step in data.env.trajectories()[0]["trajectory"]]
    path = [vp for k, vp in enumerate(path) if k == 0 or vp != path[k - 1]]
    assert path[0] == instruction.path[0] and path[-1] == instruction.path[-1] and len(seen) == len(path)
    views, moves = PathGeometry(data.data.world, "arrival", move_input).inputs(instruction.scan, path, instruction.heading)
    features = np.stack([data.table.store.get(instruction.scan, vp) for vp in path])
    with torch.no_grad():
        encoded, _, _ = model.visual(torch.as_tensor(features)[None], torch.ones(1, len(path)),
                                     torch.as_tensor(views)[None], torch.as_tensor(moves)[None])
    expected = encoded[0] if move_input == "previous" else torch.cat([torch.zeros_like(encoded[0, :1]), encoded[0, :-1]])
    torch.testing.assert_close(torch.stack(seen), expected, atol=1e-5, rtol=1e-4)


def test_mixed_rule_adds_imitation_to_every_policy_gradient_batch(smoke_data_dir, tmp_path):
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", rcm_rule="mixed", bc_warmup_steps=1, batch_size=4,
                    val_max_instructions=2)
    assert [rcm_phase(cfg, s, 0, 0) for s in range(3)] == ["bc", "mixed", "mixed"]
    assert rcm_phase(dataclasses.replace(cfg, rcm_rule="imitation"), 5, 0, 0) == "bc"
    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    task.train_step()
    both = task.train_step()
    assert both["pg"] == 1.0 and both["policy_steps"] == 1.0
    # weights: with no imitation the loss is the policy-gradient loss alone, and the two differ
    task2 = AgentTask(dataclasses.replace(cfg, out_dir=str(tmp_path / "r2"), il_weight=0.0), Distributed("cpu"))
    task2.build(None)
    task2.train_step()
    assert task2.train_step()["loss"] != pytest.approx(both["loss"])


def test_standardised_advantage_has_unit_scale_and_keeps_its_sign():
    log_p = torch.zeros(1, 3, requires_grad=True)
    returns, values = torch.tensor([[10.0, 0.0, -20.0]]), torch.zeros(1, 3)
    mask = torch.tensor([[True, True, True]])
    plain = reinforce_losses(log_p, torch.zeros(1, 3), values, returns, mask)["policy"]
    scaled = reinforce_losses(log_p, torch.zeros(1, 3), values, 100 * returns, mask, standardise=True)["policy"]
    same = reinforce_losses(log_p, torch.zeros(1, 3), values, returns, mask, standardise=True)["policy"]
    assert scaled.item() == pytest.approx(same.item())  # the reward's unit no longer matters
    assert same.item() == pytest.approx(plain.item() / returns.std().item())


def test_train_command_runs_and_refuses_bad_arguments(smoke_data_dir, tmp_path, capsys):
    from altr.agents.__main__ import main

    out = tmp_path / "run"
    assert main(["train", "--agent", "rcm", "--scale", "smoke", "--data-dir", str(smoke_data_dir), "--out", str(out),
                 "--steps", "2", "--set", "batch_size=4", "--set", "val_max_instructions=3",
                 "--set", "progress=false"]) == 0
    printed = json.loads(capsys.readouterr().out)
    assert printed["config"]["agent"] == "rcm" and "val_unseen/SR" in printed["val_metrics"]
    assert (out / "checkpoint.pt").is_file() and (out / "scalars.csv").is_file()
    with pytest.raises(SystemExit):
        main(["train", "--agent", "sf", "--warm-start", "both", "--data-dir", str(smoke_data_dir), "--out", str(out)])
    assert "needs --pretrained" in capsys.readouterr().err
    assert main(["train", "--agent", "sf", "--scale", "smoke", "--data-dir", str(smoke_data_dir), "--out",
                 str(tmp_path / "x"), "--set", "no_such_key=1"]) == 2
    assert "AgentConfig: unknown key(s)" in capsys.readouterr().err


def test_train_data_adds_instruction_files_to_the_run_identity(smoke_data_dir, tmp_path):
    from altr.training.runs import run_identity

    data = DataDir(smoke_data_dir)
    extra = tmp_path / "extra.json"
    records = json.loads(data.split_path("val_seen").read_text())[:3]
    extra.write_text(json.dumps([{**r, "path_id": 900_000 + i} for i, r in enumerate(records)]))
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", train_data=("train", str(extra)))
    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    n_extra = sum(len(r["instructions"]) for r in records)
    assert len(task.train_instr) == len(data.instructions("train")) + n_extra
    assert task.train_instr[-1].instr_id.startswith("90000")
    default = smoke_cfg(smoke_data_dir, tmp_path / "run")
    assert run_identity(cfg) != run_identity(default) and cfg.digest() != default.digest()
    with pytest.raises(FileNotFoundError, match="nowhere.json: training data file not found"):
        AgentTask(smoke_cfg(smoke_data_dir, tmp_path / "r3", train_data="train," + str(tmp_path / "nowhere.json")),
                  Distributed("cpu")).build(None)


def test_train_data_repeats_set_each_sources_share_of_an_epoch(smoke_data_dir, tmp_path):
    from altr.training.runs import run_identity

    data = DataDir(smoke_data_dir)
    extra = tmp_path / "extra.json"
    records = json.loads(data.split_path("val_seen").read_text())[:3]
    extra.write_text(json.dumps([{**r, "path_id": 900_000 + i} for i, r in enumerate(records)]))
    n_train, n_extra = len(data.instructions("train")), sum(len(r["instructions"]) for r in records)
    cfg = smoke_cfg(smoke_data_dir, tmp_path / "run", train_data=("train", str(extra)), train_data_repeats="3,1")
    assert cfg.train_data_repeats == (3, 1)
    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    assert len(task.train_instr) == 3 * n_train + n_extra
    assert [i.instr_id for i in task.train_instr[:n_train]] == [i.instr_id for i in task.train_instr[n_train:2 * n_train]]
    assert task.train_instr[-1].instr_id.startswith("90000")
    plain = smoke_cfg(smoke_data_dir, tmp_path / "run", train_data=("train", str(extra)))
    assert "train_data_repeats" not in plain.semantic_dict(), "released runs without it keep their digests"
    assert run_identity(cfg) != run_identity(plain) and cfg.digest() != plain.digest()
    for bad in ("2", "0,1", "1,x"):
        with pytest.raises(ValueError, match="train_data_repeats"):
            smoke_cfg(smoke_data_dir, tmp_path / "bad", train_data=("train", str(extra)), train_data_repeats=bad)


def test_swapped_instructions_keep_the_episode_and_take_another_paths_text(smoke_data_dir):
    from altr.agents.controls import swapped_within_house

    instr = DataDir(smoke_data_dir).instructions("val_unseen")
    swapped = swapped_within_house(instr)
    assert swapped == swapped_within_house(instr)  # seeded
    by_text = {}
    for ins in instr:
        by_text.setdefault(ins.text, set()).add(ins.path_id)
    changed = 0
    for before, after in zip(instr, swapped, strict=True):
        assert (after.instr_id, after.scan, after.path, after.heading) == (before.instr_id, before.scan, before.path,
                                                                          before.heading)
        same_scan = {i.path_id for i in instr if i.scan == before.scan}
        if len(same_scan) > 1:
            assert before.path_id not in by_text[after.text] or len(by_text[after.text]) > 1
            changed += after.text != before.text
    assert changed > 0.9 * len(instr)


def test_text_free_agent_reads_no_words(smoke_data_dir, tmp_path):
    from altr.agents.trainer import instruction_texts

    instr = DataDir(smoke_data_dir).instructions("train")[:3]
    cfg = smoke_cfg(smoke_data_dir, tmp_path, text_input="none")
    assert instruction_texts(instr, cfg) == ["", "", ""]
    assert instruction_texts(instr, smoke_cfg(smoke_data_dir, tmp_path)) == [i.text for i in instr]
    with pytest.raises(ValueError, match="text_input"):
        smoke_cfg(smoke_data_dir, tmp_path, text_input="some")


def test_a_release_evaluates_like_its_run_and_keeps_no_optimizer_state(sf_run, smoke_data_dir, tmp_path, capsys):
    from altr.agents.__main__ import main
    from altr.agents.release import config_digest, read_release

    release = tmp_path / "releases" / "sf"
    assert main(["release", str(sf_run.out_dir), "--out", str(release), "--trained-by", "python -m altr.agents ..."]) == 0
    state = torch.load(release / "checkpoint.pt", weights_only=True)
    assert "optimizer" not in state and "scheduler" not in state
    record = read_release(release)
    assert record["config_digest"] == config_digest(json.loads((release / "config.json").read_text()))
    assert record["val_metrics"] == sf_run.val_metrics and "val_unseen/swapped_SR" in record["val_metrics"]
    assert "| [sf](sf/) | sf |" in (release.parent / "README.md").read_text()
    environment = json.loads((sf_run.out_dir / "environment.json").read_text())
    assert record["machine"] == {k: environment[k] for k in ("cpu", "cpu_count", "device", "torch_threads")}
    capsys.readouterr()
    for source in (sf_run.out_dir, release):
        assert main(["evaluate", str(source), "--split", "val_unseen", "--data-dir", str(smoke_data_dir),
                     "--results", str(tmp_path / f"{source.name}.json")]) == 0
    a = json.loads((tmp_path / f"{sf_run.out_dir.name}.json").read_text())
    b = json.loads((tmp_path / "sf.json").read_text())
    assert a == b
    with pytest.raises(FileNotFoundError, match="not a finished agent run"):
        from altr.agents.release import release_run

        release_run(tmp_path, tmp_path / "nothing", "x")


def collapsed(trajectory) -> list[str]:
    """The viewpoints of a results-format trajectory, heading-only entries merged."""
    viewpoints = [step[0] for step in trajectory]
    return viewpoints[:1] + [b for a, b in zip(viewpoints, viewpoints[1:], strict=False) if a != b]


def test_the_followers_decoding_rule_stops_it_within_2_m_of_the_reference_path_length(sf_run, smoke_data_dir):
    """Greedy decoding with stop_on_revisit (the follower's preset) never stands on a viewpoint
    twice, and brings the smoke follower's mean path length to within 2 m of the reference
    paths' on val unseen; without the rule it wanders longer."""
    from altr.agents.evaluate import decoding_data, load_agent
    from altr.agents.trainer import greedy_trajectories

    assert sf_run.config.stop_on_revisit and not AgentConfig.preset("smoke", agent="rcm").stop_on_revisit
    model, cfg, vocab = load_agent(sf_run.out_dir)
    data = DataDir(smoke_data_dir)
    instructions = data.instructions("val_unseen")[:200]
    agent_data = decoding_data(cfg, vocab, data, ["val_unseen"])
    reference = evaluate(data.world, instructions, [i.path for i in instructions])["PL"]
    pl = {}
    for rule in (True, False):
        trajectories = greedy_trajectories(model, agent_data, instructions, dataclasses.replace(cfg, stop_on_revisit=rule))
        paths = [collapsed(t["trajectory"]) for t in trajectories]
        if rule:
            assert all(len(set(p)) == len(p) for p in paths)
        pl[rule] = evaluate(data.world, instructions, paths)["PL"]
    assert abs(pl[True] - reference) <= 2.0, (pl, reference)
    assert pl[False] > pl[True]


def test_candidate_visited_marks_the_way_back(smoke_data_dir):
    data = DataDir(smoke_data_dir)
    table = FeatureTable(data.features("objects"), data.world, sorted(data.scans("train")), 64.0)
    env = PanoramicEnv(data.world, table)
    from altr.agents.env import Episode

    instruction = data.instructions("train")[0]
    obs = env.reset([Episode.from_instruction(instruction)])
    assert not env.candidate_visited().any()
    obs = env.step(np.array([int(obs.teacher[0])]))
    back = env.candidate_visited()[0]
    start = data.world.index_of(instruction.scan, instruction.path[0])
    assert back.sum() == 1 and env._cand.index[0, int(np.flatnonzero(back)[0])] == start


def test_redecode_rewrites_a_release_with_a_decoding_field_and_refuses_any_other(sf_run, smoke_data_dir, tmp_path):
    from altr.agents.__main__ import main
    from altr.agents.release import config_digest, read_release, redecode_release, release_run

    release = release_run(sf_run.out_dir, tmp_path / "releases" / "sf", "python -m altr.agents ...")
    before = read_release(release)
    assert main(["redecode", str(release), "--data-dir", str(smoke_data_dir), "--set", "stop_on_revisit=false"]) == 0
    after = read_release(release)
    config = json.loads((release / "config.json").read_text())
    assert config["stop_on_revisit"] is False and after["config_digest"] == config_digest(config) != before["config_digest"]
    assert after["weights_digest"] == before["weights_digest"]
    assert after["redecoded"][0]["changes"] == {"stop_on_revisit": False}
    assert after["redecoded"][0]["replaced_val_metrics"] == before["val_metrics"]
    assert after["val_metrics"]["val_unseen/PL"] > before["val_metrics"]["val_unseen/PL"]
    rescored = evaluate_results_file(release / "results_val_unseen.json", "val_unseen", smoke_data_dir)
    assert rescored["PL"] == pytest.approx(after["val_metrics"]["val_unseen/PL"])
    with pytest.raises(ValueError, match=r"\['lr'\] change what the agent learns"):
        redecode_release(release, smoke_data_dir, {"lr": 0.1}, "x")


def test_committed_releases_load_and_match_their_config_digest():
    from pathlib import Path

    from altr.agents.evaluate import load_agent
    from altr.agents.release import config_digest, read_release
    from altr.training.checkpoint import state_digest

    released = sorted(p.parent for p in (Path(__file__).parent.parent / "docs" / "results").glob("*/*/checkpoint.pt")
                      if (p.parent / "release.json").is_file())
    releases = [r for r in released if (r / "config.json").is_file()]  # agents (pre-training releases: test_pretrain)
    assert releases, "the headline real-data runs are released under docs/results/"
    for release in releases:
        record = read_release(release)
        model, cfg, _ = load_agent(release)
        assert config_digest(cfg.to_dict()) == record["config_digest"], release
        assert state_digest(model.state_dict()) == record["weights_digest"], release


def _stop_label_share(cfg) -> float:
    """Share of STOP (column 0) among the supervised labels of one SF training step."""
    import altr.agents.trainer as trainer

    labels: list[torch.Tensor] = []
    original = trainer.imitation_loss

    def spy(logits, targets, mask):
        labels.append(targets[mask])
        return original(logits, targets, mask)

    task = AgentTask(cfg, Distributed("cpu"))
    task.build(None)
    trainer.imitation_loss = spy
    try:
        task.train_step()
    finally:
        trainer.imitation_loss = original
    every = torch.cat(labels)
    return float((every == 0).float().mean())


def test_the_follower_sees_stop_labels_in_every_batch(smoke_data_dir, tmp_path):
    """Pure student forcing from a fresh policy almost never visits the goal, so STOP is
    almost never its label and the follower learns never to stop; the teacher-forced pass
    in every batch (sf_teacher_weight) gives each demonstration its STOP label."""
    common = dict(agent="sf", bc_warmup_steps=0, batch_size=16, val_max_instructions=2)
    pure = _stop_label_share(smoke_cfg(smoke_data_dir, tmp_path / "pure", sf_teacher_weight=0.0, **common))
    ours = _stop_label_share(smoke_cfg(smoke_data_dir, tmp_path / "ours", **common))
    assert pure < 0.02 and ours > 0.05, (pure, ours)  # measured: 0.0 and 0.087
