"""Command line of altr.data:

python -m altr.data generate OUT_DIR [--size smoke|default|large] [--seed N]
python -m altr.data check DATA_DIR [--source tsv|hdf5|objects] [--path FILE]
python -m altr.data features DATA_DIR --source sight | grounded | objects | tsv PATH | hdf5 PATH

DATA_DIR (or `--data-dir DATA_DIR`) is a directory, `real` or `embedded:<smoke|default|large>`
(see altr.data.locate).
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir


def _generate(args: argparse.Namespace) -> int:
    from altr.data.generate import generate_world

    out = generate_world(Path(args.out_dir), args.size, args.seed)
    print(f"generated a {args.size} world (seed {args.seed}) in {out}")
    return 0


def _check(args: argparse.Namespace) -> int:
    from altr.data.check import check_data_dir, format_report

    report = check_data_dir(args.data_dir, source=args.source, path=args.path)
    print(format_report(report))
    return 0 if report.ok else 1


BUILT_FROM_THE_DATA_DIR = ("sight", "grounded", "objects")


def _features(args: argparse.Namespace) -> int:
    from altr.data.dataset import DataDir

    source, path = args.source[0], (args.source[1] if len(args.source) > 1 else None)
    built_here = source in BUILT_FROM_THE_DATA_DIR
    if len(args.source) > 2 or built_here != (path is None):
        print("error: use --source sight, grounded or objects (built from the data dir), "
              "--source tsv PATH or --source hdf5 PATH", file=sys.stderr)
        return 2
    options = {"workers": args.workers} if source == "objects" else {}
    started = time.perf_counter()
    store = DataDir(args.data_dir).features(source, path, progress=True, **options)
    print(f"{store!r}: ready in {time.perf_counter() - started:.1f} s")
    meta = getattr(store, "meta", {})
    for key, value in meta.items():
        print(f"  {key}: {value}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m altr.data", description="R2R data tools of altr"
    )
    commands = parser.add_subparsers(dest="command", required=True)

    generate = commands.add_parser(
        "generate", help="write an embedded (generated) world in the R2R layout"
    )
    generate.add_argument("out_dir")
    generate.add_argument("--size", choices=("smoke", "default", "large"), default="default")
    generate.add_argument("--seed", type=int, default=0)
    generate.set_defaults(run=_generate)

    check = commands.add_parser("check", help="validate a data directory and print statistics")
    check.add_argument("data_dir", nargs="?", type=data_dir_argument, help=DATA_DIR_HELP)
    check.add_argument(
        "--source", choices=("objects", "tsv", "hdf5"), help="check coverage of this feature store"
    )
    check.add_argument("--path", help="feature file for --source tsv/hdf5")
    check.set_defaults(run=_check)

    features = commands.add_parser("features", help="build the memory-mapped feature cache")
    features.add_argument("data_dir", nargs="?", type=data_dir_argument, help=DATA_DIR_HELP)
    features.add_argument(
        "--source",
        nargs="+",
        required=True,
        metavar=("SOURCE", "PATH"),
        help="sight | grounded | objects | tsv PATH | hdf5 PATH",
    )
    features.add_argument(
        "--workers", type=int, default=None, help="processes for --source objects"
    )
    features.set_defaults(run=_features)
    for sub in (check, features):
        sub.add_argument("--data-dir", dest="data_dir_option", type=data_dir_argument,
                         metavar="DATA_DIR", help="the same as the positional DATA_DIR")

    args = parser.parse_args(argv)
    if args.command in ("check", "features"):
        if (args.data_dir is None) == (args.data_dir_option is None):
            parser.error(f"{args.command}: give the data directory once, as DATA_DIR or --data-dir")
        args.data_dir = resolve_data_dir(args.data_dir or args.data_dir_option)
    try:
        return args.run(args)
    except (OSError, ValueError, KeyError) as err:
        message = err.args[0] if isinstance(err, KeyError) and err.args else err
        print(f"error: {message}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main())
