"""Training checkpoints: one file holding the model, optimiser and scheduler states, the
position in the data stream (step, epoch, next batch), the history so far, the resolved
config, the git revision and the seed. Written atomically (temporary file + rename), so a run
killed while saving leaves the previous checkpoint intact.

No RNG state needs saving: nothing in training draws random numbers after the model is built
(no dropout), and the data order and negatives of an epoch are pure functions of
(seed, epoch), so a resumed run re-derives them exactly.
"""

from __future__ import annotations

import os
import subprocess
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from altr.models import TwoTowerConfig, TwoTowerModel
from altr.paths import REPO_ROOT
from altr.pretrain.config import NON_SEMANTIC, PretrainConfig

CHECKPOINT_FORMAT = "altr-pretrain/1"
CHECKPOINT_NAME = "checkpoint.pt"


def git_revision() -> str:
    """`git rev-parse HEAD` of the checkout altr runs from, or "unknown"."""
    try:
        out = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO_ROOT, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() if out.returncode == 0 and out.stdout.strip() else "unknown"


def save_checkpoint(path: Path, state: dict[str, Any]) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    torch.save({"format": CHECKPOINT_FORMAT, **state}, tmp)
    os.replace(tmp, path)


def read_checkpoint(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if path.is_dir():
        path = path / CHECKPOINT_NAME
    if not path.is_file():
        raise FileNotFoundError(f"{path}: checkpoint not found")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for a truncated or foreign file
        raise ValueError(f"{path}: not a readable checkpoint ({type(err).__name__}: {err})") from None
    if not isinstance(state, dict) or state.get("format") != CHECKPOINT_FORMAT:
        raise ValueError(f"{path}: not an altr pre-training checkpoint (format {CHECKPOINT_FORMAT})")
    return state


def config_differences(saved: dict[str, Any], current: PretrainConfig) -> list[str]:
    """Semantic config fields whose values differ between a checkpoint and `current`."""
    now = current.to_dict()
    keys = (set(saved) | set(now)) - set(NON_SEMANTIC)
    return sorted(k for k in keys if saved.get(k) != now.get(k))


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
