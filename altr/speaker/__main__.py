"""python -m altr.speaker train --scale S --data-dir D --out RUN [--features SOURCE[:PATH]] [--steps N] [--seed S]
[--device cpu|cuda|auto] [--threads T]
[--set key=value ...]

python -m altr.speaker evaluate RUN --split val_seen|val_unseen --data-dir D [--beam K]

python -m altr.speaker augment --data-dir D --run RUN --out FILE --size N [--seed S] [--beam K]

`train` prints the result JSON (without the history) on rank 0. `evaluate` prints JSON with
the BLEU-4 of the speaker (greedy, or beam search with --beam K) and of the
copy-the-nearest-train-instruction baseline on the same paths. `augment` samples N new paths
in the train houses and writes them with one generated instruction each (R2R JSON, plus
speaker_logprob and speaker_tokens). Bad input is an error message and exit status 2."""

from __future__ import annotations

import argparse
import json
import sys

from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
from altr.speaker.config import PRESETS, SPLITS, SpeakerConfig
from altr.training.launcher import add_run_arguments, config_from_arguments, print_result


def _train(args, parser) -> int:
    from altr.speaker.trainer import train

    cfg = config_from_arguments(SpeakerConfig, args, parser)
    print_result(train(cfg), cfg)
    return 0


def _evaluate(args) -> int:
    from altr.speaker.evaluate import evaluate_split
    from altr.training import resolve_device

    result = evaluate_split(args.run, args.split, resolve_data_dir(args.data_dir), beam=args.beam,
                            device=resolve_device(args.device))
    print(json.dumps(result, indent=1))
    return 0


def _augment(args) -> int:
    from altr.speaker.augment import augment
    from altr.training import resolve_device

    summary = augment(args.run, resolve_data_dir(args.data_dir), args.out, args.size, seed=args.seed,
                      beam=args.beam, device=resolve_device(args.device))
    print(json.dumps(summary, indent=1))
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m altr.speaker", description=__doc__.split("\n\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    t = sub.add_parser("train", help="train a speaker (teacher forcing) and validate its BLEU-4")
    add_run_arguments(t, PRESETS, "SpeakerConfig")
    e = sub.add_parser("evaluate", help="BLEU-4 of a trained speaker on a validation split, beside the baseline")
    e.add_argument("run", help="the speaker run directory (its checkpoint.pt)")
    e.add_argument("--split", required=True, choices=SPLITS)
    e.add_argument("--data-dir", type=data_dir_argument, required=True, help=DATA_DIR_HELP)
    e.add_argument("--beam", type=int, default=1, help="beam size (1 = greedy)")
    e.add_argument("--device", default="cpu")
    a = sub.add_parser("augment", help="sample train-house paths and write generated instructions (R2R JSON)")
    a.add_argument("--data-dir", type=data_dir_argument, required=True, help=DATA_DIR_HELP)
    a.add_argument("--run", required=True, help="the speaker run directory (its checkpoint.pt)")
    a.add_argument("--out", required=True, help="the JSON file to write")
    a.add_argument("--size", type=int, required=True, help="number of paths")
    a.add_argument("--seed", type=int, default=0)
    a.add_argument("--beam", type=int, default=1, help="beam size (1 = greedy)")
    a.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    try:
        if args.command == "train":
            return _train(args, parser)
        if args.command == "evaluate":
            return _evaluate(args)
        return _augment(args)
    except (ValueError, OSError, KeyError) as err:  # OSError: unreadable or unwritable paths, named by it
        message = err.args[0] if isinstance(err, KeyError) and err.args else err
        print(f"error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
