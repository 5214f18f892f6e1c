"""`AgentConfig`: the one flat, typed configuration of navigation-agent training, and its
scale presets.

Choices the paper leaves open (Sec. 5.2 / 6.1), stated once here:
- Step limit `max_steps` = 20 panoramic moves (R2R paths have 4-6 hops; the limit only
  stops agents that wander).
- RCM: gamma = 0.9; entropy bonus 0.01 x the mean policy entropy; value (baseline) loss
  weight 0.5. Behaviour cloning is teacher forcing along the shortest path (the
  demonstrations); it alone fills the first `bc_warmup_steps` batches. After them,
  `rcm_rule` says how imitation and policy gradient share the batches:
  - "interleaved": each policy-gradient batch is preceded by K behaviour-cloning batches,
    K = floor(bc_k0 * bc_k_decay ** n) after n policy-gradient batches (exponential decay,
    so training becomes pure policy gradient: with bc_k0 = 4 and decay 0.9 after 14 PG
    batches); the advantage R_t - b_t is not normalised;
  - "mixed" (EnvDrop, Tan et al. 2019): every batch is rolled out twice, teacher-forced and
    sampled, and the loss is il_weight x imitation + pg_weight x (policy-gradient loss),
    the advantage standardised over the batch's acting steps, so the policy term has the
    imitation term's scale whatever the reward's unit (metres);
  - "imitation": behaviour cloning only (no policy gradient).
- SF: student forcing: every action is sampled from the policy and the loss is the
  cross-entropy against the teacher's action at the visited state, after `bc_warmup_steps`
  teacher-forced batches: a fresh policy sampled from the start almost never visits the goal,
  so STOP is almost never the teacher's label and P(STOP) collapses (measured on the smoke
  world: 1 STOP label in 995), and the follower never learns to stop. The warm-up is our
  departure from pure student forcing; `sf_teacher_weight` > 0 adds a second one, a
  teacher-forced pass in every batch (loss: student CE + weight x teacher CE), which keeps
  one STOP label per demonstration in every batch.
- SF decoding, `stop_on_revisit` (on for SF at every scale, off for RCM): greedy decoding
  stops where the argmax would step back onto a viewpoint the agent has already stood on.
  Student forcing labels every state with the shortest-path oracle's action, which never
  stops away from the goal, so a lost follower learns to keep moving: on the real data 19 %
  of its val-unseen episodes cycled until the step limit (PL 16.4 m against the reference's
  9.5). Choice made on val seen, both SF seeds, by re-decoding the same weights (the rule
  only cuts a greedy trajectory short, so it was measured exactly on the results files):
  SPL 47.05 without the rule, 48.25 with it (SR 52.55 -> 51.15); Fried et al.'s 10-move
  limit 47.9, third entry 47.8. RCM, whose rewards already teach it to stop: val-seen SR
  48.6 -> 47.8 with it, so off.
- Step order and move input (`move_input`): "previous" (the default) updates the
  navigator's state with the current panorama and the previous action before deciding, the
  order of Fried et al. and RCM, and pre-training's move input "previous"; "next" decides
  first and advances after, with the chosen move (pre-training's "next", the ablation);
  "none" updates first without any move input. A warm-started visual encoder must have been
  pre-trained with the same move input.
- Learning rates: `lr` for every parameter that is not warm-started and `lr_pretrained` for
  the warm-started encoders (the paper: 1e-4 without pre-training, 1e-5 with; we read
  "1e-5 if warm-started" as applying to the pre-trained parts, the new layers keeping 1e-4).
  Decay by `lr_decay` every `lr_decay_every` steps (paper: 0.5 every 0.2 M steps; 0 = never).
- Warm-start recipes (`warm_recipe`, applied by `AgentConfig.preset` from the cold rate `lr`
  of the scale; fields given explicitly win):
  - "split-lr" (the default): new layers at `lr`, the warm-started encoders at `lr` / 10;
  - "paper": the whole warm-started agent at `lr` / 10, the paper's 1e-5 against its cold
    agent's 1e-4 (Sec. 6.1);
  - "same-lr": every parameter at `lr`;
  - "freeze-then-tune": the encoders frozen for the first third of the run, then at `lr` / 10
    (PRESS and PREVALENT freeze their pre-trained encoders first);
  - "with-projections": "split-lr", and the navigator's text-attention query starts from
    the pre-trained CMA projections (`warm_projections`, see altr.agents.warm_start);
  - the plasticity controls, each "same-lr" with one change (altr.agents.plasticity):
    "shrink-perturb" (`warm_init`: shrink_lambda * pre-trained + perturb_sigma * fresh init),
    "norm-matched" (each warm tensor rescaled to its fresh init's norm) and "relative-lr"
    (`relative_lr`: each warm tensor's rate scaled by its norm over its fresh init's).
  `frozen_encoder_steps` also serves the frozen-encoder probe: the encoders (pre-trained or
  randomly initialised) stay frozen for the whole run and only the navigator's layers learn.
- The towers' sizes (altr.models.sizes.EncoderSizes, one table per scale shared with
  pre-training) must equal a warm-started encoder's, as its encoders.json records them: a
  mismatch is an error naming the field, so a config records the sizes that were trained.
  For the visual encoder its feature normalisation, move input and view dropout come from the
  pre-training run's encoders.json, for the language encoder its vocabulary. `warm_view_dropout="agent"`
  gives the warm-started visual encoder this config's `view_dropout` instead.

Presets: "paper" has the paper's sizes and optimisers (batch size and steps are ours).
"smoke" and "default" deviate on purpose, as pre-training's small presets do: Adam with lr
1e-3 for both agents (momentum SGD at 1e-4 does not leave the random policy within the few
hundred steps a test can afford), small towers, few steps.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from altr.agents.plasticity import WARM_INITS
from altr.models.sizes import SCALE_SIZES, EncoderSizes
from altr.training.config import RunConfig

AGENTS = ("sf", "rcm")
WARM_STARTS = ("none", "language", "visual", "both")
OPTIMIZERS = ("sgd", "adam")
MOVE_INPUTS = ("previous", "next", "none")
RCM_RULES = ("interleaved", "mixed", "imitation")
WARM_RECIPES = ("split-lr", "paper", "same-lr", "freeze-then-tune", "with-projections", "shrink-perturb",
                "norm-matched", "relative-lr")
TEXT_INPUTS = ("instruction", "none")
WARM_VIEW_DROPOUTS = ("pretraining", "agent")


@dataclass
class AgentConfig(EncoderSizes, RunConfig):
    agent: str = "rcm"
    warm_start: str = "none"
    pretrained: str = ""  # a pre-training run directory (its encoders/) or an encoders directory
    warm_recipe: str = "split-lr"  # how a warm-started agent trains (WARM_RECIPES, module docstring)
    warm_projections: bool = False  # the text-attention query from the pre-trained CMA projections
    frozen_encoder_steps: int = 0  # the language and visual encoders get no update before this step
    # A warm-started visual encoder's dropout on the views: "pretraining" keeps the rate it was
    # pre-trained with (its encoders.json: 0.3 on the real data), "agent" uses `view_dropout`, the
    # cold agent's rate (0.1), so that warm and cold agents regularise their views alike.
    warm_view_dropout: str = "pretraining"
    # What the warm tensors start from (altr.agents.plasticity): "as-pretrained", or
    # "shrink-perturb" (shrink_lambda * pre-trained + perturb_sigma * fresh init) or
    # "norm-matched" (each tensor at its fresh init's norm); relative_lr gives each warm tensor
    # the rate lr_pretrained * ||pre-trained|| / ||fresh init||.
    warm_init: str = "as-pretrained"
    shrink_lambda: float = 0.4
    perturb_sigma: float = 0.1
    relative_lr: bool = False
    # Inputs
    text_input: str = "instruction"  # "none": the text-free control (every instruction empty)
    # What the agent trains on, in order: split names of the data dir ("train") and/or R2R-format
    # JSON files (e.g. speaker-augmented paths); the paper's ALTR trains on train + augmented.
    train_data: tuple[str, ...] = ("train",)
    # How many times each source of train_data enters an epoch, one count per source (empty =
    # once each). The mixture's share of human instructions: train once beside the 160 k
    # augmented pairs is 8% of every batch; (10, 1) makes it 47%.
    train_data_repeats: tuple[int, ...] = ()
    # Model sizes: the towers' (text_hidden ... attn_dim) come from EncoderSizes (altr.models.sizes),
    # shared with pre-training; a warm-started tower must have them (see the module docstring).
    move_input: str = "previous"
    proj_dim: int = 128
    value_hidden: int = 128
    # Environment and decoding
    max_steps: int = 20
    stop_on_revisit: bool = False  # greedy decoding stops rather than step back onto a visited viewpoint
    # Optimisation
    batch_size: int = 64
    steps: int = 1_000_000
    optimizer: str = "adam"
    lr: float = 1e-4
    lr_pretrained: float = 1e-5
    momentum: float = 0.9
    lr_decay: float = 0.5
    lr_decay_every: int = 200_000  # 0 = never
    # RCM
    gamma: float = 0.9
    entropy_coef: float = 0.01
    value_coef: float = 0.5
    bc_warmup_steps: int = 0
    bc_k0: float = 4.0
    bc_k_decay: float = 0.9
    rcm_rule: str = "interleaved"
    il_weight: float = 1.0  # "mixed": weight of the imitation loss
    pg_weight: float = 1.0  # "mixed": weight of the policy-gradient loss (policy + value + entropy)
    sf_teacher_weight: float = 1.0  # SF: weight of a teacher-forced pass added to every student-forced batch
    # Validation
    val_splits: tuple[str, ...] = ("val_seen", "val_unseen")
    val_max_instructions: int = 0  # 0 = all
    # The learning curve: with N > 0, every evaluation during training (step 0, every
    # `eval_every` steps and the last step) decodes the same N instructions of R2R train and of
    # each validation split (altr.agents.curve.curve_subset: fixed, whatever the seed or the
    # agent) and records the encoder diagnostics (altr.agents.diagnostics); the run leaves
    # curve.csv. 0 = evaluations during training decode the whole validation splits.
    curve_instructions: int = 0

    # Added after runs were released: they enter the digest and the run identity
    # (altr.training.runs) only when set, so a released run's digest does not change.
    DIGEST_ONLY_WHEN_SET: ClassVar[tuple[str, ...]] = ("warm_recipe", "warm_projections", "frozen_encoder_steps",
                                                       "stop_on_revisit", "train_data_repeats", "warm_view_dropout",
                                                       "curve_instructions", "warm_init", "shrink_lambda",
                                                       "perturb_sigma", "relative_lr")
    # Fields that change how a trained agent decodes, not what it learns: a released run may be
    # decoded again with them changed (python -m altr.agents redecode).
    DECODING: ClassVar[tuple[str, ...]] = ("stop_on_revisit",)
    NON_SEMANTIC: ClassVar[tuple[str, ...]] = (*RunConfig.NON_SEMANTIC, "pretrained")
    COMMAND_FIELDS: ClassVar[tuple[str, ...]] = ("seed", "agent", "warm_start", "warm_recipe", "pretrained")

    def __post_init__(self) -> None:
        for name in ("val_splits", "train_data"):
            value = getattr(self, name)
            if isinstance(value, str):
                value = [v for v in value.split(",") if v]
            setattr(self, name, tuple(value))
        if not self.train_data:
            raise ValueError("AgentConfig.train_data: name at least one split or file")
        repeats = self.train_data_repeats
        if isinstance(repeats, str | int):
            repeats = [r for r in str(repeats).split(",") if r]
        try:
            self.train_data_repeats = tuple(int(r) for r in repeats)
        except (TypeError, ValueError):
            raise ValueError(f"AgentConfig.train_data_repeats must be whole numbers, got {repeats!r}") from None
        if self.train_data_repeats and (len(self.train_data_repeats) != len(self.train_data)
                                        or min(self.train_data_repeats) < 1):
            raise ValueError(f"AgentConfig.train_data_repeats needs one count >= 1 per source of train_data "
                             f"{list(self.train_data)}, got {list(self.train_data_repeats)}")
        for name, allowed in (("agent", AGENTS), ("warm_start", WARM_STARTS), ("warm_recipe", WARM_RECIPES), ("optimizer", OPTIMIZERS),
                              ("move_input", MOVE_INPUTS), ("rcm_rule", RCM_RULES), ("text_input", TEXT_INPUTS),
                              ("warm_view_dropout", WARM_VIEW_DROPOUTS), ("feature_norm", ("per_dim", "global", "none"))):
            if getattr(self, name) not in allowed:
                raise ValueError(f"AgentConfig.{name} must be one of {allowed}, got {getattr(self, name)!r}")
        if self.warm_start != "none" and not self.pretrained:
            raise ValueError(f"AgentConfig: warm_start={self.warm_start!r} needs `pretrained` (a pre-training run)")
        if self.warm_start == "none" and self.warm_recipe != "split-lr":
            raise ValueError(f"AgentConfig: warm_recipe={self.warm_recipe!r} is a recipe for a warm-started agent "
                             "(set warm_start); a cold agent's rate is `lr`")
        if self.warm_projections and self.warm_start != "both":
            raise ValueError("AgentConfig: warm_projections pairs the pre-trained language and visual encoders "
                             f"through their CMA projections; it needs warm_start='both', got {self.warm_start!r}")
        if self.warm_view_dropout != "pretraining" and not self.warm_visual():
            raise ValueError(f"AgentConfig: warm_view_dropout={self.warm_view_dropout!r} sets a warm-started visual "
                             f"encoder's dropout; warm_start={self.warm_start!r} warm-starts none")
        if self.warm_init not in WARM_INITS:
            raise ValueError(f"AgentConfig.warm_init must be one of {WARM_INITS}, got {self.warm_init!r}")
        if (self.warm_init != "as-pretrained" or self.relative_lr) and self.warm_start == "none":
            raise ValueError("AgentConfig: warm_init and relative_lr act on warm-started encoders; "
                             "warm_start='none' has none")
        if self.warm_init == "shrink-perturb" and not (self.shrink_lambda >= 0 and self.perturb_sigma >= 0):
            raise ValueError("AgentConfig: shrink_lambda and perturb_sigma must be >= 0")
        if self.curve_instructions < 0:
            raise ValueError(f"AgentConfig.curve_instructions must be >= 0, got {self.curve_instructions}")
        if self.frozen_encoder_steps < 0:
            raise ValueError(f"AgentConfig.frozen_encoder_steps must be >= 0, got {self.frozen_encoder_steps}")
        for name in ("batch_size", "steps", "max_steps", "log_every", "checkpoint_every"):
            if getattr(self, name) < 1:
                raise ValueError(f"AgentConfig.{name} must be at least 1, got {getattr(self, name)}")
        if not 0.0 <= self.gamma <= 1.0:
            raise ValueError(f"AgentConfig.gamma must lie in [0, 1], got {self.gamma}")
        if not 0.0 < self.bc_k_decay <= 1.0 or self.bc_k0 < 0:
            raise ValueError("AgentConfig: bc_k0 must be >= 0 and bc_k_decay in (0, 1]")

    def unread_fields(self) -> set[str]:
        """What the trainer (altr.agents.trainer) never reads under these settings."""
        policy_gradient = {"gamma", "entropy_coef", "value_coef"}
        schedules = {"interleaved": {"il_weight", "pg_weight"}, "mixed": {"bc_k0", "bc_k_decay"},
                     "imitation": {*policy_gradient, "il_weight", "pg_weight", "bc_k0", "bc_k_decay"}}
        if self.agent == "sf":
            unread = {"rcm_rule", *policy_gradient, "il_weight", "pg_weight", "bc_k0", "bc_k_decay"}
        else:
            unread = {"sf_teacher_weight", *schedules[self.rcm_rule]}
        if self.optimizer != "sgd":
            unread.add("momentum")
        if self.lr_decay_every == 0:
            unread.add("lr_decay")
        if self.warm_start == "none":
            unread.add("lr_pretrained")
        if self.warm_init != "shrink-perturb":
            unread |= {"shrink_lambda", "perturb_sigma"}
        return unread

    def warm_language(self) -> bool:
        return self.warm_start in ("language", "both")

    def warm_visual(self) -> bool:
        return self.warm_start in ("visual", "both")

    @classmethod
    def preset_fields(cls, scale: str, overrides: dict[str, Any]) -> dict[str, Any]:
        """The scale's fields, the agent's within it, then the warm-start recipe's (computed
        from the cold rate and the run length after `overrides`; fields given explicitly win)."""
        agent = overrides.get("agent", "rcm")
        merged = {**PRESETS[scale], **AGENT_PRESETS.get((scale, agent), {}), **overrides}
        recipe = recipe_fields(merged.get("warm_recipe", "split-lr"), float(merged.get("lr", cls.lr)),
                               int(merged.get("steps", cls.steps)))
        return {**PRESETS[scale], **AGENT_PRESETS.get((scale, agent), {}), **recipe}


NON_SEMANTIC = AgentConfig.NON_SEMANTIC


def recipe_fields(recipe: str, lr: float, steps: int) -> dict[str, Any]:
    """The fields a warm-start recipe sets, given the cold agent's rate `lr` and the run's
    length (module docstring)."""
    if recipe not in WARM_RECIPES:
        raise ValueError(f"AgentConfig.warm_recipe must be one of {WARM_RECIPES}, got {recipe!r}")
    recipes: dict[str, dict[str, Any]] = {
            "split-lr": dict(lr_pretrained=lr / 10),
            "paper": dict(lr=lr / 10, lr_pretrained=lr / 10),
            "same-lr": dict(lr_pretrained=lr),
            "freeze-then-tune": dict(lr_pretrained=lr / 10, frozen_encoder_steps=steps // 3),
            "with-projections": dict(lr_pretrained=lr / 10, warm_projections=True),
            "shrink-perturb": dict(lr_pretrained=lr, warm_init="shrink-perturb"),
            "norm-matched": dict(lr_pretrained=lr, warm_init="norm-matched"),
            "relative-lr": dict(lr_pretrained=lr, relative_lr=True)}
    return recipes[recipe]


_SMALL = dict(embed_dim=300, proj_dim=32, value_hidden=32, optimizer="adam", lr=3e-3, lr_pretrained=3e-4,
              lr_decay_every=0)

PRESETS: dict[str, dict[str, Any]] = {
    # Seconds on one CPU core: tiny towers, a short run, few validation instructions.
    "smoke": dict(_SMALL, **SCALE_SIZES["smoke"], batch_size=16, steps=60, max_steps=10, checkpoint_every=30, log_every=10,
                  val_max_instructions=60, bc_warmup_steps=30, bc_k0=3.0, bc_k_decay=0.95),
    # One table row on the embedded default world in a few CPU minutes. 500 steps, 100 of them
    # behaviour cloning: 130-160 s an RCM run and 220-240 s a Speaker-Follower run, two at a
    # time, so that the 20 agent runs fit the main command's hour beside the pre-training runs
    # (measured from scratch: 44 min in all; at 1,000 steps it was projected at about 90 min
    # on the same slow machine). RCM then ends at val-unseen SR 20.6 (23.6 at 1,000 steps).
    # K decays by 0.999 per PG batch (K is still 3 at the end): with 0.99 RCM turned pure
    # policy gradient by step ~600 of 1,000 and collapsed to val-unseen SR 5.6 (random 2.2).
    "default": dict(_SMALL, **SCALE_SIZES["default"], proj_dim=64, batch_size=32, steps=500, checkpoint_every=250, log_every=25,
                    bc_warmup_steps=100, bc_k_decay=0.999),
    # The real data on one CPU core per run: the sizes of pre-training's "real" preset (so its
    # encoders warm-start), line-of-sight features (one global scale), view dropout 0.1, 3,000
    # steps of 32 episodes (about 7 epochs of the 14k train instructions), lr halved every
    # 1,000 steps. lr 1e-3 / 1e-4 rather than the paper's 1e-4 / 1e-5 (same 10x ratio), chosen
    # on val seen at seed 0: the cold RCM ends at SR / SPL 48.6 / 46.4 at 1e-3 against 33.5 / 32.2
    # at 1e-4 (real-agents-line-of-sight/rcm-seed0, real-transfer/rcm-none-lr1e-4-seed0). RCM learns by the "mixed" rule after 500 behaviour-cloning batches,
    # SF by student forcing with a teacher-forced pass in every batch after 500 teacher-forced
    # batches. Every 250 steps (and at step 0) a learning-curve point on 500 fixed instructions
    # of each split (curve_instructions). Chosen on val seen at seed 0 (docs/results/real-agents-line-of-sight/): RCM val
    # seen SR 48.6 with the decay against 45.9 without it and 45.8 for imitation alone; 22 min
    # a run with the other core busy.
    "real": dict(_SMALL, **SCALE_SIZES["real"], proj_dim=64, batch_size=32, steps=3000, checkpoint_every=500, log_every=50,
                 eval_every=250, curve_instructions=500, feature_source="sight", feature_norm="global", view_dropout=0.1,
                 bc_warmup_steps=500, rcm_rule="mixed", lr=1e-3, lr_pretrained=1e-4, lr_decay_every=1000),
    # The same recipe for 1,000 steps (about 2 epochs), so that every table of the paper fits
    # one `altr.reproduce --data-dir real --jobs 2` (scale real_quick) on this 2-core machine.
    # Behaviour cloning (teacher forcing for SF) for a fifth of the run.
    "real_quick": dict(_SMALL, **SCALE_SIZES["real_quick"], proj_dim=64, batch_size=32, steps=1000, checkpoint_every=500, log_every=50,
                       eval_every=500, feature_source="sight", feature_norm="global", view_dropout=0.1,
                       bc_warmup_steps=200, rcm_rule="mixed", lr=1e-3, lr_pretrained=1e-4),
    # The paper's sizes and optimisers (Sec. 6.1); batch size and step count are ours.
    "paper": dict(**SCALE_SIZES["paper"], batch_size=64, steps=1_000_000, lr=1e-4, lr_pretrained=1e-5, lr_decay=0.5,
                  lr_decay_every=200_000, checkpoint_every=5000, log_every=100, feature_source="sight",
                  feature_norm="global", bc_warmup_steps=10_000, rcm_rule="mixed"),
}

# Per-agent differences within a scale: SF uses momentum SGD at the paper scale. On the real
# data SF keeps a constant rate and the step limit of 20: at seed 0 (val seen, the split that
# chooses) SR / SPL 52.7 / 47.1, against 49.9 / 45.3 with Fried et al.'s limit of 10 moves
# (which shortens val-unseen PL from 16.4 to 12.7 m); the decay was chosen on RCM alone.
AGENT_PRESETS: dict[tuple[str, str], dict[str, Any]] = {
    ("real", "sf"): dict(lr_decay_every=0),
    ("paper", "sf"): dict(optimizer="sgd", momentum=0.9),
}
for _scale in PRESETS:  # the follower's decoding rule (module docstring)
    AGENT_PRESETS[(_scale, "sf")] = {**AGENT_PRESETS.get((_scale, "sf"), {}), "stop_on_revisit": True}


def _defaults_are_valid() -> None:
    for scale in PRESETS:
        for agent in AGENTS:
            AgentConfig.preset(scale, agent=agent)


AgentConfig.PRESETS = PRESETS
_defaults_are_valid()
