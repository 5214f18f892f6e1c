"""Data-parallel training under `torchrun`: the process group (gloo on CPU, nccl on GPU), this
process's rank and device, and the few collectives a trainer needs. Single-process when
WORLD_SIZE is unset or 1, so the same trainer code runs either way."""

from __future__ import annotations

import os
from typing import Any

import torch
import torch.distributed as dist


class Distributed:
    """Rank, world size and device; joins the torchrun process group when WORLD_SIZE > 1
    (and leaves it on `close`, if it joined)."""

    def __init__(self, device: str):
        self.owned = False
        if dist.is_available() and dist.is_initialized():
            self.rank, self.world = dist.get_rank(), dist.get_world_size()
        elif int(os.environ.get("WORLD_SIZE", "1")) > 1:
            dist.init_process_group("nccl" if device.startswith("cuda") else "gloo")
            self.owned = True
            self.rank, self.world = dist.get_rank(), dist.get_world_size()
        else:
            self.rank, self.world = 0, 1
        if self.world > 1 and device == "cuda":
            device = f"cuda:{int(os.environ.get('LOCAL_RANK', '0'))}"
        self.device = torch.device(device)

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    def check_divisible(self, n: int, what: str) -> None:
        """A global batch of `n` items must split evenly into one shard per rank."""
        if n % self.world:
            raise ValueError(f"{what} {n} is not divisible by the {self.world} ranks")

    def shard(self, global_batch: Any) -> Any:
        """This rank's share of a global batch (a list, tuple or array): items rank,
        rank + world, ... (disjoint shards; the global batch is the same whatever the number
        of ranks)."""
        return global_batch[self.rank :: self.world]

    def mean(self, values: list[float]) -> list[float]:
        """Element-wise mean over ranks (float64 all-reduce); identity on one process."""
        if self.world == 1:
            return values
        t = torch.tensor(values, dtype=torch.float64)
        dist.all_reduce(t)
        return (t / self.world).tolist()

    def global_mean(self, local_mean: torch.Tensor, count: float) -> torch.Tensor:
        """This rank's share of a mean over the items of every rank's shard: `local_mean` (over
        this rank's `count` items) times count / (mean count over ranks). Averaging gradients
        over ranks (DDP, AgentTask) then gives the gradient of the global batch's mean, as one
        process with the whole batch would, not the mean of per-rank means (which weighs an
        item by 1 / its shard's count). Identity on one process."""
        if self.world == 1:
            return local_mean
        mean_count = self.mean([float(count)])[0]
        return local_mean * (float(count) / mean_count) if mean_count > 0 else local_mean

    def gather(self, value: Any) -> list[Any]:
        """`value` of every rank, in rank order."""
        if self.world == 1:
            return [value]
        out: list[Any] = [None] * self.world
        dist.all_gather_object(out, value)
        return out

    def wrap(self, model: torch.nn.Module, *, find_unused_parameters: bool = False) -> torch.nn.Module:
        """`model` under DistributedDataParallel when there are several ranks, else itself."""
        if self.world == 1:
            return model
        return torch.nn.parallel.DistributedDataParallel(model, find_unused_parameters=find_unused_parameters)

    def barrier(self) -> None:
        if self.world > 1:
            dist.barrier()

    def close(self) -> None:
        if self.owned:
            dist.destroy_process_group()
            self.owned = False
