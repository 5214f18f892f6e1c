"""Saving and loading the pre-trained encoders in the form the navigation agents warm-start
from: `language_encoder.pt` and `visual_encoder.pt` (plain state dicts) beside
`encoders.json` (their configs, the vocabulary, the feature source and provenance)."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import torch

from altr.models.language import LanguageEncoder, LanguageEncoderConfig
from altr.models.visual import VisualEncoder, VisualEncoderConfig

LANGUAGE_FILE = "language_encoder.pt"
VISUAL_FILE = "visual_encoder.pt"
META_FILE = "encoders.json"
FORMAT_VERSION = 1


@dataclass
class Encoders:
    language: LanguageEncoder
    visual: VisualEncoder
    vocab_tokens: list[str]
    meta: dict  # everything in encoders.json (configs, feature_source, git_revision, seed, ...)


def save_encoders(
    language: LanguageEncoder,
    visual: VisualEncoder,
    vocab_tokens: list[str],
    out_dir: str | Path,
    **extra: object,
) -> Path:
    """Write the two encoders and their metadata into `out_dir`; `extra` (JSON-serialisable)
    goes into encoders.json too. Returns out_dir."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    if len(vocab_tokens) != language.cfg.vocab_size:
        raise ValueError(f"vocabulary has {len(vocab_tokens)} tokens but the encoder embeds {language.cfg.vocab_size}")
    torch.save({k: v.detach().cpu() for k, v in language.state_dict().items()}, out / LANGUAGE_FILE)
    torch.save({k: v.detach().cpu() for k, v in visual.state_dict().items()}, out / VISUAL_FILE)
    meta = {
        "format_version": FORMAT_VERSION,
        "language": language.cfg.to_dict(),
        "visual": visual.cfg.to_dict(),
        "vocab": list(vocab_tokens),
        **extra,
    }
    (out / META_FILE).write_text(json.dumps(meta, indent=1))
    return out


def load_encoders(directory: str | Path, device: torch.device | str = "cpu") -> Encoders:
    """Rebuild the language and visual encoders saved by `save_encoders` (or by the
    pre-training run whose `encoders/` folder this is)."""
    root = Path(directory)
    for name in (META_FILE, LANGUAGE_FILE, VISUAL_FILE):
        if not (root / name).is_file():
            raise FileNotFoundError(f"{root / name}: missing (not an encoder directory written by altr.pretrain)")
    try:
        meta = json.loads((root / META_FILE).read_text())
        language_cfg = LanguageEncoderConfig(**meta["language"])
        visual_cfg = VisualEncoderConfig(**meta["visual"])
        vocab = list(meta["vocab"])
    except (json.JSONDecodeError, KeyError, TypeError) as err:
        raise ValueError(f"{root / META_FILE}: malformed encoder metadata ({err})") from None
    if meta.get("format_version") != FORMAT_VERSION:
        raise ValueError(f"{root / META_FILE}: format_version {meta.get('format_version')} is not {FORMAT_VERSION}")
    visual_state = torch.load(root / VISUAL_FILE, map_location="cpu", weights_only=True)
    language = LanguageEncoder(language_cfg)
    visual = VisualEncoder(visual_cfg, visual_state["orientations"].numpy())
    language.load_state_dict(torch.load(root / LANGUAGE_FILE, map_location="cpu", weights_only=True))
    visual.load_state_dict(visual_state)
    return Encoders(language.to(device), visual.to(device), vocab, meta)
