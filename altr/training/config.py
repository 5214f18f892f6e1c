"""What every run configuration shares (`PretrainConfig`, `AgentConfig`, `SpeakerConfig`):
flat dataclasses with scale presets, overrides whose unknown keys are an error naming the
class and the keys, JSON in and out, and a stable digest of the fields that change the result.

A config class lists its presets in `PRESETS` (scale -> field overrides), the fields that
do not change the result in `NON_SEMANTIC`, those its own settings leave unread in
`unread_fields` (two runs that differ only there are the same run), and in `DIGEST_ONLY_WHEN_SET` the fields added
after digests were published (released runs): they enter the digest only when they differ
from their default, so adding a field does not change the digest of a run that never set it.
`preset_fields` is the hook for a config whose preset depends on more than the scale (the
agents: per-agent overrides, warm-start recipes).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any, ClassVar, TypeVar

from altr.config_file import read_config_object

Config = TypeVar("Config", bound="RunConfig")


@dataclass
class RunConfig:
    """The fields of how a run is run and of the data it reads, shared by every config (they
    come first in its fields). A subclass adds its own, each with a default."""

    eval_every: int = 0  # validate every N steps (0 = only at the end)
    seed: int = 0
    threads: int = 1  # torch threads of the process
    device: str = "cpu"
    checkpoint_every: int = 1000
    log_every: int = 10
    resume: bool = True  # continue a run found in out_dir (bit-exact)
    progress: bool = True  # the progress bar
    # The data a run reads, read the same way by every trainer
    data_dir: str = ""
    out_dir: str = ""
    scale: str = "default"  # the preset these values started from (recorded, not used)
    feature_source: str = "objects"
    feature_path: str = ""  # "" = the source's default location
    feature_norm: str = "per_dim"  # "per_dim", "global" or "none" (altr.training.inputs)
    prefetch_mb: float = 1024.0  # features of the used scans are loaded into memory below this
    max_tokens: int = 80  # instructions are cut to this many token ids
    max_train_instructions: int = 0  # 0 = all
    embed_dim: int = 300  # word embeddings (GloVe)
    view_dropout: float = 0.0  # dropout on the image features (training only)
    grad_clip: float = 5.0  # max global gradient norm; 0 = no clipping

    PRESETS: ClassVar[dict[str, dict[str, Any]]] = {}
    # Where a run is written, how it reports, and the preset its values started from (a label:
    # the fields themselves are the run) change nothing it computes.
    NON_SEMANTIC: ClassVar[tuple[str, ...]] = ("progress", "resume", "out_dir", "data_dir", "scale")
    DIGEST_ONLY_WHEN_SET: ClassVar[tuple[str, ...]] = ()
    # The fields a command names beside --scale, which a preset leaves to it (the seed; an
    # agent's kind and warm start): what `nearest_preset` keeps when it builds each preset.
    COMMAND_FIELDS: ClassVar[tuple[str, ...]] = ("seed",)

    def to_dict(self) -> dict[str, Any]:
        """Every field, tuples as lists (the JSON form)."""
        data = dataclasses.asdict(self)
        return {k: list(v) if isinstance(v, tuple) else v for k, v in data.items()}

    @classmethod
    def from_dict(cls: type[Config], data: dict[str, Any]) -> Config:
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise ValueError(f"{cls.__name__}: unknown key(s) {unknown}; known: {sorted(known)}")
        return cls(**data)

    @classmethod
    def from_json(cls: type[Config], path: str | Path) -> Config:
        data = read_config_object(path)
        try:
            return cls.from_dict(data)
        except (TypeError, ValueError) as err:
            raise ValueError(f"{path}: {err}") from None

    @classmethod
    def preset_fields(cls, scale: str, overrides: dict[str, Any]) -> dict[str, Any]:
        """The fields of preset `scale` before `overrides` (a hook; the scale's dict by default)."""
        return dict(cls.PRESETS[scale])

    @classmethod
    def preset(cls: type[Config], scale: str, **overrides: Any) -> Config:
        """The preset `scale` with `overrides` applied (unknown keys are an error)."""
        if scale not in cls.PRESETS:
            raise ValueError(f"{cls.__name__}: unknown scale {scale!r}; choose from {sorted(cls.PRESETS)}")
        return cls.from_dict({**cls.preset_fields(scale, overrides), "scale": scale, **overrides})

    def unread_fields(self) -> set[str]:
        """The fields this config's own settings leave unread (e.g. the policy-gradient
        coefficients of an agent that only imitates): a hook, none by default."""
        return set()

    def semantic_dict(self) -> dict[str, Any]:
        """The fields that change the result: NON_SEMANTIC and unread fields left out, and
        DIGEST_ONLY_WHEN_SET ones left out at their default."""
        # Defaults in the JSON form of to_dict (tuples as lists), so a tuple field at its default is left out.
        defaults = {f.name: list(f.default) if isinstance(f.default, tuple) else f.default for f in dataclasses.fields(self)}
        unread = self.unread_fields()
        return {k: v for k, v in self.to_dict().items() if k not in self.NON_SEMANTIC and k not in unread
                and not (k in self.DIGEST_ONLY_WHEN_SET and v == defaults[k])}

    def nearest_preset(self) -> tuple[str, dict[str, Any]]:
        """What this run is, whatever its `scale` label says: the scale whose preset (given this
        run's COMMAND_FIELDS) differs from it in the fewest fields of the digest, and those
        fields with this run's values ({} when the run equals the preset). A run made from
        `real_quick` plus overrides that add up to `real` is ("real", {}); the label wins ties."""
        ours = self.to_dict()
        command = {k: getattr(self, k) for k in self.COMMAND_FIELDS}
        best: tuple[str, dict[str, Any]] | None = None
        for scale in sorted(self.PRESETS, key=lambda s: s != self.scale):
            try:
                preset = type(self).preset(scale, **command)
            except ValueError:  # a preset these command fields cannot make
                continue
            theirs = preset.to_dict()
            # A field one side never reads differs only through the field that decides it (a rule).
            compared = (set(self.semantic_dict()) | set(preset.semantic_dict())) - self.unread_fields() - preset.unread_fields()
            differs = {k: ours[k] for k in sorted(compared) if ours[k] != theirs[k]}
            if best is None or len(differs) < len(best[1]):
                best = (scale, differs)
        return best if best is not None else (self.scale, self.semantic_dict())

    def digest(self) -> str:
        """sha256 of the semantic fields as sorted JSON: equal configs, equal digests."""
        return hashlib.sha256(json.dumps(self.semantic_dict(), sort_keys=True).encode()).hexdigest()
