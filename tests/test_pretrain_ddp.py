"""The trainer under DistributedDataParallel: 2 CPU processes (gloo) end with bitwise
identical weights, and the checkpoint holds those weights."""

from __future__ import annotations

import os
import socket

import pytest
import torch.multiprocessing as mp

from altr.pretrain import PretrainConfig, load_pretrained
from altr.pretrain.checkpoint import read_checkpoint
from altr.pretrain.trainer import weights_digest


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rank_main(rank: int, world: int, port: int, cfg_dict: dict) -> None:
    from altr.pretrain import PretrainConfig, train

    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), RANK=str(rank),
                      WORLD_SIZE=str(world), LOCAL_RANK=str(rank))
    train(PretrainConfig.from_dict(cfg_dict))


@pytest.mark.slow
def test_two_ranks_hold_identical_weights(smoke_data_dir, tmp_path):
    cfg = PretrainConfig.preset(
        "smoke", data_dir=str(smoke_data_dir), out_dir=str(tmp_path), steps=6, batch_instructions=4,
        checkpoint_every=3, log_every=3, val_max_instructions=8, progress=False,
        text_hidden=8, text_out=8, visual_hidden=8, attn_dim=8, cross_dim=8)
    mp.spawn(_rank_main, args=(2, _free_port(), cfg.to_dict()), nprocs=2, join=True)
    state = read_checkpoint(tmp_path)
    assert state["step"] == 6 and state["finished"]
    digests = state["rank_digests"]
    assert len(digests) == 2 and digests[0] == digests[1]
    assert weights_digest(load_pretrained(tmp_path).model) == digests[0]
    assert state["history"][-1]["pairs_per_s"] > 0
