"""Where altr looks for data and keeps its caches (no cwd-relative paths anywhere else)."""

from __future__ import annotations

import os
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent


def cache_dir() -> Path:
    """Root of altr's caches (generated worlds, feature stores): `$ALTR_CACHE`, else
    `~/.cache/altr`."""
    root = os.environ.get("ALTR_CACHE")
    path = Path(root) if root else Path.home() / ".cache" / "altr"
    path.mkdir(parents=True, exist_ok=True)
    return path


def shared_data_dir() -> Path | None:
    """The real R2R data directory if one is present: `$ALTR_DATA`, else `../shared/data`
    beside the checkout. `None` when neither exists."""
    env = os.environ.get("ALTR_DATA")
    candidates = [Path(env)] if env else []
    candidates.append(REPO_ROOT.parent / "shared" / "data")
    for candidate in candidates:
        if (candidate / "connectivity").is_dir():
            return candidate
    return None
