"""The two agents' trainers as `TrainingTask`s of the shared runtime (`altr.training`), and
the navigator's construction with warm start. Speaker-Follower and RCM share everything but
the learning rule of a step (`sf_step` / `rcm_bc_step` / `rcm_pg_step`, each a few lines over
a rollout record; the rules are in altr.agents.losses).

Data stream: epoch e visits the train instructions in the order of a permutation drawn from
numpy's PCG64 seeded with (seed, e); a step takes the next `batch_size` instructions (the
last incomplete batch is dropped); under DDP rank r takes items r, r + world, ... of the
global batch. Randomness: before step s torch's global generator is seeded with
(seed, s, rank) (view dropout) and actions are sampled from a torch.Generator seeded with the
same number, so a resumed run draws what the uninterrupted one would have, without saving
generator state. Model initialisation comes from a generator seeded by `seed`.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import torch

from altr.agents.config import AgentConfig
from altr.agents.env import Episode, PanoramicEnv
from altr.agents.losses import discounted_returns, imitation_loss, reinforce_losses
from altr.agents.navigator import Navigator, NavigatorConfig
from altr.agents.rollout import Rollout, rollout
from altr.agents.warm_start import encoder_parameters, load_projections
from altr.data.features.identity import build_difference
from altr.models import LanguageEncoderConfig, VisualEncoderConfig, load_encoders
from altr.models.sizes import language_sizes, size_mismatches, tower_configs, visual_sizes
from altr.training import Distributed, TrainingTask, train_config
from altr.training.inputs import EpochBatches, normalise_visual_features

CHECKPOINT_FORMAT = "altr-agent/1"
SWAPPED_KEYS = ("swapped_SR", "swapped_SPL")  # the swapped-instruction control (altr.agents.controls)
RESULT_NAME = "result.json"


def encoders_dir(pretrained: str | Path) -> Path:
    """The encoders directory of a pre-training run directory (its `encoders/`), or the
    directory itself if it holds encoders.json."""
    root = Path(pretrained)
    if (root / "encoders.json").is_file():
        return root
    if (root / "encoders" / "encoders.json").is_file():
        return root / "encoders"
    raise FileNotFoundError(f"{root}: neither a pre-training run (encoders/encoders.json) nor an encoders directory")


def training_instructions(data, sources: Sequence[str], repeats: Sequence[int] = ()) -> list:
    """The instructions of `sources` in order, each source `repeats[i]` times (once when
    `repeats` is empty): split names of `data`, or R2R-format JSON files (anything ending in
    .json), e.g. speaker-augmented paths."""
    from altr.data.records import load_split_file, to_instructions

    out: list = []  # AgentConfig checks one count per source; strict zip guards other callers
    for source, times in zip(sources, repeats or [1] * len(sources), strict=True):
        if source.endswith(".json"):
            path = Path(source)
            if not path.is_file():
                raise FileNotFoundError(f"{path}: training data file not found (AgentConfig.train_data)")
            items = to_instructions(load_split_file(path))
        else:
            items = data.instructions(source)
        out += items * times
    return out


def step_seed(cfg: AgentConfig, step: int, rank: int) -> int:
    return (cfg.seed * 1_000_003 + step) * 1_009 + rank


def rcm_phase(cfg: AgentConfig, step: int, pg_done: int, bc_since_pg: int) -> str:
    """"bc", "pg" or "mixed" (imitation and policy gradient in one batch) for step `step`
    (0-based) of RCM under `cfg.rcm_rule`, given the policy-gradient batches done and the
    behaviour-cloning batches since the last one (see AgentConfig's docstring)."""
    if step < cfg.bc_warmup_steps or cfg.rcm_rule == "imitation":
        return "bc"
    if cfg.rcm_rule == "mixed":
        return "mixed"
    k = int(np.floor(cfg.bc_k0 * cfg.bc_k_decay ** pg_done))
    return "bc" if bc_since_pg < k else "pg"


def build_navigator(cfg: AgentConfig, vocab_size: int, feature_dim: int, orientations: np.ndarray,
                    word_vectors: np.ndarray | None) -> Navigator:
    lang, vis = tower_configs(cfg, vocab_size, feature_dim)
    return navigator_with(cfg, lang, vis, orientations, word_vectors)


def navigator_with(cfg: AgentConfig, lang: LanguageEncoderConfig, vis: VisualEncoderConfig,
                   orientations: np.ndarray, word_vectors: np.ndarray | None) -> Navigator:
    ncfg = NavigatorConfig(language=lang, visual=vis, proj_dim=cfg.proj_dim, value_hidden=cfg.value_hidden,
                           updates_first=cfg.move_input != "next")
    return Navigator(ncfg, orientations, generator=torch.Generator().manual_seed(cfg.seed), word_vectors=word_vectors)


def check_warm_sizes(cfg: AgentConfig, warm: Any) -> None:
    """Refuse a warm start whose pre-trained towers have other sizes than `cfg` sets (one
    declaration, altr.models.sizes): the run's config then records the sizes it trained."""
    found = {**(language_sizes(warm.language.cfg) if cfg.warm_language() else {}),
             **(visual_sizes(warm.visual.cfg) if cfg.warm_visual() else {})}
    if mismatches := size_mismatches(cfg, found):
        raise ValueError(f"{cfg.pretrained}: the pre-trained encoders have other sizes than this agent "
                         f"({'; '.join(mismatches)}): pre-train at the agent's scale, or set the agent's sizes "
                         "to the pre-training's (--set NAME=VALUE)")


@dataclass
class AgentData:
    """What training and evaluation read: data dir, vocabulary, features and environment."""

    data: Any
    vocab: Any
    table: Any
    env: PanoramicEnv


def instruction_texts(instructions: Sequence, cfg: AgentConfig) -> list[str]:
    """What the agent reads of each instruction: its text, or nothing for the text-free control."""
    return [i.text if cfg.text_input == "instruction" else "" for i in instructions]


def encode(vocab, texts: Sequence[str], max_tokens: int) -> tuple[torch.Tensor, torch.Tensor]:
    ids = [vocab.encode(t, max_tokens) or [vocab.unk_id] for t in texts]
    length = max(len(i) for i in ids)
    tokens = torch.zeros(len(ids), length, dtype=torch.int64)
    for b, row in enumerate(ids):
        tokens[b, : len(row)] = torch.as_tensor(row)
    return tokens, torch.as_tensor([len(i) for i in ids], dtype=torch.int64)


class AgentTask(EpochBatches, TrainingTask):
    """The hooks of Speaker-Follower and RCM training for `altr.training.run_loop`."""

    model: Navigator
    cfg: AgentConfig

    # ------------------------------------------------------------------ build
    def build(self, saved: Mapping[str, Any] | None) -> None:
        from altr.data import DataDir, FeatureTable, Vocab, resolve_data_dir, view_orientations

        cfg = self.cfg
        data = DataDir(resolve_data_dir(cfg.data_dir))
        warm = load_encoders(encoders_dir(cfg.pretrained)) if cfg.warm_start != "none" else None
        if warm is not None and cfg.warm_visual() and warm.meta.get("feature_source", cfg.feature_source) != cfg.feature_source:
            raise ValueError(f"{cfg.pretrained}: the visual encoder was pre-trained on {warm.meta['feature_source']!r} "
                             f"features, this agent reads {cfg.feature_source!r} (set feature_source)")
        if warm is not None and cfg.warm_visual() and warm.meta.get("move_input", "next") != cfg.move_input:
            raise ValueError(f"{cfg.pretrained}: the visual encoder was pre-trained with move input "
                             f"{warm.meta.get('move_input', 'next')!r}, this agent uses {cfg.move_input!r} (set "
                             "move_input, or pre-train with the agent's: the encoder must see what it was trained on)")
        if saved:
            vocab = Vocab(saved["vocab"])
        elif warm is not None and cfg.warm_language():
            vocab = Vocab(warm.vocab_tokens)
        else:
            vocab = data.vocab()
        self.train_instr = training_instructions(data, cfg.train_data, cfg.train_data_repeats)
        if cfg.max_train_instructions:
            self.train_instr = self.train_instr[: cfg.max_train_instructions]
        if len(self.train_instr) < cfg.batch_size:
            raise ValueError(f"{data}: {len(self.train_instr)} train instructions, fewer than one batch of {cfg.batch_size}")
        store = data.features(cfg.feature_source, cfg.feature_path or None)
        scans = {i.scan for i in self.train_instr} | {s for split in cfg.val_splits for s in data.scans(split)}
        table = FeatureTable(store, data.world, sorted(scans), cfg.prefetch_mb)
        self.features = store.identity()
        trained_on = warm.meta.get("features") if warm is not None and cfg.warm_visual() else None
        difference = build_difference(trained_on, self.features) if trained_on else None
        if difference:
            raise ValueError(f"{cfg.pretrained}: the visual encoder was pre-trained on other "
                             f"{cfg.feature_source!r} features than this agent reads ({difference}): "
                             "a warm-started encoder must see what it was trained on")
        self.agent_data = AgentData(data, vocab, table, PanoramicEnv(data.world, table, max_steps=cfg.max_steps))

        if saved:
            ncfg = NavigatorConfig.from_dict(saved["navigator_config"])
            model = Navigator(ncfg, view_orientations(), generator=torch.Generator().manual_seed(cfg.seed))
        else:
            model = self._fresh_model(data, vocab, table, warm, view_orientations())
        pretrained_params = set()
        if cfg.warm_language():
            pretrained_params |= {id(p) for p in model.language.parameters()}
        if cfg.warm_visual():
            pretrained_params |= {id(p) for p in model.visual.parameters()}
        model.to(self.dist.device)
        new = [p for p in model.parameters() if id(p) not in pretrained_params]
        old = [p for p in model.parameters() if id(p) in pretrained_params]
        groups = [{"params": new, "lr": cfg.lr}] + ([{"params": old, "lr": cfg.lr_pretrained}] if old else [])
        if cfg.relative_lr:  # one group per warm tensor; a resumed run's rates come from its optimizer state
            factors = getattr(self, "rate_factors", {})
            groups = [groups[0]] + [{"params": [p], "lr": cfg.lr_pretrained * factors.get(name, 1.0)}
                                    for name, p in model.named_parameters() if id(p) in pretrained_params]
        if cfg.optimizer == "sgd":
            optimizer: torch.optim.Optimizer = torch.optim.SGD(groups, lr=cfg.lr, momentum=cfg.momentum)
        else:
            optimizer = torch.optim.Adam(groups, lr=cfg.lr)
        every = cfg.lr_decay_every or cfg.steps + 1
        scheduler = torch.optim.lr_scheduler.StepLR(optimizer, step_size=every, gamma=cfg.lr_decay)
        self.epoch, self.next_batch, self.pg_done, self.bc_since_pg = 0, 0, 0, 0
        if saved:
            model.load_state_dict(saved["model"])
            optimizer.load_state_dict(saved["optimizer"])
            scheduler.load_state_dict(saved["scheduler"])
            self.epoch, self.next_batch = saved["epoch"], saved["next_batch"]
            self.pg_done, self.bc_since_pg = saved["pg_done"], saved["bc_since_pg"]
        self.model, self.optimizer, self.scheduler, self.vocab = model, optimizer, scheduler, vocab
        self.encoder_params = [p for p in encoder_parameters(model) if p.requires_grad]
        # Not wrapped in DistributedDataParallel: a rollout is many forward calls of parts of
        # the model, so gradients are averaged over ranks by hand after backward. Every rank
        # builds the same initial weights (same seed), which the loop's digest check confirms.
        self.step = int(saved["step"]) if saved else 0
        self.order = self._order()
        self.val_instr = {split: self._val(data, split) for split in cfg.val_splits} if self.dist.is_main else {}
        self.curve_instr = {}
        if cfg.curve_instructions and self.dist.is_main:
            from altr.agents.curve import curve_subset

            self.curve_instr = {split: curve_subset(data.instructions(split), cfg.curve_instructions)
                                for split in ("train", *cfg.val_splits)}
        model.train()

    @property
    def curve(self) -> bool:
        """Evaluations are learning-curve points (AgentConfig.curve_instructions)."""
        return self.cfg.curve_instructions > 0

    def _fresh_model(self, data, vocab, table, warm, orientations) -> Navigator:
        cfg = self.cfg
        vectors = None
        if not cfg.warm_language():
            try:
                vectors = data.word_vectors(vocab, dim=cfg.embed_dim)[0]
            except FileNotFoundError:
                vectors = None  # no GloVe in this data dir: random embeddings (seeded)
        if warm is not None:
            check_warm_sizes(cfg, warm)
        model = build_navigator(cfg, len(vocab), table.dim, orientations, vectors)
        if warm is not None:
            lang = warm.language.cfg if cfg.warm_language() else model.cfg.language
            vis = warm.visual.cfg if cfg.warm_visual() else model.cfg.visual
            if cfg.warm_visual() and cfg.warm_view_dropout == "agent":
                vis = replace(vis, view_dropout=cfg.view_dropout)  # a training choice, not the encoder's shape
            if vis.feature_dim != table.dim:
                raise ValueError(f"{cfg.pretrained}: visual encoder reads {vis.feature_dim}-d features, "
                                 f"{cfg.feature_source!r} has {table.dim}")
            if (lang, vis) != (model.cfg.language, model.cfg.visual):
                model = navigator_with(cfg, lang, vis, orientations, vectors if not cfg.warm_language() else None)
            # Strict key checks: a mismatched checkpoint fails loudly.
            if cfg.warm_language():
                model.language.load_state_dict(warm.language.state_dict(), strict=True)
            if cfg.warm_visual():
                model.visual.load_state_dict(warm.visual.state_dict(), strict=True)
            if cfg.warm_projections:
                load_projections(model, cfg.pretrained)
            if cfg.warm_init != "as-pretrained" or cfg.relative_lr:
                self._keep_plasticity(model, data, vocab, orientations)
        if not cfg.warm_visual():
            normalise_visual_features(model.visual, table, data.world, self.train_instr, cfg.feature_norm)
        return model

    def _keep_plasticity(self, model: Navigator, data, vocab, orientations) -> None:
        """The plasticity controls (altr.agents.plasticity), measured against the navigator a
        cold agent of this seed would start from, with the warm encoders' sizes."""
        from altr.agents.plasticity import apply_warm_init, relative_rates

        cfg = self.cfg
        try:
            glove = data.word_vectors(vocab, dim=model.cfg.language.embed_dim)[0]
        except FileNotFoundError:
            glove = None  # as the cold agent: random embeddings (seeded)
        fresh = navigator_with(cfg, model.cfg.language, model.cfg.visual, orientations, glove)
        parts = dict(language=cfg.warm_language(), visual=cfg.warm_visual())
        if cfg.warm_init != "as-pretrained":
            apply_warm_init(model, fresh, cfg.warm_init, shrink_lambda=cfg.shrink_lambda,
                            perturb_sigma=cfg.perturb_sigma, **parts)
        if cfg.relative_lr:
            self.rate_factors = relative_rates(model, fresh, **parts)

    def _val(self, data, split: str) -> list:
        instr = data.instructions(split)
        return instr[: self.cfg.val_max_instructions] if self.cfg.val_max_instructions else instr

    def state_dict(self) -> dict[str, Any]:
        return {"navigator_config": self.model.cfg.to_dict(), "vocab": list(self.vocab.tokens),
                "epoch": self.epoch, "next_batch": self.next_batch, "pg_done": self.pg_done,
                "bc_since_pg": self.bc_since_pg, "model": self.model.state_dict(),
                "optimizer": self.optimizer.state_dict(), "scheduler": self.scheduler.state_dict(),
                "agent": self.cfg.agent, "warm_start": self.cfg.warm_start}

    # ------------------------------------------------------------------ one step
    def train_step(self) -> dict[str, float]:
        cfg = self.cfg
        t0 = time.perf_counter()
        instr = self._batch()
        # Frozen encoders take no gradient (so the backward pass stops at them, and Adam and the
        # clip leave them alone); the check each step is what makes a resumed run agree.
        frozen = self.step < cfg.frozen_encoder_steps
        for p in self.encoder_params:
            p.requires_grad_(not frozen)
        seed = step_seed(cfg, self.step, self.dist.rank)
        torch.manual_seed(seed)
        generator = torch.Generator().manual_seed(seed)
        tokens, lengths = encode(self.vocab, instruction_texts(instr, cfg), cfg.max_tokens)
        tokens, lengths = tokens.to(self.dist.device), lengths.to(self.dist.device)
        episodes = [Episode.from_instruction(i) for i in instr]
        env = self.agent_data.env
        if cfg.agent == "sf":
            phase = "bc" if self.step < cfg.bc_warmup_steps else "sf"
        else:
            phase = rcm_phase(cfg, self.step, self.pg_done, self.bc_since_pg)
        imitation = None
        # The teacher-forced pass first, then the sampled one, whose environment state (rewards,
        # success) the step reports.
        if phase == "mixed" or (phase == "sf" and cfg.sf_teacher_weight > 0):
            imitation = rollout(self.model, env, episodes, tokens, lengths, "teacher", generator=generator)
        mode = "teacher" if phase == "bc" else "sample"
        record = rollout(self.model, env, episodes, tokens, lengths, mode, generator=generator)
        rewards = torch.as_tensor(env.rewards(), dtype=torch.float32, device=self.dist.device)
        pad = record.mask.shape[1] - rewards.shape[1]
        if pad > 0:
            rewards = torch.nn.functional.pad(rewards, (0, pad))
        losses = self._losses(phase, record, rewards, imitation)
        self.optimizer.zero_grad(set_to_none=True)
        losses["loss"].backward()
        if self.dist.world > 1:  # average the gradients over ranks (see build)
            for p in self.model.parameters():
                if p.grad is not None:
                    torch.distributed.all_reduce(p.grad)
                    p.grad /= self.dist.world
        if cfg.grad_clip > 0:  # the baseline apart: its regression of metre-sized returns must not shrink the policy's step
            value_params = set(map(id, self.model.value.parameters()))
            torch.nn.utils.clip_grad_norm_([p for p in self.model.parameters() if id(p) not in value_params], cfg.grad_clip)
            torch.nn.utils.clip_grad_norm_(self.model.value.parameters(), cfg.grad_clip)
        self.optimizer.step()
        self.scheduler.step()
        if phase in ("pg", "mixed"):
            self.pg_done, self.bc_since_pg = self.pg_done + 1, 0
        elif phase == "bc" and self.step >= cfg.bc_warmup_steps:
            self.bc_since_pg += 1
        self.step += 1
        elapsed = time.perf_counter() - t0
        # Teacher-forced episodes always succeed: the training SR counts the policy's own only.
        policy = phase != "bc"
        return {"loss": float(losses["loss"].detach()), "reward": float(rewards.sum(1).mean()),
                "policy_success": float(env.success().mean()) if policy else 0.0,
                "policy_steps": 1.0 if policy else 0.0, "episodes": float(len(instr) * self.dist.world),
                "step_s": elapsed, "env_s": record.env_s + (imitation.env_s if imitation else 0.0),
                "pg": 1.0 if phase in ("pg", "mixed") else 0.0}

    def _losses(self, phase: str, record: Rollout, rewards: torch.Tensor,
                imitation: Rollout | None = None) -> dict[str, torch.Tensor]:
        cfg = self.cfg
        assert record.teacher is not None
        # Each mean over acting steps as this rank's share of the global batch's mean
        # (Distributed.global_mean; the advantage's spread stays per rank).
        share = lambda loss, mask: self.dist.global_mean(loss, float(mask.sum()))  # noqa: E731
        if phase == "bc" or (phase == "sf" and imitation is None):
            return {"loss": share(imitation_loss(record.logits, record.teacher, record.mask), record.mask)}
        if phase == "sf":
            assert imitation is not None and imitation.teacher is not None
            teacher = imitation_loss(imitation.logits, imitation.teacher, imitation.mask)
            return {"loss": share(imitation_loss(record.logits, record.teacher, record.mask), record.mask)
                    + cfg.sf_teacher_weight * share(teacher, imitation.mask)}
        returns = discounted_returns(rewards, record.mask, cfg.gamma)
        parts = reinforce_losses(record.log_probs, record.entropy, record.values, returns, record.mask,
                                 standardise=phase == "mixed")
        pg = share(parts["policy"] + cfg.value_coef * parts["value"] - cfg.entropy_coef * parts["entropy"], record.mask)
        if phase == "pg":
            return {"loss": pg}
        assert imitation is not None and imitation.teacher is not None
        il = share(imitation_loss(imitation.logits, imitation.teacher, imitation.mask), imitation.mask)
        return {"loss": cfg.il_weight * il + cfg.pg_weight * pg}

    def scalar_names(self) -> list[str]:
        return ["epoch", "lr", "loss", "reward", "success", "pg_fraction", "episodes_per_s", "env_share"]

    def log_entry(self, totals: dict[str, float], n: int, dist: Distributed) -> dict[str, float]:
        loss, reward, pg = dist.mean([totals[k] / n for k in ("loss", "reward", "pg")])
        hits, policy = dist.mean([totals["policy_success"], totals["policy_steps"]])
        return {"epoch": self.epoch, "lr": float(self.scheduler.get_last_lr()[0]), "loss": loss, "reward": reward,
                "success": hits / policy if policy else float("nan"), "pg_fraction": pg,
                "episodes_per_s": totals["episodes"] / totals["step_s"] if totals["step_s"] > 0 else 0.0,
                "env_share": totals["env_s"] / totals["step_s"] if totals["step_s"] > 0 else 0.0}

    def progress_postfix(self, entry: Mapping[str, float]) -> dict[str, str]:
        return {"reward": f"{entry['reward']:.2f}", "SR": f"{100 * entry['success']:.0f}",  # nan: teacher only
                "eps_s": f"{entry['episodes_per_s']:.0f}"}

    # ------------------------------------------------------------------ validation
    def metric_names(self) -> list[str]:
        """Every metric of the final evaluation; evaluations during training fill SR, SPL, NE."""
        from altr.eval import METRIC_KEYS

        names = [f"{split}/{key}" for split in self.cfg.val_splits for key in (*METRIC_KEYS, *SWAPPED_KEYS)]
        if self.curve:
            from altr.agents.curve import curve_names

            names += curve_names(self.model, ("train", *self.cfg.val_splits))
        return names

    def evaluate(self) -> dict[str, float]:
        if self.curve:
            from altr.agents.curve import curve_point

            return curve_point(self.model, self.agent_data, self.curve_instr, self.cfg)
        out = {}
        for split, instr in self.val_instr.items():
            metrics = greedy_metrics(self.model, self.agent_data, instr, self.cfg)
            out.update({f"{split}/{k}": metrics[k] for k in ("SR", "SPL", "NE")})
        return out

    def final_evaluation(self, history: Sequence[Mapping[str, Any]]) -> tuple[dict[str, float], dict[str, Any]]:
        """Every metric of altr.eval (PL, NE, SR, OSR, SPL, nDTW, ...) on each validation
        split, as "<split>/<metric>", and the swapped-instruction control's SR and SPL
        ("<split>/swapped_SR", altr.agents.controls); the greedy trajectories are kept for
        `finish`, which writes them as official results files."""
        out: dict[str, float] = {}
        self.final_trajectories: dict[str, list[dict]] = {}
        for split, instr in self.val_instr.items():
            metrics, self.final_trajectories[split] = final_split_metrics(self.model, self.agent_data, instr, self.cfg)
            out.update({f"{split}/{k}": v for k, v in metrics.items()})
        return out, {"features": self.features}

    def finish(self, state: Mapping[str, Any], out_dir: Path) -> None:
        from altr.agents.curve import CURVE_NAME, write_curve

        summary = {k: state[k] for k in ("config", "git_revision", "seed", "step", "wall_s", "val_metrics", "evals")}
        summary["features"] = state.get("features")
        (out_dir / RESULT_NAME).write_text(json.dumps(summary, indent=1))
        write_curve(out_dir / CURVE_NAME, state["evals"])
        for split, trajectories in getattr(self, "final_trajectories", {}).items():
            write_results_file(out_dir / results_file_name(split), trajectories)


def results_file_name(split: str) -> str:
    """The official-format results file a finished run leaves for each validation split."""
    return f"results_{split}.json"


def write_results_file(path: Path, trajectories: list[dict]) -> None:
    """[{"instr_id", "trajectory": [[viewpoint, heading, elevation], ...]}], written atomically."""
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(trajectories))
    tmp.replace(path)


@torch.no_grad()
def greedy_trajectories(model: Navigator, agent_data: AgentData, instructions: Sequence, cfg: AgentConfig, *,
                        with_goals: bool = True, batch_size: int = 64) -> list[dict]:
    """Greedy decoding, one trajectory per instruction, in the official results format."""
    was_training = model.training
    model.eval()
    device = next(model.parameters()).device
    out: list[dict] = []
    try:
        for start in range(0, len(instructions), batch_size):
            chunk = instructions[start : start + batch_size]
            tokens, lengths = encode(agent_data.vocab, instruction_texts(chunk, cfg), cfg.max_tokens)
            episodes = [Episode.from_instruction(i, with_goal=with_goals) for i in chunk]
            rollout(model, agent_data.env, episodes, tokens.to(device), lengths.to(device), "greedy",
                    stop_on_revisit=cfg.stop_on_revisit)
            out.extend(agent_data.env.trajectories())
    finally:
        model.train(was_training)
    return out


def greedy_metrics(model: Navigator, agent_data: AgentData, instructions: Sequence, cfg: AgentConfig) -> dict[str, float]:
    from altr.eval import evaluate

    trajectories = greedy_trajectories(model, agent_data, instructions, cfg)
    return evaluate(agent_data.data.world, instructions, [t["trajectory"] for t in trajectories])


def final_split_metrics(model: Navigator, agent_data: AgentData, instructions: Sequence,
                        cfg: AgentConfig) -> tuple[dict[str, float], list[dict]]:
    """Every metric of altr.eval on one split's greedy trajectories, the swapped-instruction
    control's SR and SPL ("swapped_SR", "swapped_SPL"), and the trajectories."""
    from altr.agents.controls import swapped_within_house
    from altr.eval import evaluate

    trajectories = greedy_trajectories(model, agent_data, instructions, cfg)
    metrics = evaluate(agent_data.data.world, instructions, [t["trajectory"] for t in trajectories])
    swapped = greedy_metrics(model, agent_data, swapped_within_house(instructions), cfg)
    return ({**{k: float(v) for k, v in metrics.items()},
             **{f"swapped_{k}": float(swapped[k]) for k in ("SR", "SPL")}}, trajectories)


@dataclass
class AgentResult:
    out_dir: Path
    history: list[dict[str, Any]]
    val_metrics: dict[str, float]
    wall_s: float
    config: AgentConfig
    evals: list[dict[str, Any]] = field(default_factory=list)


def train(cfg: AgentConfig, *, stop_at_step: int | None = None) -> AgentResult:
    """Train (or resume, or return the finished run in cfg.out_dir) and validate."""
    state = train_config(AgentTask, cfg, name=f"agent-{cfg.agent}", checkpoint_format=CHECKPOINT_FORMAT,
                         metrics_key="val_metrics", batch_field="batch_size", stop_at_step=stop_at_step)
    return AgentResult(out_dir=Path(cfg.out_dir), history=list(state["history"]),
                       val_metrics=dict(state["val_metrics"]), wall_s=float(state["wall_s"]), config=cfg,
                       evals=list(state["evals"]))
