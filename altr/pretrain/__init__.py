"""Pre-training on the auxiliary tasks (CMA, NVS) with mined negatives: the configuration, the
trainer (single process or torchrun/DDP), validation AUC and checkpoint utilities.

    from altr.pretrain import PretrainConfig, train, evaluate_checkpoint
    result = train(PretrainConfig.preset("smoke", data_dir=..., out_dir=...))
"""

from altr.pretrain.checkpoint import Pretrained, load_pretrained
from altr.pretrain.config import PRESETS, PretrainConfig
from altr.pretrain.evaluate import alignment_matrix, evaluate_checkpoint, score_pairs
from altr.pretrain.metrics import roc_auc
from altr.pretrain.trainer import TrainingStopped, TrainResult, train

__all__ = [
    "PRESETS",
    "PretrainConfig",
    "Pretrained",
    "TrainResult",
    "TrainingStopped",
    "alignment_matrix",
    "evaluate_checkpoint",
    "load_pretrained",
    "roc_auc",
    "score_pairs",
    "train",
]
