"""The progress bar of a training loop (tqdm), shown on the main rank only."""

from __future__ import annotations

from typing import Any

from tqdm import tqdm


def progress_bar(total: int, *, initial: int = 0, enabled: bool = True, desc: str = "train") -> Any:
    """A step counter from `initial` to `total`; a silent one when not `enabled`."""
    return tqdm(total=total, initial=initial, disable=not enabled, desc=desc, unit="step")
