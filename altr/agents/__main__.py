"""python -m altr.agents train --agent sf|rcm --warm-start none|language|visual|both [--pretrained RUN_DIR]
    [--recipe split-lr|paper|same-lr|freeze-then-tune|with-projections|shrink-perturb|norm-matched|relative-lr]
--scale S --data-dir D --out RUN [--features SOURCE[:PATH]] [--steps N] [--seed S] [--device cpu|cuda]
    [--threads T] [--set key=value ...]

python -m altr.agents evaluate RUN --split val_seen|val_unseen|test --data-dir D --results FILE
    [--swap-instructions]

python -m altr.agents release RUN --out DIR --trained-by "the command that trained RUN"

python -m altr.agents redecode RELEASE_DIR --data-dir D --set stop_on_revisit=true

`train` runs single-process or one process per rank under torchrun and prints the result
JSON (without the history) on rank 0. `evaluate` decodes greedily (one trajectory per
instruction), writes FILE in the official results format and prints the metrics JSON of
altr.eval; for `test` (no goals) FILE is the leaderboard submission and there is no score.
`redecode` decodes a release again with a decoding field changed (AgentConfig.DECODING; the
weights as trained) and rewrites its results files, metrics and config."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from altr.agents.config import AGENTS, PRESETS, WARM_RECIPES, WARM_STARTS, AgentConfig
from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
from altr.training.launcher import (
    add_run_arguments,
    config_from_arguments,
    print_result,
    set_arguments,
)


def _train(args, parser) -> int:
    from altr.agents.trainer import train

    cfg = config_from_arguments(AgentConfig, args, parser, agent=args.agent, warm_start=args.warm_start,
                                pretrained=args.pretrained, warm_recipe=args.recipe)
    print_result(train(cfg), cfg)
    return 0


def _evaluate(args) -> int:
    from altr.agents.evaluate import evaluate_split

    metrics = evaluate_split(args.run, args.split, resolve_data_dir(args.data_dir), args.results, device=args.device,
                             swap_instructions=args.swap_instructions)
    if metrics is None:
        print(f"wrote the {args.split} submission file {args.results} (official results format); the test split "
              "has no goals, so there is no score: submit it to the R2R leaderboard")
    else:
        print(json.dumps({"split": args.split, "results": str(args.results), **metrics}, indent=1))
    return 0


def _redecode(args, parser, argv: list[str] | None) -> int:
    from altr.agents.release import redecode_release, write_index

    changes = set_arguments(args.set, parser)
    command = "python -m altr.agents " + " ".join(map(shlex.quote, sys.argv[1:] if argv is None else argv))
    record = redecode_release(args.release, resolve_data_dir(args.data_dir), changes, command)
    print(json.dumps({"release": args.release, "val_metrics": record["val_metrics"]}, indent=1))
    write_index(Path(args.release).parent)
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m altr.agents", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train a Speaker-Follower or RCM agent")
    t.add_argument("--agent", choices=AGENTS, required=True)
    t.add_argument("--warm-start", choices=WARM_STARTS, default="none")
    t.add_argument("--pretrained", help="pre-training run directory (its encoders/) for --warm-start")
    t.add_argument("--recipe", choices=WARM_RECIPES,
                   help="how a warm-started agent trains, relative to the scale's cold rate (default split-lr)")
    add_run_arguments(t, PRESETS, "AgentConfig")
    e = sub.add_parser("evaluate", help="greedy decoding of a split into an official results file")
    e.add_argument("run", help="the agent run directory (its checkpoint.pt)")
    e.add_argument("--split", required=True)
    e.add_argument("--data-dir", type=data_dir_argument, required=True, help=DATA_DIR_HELP)
    e.add_argument("--results", required=True)
    e.add_argument("--device", default="cpu")
    r = sub.add_parser("release", help="a finished run's weights (no optimizer state), config and results files")
    r.add_argument("run", help="the finished agent run directory")
    r.add_argument("--out", required=True, help="the release directory; its parent's README.md lists every release")
    r.add_argument("--trained-by", required=True, help="the command that trained the run (recorded)")
    r.add_argument("--no-weights", action="store_true", help="report the run without its checkpoint")
    d = sub.add_parser("redecode", help="decode a release again with a decoding field changed (weights as trained)")
    d.add_argument("release", help="the release directory (its checkpoint.pt and release.json)")
    d.add_argument("--data-dir", type=data_dir_argument, required=True, help=DATA_DIR_HELP)
    d.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", required=True,
                   help=f"a decoding field of AgentConfig: {', '.join(AgentConfig.DECODING)}")
    e.add_argument("--swap-instructions", action="store_true",
                   help="the control: each instruction's text swapped for one of another path of the same house")
    args = parser.parse_args(argv)
    try:
        if args.command == "train":
            if args.warm_start != "none" and not args.pretrained:
                parser.error(f"--warm-start {args.warm_start} needs --pretrained RUN_DIR")
            return _train(args, parser)
        if args.command == "release":
            from altr.agents.release import release_run, write_index

            out = release_run(args.run, args.out, args.trained_by, weights=not args.no_weights)
            print(f"released {args.run} as {out}; index {write_index(out.parent)}")
            return 0
        if args.command == "redecode":
            return _redecode(args, parser, argv)
        return _evaluate(args)
    except (ValueError, FileNotFoundError, KeyError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
