"""`python -m altr.eval RESULTS.json --split val_seen [--data-dir DIR]`: score an official
results file and print the aggregate metrics as JSON (PL, NE in metres; SR, OSR, SPL, nDTW,
SDTW, CLS in percent). Exit status 1 with a message on stderr for bad input."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
from altr.eval.metrics import SUCCESS_DISTANCE
from altr.eval.split_eval import evaluate_results_file


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m altr.eval", description=__doc__)
    parser.add_argument("results", type=Path, help="official results JSON file")
    parser.add_argument("--split", required=True, help="val_seen, val_unseen, train, ...")
    parser.add_argument(
        "--data-dir",
        type=data_dir_argument,
        default="real",
        help=f"{DATA_DIR_HELP} (default: real)",
    )
    parser.add_argument(
        "--success-distance", type=float, default=SUCCESS_DISTANCE, help="metres (default 3)"
    )
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        data_dir = resolve_data_dir(args.data_dir)
        metrics = evaluate_results_file(
            args.results, args.split, data_dir, success_distance=args.success_distance
        )
    except (KeyError, ValueError, OSError) as err:
        message = err.args[0] if isinstance(err, KeyError) and err.args else err
        print(f"altr.eval: error: {message}", file=sys.stderr)
        return 1
    print(json.dumps(metrics, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
