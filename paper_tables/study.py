"""A study as data: one manifest (`study.json` in the study's folder) declares every row once
(its name, what it is, the command-line arguments that define it, its seeds, the
pre-training run it warm-starts from) and every comparison (row A against row B, the claim,
the paper's row where there is one). Runs are released into the same folder as
`<row>-seed<k>/`; nothing about a row is read from its directory name.

    python -m paper_tables.study status  [--study DIR]                 # released and missing seeds
    python -m paper_tables.study train ROW --seed S [--runs-dir D]     # train one seed, release it
    python -m paper_tables.study verdict [--study DIR] [--check]      # VERDICT.md, verdict.json, curves.png

`train` runs the row's command (the manifest's `agent_args` or `pretrain_args`, then the
row's own), with `--data-dir` the manifest's data and `--out` a run directory under
`--runs-dir`, resuming there if a run was cut short, then releases it; weights are kept for
the first planned seed of a row only, and for none of a row marked `"weights": false` (a grid
point; the repository's weight budget, docs/results/README.md).
A row's `before` commands (e.g. the speaker that writes a row's augmented pairs) run first;
`{runs_dir}` in them and in the row's arguments stands for `--runs-dir`. A row's releases are
`<row>-seed<k>/` unless its `release` names another place (a template with `{seed}`,
relative to the study folder: how a study reuses another folder's cold baselines).
A warm row names its pre-training row; its seeds warm-start from that row's first seed, or
from the seed its `pretrained_seed` names (how a second pre-training seed enters the study).

A selection picks among rows on val seen, by the mean over their released seeds or, with
`seeds`, over those seeds only (a grid at seed 0 against seed 0 of a five-seed row).

`verdict` runs the manifest's `verdict_command` where it names one (the transfer study's
writer, paper_tables.transfer_verdict, also writes the README's rows), else
paper_tables.study_verdict; either pairs rows only when their releases read the same
feature build (release.json's "features" digest): a comparison across builds is an error,
not a number.
"""

from __future__ import annotations

import argparse
import shlex
import subprocess
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from altr.config_file import read_config_object
from altr.paths import REPO_ROOT

DEFAULT_STUDY = REPO_ROOT / "docs" / "results" / "real-plasticity"
MANIFEST_NAME = "study.json"


@dataclass(frozen=True)
class Row:
    name: str
    label: str
    kind: str  # "agent" or "pretrain"
    args: tuple[str, ...]
    seeds: tuple[int, ...]
    pretrained: str = ""  # the pre-training row a warm agent row starts from
    pretrained_seed: int | None = None  # which of its seeds (None: its first)
    release: str = "{row}-seed{seed}"  # where seed k is released, relative to the study folder
    before: tuple[tuple[str, ...], ...] = ()  # python arguments run before the row's command
    paper: dict[str, Any] | None = None  # the paper's row of the same setting (paper_numbers.paper_row)
    weights: bool = True  # release its first seed's weights (a grid point's choice needs none)

    def release_name(self, seed: int) -> str:
        return self.release.format(row=self.name, seed=seed)


@dataclass(frozen=True)
class Comparison:
    a: str
    b: str
    claim: str
    paper: str = ""
    curves: bool = False  # also compare the learning curves (crossover, mean over the run)


@dataclass(frozen=True)
class Selection:
    """A choice the study makes from its runs: the row of `among` with the best mean `metric`
    on `split` over its released seeds (val seen: val unseen never chooses), or over `seeds`
    only, so that a grid run at one seed is weighed against the same seed of a row that has more."""
    name: str
    among: tuple[str, ...]
    split: str = "val_seen"
    metric: str = "SPL"
    seeds: tuple[int, ...] = ()


@dataclass
class Study:
    folder: Path
    title: str
    data: str
    agent_args: tuple[str, ...]
    pretrain_args: tuple[str, ...]
    rows: dict[str, Row]
    comparisons: list[Comparison]
    notes: list[str] = field(default_factory=list)
    summary_marker: str = ""  # the docs/results.md markers its verdict's tables go between
    selections: list[Selection] = field(default_factory=list)
    verdict_command: tuple[str, ...] = ()  # python arguments of the study's own verdict writer, if not study_verdict

    def released(self, row: Row) -> list[tuple[int, Path]]:
        """(seed, release directory) of each released seed of `row`, in seed order."""
        return [(s, self.folder / row.release_name(s)) for s in row.seeds
                if (self.folder / row.release_name(s) / "release.json").is_file()]

    def command(self, row: Row, seed: int, out: Path) -> list[str]:
        """The command that trains seed `seed` of `row` into `out`."""
        if row.kind == "pretrain":
            base = [sys.executable, "-m", "altr.pretrain", *self.pretrain_args, *row.args]
        else:
            base = [sys.executable, "-m", "altr.agents", "train", *self.agent_args, *row.args]
        base += ["--data-dir", self.data, "--seed", str(seed), "--out", str(out)]
        if row.pretrained:
            base += ["--pretrained", str(self.pretrained_release(row))]
        return base

    def pretrained_release(self, row: Row) -> Path:
        """The release warm row `row` starts from: its pre-training row's `pretrained_seed`, else first seed."""
        source = self.rows[row.pretrained]
        return self.folder / source.release_name(source.seeds[0] if row.pretrained_seed is None else row.pretrained_seed)


def _strings(value: Any, where: str) -> tuple[str, ...]:
    if not isinstance(value, list) or not all(isinstance(v, str) for v in value):
        raise ValueError(f"{where}: expected a list of strings, got {value!r}")
    return tuple(value)


def load_study(folder: Path = DEFAULT_STUDY) -> Study:
    """The study of `folder`/study.json, checked: every comparison and pre-training reference
    names a row, every row has seeds."""
    path = Path(folder) / MANIFEST_NAME
    raw = read_config_object(path)  # a missing file, malformed JSON or a non-object names the file
    rows: dict[str, Row] = {}
    for name, spec in raw.get("rows", {}).items():
        where = f"{path}: row {name!r}"
        kind = spec.get("kind", "agent")
        if kind not in ("agent", "pretrain"):
            raise ValueError(f"{where}: kind must be 'agent' or 'pretrain', got {kind!r}")
        seeds = spec.get("seeds")
        if not isinstance(seeds, list) or not seeds or not all(isinstance(s, int) for s in seeds):
            raise ValueError(f"{where}: seeds must be a non-empty list of integers")
        pretrained_seed = spec.get("pretrained_seed")
        if pretrained_seed is not None and (not isinstance(pretrained_seed, int) or "pretrained" not in spec):
            raise ValueError(f"{where}: pretrained_seed must be an integer, beside the 'pretrained' row it picks from")
        release = str(spec.get("release", Row.release))
        try:
            if release.format(row=name, seed=0) == release.format(row=name, seed=1):
                raise ValueError
        except (KeyError, IndexError, ValueError):
            raise ValueError(f"{where}: release must be a path with {{seed}} (and optionally {{row}}), "
                             f"got {release!r}") from None
        before = spec.get("before", [])
        if not isinstance(before, list):
            raise ValueError(f"{where}: before must be a list of argument lists")
        paper = spec.get("paper")
        if paper is not None and not isinstance(paper, dict):
            raise ValueError(f"{where}: paper must be an object naming the paper's table and row, got {paper!r}")
        weights = spec.get("weights", True)
        if not isinstance(weights, bool):
            raise ValueError(f"{where}: weights must be true or false, got {weights!r}")
        if not weights and kind == "pretrain":
            raise ValueError(f"{where}: a pre-training is released with its weights (the input of a warm start)")
        rows[name] = Row(name, str(spec.get("label", name)), kind, _strings(spec.get("args", []), where),
                         tuple(seeds), str(spec.get("pretrained", "")), pretrained_seed, release,
                         tuple(_strings(b, f"{where}: before") for b in before), paper, weights)
    for row in rows.values():
        if row.pretrained and (row.pretrained not in rows or rows[row.pretrained].kind != "pretrain"):
            raise ValueError(f"{path}: row {row.name!r} warm-starts from {row.pretrained!r}, not a pre-training row")
        if row.pretrained_seed is not None and row.pretrained_seed not in rows[row.pretrained].seeds:
            raise ValueError(f"{path}: row {row.name!r} warm-starts from seed {row.pretrained_seed} of "
                             f"{row.pretrained!r}, which plans seeds {list(rows[row.pretrained].seeds)}")
    comparisons = []
    for k, spec in enumerate(raw.get("comparisons", [])):
        for side in ("a", "b"):
            if spec.get(side) not in rows:
                raise ValueError(f"{path}: comparison {k} names {spec.get(side)!r}, which is not a row")
        comparisons.append(Comparison(spec["a"], spec["b"], str(spec.get("claim", f"{spec['a']} beats {spec['b']}")),
                                      str(spec.get("paper", "")), bool(spec.get("curves", False))))
    selections = []
    for k, spec in enumerate(raw.get("selections", [])):
        among = _strings(spec.get("among"), f"{path}: selection {k} among")
        if unknown := [n for n in among if n not in rows or rows[n].kind != "agent"]:
            raise ValueError(f"{path}: selection {k} chooses among {unknown}, which are not agent rows")
        split, metric = spec.get("split", "val_seen"), spec.get("metric", "SPL")
        if split == "val_unseen":
            raise ValueError(f"{path}: selection {k} chooses on val_unseen, the split that judges: choose on val_seen")
        if split != "val_seen" or metric not in ("SR", "SPL"):
            raise ValueError(f"{path}: selection {k} chooses on {split} {metric}; a row records val_seen SR and SPL")
        seeds = spec.get("seeds", [])
        if not isinstance(seeds, list) or not all(isinstance(v, int) and not isinstance(v, bool) for v in seeds):
            raise ValueError(f"{path}: selection {k} seeds must be a list of integers, got {seeds!r}")
        selections.append(Selection(str(spec.get("name", f"selection {k}")), among, split, metric, tuple(seeds)))
    return Study(Path(folder), str(raw.get("title", Path(folder).name)), str(raw.get("data", "real")),
                 _strings(raw.get("agent_args", []), f"{path}: agent_args"),
                 _strings(raw.get("pretrain_args", []), f"{path}: pretrain_args"), rows, comparisons,
                 [str(n) for n in raw.get("notes", [])], str(raw.get("summary_marker", "")), selections,
                 _strings(raw.get("verdict_command", []), f"{path}: verdict_command"))


def status_lines(study: Study) -> list[str]:
    lines = [f"{study.title} ({study.folder})", ""]
    width = max(len(n) for n in study.rows) if study.rows else 0
    for row in study.rows.values():
        done = [s for s, _ in study.released(row)]
        missing = [s for s in row.seeds if s not in done]
        lines.append(f"{row.name:<{width}}  {row.kind:<8} released {done or '-'}  missing {missing or '-'}")
    return lines


def check_feature_build(study: Study) -> None:
    """Refuse, before any training, to add a run on features other than those the study's
    released runs read (altr.data.features.identity): the verdict would refuse to compare it,
    after the run's half hour. The features are built here as a run would build them."""
    from altr.agents.release import read_release
    from altr.data import DataDir
    from altr.data.features.identity import build_difference
    from altr.data.locate import resolve_data_dir

    released = [(path, read_release(path).get("features")) for row in study.rows.values() for _, path in study.released(row)]
    if unrecorded := [path.name for path, features in released if not features]:
        raise ValueError(f"{', '.join(unrecorded[:3])}{' ...' if len(unrecorded) > 3 else ''}: released without a "
                         "recorded feature build, so no new run can be shown to read the same features; "
                         "start a new study folder for new runs")
    built: dict[str, dict] = {}
    for path, features in released:
        assert features is not None  # every release recorded its build (checked above)
        source = features["source"]
        if source not in built:
            built[source] = DataDir(resolve_data_dir(study.data)).features(source).identity()
        if difference := build_difference(features, built[source]):
            raise ValueError(f"{path.name}: this machine builds other {source!r} features than the study's runs read "
                             f"({difference}); a run on them could not be compared with the released rows")


def _with_runs_dir(command: list[str], runs_dir: Path) -> list[str]:
    return [a.replace("{runs_dir}", str(runs_dir)) for a in command]


def train_row(study: Study, name: str, seed: int, runs_dir: Path) -> Path:
    """Train seed `seed` of row `name` (resuming a run cut short) and release it."""
    if name not in study.rows:
        raise KeyError(f"{study.folder / MANIFEST_NAME}: no row {name!r} (rows: {', '.join(study.rows)})")
    row = study.rows[name]
    if seed not in row.seeds:
        raise ValueError(f"row {name!r} plans seeds {list(row.seeds)}, not {seed}: add it to the manifest first")
    if row.pretrained and not (study.pretrained_release(row) / "release.json").is_file():
        raise FileNotFoundError(f"row {name!r} warm-starts from {study.pretrained_release(row).name}, "
                                "which is not released yet")
    check_feature_build(study)
    run = Path(runs_dir) / f"{row.name}-seed{seed}"
    commands = [_with_runs_dir([sys.executable, *b], runs_dir) for b in row.before]
    commands.append(_with_runs_dir(study.command(row, seed, run), runs_dir))
    for command in commands:
        subprocess.run(command, check=True)
    recorded = " && ".join(" ".join(["python", *(shlex.quote(c) for c in command[1:])]) for command in commands)
    recorded = recorded.replace(str(run), "RUN").replace(f"{runs_dir}/", "").replace(f"{REPO_ROOT}/", "")
    out = study.folder / row.release_name(seed)
    if row.kind == "pretrain":
        release = [sys.executable, "-m", "altr.pretrain.release", str(run), "--out", str(out), "--trained-by", recorded]
    else:
        release = [sys.executable, "-m", "altr.agents", "release", str(run), "--out", str(out), "--trained-by", recorded]
        if seed != row.seeds[0] or not row.weights:
            release.append("--no-weights")
    subprocess.run(release, check=True)
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_tables.study", description=__doc__.split("\n\n")[0])
    parser.add_argument("--study", type=Path, default=DEFAULT_STUDY, help="the study folder (its study.json)")
    sub = parser.add_subparsers(dest="action", required=True)
    sub.add_parser("status", help="the released and the missing seeds of every row")
    train = sub.add_parser("train", help="train one seed of a row and release it")
    train.add_argument("row")
    train.add_argument("--seed", type=int, required=True)
    train.add_argument("--runs-dir", type=Path, default=Path("runs"), help="where run directories live (default runs/)")
    verdict = sub.add_parser("verdict", help="write VERDICT.md, verdict.json and curves.png")
    verdict.add_argument("--check", action="store_true", help="exit 1 when the committed files differ, write nothing")
    args = parser.parse_args(argv)
    try:
        study = load_study(args.study)
        if args.action == "status":
            print("\n".join(status_lines(study)))
        elif args.action == "train":
            print(f"released {train_row(study, args.row, args.seed, args.runs_dir)}")
        elif study.verdict_command:  # a study whose verdict has its own writer (real-transfer's)
            command = [sys.executable, *study.verdict_command, *(["--check"] if args.check else [])]
            return subprocess.run(command, cwd=REPO_ROOT).returncode
        else:
            from paper_tables.study_verdict import write_verdict

            return write_verdict(study, check=args.check)
    except (FileNotFoundError, KeyError, ValueError, subprocess.CalledProcessError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
