"""Models of the auxiliary tasks: the language and visual encoders (the parts the navigation
agents reuse), the cross-modal alignment score (Eqs. 7-9), the InfoNCE coherence loss (Eqs.
10-11) and the two-tower model that combines them. Nothing here imports the trainer."""

from altr.models.alignment import alignment_matrix, cma_score
from altr.models.io import Encoders, load_encoders, save_encoders
from altr.models.language import LanguageEncoder, LanguageEncoderConfig
from altr.models.losses import alignment_loss, combined_loss, info_nce
from altr.models.two_tower import NvsLogits, TwoTowerConfig, TwoTowerModel
from altr.models.visual import VisualEncoder, VisualEncoderConfig

__all__ = [
    "Encoders",
    "LanguageEncoder",
    "LanguageEncoderConfig",
    "NvsLogits",
    "TwoTowerConfig",
    "TwoTowerModel",
    "VisualEncoder",
    "VisualEncoderConfig",
    "alignment_loss",
    "alignment_matrix",
    "cma_score",
    "combined_loss",
    "info_nce",
    "load_encoders",
    "save_encoders",
]
