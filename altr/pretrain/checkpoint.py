"""Pre-training checkpoints: one file (written by `altr.training`) holding the model,
optimiser and scheduler states, the position in the data stream (step, epoch, next batch),
the history so far, the resolved config, the git revision (`git_revision` "<sha>[+dirty]",
`git` {"revision", "dirty"}) and the seed; and loading a trained model back for scoring.

No RNG state needs saving: nothing in training draws random numbers after the model is built
(no dropout), and the data order and negatives of an epoch are pure functions of
(seed, epoch), so a resumed run re-derives them exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from altr.models import TwoTowerConfig, TwoTowerModel
from altr.pretrain.config import NON_SEMANTIC, PretrainConfig
from altr.training import checkpoint as _files
from altr.training.checkpoint import CHECKPOINT_NAME

CHECKPOINT_FORMAT = "altr-pretrain/1"

__all__ = ["CHECKPOINT_FORMAT", "CHECKPOINT_NAME", "Pretrained", "config_differences", "load_pretrained",
           "read_checkpoint", "save_checkpoint"]


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    _files.save_checkpoint(path, state, CHECKPOINT_FORMAT)


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    """The state of a pre-training checkpoint (file or run directory)."""
    return _files.read_checkpoint(path, CHECKPOINT_FORMAT, "altr pre-training")


def config_differences(saved: dict[str, Any], current: PretrainConfig) -> list[str]:
    """Semantic config fields whose values differ between a checkpoint and `current`."""
    return _files.config_differences(saved, current.to_dict(), NON_SEMANTIC)


@dataclass
class Pretrained:
    """A trained two-tower model with what is needed to use it on new pairs."""

    model: TwoTowerModel
    vocab_tokens: list[str]
    config: PretrainConfig
    score_kind: str
    git_revision: str
    path: Path


def load_pretrained(path: str | Path, device: torch.device | str = "cpu") -> Pretrained:
    """Rebuild the model of a checkpoint (file or run directory) for scoring."""
    state = read_checkpoint(path)
    cfg = PretrainConfig.from_dict(state["config"])
    model_cfg = TwoTowerConfig.from_dict(state["model_config"])
    orientations = state["model"]["visual.orientations"].numpy()
    model = TwoTowerModel(model_cfg, orientations, generator=torch.Generator().manual_seed(0))
    model.load_state_dict(state["model"])
    model.to(device).eval()
    resolved = Path(path) / CHECKPOINT_NAME if Path(path).is_dir() else Path(path)
    return Pretrained(model, list(state["vocab"]), cfg, state["score_kind"], state["git_revision"], resolved)
