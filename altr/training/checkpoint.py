"""Checkpoint files: one torch file per run holding a trainer's whole state, tagged with a
format string, written atomically (temporary file + rename) so a run killed while saving
leaves the previous checkpoint intact; and the bitwise digest of a model's weights."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import torch

CHECKPOINT_NAME = "checkpoint.pt"


def save_checkpoint(path: Path, state: Mapping[str, Any], format: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + f".tmp{os.getpid()}")
    torch.save({"format": format, **state}, tmp)
    os.replace(tmp, path)


def read_checkpoint(path: str | Path, format: str, what: str = "altr") -> dict[str, Any]:
    """The state saved at `path` (a checkpoint file, or a run directory holding
    CHECKPOINT_NAME); errors name the file when it is missing, unreadable or of another format."""
    path = Path(path)
    if path.is_dir():
        path = path / CHECKPOINT_NAME
    if not path.is_file():
        raise FileNotFoundError(f"{path}: checkpoint not found")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as err:  # torch raises several types for a truncated or foreign file
        raise ValueError(f"{path}: not a readable checkpoint ({type(err).__name__}: {err})") from None
    if not isinstance(state, dict) or state.get("format") != format:
        raise ValueError(f"{path}: not an {what} checkpoint (format {format})")
    return state


def config_differences(saved: Mapping[str, Any], current: Mapping[str, Any],
                       ignore: Iterable[str] = ()) -> list[str]:
    """Config keys, other than `ignore`, whose values differ between a checkpoint and now."""
    keys = (set(saved) | set(current)) - set(ignore)
    return sorted(k for k in keys if saved.get(k) != current.get(k))


def weights_digest(model: torch.nn.Module) -> str:
    """sha256 of every parameter and buffer, in state-dict order (bitwise identity)."""
    return state_digest(model.state_dict())


def state_digest(state: Mapping[str, torch.Tensor]) -> str:
    """sha256 of a state dict's tensors, in its order (a saved model's, without building it)."""
    h = hashlib.sha256()
    for name, value in state.items():
        h.update(name.encode())
        h.update(value.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()
