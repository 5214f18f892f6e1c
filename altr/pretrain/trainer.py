"""The one trainer for every auxiliary-task variant (CMA, NVS, both; any negative kinds),
single-process or under `torchrun` (DistributedDataParallel: gloo on CPU, nccl on GPU): a
`TrainingTask` of the shared runtime `altr.training`, which owns the loop, checkpoints,
resume, logging and provenance. What is pre-training's own is here: the model and optimiser,
the data stream, one step's losses and the validation AUC.

Data stream: epoch e mines fresh negatives for every train instruction with seed
`cfg.seed + e` and visits the instructions in the order of a permutation drawn from
numpy's PCG64 seeded with (cfg.seed, e). A step takes the next `batch_instructions`
instructions (the last incomplete batch of an epoch is dropped); under DDP rank r takes
instructions r, r + world, ... of that global batch, so ranks see disjoint shards and the
global batch is the same whatever the number of ranks. Every rank mines the same negatives
(same seed), the only randomness there is; model initialisation is seeded by cfg.seed on
every rank (DDP also broadcasts rank 0's weights). The only random numbers training draws
are the view-dropout masks, from torch's global generator seeded before every step with
(seed, step, rank): a resumed run draws the same masks without saving generator state.

Views follow the package's convention (altr.data.orientation): relative to the agent's
arrival heading, with the move input of `cfg.move_input`; `PathGeometry` turns each path of a
batch into those inputs. The final validation also computes the diagnostics of
altr.pretrain.diagnostics, printed and kept in the checkpoint and result.json.
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch

from altr.data.orientation import PathGeometry
from altr.models import (
    TwoTowerConfig,
    TwoTowerModel,
    alignment_loss,
    combined_loss,
    info_nce,
    save_encoders,
)
from altr.models.sizes import tower_configs
from altr.pretrain.batches import PairBatch, collate, mine_groups
from altr.pretrain.checkpoint import CHECKPOINT_FORMAT, CHECKPOINT_NAME
from altr.pretrain.config import PretrainConfig
from altr.pretrain.diagnostics import format_report, validation_report
from altr.pretrain.metrics import constant_predictor_floor
from altr.pretrain.scoring import auc_of_groups, encode_instructions, validation_groups
from altr.training import (
    Distributed,
    TrainingStopped,
    TrainingTask,
    train_config,
    weights_digest,
)
from altr.training.inputs import epoch_order, normalise_visual_features

ENCODERS_DIR = "encoders"
RESULT_NAME = "result.json"

__all__ = ["TrainResult", "TrainingStopped", "batch_losses", "model_config", "pair_losses", "train",
           "weights_digest"]


@dataclass
class TrainResult:
    out_dir: Path
    checkpoint: Path
    encoders_dir: Path
    history: list[dict[str, Any]]
    val_auc: dict[str, float]
    wall_s: float
    config: PretrainConfig
    score_kind: str
    git_revision: str
    evals: list[dict[str, Any]] = field(default_factory=list)
    rank_digests: list[str] = field(default_factory=list)  # weights_digest of each rank at the end
    diagnostics: dict[str, Any] = field(default_factory=dict)  # altr.pretrain.diagnostics per split

    def to_json(self) -> dict[str, Any]:
        return {
            "out_dir": str(self.out_dir), "checkpoint": str(self.checkpoint), "encoders_dir": str(self.encoders_dir),
            "val_auc": self.val_auc, "wall_s": self.wall_s, "score_kind": self.score_kind,
            "git_revision": self.git_revision, "config": self.config.to_dict(), "history": self.history,
            "evals": self.evals, "rank_digests": self.rank_digests, "diagnostics": self.diagnostics,
        }


def model_config(cfg: PretrainConfig, vocab_size: int, feature_dim: int) -> TwoTowerConfig:
    language, visual = tower_configs(cfg, vocab_size, feature_dim)
    return TwoTowerConfig(
        language=language, visual=visual, cross_dim=cfg.cross_dim, nvs_ks=cfg.nvs_ks, cosine=cfg.cosine,
        temperature=cfg.temperature, nvs_target=cfg.nvs_target,
    )


def dropout_seed(cfg: PretrainConfig, step: int, rank: int) -> int:
    """Seed of torch's generator before step `step` (0-based) on `rank`."""
    return (cfg.seed * 1_000_003 + step) * 1_009 + rank


def training_diagnostics(cfg: PretrainConfig, history: list[dict[str, Any]], groups) -> dict[str, float]:
    """The final CMA loss (mean of the last tenth of the logged windows) beside the loss of
    the best constant predictor for the pair counts of the last epoch's negatives."""
    out: dict[str, float] = {}
    if "cma" in cfg.tasks and groups:
        pos_weight = float(sum(cfg.negative_counts().values())) if cfg.balance_classes else 1.0
        negatives = sum(len(g.paths) - 1 for g in groups)
        out["loss_floor_cma"] = constant_predictor_floor(len(groups), negatives, pos_weight)
        tail = [h["loss_cma"] for h in history if "loss_cma" in h][-max(1, len(history) // 10):]
        if tail:
            out["final_loss_cma"] = float(np.mean(tail))
    return out


def format_training(diag: dict[str, float]) -> str:
    if "final_loss_cma" not in diag:
        return "training: no CMA loss"
    return (f"training: final CMA loss {diag['final_loss_cma']:.4f} against the constant-predictor floor "
            f"{diag['loss_floor_cma']:.4f}")


def batch_losses(out: dict[str, torch.Tensor], labels: torch.Tensor, cfg: PretrainConfig,
                 dist: Distributed | None = None) -> dict[str, torch.Tensor]:
    """{"loss", and "cma" / "nvs" for the trained tasks} from the model's outputs; with
    several ranks each task's mean is this rank's share of the global batch's mean
    (Distributed.global_mean), the pairs and the path steps of shards differing in number."""
    pos_weight = float(sum(cfg.negative_counts().values())) if cfg.balance_classes else 1.0
    l_cma = alignment_loss(out["cma_logits"], labels, pos_weight) if "cma" in cfg.tasks else None
    l_nvs = info_nce(out["nvs_logits"], out["nvs_candidate_mask"], out["nvs_row_mask"]) if "nvs" in cfg.tasks else None
    if dist is not None:  # Distributed.global_mean is the identity on one process
        if l_cma is not None:
            l_cma = dist.global_mean(l_cma, labels.numel())
        if l_nvs is not None:
            l_nvs = dist.global_mean(l_nvs, float(out["nvs_row_mask"].sum()))
    losses = {"loss": combined_loss(l_cma, l_nvs, cfg.alpha)}
    if l_cma is not None:
        losses["cma"] = l_cma
    if l_nvs is not None:
        losses["nvs"] = l_nvs
    return losses


def pair_losses(trained: torch.nn.Module, batch: PairBatch, cfg: PretrainConfig,
                dist: Distributed | None = None) -> dict[str, torch.Tensor]:
    """One batch through the (possibly DDP-wrapped) model to its losses: the per-step body of
    pre-training, kept in one place so that changes to the forward call stay local."""
    out = trained(*batch.model_inputs(), cma="cma" in cfg.tasks, nvs="nvs" in cfg.tasks)
    return batch_losses(out, batch.labels, cfg, dist)


class PretrainTask(TrainingTask):
    """Pre-training's hooks for `altr.training.run_loop`."""

    model: TwoTowerModel
    cfg: PretrainConfig

    def build(self, saved: Mapping[str, Any] | None) -> None:
        from altr.data import DataDir, FeatureTable, Vocab, resolve_data_dir, view_orientations

        cfg, device = self.cfg, self.dist.device
        data = DataDir(resolve_data_dir(cfg.data_dir))  # a directory, "real" or "embedded:<size>"
        vocab = Vocab(saved["vocab"]) if saved else data.vocab()
        train_instr = data.instructions("train")
        if cfg.max_train_instructions:
            train_instr = train_instr[: cfg.max_train_instructions]
        if len(train_instr) < cfg.batch_instructions:
            raise ValueError(f"{data}: {len(train_instr)} train instructions, fewer than one batch of {cfg.batch_instructions}")
        train_ids = encode_instructions(vocab, train_instr, cfg.max_tokens)
        store = data.features(cfg.feature_source, cfg.feature_path or None)
        scans = {ins.scan for ins in train_instr} | {s for split in cfg.val_splits for s in data.scans(split)}
        table = FeatureTable(store, data.world, sorted(scans), cfg.prefetch_mb)
        self.features = store.identity()

        mcfg = model_config(cfg, len(vocab), table.dim)
        vectors = None if saved else data.word_vectors(vocab, dim=cfg.embed_dim)[0]
        model = TwoTowerModel(mcfg, view_orientations(), generator=torch.Generator().manual_seed(cfg.seed),
                              word_vectors=vectors)
        if not saved:
            normalise_visual_features(model.visual, table, data.world, train_instr, cfg.feature_norm)
        self.geometry = PathGeometry(data.world, cfg.view_frame, cfg.move_input)
        model.to(device)
        params = [p for p in model.parameters() if p.requires_grad]
        optimizer: torch.optim.Optimizer
        if cfg.optimizer == "sgd":
            optimizer = torch.optim.SGD(params, lr=cfg.lr, momentum=cfg.momentum)
        elif cfg.optimizer == "adam":
            optimizer = torch.optim.Adam(params, lr=cfg.lr)
        else:
            optimizer = torch.optim.AdamW(params, lr=cfg.lr, weight_decay=cfg.weight_decay)
        scheduler = torch.optim.lr_scheduler.StepLR(optimizer, step_size=cfg.decay_every(), gamma=cfg.lr_decay)
        self.epoch, self.next_batch = 0, 0
        if saved:
            model.load_state_dict(saved["model"])
            optimizer.load_state_dict(saved["optimizer"])
            scheduler.load_state_dict(saved["scheduler"])
            self.epoch, self.next_batch = saved["epoch"], saved["next_batch"]
        self.trained = self.dist.wrap(model, find_unused_parameters=set(cfg.tasks) != {"cma", "nvs"})
        self.val_groups = {}
        if self.dist.is_main:
            for split in cfg.val_splits:
                self.val_groups[split] = validation_groups(
                    data, split, vocab, n_pr=cfg.val_n_pr, n_rw=cfg.val_n_rw, min_distance=cfg.min_distance,
                    seed=cfg.val_seed, max_instructions=cfg.val_max_instructions, max_tokens=cfg.max_tokens,
                    threads=cfg.mine_threads, n_ps=cfg.val_n_ps)
        self.data, self.vocab, self.table, self.mcfg = data, vocab, table, mcfg
        self.train_instr, self.train_ids = train_instr, train_ids
        self.model, self.optimizer, self.scheduler = model, optimizer, scheduler
        self.groups: list | None = None  # the mined groups of self.epoch, and their order
        self.order = np.zeros(0, dtype=np.int64)
        self.step_epoch = self.epoch  # epoch of the last step run (for its log entry)
        self.step = int(saved["step"]) if saved else 0  # steps taken (seeds the dropout masks)
        self.last_groups: list = []  # the groups of the last epoch trained on (loss floor)
        model.train()

    def state_dict(self) -> dict[str, Any]:
        return {"model_config": self.mcfg.to_dict(), "vocab": list(self.vocab.tokens), "epoch": self.epoch,
                "next_batch": self.next_batch, "model": self.model.state_dict(),
                "optimizer": self.optimizer.state_dict(), "scheduler": self.scheduler.state_dict(),
                "score_kind": self.cfg.score_kind()}

    def train_step(self) -> dict[str, float]:
        cfg, per_batch = self.cfg, self.cfg.batch_instructions
        mining_s = 0.0
        if self.groups is None:
            # Epoch e: fresh negatives mined with seed + e, visited in a PCG64(seed, e) order.
            t_mine = time.perf_counter()
            self.groups = mine_groups(self.data.world, self.train_instr, self.train_ids, cfg.negative_counts(),
                                      min_distance=cfg.min_distance, seed=cfg.seed + self.epoch,
                                      threads=cfg.mine_threads)
            self.order = epoch_order(cfg.seed, self.epoch, len(self.groups))
            mining_s = time.perf_counter() - t_mine
        t0 = time.perf_counter()
        chosen = self.dist.shard(self.order[self.next_batch * per_batch : (self.next_batch + 1) * per_batch])
        batch = collate([self.groups[i] for i in chosen], self.table, self.geometry).to(self.dist.device)
        t1 = time.perf_counter()
        torch.manual_seed(dropout_seed(cfg, self.step, self.dist.rank))
        losses = pair_losses(self.trained, batch, cfg, self.dist)
        self.optimizer.zero_grad(set_to_none=True)
        losses["loss"].backward()
        if cfg.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), cfg.grad_clip)
        self.optimizer.step()
        self.scheduler.step()
        t2 = time.perf_counter()
        self.step_epoch = self.epoch
        self.step += 1
        self.last_groups = self.groups
        self.next_batch += 1
        if self.next_batch >= len(self.groups) // per_batch:  # the last incomplete batch is dropped
            self.epoch, self.next_batch, self.groups = self.epoch + 1, 0, None
        scalars = {("loss" if name == "loss" else f"loss_{name}"): float(value.detach())
                   for name, value in losses.items()}
        return {**scalars, "pairs": batch.n_pairs * self.dist.world, "data_s": (t1 - t0) + mining_s,
                "model_s": t2 - t1}

    def scalar_names(self) -> list[str]:
        losses = [f"loss_{task}" for task in ("cma", "nvs") if task in self.cfg.tasks]
        return ["epoch", "lr", "loss", *losses, "pairs_per_s", "data_s", "model_s"]

    def log_entry(self, totals: dict[str, float], n: int, dist: Distributed) -> dict[str, float]:
        names = [k for k in ("loss", "loss_cma", "loss_nvs") if k in totals]
        means = dist.mean([totals[k] / n for k in names])
        elapsed = totals["data_s"] + totals["model_s"]
        entry: dict[str, Any] = {"epoch": self.step_epoch, "lr": float(self.scheduler.get_last_lr()[0])}
        entry.update(zip(names, means, strict=True))
        entry.update(pairs_per_s=totals["pairs"] / elapsed if elapsed > 0 else 0.0,
                     data_s=totals["data_s"] / n, model_s=totals["model_s"] / n)
        return entry

    def progress_postfix(self, entry: Mapping[str, float]) -> dict[str, str]:
        return {"loss": f"{entry['loss']:.4f}", "pairs_s": f"{entry['pairs_per_s']:.0f}"}

    def metric_names(self) -> list[str]:
        return list(self.cfg.val_splits)

    def evaluate(self) -> dict[str, float]:
        return {split: auc_of_groups(self.model, groups, self.table, self.cfg.score_kind(), self.dist.device,
                                     self.geometry)
                for split, groups in self.val_groups.items()}

    def final_evaluation(self, history: Sequence[Mapping[str, Any]]) -> tuple[dict[str, float], dict[str, Any]]:
        """The headline AUCs and every diagnostic (altr.pretrain.diagnostics), printed when
        the run shows progress."""
        cfg = self.cfg
        diagnostics: dict[str, Any] = {
            split: validation_report(self.model, groups, self.table, cfg.score_kind(), self.dist.device,
                                     self.geometry, seed=cfg.val_seed)
            for split, groups in self.val_groups.items()}
        metrics = {split: report["auc"] for split, report in diagnostics.items()}
        diagnostics["training"] = training_diagnostics(cfg, [dict(h) for h in history], self.last_groups)
        if cfg.progress:
            for split in self.val_groups:
                print(format_report(split, diagnostics[split]))
            print(format_training(diagnostics["training"]))
        return metrics, {"diagnostics": diagnostics, "features": self.features}

    def finish(self, state: Mapping[str, Any], out_dir: Path) -> None:
        cfg = self.cfg
        save_encoders(self.model.language, self.model.visual, list(self.vocab.tokens), out_dir / ENCODERS_DIR,
                      feature_source=cfg.feature_source, git_revision=state["git_revision"], seed=cfg.seed,
                      pretrain_config=cfg.to_dict(), val_auc=state["val_auc"], view_frame=cfg.view_frame,
                      move_input=cfg.move_input, features=state.get("features"))
        result = _result(cfg, out_dir, state)
        (out_dir / RESULT_NAME).write_text(json.dumps(result.to_json(), indent=1))


def train(cfg: PretrainConfig, *, stop_at_step: int | None = None) -> TrainResult:
    """Train (or resume, or return the finished run in cfg.out_dir) and validate."""
    state = train_config(PretrainTask, cfg, name="pretrain", checkpoint_format=CHECKPOINT_FORMAT,
                         metrics_key="val_auc", batch_field="batch_instructions", stop_at_step=stop_at_step)
    return _result(cfg, Path(cfg.out_dir), state)


def _result(cfg: PretrainConfig, out_dir: Path, state: Mapping[str, Any]) -> TrainResult:
    return TrainResult(out_dir=out_dir, checkpoint=out_dir / CHECKPOINT_NAME, encoders_dir=out_dir / ENCODERS_DIR,
                       history=list(state["history"]), val_auc=dict(state["val_auc"]), wall_s=float(state["wall_s"]),
                       config=cfg, score_kind=state["score_kind"], git_revision=state["git_revision"],
                       evals=list(state["evals"]), rank_digests=list(state.get("rank_digests", [])),
                       diagnostics=dict(state.get("diagnostics", {})))
