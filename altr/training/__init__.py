"""The training runtime that pre-training, the navigation agents and the speaker share: the
loop (`run_loop` over a `TrainingTask`'s hooks), checkpoints, bit-exact resume, DDP
(`Distributed`), torch thread control, the progress bar, training curves (scalars CSV and
TensorBoard) and run provenance (git revision with a dirty flag, environment JSON).

Nothing here knows about a particular model: `altr.pretrain.trainer` is the example of a
task plugged into the loop.
"""

from altr.training.checkpoint import (
    CHECKPOINT_NAME,
    config_differences,
    read_checkpoint,
    save_checkpoint,
    weights_digest,
)
from altr.training.curves import plot_scalars
from altr.training.device import resolve_device
from altr.training.distributed import Distributed
from altr.training.loop import LoopSpec, TrainingStopped, TrainingTask, run_loop, train_config
from altr.training.progress import progress_bar
from altr.training.provenance import (
    ENVIRONMENT_NAME,
    environment,
    git_revision,
    revision_label,
    write_environment,
)
from altr.training.scalars import SCALARS_NAME, TENSORBOARD_DIR, ScalarLog, read_scalars
from altr.training.threads import torch_threads

__all__ = [
    "CHECKPOINT_NAME",
    "ENVIRONMENT_NAME",
    "SCALARS_NAME",
    "TENSORBOARD_DIR",
    "Distributed",
    "LoopSpec",
    "ScalarLog",
    "TrainingStopped",
    "TrainingTask",
    "config_differences",
    "environment",
    "git_revision",
    "plot_scalars",
    "progress_bar",
    "read_checkpoint",
    "read_scalars",
    "resolve_device",
    "revision_label",
    "run_loop",
    "save_checkpoint",
    "torch_threads",
    "train_config",
    "weights_digest",
    "write_environment",
]
