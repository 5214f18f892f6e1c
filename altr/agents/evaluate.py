"""Evaluating a trained agent on a split: greedy decoding, one trajectory per instruction, no
beam search and no exploration of the evaluated houses; the official results format."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import torch

from altr.agents.config import AgentConfig
from altr.agents.env import PanoramicEnv
from altr.agents.navigator import Navigator, NavigatorConfig
from altr.agents.trainer import (
    CHECKPOINT_FORMAT,
    AgentData,
    greedy_trajectories,
    write_results_file,
)
from altr.training import read_checkpoint


def load_agent(run_dir: str | Path, device: str = "cpu") -> tuple[Navigator, AgentConfig, Any]:
    """The navigator of a finished (or checkpointed) agent run, its config and vocabulary."""
    from altr.data import Vocab, view_orientations

    state = read_checkpoint(run_dir, CHECKPOINT_FORMAT, "altr agent")
    cfg = AgentConfig.from_dict(state["config"])
    model = Navigator(NavigatorConfig.from_dict(state["navigator_config"]), view_orientations())
    model.load_state_dict(state["model"])
    return model.to(device), cfg, Vocab(state["vocab"])


def split_instructions(data, split: str) -> list:
    instructions = data.instructions(split)
    if not instructions:
        raise ValueError(f"{data}: split {split!r} has no instructions")
    return instructions


def decoding_data(cfg: AgentConfig, vocab, data, splits: list[str]) -> AgentData:
    """The environment a trained agent decodes in: its feature source over the scans of
    `splits` of `data` (an altr.data.DataDir), its step limit."""
    from altr.data import FeatureTable

    scans = sorted(set().union(*(data.scans(split) for split in splits)))
    table = FeatureTable(data.features(cfg.feature_source, cfg.feature_path or None), data.world, scans,
                         cfg.prefetch_mb)
    return AgentData(data, vocab, table, PanoramicEnv(data.world, table, max_steps=cfg.max_steps))


def evaluate_split(run_dir: str | Path, split: str, data_dir: str | Path, results: str | Path, *,
                   device: str = "cpu", swap_instructions: bool = False) -> dict[str, float] | None:
    """Write the results file of `split` and return its metrics (None for the test split,
    which has no goals: the file is the leaderboard submission). `swap_instructions`: the
    control of altr.agents.controls, each instruction's text from another path of its house."""
    from altr.agents.controls import swapped_within_house
    from altr.data import DataDir
    from altr.eval import evaluate_results_file
    from altr.training import torch_threads

    model, cfg, vocab = load_agent(run_dir, device)
    data = DataDir(data_dir)
    instructions = split_instructions(data, split)
    if swap_instructions:
        instructions = swapped_within_house(instructions)
    agent_data = decoding_data(cfg, vocab, data, [split])
    with torch.no_grad(), torch_threads(cfg.threads):  # the run's count: shared cores oversubscribe
        trajectories = greedy_trajectories(model, agent_data, instructions, cfg, with_goals=split != "test")
    out = Path(results)
    write_results_file(out, trajectories)
    if split == "test":
        return None
    return evaluate_results_file(out, split, data.root, world=data.world)
