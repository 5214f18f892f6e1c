"""The training loop every trainer shares: restore, step, log, evaluate every N steps,
checkpoint, finish. A trainer supplies only what is its own, as a `TrainingTask`: how to
build its model and data (fresh or from a checkpoint), one optimisation step, what it
validates, and what it writes once finished. `run_loop` does the rest, identically for every
model: resuming bit-exactly from the last checkpoint (a task's state must be all it needs to
continue), refusing to resume under a changed config, the progress bar, the scalars CSV /
TensorBoard curves, the environment file, and the cross-rank weight check of DDP runs.

Checkpoints hold the task's state plus, from the loop: the resolved config, the seed, the git
revision (with a dirty flag), the step, the logged history, the evaluations, the wall time
so far and whether the run finished. The loop itself draws no random numbers.

    class MyTask(TrainingTask):
        def build(self, saved): ...            # model, optimiser, data; restore from `saved`
        def state_dict(self): ...               # what `build` needs to continue
        def train_step(self): ...               # one step; per-step scalars {"loss": ...}
        def evaluate(self): ...                 # {"val_seen": 0.71, ...} (main rank)
    state = run_loop(MyTask(...), LoopSpec(out_dir=..., steps=..., ...), Distributed("cpu"))
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import torch

from altr.training.checkpoint import (
    CHECKPOINT_NAME,
    config_differences,
    read_checkpoint,
    save_checkpoint,
    weights_digest,
)
from altr.training.distributed import Distributed
from altr.training.progress import progress_bar
from altr.training.provenance import (
    ENVIRONMENT_NAME,
    git_revision,
    revision_label,
    write_environment,
)
from altr.training.scalars import ScalarLog


class TrainingStopped(RuntimeError):
    """Raised by `run_loop(..., stop_at_step=k)` after step k: a simulated interruption."""


@dataclass(frozen=True)
class LoopSpec:
    """What the loop needs to know about a run (a trainer derives it from its own config)."""

    out_dir: Path
    steps: int
    seed: int
    config: Mapping[str, Any]  # the resolved config, saved with every checkpoint
    checkpoint_format: str  # e.g. "altr-pretrain/1": a checkpoint of another format is refused
    log_every: int = 10
    eval_every: int = 0  # 0 = only at the end
    checkpoint_every: int = 1000
    resume: bool = True
    progress: bool = True
    name: str = "train"  # progress bar label; also names the checkpoint kind in errors
    metrics_key: str = "val_metrics"  # key of the evaluation results in checkpoints and history
    non_semantic: Sequence[str] = ()  # config keys that may differ when resuming


class TrainingTask:
    """The hooks of one trainer. Subclasses override `build`, `state_dict`, `train_step` and
    `evaluate`; the others have defaults."""

    #: the module whose weights the loop checks across ranks (set by `build`)
    model: torch.nn.Module

    def __init__(self, cfg: Any, dist: Distributed):
        self.cfg = cfg  # the run's config (a dataclass of altr.training.config.RunConfig)
        self.dist = dist

    def build(self, saved: Mapping[str, Any] | None) -> None:
        """Make the model, optimiser and data; restore them from a checkpoint's state."""
        raise NotImplementedError

    def state_dict(self) -> dict[str, Any]:
        """The task's part of a checkpoint (model, optimiser, position in the data, ...)."""
        raise NotImplementedError

    def train_step(self) -> dict[str, float]:
        """One optimisation step; its scalars, summed over the steps of a log window."""
        raise NotImplementedError

    def evaluate(self) -> dict[str, float]:
        """Validation metrics (called on the main rank only)."""
        raise NotImplementedError

    @property
    def curve(self) -> bool:
        """True: `evaluate` is a learning-curve point, taken at step 0 and at the last step too."""
        return False

    def scalar_names(self) -> list[str]:
        """The names `log_entry` returns, fixed for the run (the scalars CSV columns)."""
        return ["loss"]

    def metric_names(self) -> list[str]:
        """The names `evaluate` returns (CSV columns "<metrics_key>/<name>")."""
        return []

    def log_entry(self, totals: dict[str, float], n: int, dist: Distributed) -> dict[str, float]:
        """One history entry from the sums of `n` steps' scalars (all ranks call this: a task
        may average across ranks). Default: the mean of every scalar, averaged over ranks."""
        names = sorted(totals)
        return dict(zip(names, dist.mean([totals[k] / n for k in names]), strict=True))

    def final_evaluation(self, history: Sequence[Mapping[str, Any]]) -> tuple[dict[str, float], dict[str, Any]]:
        """The metrics of the finished model and extra state for the final checkpoint (e.g.
        diagnostics too costly to compute at every evaluation; `history` is the run's logged
        entries). Default: `evaluate()`, no extra state."""
        return self.evaluate(), {}

    def progress_postfix(self, entry: Mapping[str, float]) -> dict[str, str]:
        return {"loss": f"{entry['loss']:.4f}"} if "loss" in entry else {}

    def finish(self, state: Mapping[str, Any], out_dir: Path) -> None:
        """Write what the finished run leaves besides its checkpoint (main rank only)."""


def run_loop(task: TrainingTask, spec: LoopSpec, dist: Distributed, *,
             stop_at_step: int | None = None) -> dict[str, Any]:
    """Train `task` for `spec.steps` steps (resuming from the checkpoint in `spec.out_dir`, or
    returning a finished run's state as is) and return the final checkpoint state."""
    started = time.perf_counter()
    out_dir = Path(spec.out_dir)
    ckpt_path = out_dir / CHECKPOINT_NAME
    saved = (read_checkpoint(ckpt_path, spec.checkpoint_format, spec.name)
             if spec.resume and ckpt_path.is_file() else None)
    if saved is not None:
        diff = config_differences(saved["config"], spec.config, spec.non_semantic)
        if diff:
            raise ValueError(f"{ckpt_path}: was trained with a different config ({', '.join(diff)}); "
                             "use another out_dir or resume=False")
        if saved["finished"]:
            return saved

    task.build(saved)
    step, history, evals, wall_before = 0, [], [], 0.0
    if saved is not None:
        step, history, evals = saved["step"], list(saved["history"]), list(saved["evals"])
        wall_before = float(saved["wall_s"])
    git = git_revision()
    key = spec.metrics_key

    def state(finished: bool, metrics: dict[str, float]) -> dict[str, Any]:
        return {"config": dict(spec.config), **task.state_dict(), "git_revision": revision_label(git),
                "git": git, "seed": spec.seed, "step": step, "history": history, "evals": evals,
                "wall_s": wall_before + time.perf_counter() - started, "finished": finished, key: metrics}

    scalars = None
    if dist.is_main:
        write_environment(out_dir / ENVIRONMENT_NAME, str(dist.device), seed=spec.seed, ranks=dist.world,
                          resumed_at_step=step)
        metric_columns = [f"{key}/{name}" for name in task.metric_names()]
        scalars = ScalarLog(out_dir, [*task.scalar_names(), *metric_columns], resume_step=step)
    bar = progress_bar(spec.steps, initial=step, enabled=spec.progress and dist.is_main, desc=spec.name)
    row: dict[str, float] = {}  # the scalars of the current step
    if step == spec.steps and history and history[-1]["step"] == step:  # killed before finishing
        row = {k: v for k, v in history[-1].items() if k != "step"}
    try:
        totals: dict[str, float] = {}
        n = 0
        if saved is None and task.curve and spec.eval_every and dist.is_main:
            evals.append({"step": 0, key: task.evaluate()})
        while step < spec.steps:
            for name, value in task.train_step().items():
                totals[name] = totals.get(name, 0.0) + value
            n += 1
            step += 1
            row = {}
            if step % spec.log_every == 0 or step == spec.steps:
                history.append({"step": step, **task.log_entry(totals, n, dist)})
                totals, n = {}, 0
                row.update({k: v for k, v in history[-1].items() if k != "step"})
                bar.set_postfix(task.progress_postfix(history[-1]))
            bar.update(1)
            at_end = step == spec.steps
            if (spec.eval_every and dist.is_main and (step % spec.eval_every == 0 or (at_end and task.curve))
                    and (not at_end or task.curve)):
                evals.append({"step": step, key: task.evaluate()})
                row.update({f"{key}/{k}": v for k, v in evals[-1][key].items()})
            if row and scalars is not None and step < spec.steps:  # the last row waits for the final metrics
                scalars.write(step, row)
            if step % spec.checkpoint_every == 0 and dist.is_main:
                save_checkpoint(ckpt_path, state(False, {}), spec.checkpoint_format)
            if stop_at_step is not None and step >= stop_at_step:
                raise TrainingStopped(f"stopped after step {step} as asked")
        bar.close()

        # Every rank must end with the same weights (DDP keeps them in lock-step); check it.
        digests = dist.gather(weights_digest(task.model))
        if len(set(digests)) != 1:
            raise RuntimeError(f"ranks ended with different weights: {digests}")
        if dist.is_main:
            metrics, extra = task.final_evaluation(history)
            if scalars is not None:
                scalars.write(step, {**row, **{f"{key}/{k}": v for k, v in metrics.items()}})
            final = {**extra, **state(True, metrics), "rank_digests": digests}
            save_checkpoint(ckpt_path, final, spec.checkpoint_format)
            task.finish(final, out_dir)
    finally:
        bar.close()
        if scalars is not None:
            scalars.close()
    dist.barrier()
    if not dist.is_main:
        return read_checkpoint(ckpt_path, spec.checkpoint_format, spec.name)
    return final


def train_config(task: type[TrainingTask], cfg: Any, *, name: str, checkpoint_format: str, metrics_key: str,
                 batch_field: str, device: str | None = None, stop_at_step: int | None = None) -> dict[str, Any]:
    """Run (or resume, or return the finished run of) `task` for the config `cfg` of a
    trainer: its fields `out_dir`, `data_dir`, `steps`, `seed`, `log_every`, `eval_every`,
    `checkpoint_every`, `resume`, `progress`, `threads`, `device` and `NON_SEMANTIC` set the
    loop, and the global batch `batch_field` must split evenly over the ranks. Returns the
    final state of `run_loop`."""
    from altr.training.threads import torch_threads

    if not cfg.out_dir or not cfg.data_dir:
        raise ValueError(f"{type(cfg).__name__}: data_dir and out_dir must be set")
    spec = LoopSpec(out_dir=Path(cfg.out_dir), steps=cfg.steps, seed=cfg.seed, config=cfg.to_dict(),
                    checkpoint_format=checkpoint_format, log_every=cfg.log_every, eval_every=cfg.eval_every,
                    checkpoint_every=cfg.checkpoint_every, resume=cfg.resume, progress=cfg.progress,
                    name=name, metrics_key=metrics_key, non_semantic=tuple(cfg.NON_SEMANTIC))
    with torch_threads(cfg.threads):
        dist = Distributed(device or cfg.device)
        try:
            dist.check_divisible(getattr(cfg, batch_field), batch_field)
            return run_loop(task(cfg, dist), spec, dist, stop_at_step=stop_at_step)
        finally:
            dist.close()
