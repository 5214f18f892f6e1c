"""python -m altr.pretrain --config cfg.json | --scale default --tasks cma,nvs --negatives ps,pr,rw
--data-dir DIR|real|embedded:<size> --out DIR [--steps N] [--seed S] [--device cpu|cuda] [--set key=value ...]

Runs single-process, or one process per rank under torchrun. Prints the result JSON (without
the history) on rank 0."""

from __future__ import annotations

import argparse
import json
import os
import sys

from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
from altr.pretrain.config import PRESETS, PretrainConfig
from altr.pretrain.trainer import train


def _parse_value(text: str):
    try:
        return json.loads(text)
    except json.JSONDecodeError:
        return text


def build_config(argv: list[str] | None = None) -> PretrainConfig:
    parser = argparse.ArgumentParser(prog="python -m altr.pretrain", description=__doc__.split("\n\n")[0])
    parser.add_argument("--config", help="JSON file of PretrainConfig fields (unknown keys are an error)")
    parser.add_argument("--scale", choices=sorted(PRESETS), help="preset to start from (default: default)")
    parser.add_argument("--tasks", help="comma-separated subset of cma,nvs")
    parser.add_argument("--negatives", help="comma-separated subset of ps,pr,rw")
    parser.add_argument("--data-dir", type=data_dir_argument, help=DATA_DIR_HELP)
    parser.add_argument("--out")
    parser.add_argument("--steps", type=int)
    parser.add_argument("--seed", type=int)
    parser.add_argument("--device")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="any other field")
    args = parser.parse_args(argv)
    overrides: dict = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set expects KEY=VALUE, got {item!r}")
        overrides[key] = _parse_value(value)
    data_dir = None if args.data_dir is None else str(resolve_data_dir(args.data_dir))
    named = {"tasks": args.tasks, "negatives": args.negatives, "data_dir": data_dir, "out_dir": args.out,
             "steps": args.steps, "seed": args.seed, "device": args.device}
    overrides.update({k: v for k, v in named.items() if v is not None})
    if args.config:
        if args.scale:
            parser.error("give either --config or --scale")
        base = PretrainConfig.from_json(args.config).to_dict()
        return PretrainConfig.from_dict({**base, **overrides})
    return PretrainConfig.preset(args.scale or "default", **overrides)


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
