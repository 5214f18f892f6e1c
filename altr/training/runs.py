"""A run's identity, the one every consumer uses (the tables' run cache, the reproduction's
report, releases through `RunConfig.digest`): the config's fields that change the result
(`RunConfig.semantic_dict`, whose field lists each config class declares once) together with
the inputs those fields name only by their location: the data directory, the pre-training run
a warm start reads, and instruction files an agent trains on. The data directory also enters
by its files (`DataDir.input_files_fingerprint`: path, size and time of every input file), so
a cache never returns a run trained on data that was edited since.

A location under `root` (a run cache) is written relative to it, so a cache moved elsewhere
keeps its identities; a location outside it is written as given.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path
from typing import Any

from altr.data.dataset import DataDir
from altr.training.config import RunConfig

# Fields that name an input by where it lies, which the digest leaves out (a released run's
# digest must not depend on the machine) and a run's identity puts back.
LOCATED_INPUTS = ("data_dir", "pretrained")


def _plain(value: Any) -> Any:
    """JSON-stable form (paths as strings, tuples as lists)."""
    if isinstance(value, Path):
        return str(value)
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _located(value: str, root: Path | None) -> str:
    """A path under `root` as "cache:<relative path>"; any other value as given."""
    if root is None or not value:
        return value
    path = Path(value).resolve()
    return f"cache:{path.relative_to(root)}" if path.is_relative_to(root) else value


def identity_fields(cfg: RunConfig, root: str | Path | None = None) -> dict[str, Any]:
    """What a run's identity is made of: the semantic fields and the located inputs."""
    if not isinstance(cfg, RunConfig):
        raise TypeError(f"run identity: expected a RunConfig, got {type(cfg)!r}")
    base = None if root is None else Path(root).resolve()
    fields = _plain(cfg.semantic_dict())
    for name in LOCATED_INPUTS:
        value = _plain(getattr(cfg, name, ""))
        if name == "data_dir" or value:  # every run reads a data directory; only a warm start a pre-training
            fields[name] = _located(value, base)
    if cfg.data_dir and Path(cfg.data_dir).is_dir():
        fields["data_files"] = DataDir(cfg.data_dir).input_files_fingerprint()
    if "train_data" in fields:  # an augmented set or a Table 2 subset, in the cache or elsewhere
        fields["train_data"] = [_located(v, base) if v.endswith(".json") else v for v in fields["train_data"]]
    return fields


def run_identity(cfg: RunConfig, root: str | Path | None = None) -> str:
    """16 hex digits: equal identities, the same run."""
    blob = json.dumps(identity_fields(cfg, root), sort_keys=True)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]
