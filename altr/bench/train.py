"""Pre-training throughput: pairs per second, and how the time splits between the data side
(mining, batching, feature gathering) and the model (forward, backward, optimiser step).

    python -m altr.bench train [--data-dir embedded:default] [--scale smoke] [--steps 100]

Two measurements:
1. A short `altr.pretrain.train` run; its history gives pairs/s and the data_s / model_s
   totals (the trainer times both sides of every step).
2. `altr_core.mine_negatives` timed directly on one epoch of the train split (every train
   instruction with 4 PS + 3 RW + 3 PR negatives, as the paper), set against the model time
   of one epoch extrapolated from run 1. Mining must be a negligible share of an epoch.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from altr.training.history import history_summary


def history_totals(history: Sequence[dict[str, float]]) -> dict[str, float]:
    """Totals over the logged steps (each entry holds per-step means of its window)."""
    if not history:
        raise ValueError("training history is empty: nothing was timed")
    summary = history_summary(history)
    total = summary["data_s"] + summary["model_s"]
    if total <= 0.0:
        raise ValueError("training history has no recorded time")
    return {"data_s": summary["data_s"], "model_s": summary["model_s"],
            "data_share": summary["data_s"] / total, "pairs_per_s": summary["pairs_per_s"],
            "steps": summary["steps"]}


def time_mining_epoch(data_dir: Path, *, seed: int = 0, threads: int | None = None,
                      counts: dict[str, int] | None = None,
                      min_distance: float = 5.0) -> dict[str, float]:
    """Wall time of mining the negatives of every train instruction once (one epoch)."""
    import altr_core
    from altr.data import DataDir

    counts = counts or {"ps": 4, "rw": 3, "pr": 3}
    dd = DataDir(data_dir)
    world = dd.world  # graph loading is not mining: keep it out of the timed region
    positives = [(ins.scan, list(ins.path)) for ins in dd.instructions("train")]
    start = time.perf_counter()
    mined = altr_core.mine_negatives(world, positives, ps=counts["ps"], rw=counts["rw"],
                                     pr=counts["pr"], min_distance=min_distance, seed=seed,
                                     threads=threads)
    seconds = time.perf_counter() - start
    return {"instructions": float(len(positives)), "negatives": float(len(mined)),
            "mining_s": seconds}


def run_benchmark(data_dir: Path, scale: str, steps: int, device: str, seed: int,
                  threads: int | None) -> dict[str, Any]:
    from altr.pretrain import PretrainConfig, train

    with tempfile.TemporaryDirectory(prefix="altr-bench-train-") as out_dir:
        cfg = PretrainConfig.preset(scale, data_dir=str(data_dir), out_dir=out_dir,
                                    steps=steps, seed=seed, device=device, progress=False,
                                    resume=False, checkpoint_every=steps,
                                    log_every=max(1, min(10, steps // 5)))
        result = train(cfg)
    totals = history_totals(result.history)
    mining = time_mining_epoch(data_dir, seed=seed, threads=threads)
    # One epoch of model time: seconds per step times the steps one pass over train takes.
    steps_per_epoch = mining["instructions"] / cfg.batch_instructions
    model_epoch_s = totals["model_s"] / totals["steps"] * steps_per_epoch
    return {"config": {"scale": scale, "steps": steps, "device": device, "seed": seed,
                       "batch_instructions": cfg.batch_instructions, "data_dir": str(data_dir)},
            "train_wall_s": float(result.wall_s), **totals, **mining,
            "model_epoch_s": model_epoch_s,
            "mining_share_of_epoch": mining["mining_s"] / (mining["mining_s"] + model_epoch_s)}


def report(bench: dict[str, Any]) -> str:
    cfg = bench["config"]
    return "\n".join([
        f"pre-training benchmark: scale {cfg['scale']}, {cfg['steps']} steps of "
        f"{cfg['batch_instructions']} instructions on {cfg['device']} ({cfg['data_dir']})",
        f"  throughput          {bench['pairs_per_s']:10.1f} pairs/s "
        f"(train wall {bench['train_wall_s']:.1f} s)",
        f"  data side           {bench['data_s']:10.2f} s  ({100 * bench['data_share']:.1f}% "
        f"of step time)",
        f"  model side          {bench['model_s']:10.2f} s  "
        f"({100 * (1 - bench['data_share']):.1f}%)",
        f"  mining, one epoch   {bench['mining_s']:10.3f} s  for {bench['instructions']:.0f} "
        f"train instructions -> {bench['negatives']:.0f} negatives",
        f"  model, one epoch    {bench['model_epoch_s']:10.2f} s  (extrapolated)",
        f"  mining share        {100 * bench['mining_share_of_epoch']:10.2f} % of an epoch",
    ])


def main(argv: Sequence[str] | None = None) -> int:
    from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
    from altr.training import resolve_device

    parser = argparse.ArgumentParser(prog="python -m altr.bench train", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--data-dir", type=data_dir_argument, default="embedded:default",
                        help=f"{DATA_DIR_HELP} (default: %(default)s)")
    parser.add_argument("--scale", default="smoke", choices=("smoke", "default", "paper"))
    parser.add_argument("--steps", type=int, default=100)
    parser.add_argument("--device", default="auto")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--mine-threads", type=int, default=None,
                        help="threads for the mining measurement (default: all cores)")
    args = parser.parse_args(argv)
    if args.steps < 1:
        parser.error("--steps must be >= 1")
    bench = run_benchmark(resolve_data_dir(args.data_dir), args.scale, args.steps,
                          resolve_device(args.device), args.seed, args.mine_threads)
    print(report(bench))
    return 0
