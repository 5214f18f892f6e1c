"""Agent training on 2 CPU processes (gloo): the gradients are averaged over ranks by hand
(see AgentTask.build), so both ranks must end with bitwise identical weights, and the run's
checkpoint must hold them. Each rank rolls out its own shard of the batch."""

from __future__ import annotations

import pytest
from support.ranks import spawn_ranks

from altr.agents.config import AgentConfig
from altr.agents.evaluate import load_agent
from altr.agents.trainer import train
from altr.training import read_checkpoint, weights_digest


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
