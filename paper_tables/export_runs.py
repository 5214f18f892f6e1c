"""Copy the shareable part of cached agent runs into a directory (for `docs/results/`): each
run's official results file(s), so anyone can score the trajectories with their own
evaluator, and a small JSON of its metrics, wall time, git revision and configuration, with
the machine paths left out. Checkpoints stay in the cache.

    python -m paper_tables.export_runs --cache C --out DIR KEY=NAME [KEY=NAME ...] [--splits val_unseen]

writes DIR/NAME.json and DIR/NAME.results_<split>.json for every run.
"""

from __future__ import annotations

import argparse
import json
import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from paper_tables.common import atomic_write_text

# Fields of a run's config that name places on the machine that trained it.
MACHINE_PATHS = ("data_dir", "out_dir", "pretrained", "feature_path")


def shareable_summary(run: dict[str, Any]) -> dict[str, Any]:
    """The parts of a cached run.json worth publishing: no machine paths, no checkpoint."""
    config = {k: v for k, v in run["config"].items() if k not in MACHINE_PATHS}
    pretrained = str(run["config"].get("pretrained", ""))
    if pretrained:  # keep which cached run it warm-started from, not where that lived
        config["pretrained_run_key"] = Path(pretrained).name
    if "train_data" in config:  # files (augmented data, Table 2's subsets) by name only
        config["train_data"] = [Path(v).name if str(v).endswith(".json") else v for v in config["train_data"]]
    return {"key": run["key"], "val_metrics": run["val_metrics"], "wall_s": run["wall_s"], "git": run["git"],
            "summary": run.get("summary", {}), "config": config}


def export_run(cache: Path, key: str, name: str, out: Path, splits: Sequence[str]) -> list[Path]:
    run_dir = cache / key
    run_json = run_dir / "run.json"
    if not run_json.is_file():
        raise FileNotFoundError(f"no finished run {key} in {cache} ({run_json} is missing)")
    run = json.loads(run_json.read_text())
    if not run.get("val_metrics"):
        raise ValueError(f"run {key} in {cache} is not an agent run (its run.json has no val_metrics)")
    written = [out / f"{name}.json"]
    atomic_write_text(written[0], json.dumps(shareable_summary(run), indent=1, sort_keys=True) + "\n")
    for split in splits:
        source = run_dir / f"results_{split}.json"
        if not source.is_file():
            raise FileNotFoundError(f"run {key} has no results file for {split} ({source})")
        written.append(out / f"{name}.results_{split}.json")
        shutil.copyfile(source, written[-1])
    return written


def parse_pair(spec: str) -> tuple[str, str]:
    key, sep, name = spec.partition("=")
    if not sep or not key or not name or "/" in name:
        raise argparse.ArgumentTypeError(f"expected KEY=NAME (a file stem), got {spec!r}")
    return key, name


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_tables.export_runs", description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=parse_pair, metavar="KEY=NAME")
    parser.add_argument("--cache", type=Path, required=True)
    parser.add_argument("--out", type=Path, required=True)
    parser.add_argument("--splits", default="val_unseen", help="comma-separated (default: %(default)s)")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    try:
        for key, name in args.runs:
            for path in export_run(args.cache, key, name, args.out, args.splits.split(",")):
                print(f"wrote {path}")
    except (FileNotFoundError, ValueError) as err:
        parser.exit(2, f"error: {err}\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
