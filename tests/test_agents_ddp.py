"""Agent training on 2 CPU processes (gloo): the gradients are averaged over ranks by hand
(see AgentTask.build), so both ranks must end with bitwise identical weights, the run's
checkpoint must hold them, and 2 ranks with half batches must train as 1 rank with the whole
batch. Each rank rolls out its own shard of the batch."""

from __future__ import annotations

import pytest
from support.ranks import assert_same_changes, spawn_ranks

from altr.agents.config import AgentConfig
from altr.agents.evaluate import load_agent
from altr.agents.trainer import AgentTask, train
from altr.training import Distributed, read_checkpoint, weights_digest


@pytest.mark.slow
@pytest.mark.parametrize("agent", ["sf", "rcm"])
def test_two_ranks_hold_identical_weights(agent, smoke_data_dir, tmp_path):
    cfg = AgentConfig.preset("smoke", agent=agent, data_dir=str(smoke_data_dir), out_dir=str(tmp_path), steps=6,
                             batch_size=8, checkpoint_every=3, log_every=3, bc_warmup_steps=2, bc_k0=1.0,
                             val_max_instructions=6, val_splits=("val_unseen",), progress=False)
    spawn_ranks(train, cfg)
    state = read_checkpoint(tmp_path / "checkpoint.pt", "altr-agent/1", "agent")
    assert state["step"] == 6 and state["finished"]
    digests = state["rank_digests"]
    assert len(digests) == 2 and digests[0] == digests[1]
    model, _, _ = load_agent(tmp_path)
    assert weights_digest(model) == digests[0]
    assert state["history"][-1]["episodes_per_s"] > 0


@pytest.mark.slow
def test_two_ranks_with_half_batches_train_as_one_rank_with_the_whole_batch(smoke_data_dir, tmp_path):
    """The gradient of the global batch's mean, whatever the number of ranks: drop the
    gradient average or the global normalisation (shards act for different numbers of steps)
    and the two runs part. Behaviour cloning, so that no sampling differs between ranks; plain
    SGD with a large rate, so that a weight's change is its gradient's (Adam would magnify
    float noise in near-zero gradients)."""
    common = dict(agent="rcm", data_dir=str(smoke_data_dir), steps=3, batch_size=8, checkpoint_every=3, log_every=1,
                  optimizer="sgd", momentum=0.0, lr=0.5, grad_clip=0.0, rcm_rule="imitation", bc_warmup_steps=3,
                  view_dropout=0.0, val_max_instructions=2, val_splits=("val_unseen",), progress=False)
    first = AgentTask(AgentConfig.preset("smoke", out_dir=str(tmp_path / "start"), **common), Distributed("cpu"))
    first.build(None)
    train(AgentConfig.preset("smoke", out_dir=str(tmp_path / "one"), **common))
    spawn_ranks(train, AgentConfig.preset("smoke", out_dir=str(tmp_path / "two"), **common))
    one, two = (load_agent(tmp_path / name)[0].state_dict() for name in ("one", "two"))
    assert_same_changes(two, one, first.model.state_dict())
