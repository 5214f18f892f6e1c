"""The trainer under DistributedDataParallel: 2 CPU processes (gloo) end with bitwise
identical weights, the checkpoint holds those weights, and 2 ranks with half batches train
as 1 rank with the whole batch."""

from __future__ import annotations

import pytest
from support.ranks import assert_same_changes, spawn_ranks

from altr.pretrain import PretrainConfig, load_pretrained, train
from altr.pretrain.checkpoint import read_checkpoint
from altr.pretrain.trainer import PretrainTask, weights_digest
from altr.training import Distributed


@pytest.mark.slow
def test_two_ranks_hold_identical_weights_and_train_as_one_rank_with_the_whole_batch(smoke_data_dir, tmp_path):
    """Both ranks end with the same weights, which the checkpoint holds, and train with the
    gradient of the global batch's mean (pairs for CMA, path steps for NVS) whatever the
    number of ranks: without the global normalisation the runs part by up to 10 %. Plain SGD
    with a large rate, so that a weight's change is its gradient's."""
    common = dict(data_dir=str(smoke_data_dir), steps=3, batch_instructions=4, checkpoint_every=3, log_every=1,
                  val_max_instructions=8, progress=False, text_hidden=8, text_out=8, visual_hidden=8, attn_dim=8,
                  cross_dim=8, optimizer="sgd", momentum=0.0, lr=0.5, grad_clip=0.0, view_dropout=0.0)
    first = PretrainTask(PretrainConfig.preset("smoke", out_dir=str(tmp_path / "start"), **common), Distributed("cpu"))
    first.build(None)
    train(PretrainConfig.preset("smoke", out_dir=str(tmp_path / "one"), **common))
    spawn_ranks(train, PretrainConfig.preset("smoke", out_dir=str(tmp_path / "two"), **common))
    one, two = (load_pretrained(tmp_path / name).model.state_dict() for name in ("one", "two"))
    assert_same_changes(two, one, first.model.state_dict())
    state = read_checkpoint(tmp_path / "two")  # the ranks agree bit for bit, and the checkpoint holds their weights
    assert state["step"] == 3 and state["finished"]
    digests = state["rank_digests"]
    assert len(digests) == 2 and digests[0] == digests[1]
    assert weights_digest(load_pretrained(tmp_path / "two").model) == digests[0]
    assert state["history"][-1]["pairs_per_s"] > 0
