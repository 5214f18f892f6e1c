"""A small cache of training runs (pre-training and agents) keyed by the hash of the
resolved config, so that tables sharing a configuration (Table 1's all-negatives row is
Table 3's CMA row; Figure 3 reuses Table 1's; Tables 5 and 6 share the RCM rows and warm
start from Table 3's runs) train each model once.

Layout: <root>/<key>/run.json (the record, written last and atomically, so an interrupted
run is never reused: it is trained again, and the trainer resumes from its own checkpoint),
<root>/<key>/history.json, and whatever the trainer writes into its out_dir, which is
<root>/<key>/ itself. The key is the run's identity (altr.training.runs.run_identity: the
config's semantic fields, the data directory by its place and by its input files' sizes and
times, an agent's pre-training run and training files, each located by its place in the cache
when it lies there, so a moved cache keeps its keys and edited data is trained again); the code revision is recorded (not keyed) and shown in reports, and `fresh=True`
retrains every run recorded before the session began (`fresh_since`).

Processes may share a cache: a lock per key (<root>/<key>.lock) lets one train it while the
others wait, then reuse it. `runs(items)` asks for several independent runs at once and
trains first those no other process is training, so processes asking for the same runs
(`python -m altr.reproduce --jobs N`) split them instead of queueing.

A run trained outside the cache (e.g. a long `python -m altr.pretrain` run) is adopted with
`python -m paper_tables.run_cache adopt RUN_DIR --cache DIR --scale S --data-dir D`: its
stored config must equal the one the tables would build, and the record points at it.
"""

from __future__ import annotations

import contextlib
import dataclasses
import fcntl
import json
import os
import shutil
import time
from collections.abc import Callable, Hashable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

from altr.training.history import history_summary, window_steps
from altr.training.runs import identity_fields, run_identity
from paper_tables.common import TableOptions, git_revision

TrainFn = Callable[[Any], Any]  # PretrainConfig -> TrainResult
Row = TypeVar("Row", bound=Hashable)  # what names a table row in `runs_per_row`
@dataclass(frozen=True)
class Trained:
    """What the cache stores of a finished run, whichever trainer made it."""

    checkpoint: Path
    history: list[dict[str, Any]]
    val_auc: dict[str, float]
    val_metrics: dict[str, float]
    wall_s: float
    summary: dict[str, Any]
    diagnostics: dict[str, Any]


def trained_pretraining(result: Any) -> Trained:
    history = list(result.history)
    return Trained(checkpoint=Path(result.checkpoint), history=history,
                   val_auc={k: float(v) for k, v in dict(result.val_auc).items()}, val_metrics={},
                   wall_s=float(result.wall_s),
                   summary={**history_summary(history), "score_kind": str(getattr(result, "score_kind", "?"))},
                   diagnostics=dict(getattr(result, "diagnostics", {}) or {}))


def agent_history_summary(history: Sequence[dict[str, Any]]) -> dict[str, float]:
    """Totals of an agent run's history (entries: loss, reward, success, episodes_per_s,
    env_share, each a mean over the steps since the previous entry); means weighted by steps."""
    if not history:
        return {"steps": 0.0}
    n = window_steps(history)
    total = sum(n)

    def mean(key: str) -> float:
        return sum(k * float(h[key]) for k, h in zip(n, history, strict=True)) / total

    return {"steps": float(history[-1]["step"]), "final_loss": float(history[-1]["loss"]),
            "episodes_per_s": mean("episodes_per_s"), "env_share": mean("env_share"),
            "final_train_success": float(history[-1]["success"])}


def trained_agent(result: Any) -> Trained:
    from altr.training import CHECKPOINT_NAME

    history = list(result.history)
    return Trained(checkpoint=Path(result.out_dir) / CHECKPOINT_NAME, history=history, val_auc={},
                   val_metrics={k: float(v) for k, v in dict(result.val_metrics).items()},
                   wall_s=float(result.wall_s), summary=agent_history_summary(history), diagnostics={})


def trained_speaker(result: Any) -> Trained:
    from altr.training import CHECKPOINT_NAME

    history = list(result.history)
    steps = float(history[-1]["step"]) if history else 0.0
    return Trained(checkpoint=Path(result.out_dir) / CHECKPOINT_NAME, history=history, val_auc={},
                   val_metrics={k: float(v) for k, v in dict(result.val_metrics).items()},
                   wall_s=float(result.wall_s), summary={"steps": steps}, diagnostics={})


@dataclass(frozen=True)
class RunRecord:
    key: str
    label: str
    checkpoint: Path
    val_auc: dict[str, float]
    wall_s: float
    reused: bool
    config: dict[str, Any]
    git: dict[str, Any]
    summary: dict[str, Any]  # history totals and the score kind the AUC was taken with
    diagnostics: dict[str, Any] = dataclasses.field(default_factory=dict)  # altr.pretrain.diagnostics
    val_metrics: dict[str, float] = dataclasses.field(default_factory=dict)  # agents: "<split>/<metric>"

    @property
    def run_dir(self) -> Path:
        return self.checkpoint.parent

    @property
    def kind(self) -> str:
        """"agent", "speaker" or "pretraining", from the fields of the stored config."""
        if "agent" in self.config:
            return "agent"
        return "speaker" if "max_decode_len" in self.config else "pretraining"

    def as_dict(self) -> dict[str, Any]:
        return {"key": self.key, "label": self.label, "checkpoint": str(self.checkpoint),
                "val_auc": self.val_auc, "wall_s": self.wall_s, "reused": self.reused,
                "config": self.config, "git": self.git, "summary": self.summary,
                "diagnostics": self.diagnostics, "val_metrics": self.val_metrics}

    def metric(self, split: str, name: str) -> float:
        """An agent run's validation metric (e.g. "val_unseen", "SPL"); nan if absent."""
        return float(self.val_metrics.get(f"{split}/{name}", float("nan")))

    def diagnostic(self, split: str, *path: str) -> float:
        """A number of the run's diagnostics, e.g. ("val_unseen", "auc_by_kind", "ps");
        nan when the run has none (a record written before diagnostics existed)."""
        value: Any = self.diagnostics.get(split, {})
        for key in path:
            value = value.get(key, {}) if isinstance(value, dict) else {}
        return float(value) if isinstance(value, (int, float)) else float("nan")


@contextlib.contextmanager
def _locked(path: Path, blocking: bool = True) -> Iterator[bool]:
    """An exclusive advisory lock (flock) on `path`, held for the block; released by the OS
    if the process dies, so a killed run never leaves the cache locked. Yields whether the
    lock is held: always when `blocking`, else only if no other process held it."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with path.open("a") as handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX if blocking else fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            yield False
            return
        try:
            yield True
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def row_items(rows: Mapping[Any, Sequence[tuple[Any, str]]]) -> list[tuple[Any, str]]:
    """The (cfg, label) items of {row: [(cfg, label) per seed]}, rows in order: one request."""
    return [item for items in rows.values() for item in items]


class RunCache:
    """`cache.run(cfg, label)` trains `cfg` unless a finished run with the same key exists."""

    def __init__(self, root: Path, train_fn: TrainFn | None = None, fresh: bool = False,
                 make_config: Callable[..., Any] | None = None, fresh_since: float | None = None):
        self.root = Path(root)
        self._train_fn = train_fn
        self._make_config = make_config or pretrain_config
        self.fresh = fresh
        self.used: list[RunRecord] = []  # in order of use, for environment / report files
        self._fresh_done: set[str] = set()  # `fresh` retrains a key once per session
        # With `fresh`, a record written since this time (by another process of the same
        # session, e.g. a worker of `altr.reproduce --jobs`) is this session's: reused.
        self._fresh_since = time.time() if fresh_since is None else fresh_since

    def _train(self, cfg: Any) -> Trained:
        from altr.agents.config import AgentConfig
        from altr.speaker.config import SpeakerConfig

        if isinstance(cfg, AgentConfig):
            from altr.agents.trainer import train as train_agent

            return trained_agent(train_agent(cfg))
        if isinstance(cfg, SpeakerConfig):
            from altr.speaker.trainer import train as train_speaker

            return trained_speaker(train_speaker(cfg))
        if self._train_fn is None:
            from altr.pretrain import train

            self._train_fn = train
        return trained_pretraining(self._train_fn(cfg))

    def pretrain(self, options: TableOptions, tasks: Sequence[str], negatives: Sequence[str],
                 label: str, **overrides: Any) -> RunRecord:
        """The run of one table row: the config built from the table options (by
        `make_config`, `pretrain_config` unless a test injects another) run through the cache."""
        return self.run(self.row_config(options, tasks, negatives, **overrides), label)

    def row_config(self, options: TableOptions, tasks: Sequence[str], negatives: Sequence[str],
                   **overrides: Any) -> Any:
        """The pre-training config of one table row, as `pretrain` builds it (for `runs`)."""
        return self._make_config(options, tasks, negatives, **overrides)

    def run(self, cfg: Any, label: str) -> RunRecord:
        return self.runs([(cfg, label)])[0]

    def runs(self, items: Sequence[tuple[Any, str]]) -> list[RunRecord]:
        """`[run(cfg, label) for cfg, label in items]`, records (and `used`) in that order, but
        a key another process is training is left for later instead of waited on: a first
        pass trains (or loads) the keys whose lock is free, a second waits for the others
        and reuses them (or trains them, if their owner died). Two processes asking for the
        same independent runs thus split them between themselves."""
        records: list[RunRecord | None] = [None] * len(items)
        try:
            for blocking in (False, True):
                for i, (cfg, label) in enumerate(items):
                    if records[i] is None:
                        records[i] = self._run_unless_busy(cfg, label, blocking)
        finally:  # a failed run still leaves the ones before it in `used`, for the report
            self.used.extend(record for record in records if record is not None)
        return [record for record in records if record is not None]  # all: the 2nd pass blocks

    def runs_per_row(self, rows: Mapping[Row, Sequence[tuple[Any, str]]]) -> dict[Row, list[RunRecord]]:
        """The runs of several table rows ({row: [(cfg, label) per seed]}) through one `runs`
        call, regrouped per row."""
        records = iter(self.runs(row_items(rows)))
        return {row: [next(records) for _ in items] for row, items in rows.items()}

    def _run_unless_busy(self, cfg: Any, label: str, blocking: bool) -> RunRecord | None:
        """The run of `cfg`, or None when not `blocking` and another process holds its lock."""
        key = run_identity(cfg, self.root)
        run_dir = self.root / key
        record_path = run_dir / "run.json"
        # One process trains a key at a time: a second one (another table script sharing the
        # cache) waits on the lock, then finds the finished record and reuses it.
        with _locked(self.root / f"{key}.lock", blocking) as held:
            if not held:
                return None
            reuse = record_path.is_file() and not (self.fresh and key not in self._fresh_done
                                                   and record_path.stat().st_mtime < self._fresh_since)
            record = self._load(record_path, label) if reuse else None
            if record is None:
                record = self._train_and_store(cfg, key, label, run_dir)
        return record

    def _load(self, record_path: Path, label: str) -> RunRecord | None:
        try:
            stored = json.loads(record_path.read_text())
            checkpoint = record_path.parent / stored["checkpoint"]
            if not checkpoint.exists():
                return None  # checkpoint deleted by hand: retrain instead of failing later
            return RunRecord(key=stored["key"], label=label, checkpoint=checkpoint,
                             val_auc=stored["val_auc"], wall_s=stored["wall_s"], reused=True,
                             config=stored["config"], git=stored["git"],
                             summary=stored["summary"], diagnostics=stored.get("diagnostics", {}),
                             val_metrics=stored.get("val_metrics", {}))
        except (OSError, json.JSONDecodeError, KeyError, TypeError) as err:
            raise ValueError(f"run cache: unreadable record {record_path} ({err!r}); delete "
                             "that run directory or pass --fresh") from err

    def _train_and_store(self, cfg: Any, key: str, label: str, run_dir: Path) -> RunRecord:
        if self.fresh and run_dir.is_dir():
            shutil.rmtree(run_dir)  # else the trainer would resume from the old checkpoint
        run_dir.mkdir(parents=True, exist_ok=True)
        cfg = dataclasses.replace(cfg, out_dir=str(run_dir))
        return self._store(self._train(cfg), cfg, key, label, run_dir)

    def _store(self, trained: Trained, cfg: Any, key: str, label: str, run_dir: Path,
               git: dict[str, Any] | None = None) -> RunRecord:
        checkpoint = trained.checkpoint.resolve()
        try:
            stored_checkpoint = str(checkpoint.relative_to(run_dir.resolve()))
        except ValueError:
            stored_checkpoint = str(checkpoint)  # trained elsewhere (or adopted): keep absolute
        stored: dict[str, Any] = {"key": key, "checkpoint": stored_checkpoint, "val_auc": trained.val_auc,
                                  "val_metrics": trained.val_metrics, "wall_s": trained.wall_s,
                                  "config": cfg.to_dict(), "git": git or git_revision(),
                                  "summary": trained.summary, "diagnostics": trained.diagnostics}
        run_dir.mkdir(parents=True, exist_ok=True)
        (run_dir / "history.json").write_text(json.dumps(trained.history, indent=1) + "\n")
        tmp = run_dir / "run.json.tmp"
        tmp.write_text(json.dumps(stored, indent=2, sort_keys=True) + "\n")
        os.replace(tmp, run_dir / "run.json")
        self._fresh_done.add(key)
        return RunRecord(key=key, label=label, checkpoint=checkpoint, val_auc=trained.val_auc,
                         wall_s=stored["wall_s"], reused=False, config=stored["config"], git=stored["git"],
                         summary=stored["summary"], diagnostics=trained.diagnostics,
                         val_metrics=trained.val_metrics)

    def adopt(self, cfg: Any, run_dir: Path, label: str) -> RunRecord:
        """Record the finished pre-training run in `run_dir` (trained outside the cache) as the
        run of `cfg`, after checking that it was trained with exactly that config."""
        from altr.pretrain import PretrainConfig
        from altr.training import CHECKPOINT_NAME

        run_dir = Path(run_dir).resolve()
        result_path = run_dir / "result.json"
        try:
            result = json.loads(result_path.read_text())
        except FileNotFoundError:
            raise FileNotFoundError(f"{result_path}: not a finished pre-training run (no result.json)") from None
        theirs = identity_fields(PretrainConfig.from_dict(result["config"]))
        ours = identity_fields(cfg)
        diff = sorted(k for k in set(theirs) | set(ours) if theirs.get(k) != ours.get(k))
        if diff:
            raise ValueError(f"{run_dir}: trained with another config than the table's: "
                             + ", ".join(f"{k}={theirs.get(k)!r} (table: {ours.get(k)!r})" for k in diff))
        history = list(result["history"])
        trained = Trained(checkpoint=run_dir / CHECKPOINT_NAME, history=history,
                          val_auc={k: float(v) for k, v in result["val_auc"].items()}, val_metrics={},
                          wall_s=float(result["wall_s"]),
                          summary={**history_summary(history), "score_kind": str(result.get("score_kind", "?"))},
                          diagnostics=dict(result.get("diagnostics", {})))
        key = run_identity(cfg, self.root)
        git = {"revision": result.get("git_revision", "?"), "dirty": False}
        return self._store(trained, cfg, key, label, self.root / key, git=git)


def pretrain_config(options: TableOptions, tasks: Sequence[str], negatives: Sequence[str],
                    **overrides: Any):
    """The PretrainConfig for one table row (`overrides`: config fields, e.g. an ablation's);
    out_dir is set by the cache."""
    from altr.pretrain import PretrainConfig

    return PretrainConfig.preset(options.scale, data_dir=str(options.data_dir),
                                 out_dir=str(options.cache_dir / "pending"), tasks=tuple(tasks),
                                 negatives=tuple(negatives), seed=options.seed,
                                 device=options.device, **{**options.feature_overrides(), **overrides})


def run_entry(record: RunRecord) -> dict[str, Any]:
    """The per-run line a table's environment.json and markdown carry."""
    return {"label": record.label, "key": record.key, "wall_s": record.wall_s,
            "reused": record.reused, "checkpoint": str(record.checkpoint),
            "val_auc": record.val_auc, "git": record.git, "summary": record.summary}


def main(argv: Sequence[str] | None = None) -> int:
    """`adopt`: record a pre-training run trained outside the cache as a table row's run."""
    import argparse

    from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
    from altr.pretrain.config import PRESETS

    parser = argparse.ArgumentParser(prog="python -m paper_tables.run_cache")
    sub = parser.add_subparsers(dest="command", required=True)
    adopt = sub.add_parser("adopt", help="record a finished `python -m altr.pretrain` run in a run cache")
    adopt.add_argument("run_dir", type=Path)
    adopt.add_argument("--cache", type=Path, required=True)
    adopt.add_argument("--data-dir", type=data_dir_argument, required=True, help=DATA_DIR_HELP)
    adopt.add_argument("--scale", required=True, choices=tuple(PRESETS))
    adopt.add_argument("--tasks", required=True, help="e.g. cma,nvs")
    adopt.add_argument("--negatives", default="ps,pr,rw")
    adopt.add_argument("--seed", type=int, default=0)
    adopt.add_argument("--device", default="cpu")
    args = parser.parse_args(argv)
    options = TableOptions(data_dir=resolve_data_dir(args.data_dir), out=args.cache, cache_dir=args.cache.resolve(),
                           scale=args.scale, seed=args.seed, device=args.device)
    tasks, negatives = args.tasks.split(","), args.negatives.split(",")
    cache = RunCache(options.cache_dir)
    try:
        record = cache.adopt(pretrain_config(options, tasks, negatives), args.run_dir, label=args.tasks)
    except (ValueError, FileNotFoundError) as err:
        parser.exit(2, f"error: {err}\n")
    print(f"adopted {args.run_dir} as run {record.key} in {options.cache_dir}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
