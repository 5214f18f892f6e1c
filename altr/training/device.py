"""Choosing the torch device of a run."""

from __future__ import annotations


def resolve_device(device: str) -> str:
    """`auto` means CUDA when torch sees a GPU, else CPU; anything else is passed through."""
    if device != "auto":
        return device
    import torch

    return "cuda" if torch.cuda.is_available() else "cpu"
