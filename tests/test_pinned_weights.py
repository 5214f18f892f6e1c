"""Pinned weights: a few steps of each trainer on the smoke world, one thread, end with the
weights digest written below. A refactor of the configs, the launcher or the training loop
must leave these unchanged; a change that means to alter training updates them, and says so.

Digests depend on the torch build (pinned in requirements.txt) and the CPU's kernels; if
they differ on your machine before any change of yours, run this file with
`ALTR_PRINT_DIGESTS=1` and compare with a clean checkout."""

from __future__ import annotations

import os
from pathlib import Path

import pytest
import torch

from altr.training.checkpoint import state_digest

# The same at a23695a (before DDP's global normalisation, which one process does not use)
# and after it.
PINNED = {
    "pretrain": "8f862126dd717f4cb5f4b624fa1230fe14fb06965f6e066646b6b19914cc6993",
    "rcm": "9c2b0765ce5472066efbc3901b56aa2facd19f97df4dcb714d90d5923fd45657",
    "sf": "c93b9a41bb8ff5232d5f4a968a43c1f12f11e0a97d5a90db170ff991094d8f40",
    "speaker": "f941eaa0e1e3e8672ae88c605f909f7c92dbdebe234b5221ae1da1a4e290ba13",
}


def run_digest(out: Path) -> str:
    return state_digest(torch.load(out / "checkpoint.pt", map_location="cpu", weights_only=False)["model"])


def train_one(kind: str, data_dir: Path, out: Path) -> Path:
    common = dict(data_dir=str(data_dir), out_dir=str(out), steps=4, checkpoint_every=4, log_every=2, threads=1,
                  progress=False)
    if kind == "pretrain":
        from altr.pretrain import PretrainConfig, train

        train(PretrainConfig.preset("smoke", batch_instructions=4, val_max_instructions=4, **common))
    elif kind == "speaker":
        from altr.speaker import SpeakerConfig
        from altr.speaker.trainer import train

        train(SpeakerConfig.preset("smoke", val_max_paths=4, **common))
    else:
        from altr.agents.config import AgentConfig
        from altr.agents.trainer import train

        train(AgentConfig.preset("smoke", agent=kind, batch_size=8, bc_warmup_steps=2, val_splits=("val_unseen",),
                                 val_max_instructions=4, **common))
    return out


@pytest.mark.parametrize("kind", sorted(PINNED))
def test_a_few_smoke_steps_end_with_the_pinned_weights(kind, smoke_data_dir, tmp_path):
    digest = run_digest(train_one(kind, smoke_data_dir, tmp_path / kind))
    if os.environ.get("ALTR_PRINT_DIGESTS"):
        print(f"{kind}: {digest}")
    assert digest == PINNED[kind], f"{kind}: the weights changed ({digest})"
