"""python -m altr.pretrain --config cfg.json | --scale default --tasks cma,nvs --negatives ps,pr,rw
--data-dir DIR|real|embedded:<size> --out DIR [--features SOURCE[:PATH]] [--steps N] [--seed S]
[--device cpu|cuda] [--threads T] [--set key=value ...]

Runs single-process, or one process per rank under torchrun. Prints the result JSON (without
the history) on rank 0."""

from __future__ import annotations

import argparse
import json
import os
import sys

from altr.pretrain.config import PRESETS, PretrainConfig
from altr.pretrain.trainer import train
from altr.training.launcher import add_run_arguments, config_from_arguments


def build_config(argv: list[str] | None = None) -> PretrainConfig:
    parser = argparse.ArgumentParser(prog="python -m altr.pretrain", description=__doc__.split("\n\n")[0])
    add_run_arguments(parser, PRESETS, "PretrainConfig", data_required=False, out_required=False)
    parser.add_argument("--tasks", help="comma-separated subset of cma,nvs")
    parser.add_argument("--negatives", help="comma-separated subset of ps,pr,rw")
    args = parser.parse_args(argv)
    return config_from_arguments(PretrainConfig, args, parser, tasks=args.tasks, negatives=args.negatives)


def main(argv: list[str] | None = None) -> int:
    try:
        cfg = build_config(argv)
        result = train(cfg)
    except (ValueError, FileNotFoundError, KeyError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if int(os.environ.get("RANK", "0")) == 0:
        summary = result.to_json()
        summary.pop("history")
        print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
