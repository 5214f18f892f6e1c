"""Released agent runs: a finished run's weights without optimizer state, its config, its
official results files and a record of how it was made, in a directory that
`python -m altr.agents evaluate DIR ...` accepts as it accepts the run itself.

A release directory holds
- checkpoint.pt: the run's checkpoint less the optimizer and scheduler state (the same
  format, so `load_agent` reads it), a few MB;
- config.json: the AgentConfig, data and output paths blanked;
- release.json: the config digest (sha256 of the fields that change the result), the weights
  digest, the training revision, step, wall time, the command that trained it, and the final
  validation metrics (SR, SPL, ... and the swapped-instruction control);
- results_<split>.json: the run's greedy trajectories in the official results format;
- curve.csv (runs with a learning curve, altr.agents.curve), with release.json's
  "encoder_diagnostics" at the curve's first and last point and "train_subset" SR / SPL,
  and "features", the identity of the feature build the run read.

`redecode_release` decodes a release again with a decoding field changed (the weights as
trained), recording the change and the metrics it replaced in release.json.

`write_index` lists every release of a folder in its README.md, one row each."""

from __future__ import annotations

import json
import shutil
from pathlib import Path
from typing import Any

import torch

from altr.agents.config import AgentConfig
from altr.agents.curve import CURVE_NAME
from altr.agents.curve import PREFIX as CURVE_PREFIX
from altr.agents.trainer import CHECKPOINT_FORMAT, RESULT_NAME, results_file_name
from altr.data.features.identity import build_difference
from altr.training import read_checkpoint
from altr.training.checkpoint import state_digest
from altr.training.provenance import machine_record

RELEASE_NAME = "release.json"
CONFIG_NAME = "config.json"
KEPT = ("format", "config", "navigator_config", "vocab", "model", "step", "agent", "warm_start")


def config_digest(config: dict[str, Any]) -> str:
    """sha256 of the config fields that change the result (`AgentConfig.digest`)."""
    return AgentConfig.from_dict(config).digest()


def release_run(run_dir: str | Path, out_dir: str | Path, command: str, *, weights: bool = True) -> Path:
    """Write the release of the finished run `run_dir` into `out_dir` (see the module
    docstring); `weights=False` leaves out checkpoint.pt (a run reported, not released)."""
    run, out = Path(run_dir), Path(out_dir)
    result_path = run / RESULT_NAME
    if not result_path.is_file():
        raise FileNotFoundError(f"{result_path}: not a finished agent run (no {RESULT_NAME})")
    result = json.loads(result_path.read_text())
    state = read_checkpoint(run, CHECKPOINT_FORMAT, "altr agent")
    config = {**state["config"], "data_dir": "", "out_dir": ""}
    if config.get("pretrained"):  # the pre-training run by name, not by where it lived on the training machine
        config["pretrained"] = Path(config["pretrained"]).name
    out.mkdir(parents=True, exist_ok=True)
    if weights:
        torch.save({k: state[k] for k in KEPT if k in state} | {"config": config}, out / "checkpoint.pt")
    (out / CONFIG_NAME).write_text(json.dumps(config, indent=1))
    record = {"config_digest": config_digest(config), "weights_digest": state_digest(state["model"]),
              "git_revision": result.get("git_revision"), "step": result.get("step"), "wall_s": result.get("wall_s"),
              "command": command, "val_metrics": result.get("val_metrics", {})}
    if result.get("features"):
        record["features"] = result["features"]
    record.update(curve_summary(result.get("evals", [])))
    record.update(machine_record(run))
    (out / RELEASE_NAME).write_text(json.dumps(record, indent=1))
    if (run / CURVE_NAME).is_file():
        shutil.copyfile(run / CURVE_NAME, out / CURVE_NAME)
    for split in config.get("val_splits", []):
        source = run / results_file_name(split)
        if source.is_file():
            shutil.copyfile(source, out / results_file_name(split))
    return out


def curve_summary(evals: list[dict[str, Any]]) -> dict[str, Any]:
    """release.json's record of the curve: the encoder diagnostics at the first and the last
    curve point ({"step", "saturation": {...}, "norms": {...}}) and the train-subset SR and SPL
    at the end; nothing for a run without a curve."""
    points = [e for e in evals if any(k.startswith(CURVE_PREFIX) for k in e.get("val_metrics", {}))]
    if not points:
        return {}

    def diagnostics(entry: dict[str, Any]) -> dict[str, Any]:
        point = {k[len(CURVE_PREFIX):]: v for k, v in entry["val_metrics"].items() if k.startswith(CURVE_PREFIX)}
        return {"step": entry["step"],
                "saturation": {k: v for k, v in point.items() if k.split("/")[0] in ("language", "visual")},
                "norms": {k[len("norm/"):]: v for k, v in point.items() if k.startswith("norm/")}}

    last = {k[len(CURVE_PREFIX):]: v for k, v in points[-1]["val_metrics"].items() if k.startswith(CURVE_PREFIX)}
    return {"encoder_diagnostics": {"start": diagnostics(points[0]), "end": diagnostics(points[-1])},
            "train_subset": {k: last[f"train/{k}"] for k in ("SR", "SPL") if f"train/{k}" in last}}


def redecode_release(release_dir: str | Path, data_dir: str | Path, changes: dict[str, Any], command: str) -> dict:
    """Decode a released run again with decoding fields changed (AgentConfig.DECODING): the
    weights stay as trained; checkpoint.pt's and config.json's config, the results files and
    the metrics are rewritten, and release.json records the change beside the metrics it
    replaced ("redecoded"). Returns the new release record."""
    from altr.agents.evaluate import decoding_data, load_agent, split_instructions
    from altr.agents.trainer import final_split_metrics, write_results_file
    from altr.data import DataDir
    from altr.training import git_revision, revision_label, torch_threads

    revision = revision_label(git_revision())  # the code that decodes, read before any of it runs
    release = Path(release_dir)
    record = read_release(release)
    not_decoding = sorted(set(changes) - set(AgentConfig.DECODING))
    if not_decoding:
        raise ValueError(f"redecode changes only decoding fields {list(AgentConfig.DECODING)}; "
                         f"{not_decoding} change what the agent learns (train it again)")
    if not (release / "checkpoint.pt").is_file():
        raise FileNotFoundError(f"{release / 'checkpoint.pt'}: a release without weights cannot be decoded again")
    model, cfg, vocab = load_agent(release)
    config = {**cfg.to_dict(), **changes}
    cfg = AgentConfig.from_dict(config)  # validated
    data = DataDir(data_dir)
    agent_data = decoding_data(cfg, vocab, data, list(cfg.val_splits))
    metrics: dict[str, float] = {}
    with torch.no_grad(), torch_threads(cfg.threads):
        for split in cfg.val_splits:
            split_metrics, trajectories = final_split_metrics(model, agent_data, split_instructions(data, split), cfg)
            metrics.update({f"{split}/{k}": v for k, v in split_metrics.items()})
            write_results_file(release / results_file_name(split), trajectories)
    config = cfg.to_dict()
    state = torch.load(release / "checkpoint.pt", map_location="cpu", weights_only=False)
    torch.save({**state, "config": config}, release / "checkpoint.pt")
    (release / CONFIG_NAME).write_text(json.dumps(config, indent=1))
    history = [*record.get("redecoded", []), {"changes": changes, "command": command,
                                               "git_revision": revision,
                                               "replaced_val_metrics": record.get("val_metrics", {})}]
    record = {**record, "config_digest": config_digest(config), "val_metrics": metrics, "redecoded": history}
    (release / RELEASE_NAME).write_text(json.dumps(record, indent=1))
    return record


def read_release(release_dir: str | Path) -> dict[str, Any]:
    path = Path(release_dir) / RELEASE_NAME
    if not path.is_file():
        raise FileNotFoundError(f"{path}: not a released agent run")
    return json.loads(path.read_text())


def feature_identity(release_dir: str | Path) -> dict[str, Any] | None:
    """The identity of the feature build a released run read (release.json's "features"), or
    None for a release made before runs recorded it."""
    return read_release(release_dir).get("features")


def same_features(runs_a: list[Path], runs_b: list[Path]) -> None:
    """Refuse to compare runs that read different features (altr.data.features.identity)."""
    runs = [*runs_a, *runs_b]
    identities = [feature_identity(r) for r in runs]
    if not any(identities):
        return  # releases from before runs recorded their features: nothing to tell them apart
    for run, identity in zip(runs[1:], identities[1:], strict=True):
        difference = build_difference(identities[0], identity)
        if difference:
            raise ValueError(f"{Path(runs[0]).name} and {Path(run).name} read different features ({difference}): "
                             "runs are compared only on the same features")


ROW_KEYS = (("val_seen", "SR"), ("val_seen", "SPL"), ("val_unseen", "SR"), ("val_unseen", "SPL"),
            ("val_unseen", "PL"), ("val_unseen", "swapped_SR"))


def short_revision(revision: str | None) -> str:
    """"1234567" of a revision, "1234567+dirty" for a tree with local changes."""
    if not revision:
        return "-"
    return revision[:7] + ("+dirty" if revision.endswith("+dirty") else "")


def write_index(folder: str | Path) -> Path:
    """README.md of `folder`: one row per agent release in it (sorted by name), and one per
    pre-training release (altr.pretrain.release) when the folder has any."""
    folder = Path(folder)
    releases = sorted(p.parent for p in folder.glob(f"*/{RELEASE_NAME}"))
    agents = [r for r in releases if (r / CONFIG_NAME).is_file()]
    pretraining = [r for r in releases if r not in agents]
    rows = ["| run | agent | val seen SR | val seen SPL | val unseen SR | val unseen SPL | val unseen PL (m) "
            "| swapped-instruction SR | steps | wall (min) | trained at | weights |",
            "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for release in agents:
        record = read_release(release)
        config = json.loads((release / CONFIG_NAME).read_text())
        metrics = record["val_metrics"]
        cells = [f"{metrics[f'{s}/{k}']:.1f}" if f"{s}/{k}" in metrics else "-" for s, k in ROW_KEYS]
        wall = f"{record['wall_s'] / 60:.0f}" if record.get("wall_s") else "-"
        rows.append(f"| [{release.name}]({release.name}/) | {config['agent']} | " + " | ".join(cells)
                    + f" | {record.get('step', '-')} | {wall} | {short_revision(record.get('git_revision'))} | "
                    + ("checkpoint.pt" if (release / "checkpoint.pt").is_file() else "-") + " |")
    pre_rows = []
    if pretraining:
        pre_rows = ["Pre-training runs (AUC in %, PR+RW validation negatives; `vs PS`: against PS negatives only; "
                    "`swapped`: PR+RW with every instruction swapped for another path's):", "",
                    "| run | tasks | val seen AUC | val unseen AUC | vs PS (unseen) | swapped (unseen) | wall (min) "
                    "| trained at | weights |", "|---|---|---|---|---|---|---|---|---|"]
        for release in pretraining:
            record = read_release(release)
            unseen = (record.get("diagnostics") or {}).get("val_unseen", {})
            auc = record.get("val_auc") or {}
            cells = [f"{100 * auc[s]:.1f}" if s in auc else "-" for s in ("val_seen", "val_unseen")]
            cells += [f"{100 * unseen['auc_by_kind']['ps']:.1f}" if "auc_by_kind" in unseen else "-",
                      f"{100 * unseen['shuffled_instruction_auc']:.1f}" if "shuffled_instruction_auc" in unseen else "-"]
            wall = f"{record['wall_s'] / 60:.0f}" if record.get("wall_s") else "-"
            pre_rows.append(f"| [{release.name}]({release.name}/) | {'+'.join(record['config']['tasks'])} | "
                            + " | ".join(cells) + f" | {wall} | {short_revision(record.get('git_revision'))} | "
                            + ("checkpoint.pt, encoders/" if (release / "checkpoint.pt").is_file() else "-") + " |")
        pre_rows.append("")
    commands = [f"- `{r.name}`: `{read_release(r)['command']}`" for r in releases]
    text = "\n".join([f"# {folder.name}", "",
                      "Real R2R data, greedy decoding, one trajectory per instruction; every metric as altr.eval "
                      "computes it (official definitions). Swapped-instruction SR: the same episodes with each "
                      "instruction taken from another path of the same house (altr.agents.controls). Generated by "
                      f"`python -m altr.agents release RUN --out {folder}/NAME --trained-by COMMAND`.", "", *rows, "",
                      *pre_rows, "Commands:", "", *commands, ""])
    (folder / "README.md").write_text(text)
    return folder / "README.md"
