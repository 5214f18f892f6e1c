"""Released pre-training runs: what an agent needs to warm-start from a finished run, and a
record of how it was made, without the optimiser state.

    python -m altr.pretrain.release RUN --out DIR --trained-by "the command that trained RUN"

DIR then holds
- checkpoint.pt: the run's checkpoint less the optimiser and scheduler state (the same
  format: `load_pretrained`, scoring and the agents' `with-projections` recipe read it);
- encoders/: the language and visual encoders (`--pretrained DIR` of `altr.agents train`);
- release.json: the training revision, wall time, command, validation AUC and every
  diagnostic (AUC by negative kind, the swapped-instruction control, interaction share), the
  config with its machine paths blanked, and the weights digest;
- scalars.csv: the training curve.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import torch

from altr.pretrain.checkpoint import read_checkpoint
from altr.training.checkpoint import state_digest
from altr.training.provenance import machine_record

RELEASE_NAME = "release.json"
KEPT = ("format", "config", "model_config", "model", "vocab", "score_kind", "git_revision", "git", "step", "seed")
MACHINE_PATHS = ("data_dir", "out_dir", "feature_path")


def release_pretraining(run_dir: str | Path, out_dir: str | Path, command: str) -> Path:
    run, out = Path(run_dir), Path(out_dir)
    result_path = run / "result.json"
    if not result_path.is_file():
        raise FileNotFoundError(f"{result_path}: not a finished pre-training run (no result.json)")
    result = json.loads(result_path.read_text())
    state = read_checkpoint(run)
    config = {**state["config"], **{k: "" for k in MACHINE_PATHS}}
    out.mkdir(parents=True, exist_ok=True)
    torch.save({k: state[k] for k in KEPT if k in state} | {"config": config}, out / "checkpoint.pt")
    if (out / "encoders").exists():
        shutil.rmtree(out / "encoders")
    shutil.copytree(run / "encoders", out / "encoders")
    meta_path = out / "encoders" / "encoders.json"
    meta = json.loads(meta_path.read_text())
    if "pretrain_config" in meta:
        meta["pretrain_config"] = {**meta["pretrain_config"], **{k: "" for k in MACHINE_PATHS}}
    meta_path.write_text(json.dumps(meta, indent=1))
    if (run / "scalars.csv").is_file():
        shutil.copyfile(run / "scalars.csv", out / "scalars.csv")
    record = {"git_revision": result.get("git_revision"), "wall_s": result.get("wall_s"), "command": command,
              "score_kind": result.get("score_kind"), "val_auc": result.get("val_auc"),
              "diagnostics": result.get("diagnostics"), "weights_digest": state_digest(state["model"]),
              "config": config, **({"features": state["features"]} if state.get("features") else {})}
    record.update(machine_record(run))
    (out / RELEASE_NAME).write_text(json.dumps(record, indent=1))
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m altr.pretrain.release", description=__doc__.split("\n\n")[0])
    parser.add_argument("run", help="the finished pre-training run directory")
    parser.add_argument("--out", required=True, help="the release directory")
    parser.add_argument("--trained-by", required=True, help="the command that trained the run (recorded)")
    args = parser.parse_args(argv)
    try:
        out = release_pretraining(args.run, args.out, args.trained_by)
    except (ValueError, FileNotFoundError, KeyError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    print(f"released {args.run} as {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
