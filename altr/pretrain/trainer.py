"""The one trainer for every auxiliary-task variant (CMA, NVS, both; any negative kinds),
single-process or under `torchrun` (DistributedDataParallel: gloo on CPU, nccl on GPU).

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
"""

from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import torch
import torch.distributed as dist
from tqdm import tqdm

from altr.data.orientation import MOVE_DIM, PathGeometry
from altr.models import (
    LanguageEncoderConfig,
    TwoTowerConfig,
    TwoTowerModel,
    VisualEncoderConfig,
    alignment_loss,
    combined_loss,
    info_nce,
    save_encoders,
)
from altr.pretrain.batches import FeatureTable, collate, mine_groups
from altr.pretrain.checkpoint import (
    CHECKPOINT_NAME,
    config_differences,
    git_revision,
    read_checkpoint,
    save_checkpoint,
)
from altr.pretrain.config import PretrainConfig
from altr.pretrain.diagnostics import constant_predictor_floor, format_report, validation_report
from altr.pretrain.scoring import auc_of_groups, encode_instructions, validation_groups

ENCODERS_DIR = "encoders"
RESULT_NAME = "result.json"


class TrainingStopped(RuntimeError):
    """Raised by `train(..., stop_at_step=k)` after step k: a simulated interruption."""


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
    return TwoTowerConfig(
        language=LanguageEncoderConfig(vocab_size=vocab_size, embed_dim=cfg.embed_dim, hidden=cfg.text_hidden,
                                       layers=cfg.text_layers, out_dim=cfg.text_out),
        visual=VisualEncoderConfig(feature_dim=feature_dim, hidden=cfg.visual_hidden, layers=cfg.visual_layers,
                                   attn_dim=cfg.attn_dim, move_dim=0 if cfg.move_input == "none" else MOVE_DIM,
                                   view_dropout=cfg.view_dropout),
        cross_dim=cfg.cross_dim, nvs_ks=cfg.nvs_ks, cosine=cfg.cosine, temperature=cfg.temperature,
        nvs_target=cfg.nvs_target,
    )


def feature_normalisation(table: FeatureTable, world, scans, mode: str) -> tuple[np.ndarray, np.ndarray] | None:
    """(mean, std) for VisualEncoder.set_feature_normalisation from the train scans' views:
    "per_dim" standardises each dimension; "global" divides every dimension by one scale,
    the root mean square of all entries (zero stays zero: an absent object is not shifted
    into a value, and a rare category is not blown up to tens of units); "none" = None."""
    if mode == "none":
        return None
    mean, std = table.statistics(world, scans)
    if mode == "per_dim":
        return mean, std
    rms = float(np.sqrt(np.mean(std**2 + mean**2)))
    return np.zeros_like(mean), np.full_like(std, rms if rms > 0 else 1.0)


def dropout_seed(cfg: PretrainConfig, step: int, rank: int) -> int:
    """Seed of torch's generator before step `step` (0-based) on `rank`."""
    return (cfg.seed * 1_000_003 + step) * 1_009 + rank


def batch_losses(out: dict[str, torch.Tensor], labels: torch.Tensor, cfg: PretrainConfig) -> dict[str, torch.Tensor]:
    """{"loss", and "cma" / "nvs" for the trained tasks} from the model's outputs."""
    pos_weight = float(sum(cfg.negative_counts().values())) if cfg.balance_classes else 1.0
    l_cma = alignment_loss(out["cma_logits"], labels, pos_weight) if "cma" in cfg.tasks else None
    l_nvs = info_nce(out["nvs_logits"], out["nvs_candidate_mask"], out["nvs_row_mask"]) if "nvs" in cfg.tasks else None
    losses = {"loss": combined_loss(l_cma, l_nvs, cfg.alpha)}
    if l_cma is not None:
        losses["cma"] = l_cma
    if l_nvs is not None:
        losses["nvs"] = l_nvs
    return losses


class _Distributed:
    """Rank, world size and device; joins the torchrun process group when WORLD_SIZE > 1."""

    def __init__(self, cfg: PretrainConfig):
        self.owned = False
        if dist.is_available() and dist.is_initialized():
            self.rank, self.world = dist.get_rank(), dist.get_world_size()
        elif int(os.environ.get("WORLD_SIZE", "1")) > 1:
            dist.init_process_group("nccl" if cfg.device.startswith("cuda") else "gloo")
            self.owned = True
            self.rank, self.world = dist.get_rank(), dist.get_world_size()
        else:
            self.rank, self.world = 0, 1
        device = cfg.device
        if self.world > 1 and device == "cuda":
            device = f"cuda:{int(os.environ.get('LOCAL_RANK', '0'))}"
        self.device = torch.device(device)
        if cfg.batch_instructions % self.world:
            raise ValueError(f"batch_instructions {cfg.batch_instructions} is not divisible by the {self.world} ranks")

    @property
    def is_main(self) -> bool:
        return self.rank == 0

    def mean(self, values: list[float]) -> list[float]:
        if self.world == 1:
            return values
        t = torch.tensor(values, dtype=torch.float64)
        dist.all_reduce(t)
        return (t / self.world).tolist()

    def barrier(self) -> None:
        if self.world > 1:
            dist.barrier()

    def close(self) -> None:
        if self.owned:
            dist.destroy_process_group()


def train(cfg: PretrainConfig, *, stop_at_step: int | None = None) -> TrainResult:
    """Train (or resume, or return the finished run in cfg.out_dir) and validate."""
    if not cfg.out_dir or not cfg.data_dir:
        raise ValueError("PretrainConfig: data_dir and out_dir must be set")
    threads_before = torch.get_num_threads()
    torch.set_num_threads(cfg.threads)
    ctx = _Distributed(cfg)
    try:
        return _train(cfg, ctx, stop_at_step)
    finally:
        ctx.close()
        torch.set_num_threads(threads_before)


def _train(cfg: PretrainConfig, ctx: _Distributed, stop_at_step: int | None) -> TrainResult:
    from altr.data import DataDir, Vocab, view_orientations

    started = time.perf_counter()
    out_dir = Path(cfg.out_dir)
    ckpt_path = out_dir / CHECKPOINT_NAME
    saved = read_checkpoint(ckpt_path) if cfg.resume and ckpt_path.is_file() else None
    if saved is not None:
        diff = config_differences(saved["config"], cfg)
        if diff:
            raise ValueError(f"{ckpt_path}: was trained with a different config ({', '.join(diff)}); "
                             "use another out_dir or resume=False")
        if saved["finished"]:
            return _result(cfg, out_dir, saved)

    data = DataDir(cfg.data_dir)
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

    mcfg = model_config(cfg, len(vocab), table.dim)
    vectors = None if saved else data.word_vectors(vocab, dim=cfg.embed_dim)[0]
    model = TwoTowerModel(mcfg, view_orientations(), generator=torch.Generator().manual_seed(cfg.seed),
                          word_vectors=vectors)
    norm = None if saved else feature_normalisation(table, data.world, sorted({i.scan for i in train_instr}),
                                                    cfg.feature_norm)
    if norm is not None:
        model.visual.set_feature_normalisation(*norm)
    geometry = PathGeometry(data.world, cfg.view_frame, cfg.move_input)
    model.to(ctx.device)
    params = [p for p in model.parameters() if p.requires_grad]
    if cfg.optimizer == "sgd":
        optimizer: torch.optim.Optimizer = torch.optim.SGD(params, lr=cfg.lr, momentum=cfg.momentum)
    else:
        optimizer = torch.optim.Adam(params, lr=cfg.lr)
    scheduler = torch.optim.lr_scheduler.StepLR(optimizer, step_size=cfg.decay_every(), gamma=cfg.lr_decay)
    step, epoch, next_batch, history, evals, wall_before = 0, 0, 0, [], [], 0.0
    if saved:
        model.load_state_dict(saved["model"])
        optimizer.load_state_dict(saved["optimizer"])
        scheduler.load_state_dict(saved["scheduler"])
        step, epoch, next_batch = saved["step"], saved["epoch"], saved["next_batch"]
        history, evals, wall_before = list(saved["history"]), list(saved["evals"]), float(saved["wall_s"])
    trained: torch.nn.Module = model
    if ctx.world > 1:
        trained = torch.nn.parallel.DistributedDataParallel(
            model, find_unused_parameters=set(cfg.tasks) != {"cma", "nvs"})

    val_groups = {}
    if ctx.is_main:
        for split in cfg.val_splits:
            val_groups[split] = validation_groups(
                data, split, vocab, n_pr=cfg.val_n_pr, n_rw=cfg.val_n_rw, min_distance=cfg.min_distance,
                seed=cfg.val_seed, max_instructions=cfg.val_max_instructions, max_tokens=cfg.max_tokens,
                threads=cfg.mine_threads, n_ps=cfg.val_n_ps)

    def state(finished: bool, val_auc: dict[str, float]) -> dict[str, Any]:
        return {"config": cfg.to_dict(), "model_config": mcfg.to_dict(), "vocab": list(vocab.tokens),
                "git_revision": git_revision(), "seed": cfg.seed, "step": step, "epoch": epoch,
                "next_batch": next_batch, "history": history, "evals": evals,
                "wall_s": wall_before + time.perf_counter() - started, "model": model.state_dict(),
                "optimizer": optimizer.state_dict(), "scheduler": scheduler.state_dict(),
                "finished": finished, "val_auc": val_auc, "score_kind": cfg.score_kind()}

    def validate() -> dict[str, float]:
        return {split: auc_of_groups(model, groups, table, cfg.score_kind(), ctx.device, geometry)
                for split, groups in val_groups.items()}

    counts = cfg.negative_counts()
    per_batch = cfg.batch_instructions
    bar = tqdm(total=cfg.steps, initial=step, disable=not (cfg.progress and ctx.is_main), desc="pretrain", unit="step")
    window: dict[str, float] = {}
    groups: list = []
    model.train()
    while step < cfg.steps:
        t_mine = time.perf_counter()
        groups = mine_groups(data.world, train_instr, train_ids, counts, min_distance=cfg.min_distance,
                             seed=cfg.seed + epoch, threads=cfg.mine_threads)
        order = np.random.Generator(np.random.PCG64([cfg.seed, epoch])).permutation(len(groups))
        mining_s = time.perf_counter() - t_mine
        n_batches = len(groups) // per_batch
        while next_batch < n_batches and step < cfg.steps:
            t0 = time.perf_counter()
            chosen = order[next_batch * per_batch : (next_batch + 1) * per_batch][ctx.rank :: ctx.world]
            batch = collate([groups[i] for i in chosen], table, geometry).to(ctx.device)
            t1 = time.perf_counter()
            torch.manual_seed(dropout_seed(cfg, step, ctx.rank))
            out = trained(*batch.model_inputs(), cma="cma" in cfg.tasks, nvs="nvs" in cfg.tasks)
            losses = batch_losses(out, batch.labels, cfg)
            optimizer.zero_grad(set_to_none=True)
            losses["loss"].backward()
            if cfg.grad_clip > 0:
                torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            optimizer.step()
            scheduler.step()
            t2 = time.perf_counter()
            step += 1
            next_batch += 1
            data_s = (t1 - t0) + mining_s
            mining_s = 0.0
            for name, value in losses.items():
                window[name] = window.get(name, 0.0) + float(value.detach())
            window["pairs"] = window.get("pairs", 0.0) + batch.n_pairs * ctx.world
            window["data_s"] = window.get("data_s", 0.0) + data_s
            window["model_s"] = window.get("model_s", 0.0) + (t2 - t1)
            window["n"] = window.get("n", 0.0) + 1
            if step % cfg.log_every == 0 or step == cfg.steps:
                history.append(_log_entry(window, step, epoch, float(scheduler.get_last_lr()[0]), ctx))
                window = {}
                bar.set_postfix(loss=f"{history[-1]['loss']:.4f}", pairs_s=f"{history[-1]['pairs_per_s']:.0f}")
            bar.update(1)
            if cfg.eval_every and step % cfg.eval_every == 0 and step < cfg.steps and ctx.is_main:
                evals.append({"step": step, "val_auc": validate()})
            if step % cfg.checkpoint_every == 0 and ctx.is_main:
                save_checkpoint(out_dir / CHECKPOINT_NAME, state(False, {}))
            if stop_at_step is not None and step >= stop_at_step:
                bar.close()
                raise TrainingStopped(f"stopped after step {step} as asked")
        if next_batch >= n_batches:
            epoch, next_batch = epoch + 1, 0
    bar.close()

    # Every rank must end with the same weights (DDP keeps them in lock-step); check it.
    digests: list[Any] = [weights_digest(model)]
    if ctx.world > 1:
        digests = [None] * ctx.world
        dist.all_gather_object(digests, weights_digest(model))
        if len(set(digests)) != 1:
            raise RuntimeError(f"ranks ended with different weights: {digests}")
    val_auc: dict[str, float] = {}
    if ctx.is_main:
        diagnostics = {split: validation_report(model, groups_, table, cfg.score_kind(), ctx.device, geometry,
                                                seed=cfg.val_seed)
                       for split, groups_ in val_groups.items()}
        val_auc = {split: report["auc"] for split, report in diagnostics.items()}
        diagnostics["training"] = training_diagnostics(cfg, history, groups)
        if cfg.progress:
            for split, report in diagnostics.items():
                if split != "training":
                    print(format_report(split, report))
            print(format_training(diagnostics["training"]))
        final = {**state(True, val_auc), "rank_digests": digests, "diagnostics": diagnostics}
        save_checkpoint(out_dir / CHECKPOINT_NAME, final)
        save_encoders(model.language, model.visual, list(vocab.tokens), out_dir / ENCODERS_DIR,
                      feature_source=cfg.feature_source, git_revision=final["git_revision"], seed=cfg.seed,
                      pretrain_config=cfg.to_dict(), val_auc=val_auc, view_frame=cfg.view_frame,
                      move_input=cfg.move_input)
        result = _result(cfg, out_dir, final)
        (out_dir / RESULT_NAME).write_text(json.dumps(result.to_json(), indent=1))
    ctx.barrier()
    if not ctx.is_main:
        return _result(cfg, out_dir, read_checkpoint(out_dir / CHECKPOINT_NAME))
    return result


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


def weights_digest(model: torch.nn.Module) -> str:
    """sha256 of every parameter and buffer, in state-dict order (bitwise identity)."""
    h = hashlib.sha256()
    for name, value in model.state_dict().items():
        h.update(name.encode())
        h.update(value.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()


def _log_entry(window: dict[str, float], step: int, epoch: int, lr: float, ctx: _Distributed) -> dict[str, Any]:
    n = window["n"]
    names = [k for k in ("loss", "cma", "nvs") if k in window]
    means = ctx.mean([window[k] / n for k in names])
    elapsed = window["data_s"] + window["model_s"]
    entry: dict[str, Any] = {"step": step, "epoch": epoch, "lr": lr}
    for name, value in zip(names, means, strict=True):
        entry[name if name == "loss" else f"loss_{name}"] = value
    entry.update(pairs_per_s=window["pairs"] / elapsed if elapsed > 0 else 0.0,
                 data_s=window["data_s"] / n, model_s=window["model_s"] / n)
    return entry


def _result(cfg: PretrainConfig, out_dir: Path, state: dict[str, Any]) -> TrainResult:
    return TrainResult(out_dir=out_dir, checkpoint=out_dir / CHECKPOINT_NAME, encoders_dir=out_dir / ENCODERS_DIR,
                       history=list(state["history"]), val_auc=dict(state["val_auc"]), wall_s=float(state["wall_s"]),
                       config=cfg, score_kind=state["score_kind"], git_revision=state["git_revision"],
                       evals=list(state["evals"]), rank_digests=list(state.get("rank_digests", [])),
                       diagnostics=dict(state.get("diagnostics", {})))
