"""Running a trainer on 2 CPU processes (gloo) in a test: a free port and the per-rank
environment torchrun would set."""

from __future__ import annotations

import os
import socket
from collections.abc import Callable
from typing import Any

import torch
import torch.multiprocessing as mp


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _rank_main(rank: int, world: int, port: int, train: Callable[[Any], Any], cfg: Any) -> None:
    os.environ.update(MASTER_ADDR="127.0.0.1", MASTER_PORT=str(port), RANK=str(rank),
                      WORLD_SIZE=str(world), LOCAL_RANK=str(rank))
    train(cfg)


def spawn_ranks(train: Callable[[Any], Any], cfg: Any, world: int = 2) -> None:
    """`train(cfg)` in `world` processes that form one gloo group; raises if a rank fails.
    `train` must be importable (a module-level function) and `cfg` picklable."""
    mp.spawn(_rank_main, args=(world, free_port(), train, cfg), nprocs=world, join=True)


def assert_same_changes(two: dict[str, torch.Tensor], one: dict[str, torch.Tensor], start: dict[str, torch.Tensor],
                        rtol: float = 1e-2) -> None:
    """Each floating tensor's change from `start` under 2 ranks within `rtol` of its largest
    change under 1 rank (measured: 1e-3 or less with the global normalisation of
    Distributed.global_mean, 0.1-0.15 without it)."""
    for name, initial in start.items():
        if not initial.is_floating_point():
            continue
        change = one[name] - initial
        scale = float(change.abs().max())
        if scale > 0:
            assert float((two[name] - initial - change).abs().max()) <= rtol * scale, name
