"""Speaker training as a `TrainingTask` of the shared runtime (`altr.training`): teacher
forcing with cross-entropy on R2R train, validation BLEU-4 of greedy decoding on val_seen /
val_unseen beside the nearest-train-instruction baseline.

Data stream: every train instruction is one example (a path with 3 instructions is 3
examples). Epoch e visits them in the order of a permutation drawn from numpy's PCG64 seeded
with (seed, e); a step takes the next `batch_size` (the last incomplete batch is dropped);
under DDP rank r takes items r, r + world, ... of the global batch. Before step s torch's
global generator is seeded with (seed, s, rank) (dropout), so a resumed run draws what the
uninterrupted one would have, without saving generator state. Model initialisation comes
from a generator seeded by `seed`.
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

from altr.speaker.baseline import NearestTrainInstruction
from altr.speaker.batches import path_batch, target_ids
from altr.speaker.bleu import corpus_bleu4
from altr.speaker.config import SpeakerConfig
from altr.speaker.inference import (
    CHECKPOINT_FORMAT,
    Generated,
    SpeakerInputs,
    generate,
    open_inputs,
)
from altr.speaker.losses import teacher_forcing_loss
from altr.speaker.model import Speaker, SpeakerModelConfig
from altr.training import Distributed, TrainingTask, train_config
from altr.training.inputs import EpochBatches, normalise_visual_features

RESULT_NAME = "result.json"


def generated_file_name(split: str) -> str:
    """The greedy instructions a finished run leaves for each validation split."""
    return f"generated_{split}.json"


def step_seed(cfg: SpeakerConfig, step: int, rank: int) -> int:
    return (cfg.seed * 1_000_003 + step) * 1_009 + rank


def model_config(cfg: SpeakerConfig, vocab_size: int, feature_dim: int) -> SpeakerModelConfig:
    return SpeakerModelConfig(vocab_size=vocab_size, feature_dim=feature_dim, embed_dim=cfg.embed_dim,
                              hidden=cfg.hidden, encoder_layers=cfg.encoder_layers, attn_dim=cfg.attn_dim,
                              dropout=cfg.dropout, view_dropout=cfg.view_dropout)


def split_bleu(model: Speaker, inputs: SpeakerInputs, records: Sequence, cfg: SpeakerConfig, *,
               beam: int = 1) -> tuple[float, list[Generated]]:
    """BLEU-4 of one generated instruction per path against all of the path's instructions."""
    generated = generate(model, inputs, records, beam=beam, max_len=cfg.max_decode_len, decode_unk=cfg.decode_unk)
    return corpus_bleu4([g.words for g in generated], [r.instructions for r in records]), generated


def baseline_bleu(baseline: NearestTrainInstruction, records: Sequence) -> float:
    copies = baseline.pick_all(records)
    return corpus_bleu4([c.text for c in copies], [r.instructions for r in records])


class SpeakerTask(EpochBatches, TrainingTask):
    """The hooks of speaker training for `altr.training.run_loop`."""

    model: Speaker
    cfg: SpeakerConfig

    # ------------------------------------------------------------------ build
    def build(self, saved: Mapping[str, Any] | None) -> None:
        from altr.data import DataDir, Vocab, resolve_data_dir, view_orientations

        cfg = self.cfg
        data = DataDir(resolve_data_dir(cfg.data_dir))
        vocab = Vocab(saved["vocab"]) if saved else data.vocab()
        self.data = data
        self.train_instr = data.instructions("train")
        if cfg.max_train_instructions:
            self.train_instr = self.train_instr[: cfg.max_train_instructions]
        if len(self.train_instr) < cfg.batch_size:
            raise ValueError(f"{data}: {len(self.train_instr)} train instructions, "
                             f"fewer than one batch of {cfg.batch_size}")
        self.val_records = {split: self._val(data, split) for split in cfg.val_splits}
        scans = {i.scan for i in self.train_instr} | {r.scan for rs in self.val_records.values() for r in rs}
        self.inputs = open_inputs(data, cfg, vocab, sorted(scans))
        if saved:
            model = Speaker(SpeakerModelConfig.from_dict(saved["model_config"]), view_orientations())
        else:
            model = self._fresh_model(data, vocab, view_orientations())
        model.to(self.dist.device)
        optimizer = torch.optim.Adam(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
        self.epoch, self.next_batch = 0, 0
        if saved:
            model.load_state_dict(saved["model"])
            optimizer.load_state_dict(saved["optimizer"])
            self.epoch, self.next_batch = saved["epoch"], saved["next_batch"]
        self.model, self.optimizer, self.vocab = model, optimizer, vocab
        # Not wrapped in DistributedDataParallel (as the agents): gradients are averaged over
        # ranks by hand; every rank builds the same initial weights (same seed).
        self.step = int(saved["step"]) if saved else 0
        self.order = self._order()
        self.baseline = NearestTrainInstruction(self.train_instr, self.inputs.geometry) if self.dist.is_main else None
        model.train()

    def _fresh_model(self, data, vocab, orientations: np.ndarray) -> Speaker:

        cfg = self.cfg
        vectors = None
        if cfg.glove:
            try:
                vectors = data.word_vectors(vocab, dim=cfg.embed_dim)[0]
            except FileNotFoundError:
                vectors = None  # no GloVe in this data dir: random embeddings (seeded)
        model = Speaker(model_config(cfg, len(vocab), self.inputs.table.dim), orientations,
                        generator=torch.Generator().manual_seed(cfg.seed), word_vectors=vectors)
        normalise_visual_features(model.visual, self.inputs.table, data.world, self.train_instr, cfg.feature_norm)
        return model

    def _val(self, data, split: str) -> list:
        records = data.split(split)
        return records[: self.cfg.val_max_paths] if self.cfg.val_max_paths else records

    def state_dict(self) -> dict[str, Any]:
        return {"model_config": self.model.cfg.to_dict(), "vocab": list(self.vocab.tokens), "epoch": self.epoch,
                "next_batch": self.next_batch, "model": self.model.state_dict(),
                "optimizer": self.optimizer.state_dict()}

    # ------------------------------------------------------------------ one step
    def train_step(self) -> dict[str, float]:
        cfg = self.cfg
        t0 = time.perf_counter()
        instr = self._batch()
        torch.manual_seed(step_seed(cfg, self.step, self.dist.rank))
        batch = path_batch(instr, self.inputs.table, self.inputs.geometry).to(self.dist.device)
        targets = target_ids(self.vocab, [i.text for i in instr], cfg.max_tokens).to(self.dist.device)
        logits = self.model(*batch.inputs(), targets)
        loss = teacher_forcing_loss(logits, targets, self.vocab.pad_id)
        self.optimizer.zero_grad(set_to_none=True)
        loss.backward()
        if self.dist.world > 1:  # average the gradients over ranks (see build)
            for p in self.model.parameters():
                if p.grad is not None:
                    torch.distributed.all_reduce(p.grad)
                    p.grad /= self.dist.world
        if cfg.grad_clip > 0:
            torch.nn.utils.clip_grad_norm_(self.model.parameters(), cfg.grad_clip)
        self.optimizer.step()
        self.step += 1
        return {"loss": float(loss.detach()), "examples": float(len(instr) * self.dist.world),
                "step_s": time.perf_counter() - t0}

    def scalar_names(self) -> list[str]:
        return ["epoch", "lr", "loss", "examples_per_s"]

    def log_entry(self, totals: dict[str, float], n: int, dist: Distributed) -> dict[str, float]:
        (loss,) = dist.mean([totals["loss"] / n])
        return {"epoch": self.epoch, "lr": float(self.optimizer.param_groups[0]["lr"]), "loss": loss,
                "examples_per_s": totals["examples"] / totals["step_s"] if totals["step_s"] > 0 else 0.0}

    def progress_postfix(self, entry: Mapping[str, float]) -> dict[str, str]:
        return {"loss": f"{entry['loss']:.3f}", "ex_s": f"{entry['examples_per_s']:.0f}"}

    # ------------------------------------------------------------------ validation
    def metric_names(self) -> list[str]:
        return [f"{split}/{key}" for split in self.cfg.val_splits for key in ("bleu4", "baseline_bleu4")]

    def evaluate(self) -> dict[str, float]:
        return {f"{split}/bleu4": split_bleu(self.model, self.inputs, records, self.cfg)[0]
                for split, records in self.val_records.items()}

    def final_evaluation(self, history: Sequence[Mapping[str, Any]]) -> tuple[dict[str, float], dict[str, Any]]:
        """BLEU-4 of the speaker (greedy) and of the nearest-train-instruction baseline on each
        validation split; the generated instructions are kept for `finish`."""
        assert self.baseline is not None
        out: dict[str, float] = {}
        self.final_generated: dict[str, list[dict[str, Any]]] = {}
        for split, records in self.val_records.items():
            score, generated = split_bleu(self.model, self.inputs, records, self.cfg)
            out[f"{split}/bleu4"] = score
            out[f"{split}/baseline_bleu4"] = baseline_bleu(self.baseline, records)
            self.final_generated[split] = [
                {"path_id": r.path_id, "instruction": g.text, "log_prob": g.log_prob, "ended": g.ended}
                for r, g in zip(records, generated, strict=True)]
        return out, {}

    def finish(self, state: Mapping[str, Any], out_dir: Path) -> None:
        summary = {k: state[k] for k in ("config", "git_revision", "seed", "step", "wall_s", "val_metrics", "evals")}
        (out_dir / RESULT_NAME).write_text(json.dumps(summary, indent=1))
        for split, rows in getattr(self, "final_generated", {}).items():
            (out_dir / generated_file_name(split)).write_text(json.dumps(rows, indent=1))


@dataclass
class SpeakerResult:
    out_dir: Path
    history: list[dict[str, Any]]
    val_metrics: dict[str, float]
    wall_s: float
    config: SpeakerConfig
    evals: list[dict[str, Any]] = field(default_factory=list)


def train(cfg: SpeakerConfig, *, stop_at_step: int | None = None) -> SpeakerResult:
    """Train (or resume, or return the finished run in cfg.out_dir) and validate."""
    from altr.training import resolve_device

    state = train_config(SpeakerTask, cfg, name="speaker", checkpoint_format=CHECKPOINT_FORMAT,
                         metrics_key="val_metrics", batch_field="batch_size", device=resolve_device(cfg.device),
                         stop_at_step=stop_at_step)
    return SpeakerResult(out_dir=Path(cfg.out_dir), history=list(state["history"]),
                         val_metrics=dict(state["val_metrics"]), wall_s=float(state["wall_s"]), config=cfg,
                         evals=list(state["evals"]))
