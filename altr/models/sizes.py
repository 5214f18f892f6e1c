"""The two towers' sizes (the language and the visual encoder), declared once for pre-training
and the agents: an agent warm-starts a pre-trained tower only when its sizes are the
pre-training's, field for field (altr.agents.trainer refuses otherwise, naming the field).

`EncoderSizes` holds the fields, with the paper's sizes as defaults (Sec. 6.1); both
`PretrainConfig` and `AgentConfig` inherit them. `SCALE_SIZES` gives each scale preset's
sizes, read by both presets, so the smoke, default and real presets of the two trainers cannot
drift apart. The speaker is not a tower (it shares no weights with them) and keeps its own
sizes (altr.speaker.config).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any


@dataclass
class EncoderSizes:
    text_hidden: int = 256  # language LSTM state, per direction
    text_layers: int = 2
    text_out: int = 512  # H^X: the language tower's output
    visual_hidden: int = 512  # visual LSTM state (H^V)
    visual_layers: int = 2
    attn_dim: int = 128  # the visual tower's view attention


ENCODER_FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(EncoderSizes))

# Small towers for the CPU presets: "smoke" trains in seconds; "default", "real" and
# "real_quick" fit one CPU core per run on the real data (wall times: docs/measured-times.md).
_CPU = dict(text_hidden=64, text_layers=2, text_out=128, visual_hidden=128, visual_layers=2, attn_dim=64)
SCALE_SIZES: dict[str, dict[str, Any]] = {
    "smoke": dict(text_hidden=64, text_layers=1, text_out=64, visual_hidden=64, visual_layers=1, attn_dim=32),
    "default": _CPU,
    "real": _CPU,
    "real_quick": _CPU,
    "paper": {},  # the defaults
}


def size_mismatches(config: Any, found: dict[str, int]) -> list[str]:
    """One 'field: this config's X, the pre-trained encoder's Y' per size of `found` (by
    EncoderSizes name, as language_sizes / visual_sizes give them) that `config` sets otherwise."""
    return [f"{name}: this config's {getattr(config, name)}, the pre-trained encoder's {value}"
            for name, value in found.items() if getattr(config, name) != value]


def tower_configs(cfg: Any, vocab_size: int, feature_dim: int) -> tuple[Any, Any]:
    """The language and visual tower configs that `cfg` (a PretrainConfig or an AgentConfig:
    EncoderSizes with embed_dim, move_input and view_dropout) builds; language_sizes and
    visual_sizes read the sizes back."""
    from altr.data.orientation import MOVE_DIM
    from altr.models.language import LanguageEncoderConfig
    from altr.models.visual import VisualEncoderConfig

    language = LanguageEncoderConfig(vocab_size=vocab_size, embed_dim=cfg.embed_dim, hidden=cfg.text_hidden,
                                     layers=cfg.text_layers, out_dim=cfg.text_out)
    visual = VisualEncoderConfig(feature_dim=feature_dim, hidden=cfg.visual_hidden, layers=cfg.visual_layers,
                                 attn_dim=cfg.attn_dim, move_dim=0 if cfg.move_input == "none" else MOVE_DIM,
                                 view_dropout=cfg.view_dropout)
    return language, visual


def language_sizes(cfg: Any) -> dict[str, int]:
    """A language tower's sizes (altr.models.language.LanguageEncoderConfig) by EncoderSizes name."""
    return {"embed_dim": cfg.embed_dim, "text_hidden": cfg.hidden, "text_layers": cfg.layers, "text_out": cfg.out_dim}


def visual_sizes(cfg: Any) -> dict[str, int]:
    """A visual tower's sizes (altr.models.visual.VisualEncoderConfig) by EncoderSizes name."""
    return {"visual_hidden": cfg.hidden, "visual_layers": cfg.layers, "attn_dim": cfg.attn_dim}
