"""`PretrainConfig`: the one flat, typed configuration of auxiliary-task pre-training, and its
scale presets.

Presets ("smoke", "default", "paper") set sizes and budgets; any field can be overridden.
"paper" uses the sizes and optimiser of Sec. 6.1 (2x256 BiLSTM, 300-d GloVe, 2x512 visual
LSTM, 128-unit cross-modal layers, momentum SGD lr 1e-2 decayed by 0.8 every 0.5 M steps).
The paper gives neither the batch size nor the number of steps; we choose 32 instructions per
batch (each with its positive and 10 negatives, 352 pairs) and 1.5 M steps. At every scale
the learning rate decays by `lr_decay` every `lr_decay_every` steps, and `lr_decay_every = 0`
means steps // 3 (0.5 M of 1.5 M at paper scale), so smaller budgets see the same schedule
shape.

The small presets ("smoke", "default") deviate on purpose, and say so here: Adam (lr 3e-3)
instead of momentum SGD, cosine alignment (`cosine`, see altr.models.two_tower) and
class-balanced BCE (`balance_classes`). Measured on the smoke world: with the paper's recipe
the CMA loss stays at 0.305 (the entropy of the 1:10 label prior) for the 300 steps such a
run has, and the AUC at 0.5; the paper's 1.5 M steps are not a budget a test can afford.

Alignment score for AUC (`score`): "auto" uses the CMA logit when CMA is trained, otherwise
(the NVS-only row of Table 3) the NVS-derived path score of altr.models.two_tower, since an
untrained CMA head would only measure its random initialisation.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from altr.data.orientation import MOVE_INPUTS, VIEW_FRAMES
from altr.models.sizes import SCALE_SIZES, EncoderSizes
from altr.models.two_tower import NVS_TARGETS
from altr.negative_kinds import NEGATIVE_KINDS, canonical_order
from altr.training.config import RunConfig

TASKS = ("cma", "nvs")
SCORE_KINDS = ("auto", "cma", "nvs")
FEATURE_NORMS = ("per_dim", "global", "none")

# Fields that do not change what is computed: they may differ when a run is resumed.
NON_SEMANTIC = RunConfig.NON_SEMANTIC


@dataclass
class PretrainConfig(EncoderSizes, RunConfig):
    # What is trained
    tasks: tuple[str, ...] = ("cma", "nvs")
    negatives: tuple[str, ...] = NEGATIVE_KINDS  # kept in NEGATIVE_KINDS order (a set, really)
    n_ps: int = 4  # negatives per positive of each kind (paper: 4 PS, 3 RW, 3 PR)
    n_rw: int = 3
    n_pr: int = 3
    min_distance: float = 5.0  # RW threshold in metres (paper: 5 m)
    balance_classes: bool = False  # weigh positive pairs by the negatives per positive in the BCE
    alpha: float = 0.5  # alpha * L_alignment + (1 - alpha) * L_coherence
    score: str = "auto"  # alignment score used for AUC: auto = cma if trained, else nvs
    # Model sizes: the towers' (text_hidden ... attn_dim) come from EncoderSizes (altr.models.sizes),
    # shared with the agents that warm-start from them; the CMA projections' are these.
    cross_dim: int = 128
    nvs_ks: tuple[int, ...] = (1, 2)
    # feature_norm (a RunConfig field): "per_dim" standardises each dimension (train-scan
    # statistics; dense CNN features); "global": one scale for all dimensions (sparse
    # features, e.g. "sight"); "none".
    # The view convention (altr.data.orientation): views relative to the arrival heading or
    # in the house frame (ablation); the per-step move input (previous move, next move, none).
    # "previous" is the agents' default step order (altr.agents.navigator): at step t the state
    # reads the views of t and the move that led there, so a warm-started encoder sees in
    # navigation exactly what it saw here.
    view_frame: str = "arrival"
    move_input: str = "previous"
    nvs_target: str = "learned"  # NVS latents: context-free pooling, or "state" (ablation)
    cosine: bool = False  # CMA on L2-normalised projections x learned temperature (not the paper)
    temperature: float = 5.0
    # Optimisation
    optimizer: str = "sgd"  # "sgd" (momentum SGD, the paper), "adam", or "adamw" (decoupled weight decay)
    weight_decay: float = 0.0  # AdamW's decoupled decay: keeps the encoders near a fresh init's scale
    batch_instructions: int = 32
    steps: int = 1_500_000
    lr: float = 1e-2
    momentum: float = 0.9
    lr_decay: float = 0.8
    lr_decay_every: int = 0  # 0 = steps // 3
    # Validation (PR + RW negatives only, as the paper; mined once with val_seed)
    val_splits: tuple[str, ...] = ("val_seen", "val_unseen")
    val_n_pr: int = 3
    val_n_rw: int = 3
    val_n_ps: int = 3  # PS validation negatives: diagnostics only, never in the headline AUC
    val_seed: int = 0
    val_max_instructions: int = 0  # 0 = all; else the first N instructions of each split
    mine_threads: int = 1  # threads of the Rust negative mining

    # Added after runs were released: digested (and so in the run identity) only when set, so
    # earlier runs keep their digests.
    DIGEST_ONLY_WHEN_SET: ClassVar[tuple[str, ...]] = ("weight_decay",)
    COMMAND_FIELDS: ClassVar[tuple[str, ...]] = ("seed", "tasks", "negatives")

    def __post_init__(self) -> None:
        if isinstance(self.feature_norm, bool):  # configs written before the three modes
            self.feature_norm = "per_dim" if self.feature_norm else "none"
        for name in ("tasks", "negatives", "nvs_ks", "val_splits"):
            value = getattr(self, name)
            if isinstance(value, str):
                value = [v for v in value.split(",") if v]
            setattr(self, name, tuple(value))
        self.negatives = canonical_order(self.negatives)  # the same run, whatever order they were given in
        self.validate()

    def validate(self) -> None:
        def bad(msg: str) -> None:
            raise ValueError(f"PretrainConfig: {msg}")

        if not self.tasks or set(self.tasks) - set(TASKS) or len(set(self.tasks)) != len(self.tasks):
            bad(f"tasks must be a non-empty subset of {TASKS}, got {self.tasks}")
        if not self.negatives or set(self.negatives) - set(NEGATIVE_KINDS) or len(set(self.negatives)) != len(self.negatives):
            bad(f"negatives must be a non-empty subset of {NEGATIVE_KINDS}, got {self.negatives}")
        if self.optimizer not in ("sgd", "adam", "adamw"):
            bad(f"optimizer must be 'sgd', 'adam' or 'adamw', got {self.optimizer!r}")
        if self.weight_decay < 0 or (self.weight_decay and self.optimizer != "adamw"):
            bad(f"weight_decay is AdamW's decoupled decay (optimizer='adamw', decay >= 0), got {self.weight_decay} "
                f"with {self.optimizer!r}")
        if not self.temperature > 0:
            bad(f"temperature must be > 0, got {self.temperature}")
        for name, allowed in (("feature_norm", FEATURE_NORMS), ("view_frame", VIEW_FRAMES),
                              ("move_input", MOVE_INPUTS), ("nvs_target", NVS_TARGETS)):
            if getattr(self, name) not in allowed:
                bad(f"{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if not 0.0 <= self.view_dropout < 1.0:
            bad(f"view_dropout must be in [0, 1), got {self.view_dropout}")
        if self.score not in SCORE_KINDS:
            bad(f"score must be one of {SCORE_KINDS}, got {self.score!r}")
        if self.score == "nvs" and "nvs" not in self.tasks:
            bad("score 'nvs' needs the nvs task")
        if sum(self.negative_counts().values()) < 1:
            bad("no negatives per positive: raise n_ps / n_rw / n_pr for the chosen kinds")
        if not self.nvs_ks or any(k < 1 for k in self.nvs_ks):
            bad(f"nvs_ks must be positive offsets, got {self.nvs_ks}")
        if not 0.0 <= self.alpha <= 1.0:
            bad(f"alpha must be in [0, 1], got {self.alpha}")
        positive = ("embed_dim", "text_hidden", "text_layers", "text_out", "visual_hidden", "visual_layers",
                    "attn_dim", "cross_dim", "batch_instructions", "steps", "threads", "mine_threads",
                    "checkpoint_every", "log_every", "max_tokens")
        for name in positive:
            if getattr(self, name) < 1:
                bad(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.checkpoint_every % self.log_every:
            # a resumed run restarts its logging window at the checkpoint: keep windows aligned
            bad(f"checkpoint_every ({self.checkpoint_every}) must be a multiple of log_every ({self.log_every})")
        for name in ("lr", "momentum", "lr_decay", "grad_clip", "prefetch_mb", "min_distance"):
            value = getattr(self, name)
            if not value >= 0.0:  # also rejects NaN
                bad(f"{name} must be >= 0, got {value}")
        for name in ("n_ps", "n_rw", "n_pr", "val_n_pr", "val_n_rw", "val_n_ps", "lr_decay_every", "eval_every",
                     "max_train_instructions", "val_max_instructions"):
            if getattr(self, name) < 0:
                bad(f"{name} must be >= 0, got {getattr(self, name)}")

    # -- derived values ----------------------------------------------------------------
    def negative_counts(self) -> dict[str, int]:
        """Negatives per positive of each kind used for training (0 for kinds not chosen)."""
        counts = {"ps": self.n_ps, "rw": self.n_rw, "pr": self.n_pr}
        return {k: (counts[k] if k in self.negatives else 0) for k in NEGATIVE_KINDS}

    def decay_every(self) -> int:
        return self.lr_decay_every or max(1, self.steps // 3)

    def score_kind(self) -> str:
        if self.score != "auto":
            return self.score
        return "cma" if "cma" in self.tasks else "nvs"

    # -- (de)serialisation ---------------------------------------------------------------



PRESETS: dict[str, dict[str, Any]] = {
    # Seconds on one CPU core: small towers, a short run, few validation pairs. Adam, cosine
    # alignment and class-balanced BCE: with the paper's momentum SGD, plain dot product and
    # 1:10 BCE the score sits at the constant-prior plateau for the whole of such short runs
    # (measured: loss 0.305 = entropy of the 1:11 prior after 300 steps, AUC ~0.5). With this
    # recipe, one-layer towers (altr.models.sizes) and 200 steps the smoke world's val AUC is
    # 83 seen / 75 unseen.
    "smoke": dict(**SCALE_SIZES["smoke"], cross_dim=32,
                  batch_instructions=16, steps=200, optimizer="adam", lr=3e-3, cosine=True,
                  balance_classes=True, checkpoint_every=100, log_every=10, val_max_instructions=60),
    # One table row on the embedded default world in a few CPU minutes (same recipe): 600
    # steps, 160-270 s a run two at a time, the 9 runs of Tables 1 and 3 in a third of the
    # main command's hour (1,000 steps put the whole command at about 90 min on a slow day).
    "default": dict(**SCALE_SIZES["default"], cross_dim=64,
                    batch_instructions=16, steps=600, optimizer="adam", lr=3e-3, cosine=True,
                    balance_classes=True, checkpoint_every=200, log_every=25),
    # The real R2R data on this project's 2-core CPU: the default towers and recipe on the
    # line-of-sight views (one global scale), with dropout 0.3 on them (unseen-house AUC is
    # limited by overfitting to the 61 training houses). 4,400 steps of 16 instructions = 5
    # epochs of the 14,039 train instructions (wall times: docs/measured-times.md).
    "real": dict(**SCALE_SIZES["real"], cross_dim=64,
                 batch_instructions=16, steps=4400, optimizer="adam", lr=3e-3, cosine=True,
                 balance_classes=True, checkpoint_every=500, log_every=25, feature_source="sight",
                 feature_norm="global", view_dropout=0.3),
    # The same recipe for half an epoch (440 steps): the
    # scale at which the tables' orderings are judged over 3 seeds on this machine (Tables 1
    # and 3 are 9 runs per seed).
    "real_quick": dict(**SCALE_SIZES["real_quick"], cross_dim=64,
                       batch_instructions=16, steps=440, optimizer="adam", lr=3e-3, cosine=True,
                       balance_classes=True, checkpoint_every=220, log_every=20, feature_source="sight",
                       feature_norm="global", view_dropout=0.3),
    # The paper's sizes and optimiser (Sec. 6.1); batch size and step count are our choice.
    # The paper used ResNet-152 features; without images it reads the line-of-sight views.
    "paper": dict(**SCALE_SIZES["paper"], batch_instructions=32, steps=1_500_000, optimizer="sgd", lr=1e-2, checkpoint_every=5000,
                  log_every=100, feature_source="sight", feature_norm="global"),
}


def _defaults_are_valid() -> None:  # executed at import: a broken preset fails loudly
    for scale in PRESETS:
        PretrainConfig.preset(scale)


PretrainConfig.PRESETS = PRESETS
_defaults_are_valid()
