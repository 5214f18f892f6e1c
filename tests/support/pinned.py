"""Pinned weights: the smoke runs the test modules already train (their module fixtures) end
with the weights digests below. A refactor of the configs, the launcher or the training loop
must leave them unchanged; a change that means to alter training updates them, and says so.

Digests depend on the torch build (pinned in requirements.txt) and the CPU's kernels: on
another machine, compare with a clean checkout first (`ALTR_PRINT_DIGESTS=1 pytest -s -k
pinned` prints them)."""

from __future__ import annotations

import os
from pathlib import Path

import torch

from altr.training.checkpoint import state_digest

PINNED = {
    "pretrain": "0a7107913fcd8dd1255ba05268a780165e523df04c02fdfe42fbd2457132dc77",  # tests/test_pretrain.py smoke_run
    "rcm": "b67cf170ec5bf5b37960882f25c98a98ba776a35957990f88030e62a89d3dcb5",  # tests/test_agents.py rcm_run
    "sf": "0f3fec8eb3d38cb30d64627b619486fcd98e4259f9a382a65589a9e643b14292",  # tests/test_agents.py sf_run
    "speaker": "507ef999c824d0421b285c5e8515b3379797b420fe067167308a9366a0e1940b",  # tests/test_speaker.py tiny_run
}


def assert_pinned(kind: str, run_dir: Path) -> None:
    state = torch.load(Path(run_dir) / "checkpoint.pt", map_location="cpu", weights_only=False)
    digest = state_digest(state["model"])
    if os.environ.get("ALTR_PRINT_DIGESTS"):
        print(f"pinned {kind}: {digest}")
    assert digest == PINNED[kind], f"{kind}: the smoke run's weights changed ({digest})"
