"""The trainer under DistributedDataParallel: 2 CPU processes (gloo) end with bitwise
identical weights, and the checkpoint holds those weights."""

from __future__ import annotations

import pytest
from support.ranks import spawn_ranks

from altr.pretrain import PretrainConfig, load_pretrained, train
from altr.pretrain.checkpoint import read_checkpoint
from altr.pretrain.trainer import weights_digest


@pytest.mark.slow
def test_two_ranks_hold_identical_weights(smoke_data_dir, tmp_path):
    cfg = PretrainConfig.preset(
        "smoke", data_dir=str(smoke_data_dir), out_dir=str(tmp_path), steps=6, batch_instructions=4,
        checkpoint_every=3, log_every=3, val_max_instructions=8, progress=False,
        text_hidden=8, text_out=8, visual_hidden=8, attn_dim=8, cross_dim=8)
    spawn_ranks(train, cfg)
    state = read_checkpoint(tmp_path)
    assert state["step"] == 6 and state["finished"]
    digests = state["rank_digests"]
    assert len(digests) == 2 and digests[0] == digests[1]
    assert weights_digest(load_pretrained(tmp_path).model) == digests[0]
    assert state["history"][-1]["pairs_per_s"] > 0
