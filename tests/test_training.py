"""The shared training runtime (`altr.training`) on a toy task that needs no data: resume is
bit-exact, the curves (scalars CSV, TensorBoard) are the same for an interrupted run, a
changed config is refused, provenance carries the git revision with its dirty flag and no
machine paths."""

from __future__ import annotations

import json
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import pytest
import torch

from altr.training import (
    Distributed,
    LoopSpec,
    ScalarLog,
    TrainingStopped,
    TrainingTask,
    git_revision,
    read_checkpoint,
    read_scalars,
    revision_label,
    run_loop,
    weights_digest,
)
from altr.training.scalars import SCALARS_NAME, TENSORBOARD_DIR

FORMAT = "altr-test/1"


class LinearTask(TrainingTask):
    """Least squares on 8 fixed points, one full-batch SGD step per step."""

    def __init__(self) -> None:
        self.evaluations = 0

    def build(self, saved: Mapping[str, Any] | None) -> None:
        self.model = torch.nn.Linear(2, 1)
        with torch.no_grad():
            self.model.weight.fill_(0.5)
            self.model.bias.zero_()
        self.optimizer = torch.optim.SGD(self.model.parameters(), lr=0.1, momentum=0.9)
        self.x = torch.linspace(-1, 1, 16, dtype=torch.float32).reshape(8, 2)
        self.y = self.x @ torch.tensor([[2.0], [-1.0]]) + 0.3
        if saved is not None:
            self.model.load_state_dict(saved["model"])
            self.optimizer.load_state_dict(saved["optimizer"])

    def state_dict(self) -> dict[str, Any]:
        return {"model": self.model.state_dict(), "optimizer": self.optimizer.state_dict()}

    def train_step(self) -> dict[str, float]:
        loss = torch.nn.functional.mse_loss(self.model(self.x), self.y)
        self.optimizer.zero_grad()
        loss.backward()
        self.optimizer.step()
        return {"loss": float(loss.detach())}

    def metric_names(self) -> list[str]:
        return ["mse"]

    def evaluate(self) -> dict[str, float]:
        self.evaluations += 1
        with torch.no_grad():
            return {"mse": float(torch.nn.functional.mse_loss(self.model(self.x), self.y))}


def spec(out_dir: Path, **overrides: Any) -> LoopSpec:
    base: dict[str, Any] = dict(out_dir=out_dir, steps=12, seed=0, config={"lr": 0.1, "out_dir": str(out_dir)},
                                checkpoint_format=FORMAT, log_every=2, eval_every=4, checkpoint_every=4,
                                progress=False, name="toy", metrics_key="val", non_semantic=("out_dir",))
    return LoopSpec(**{**base, **overrides})


def run(out_dir: Path, **kwargs: Any) -> tuple[LinearTask, dict[str, Any]]:
    task = LinearTask()
    stop = kwargs.pop("stop_at_step", None)
    return task, run_loop(task, spec(out_dir, **kwargs), Distributed("cpu"), stop_at_step=stop)


def test_run_logs_evaluates_and_checkpoints(tmp_path):
    task, state = run(tmp_path)
    assert state["finished"] and state["step"] == 12 and state["seed"] == 0
    assert [h["step"] for h in state["history"]] == [2, 4, 6, 8, 10, 12]
    assert [e["step"] for e in state["evals"]] == [4, 8] and task.evaluations == 3  # + the final one
    assert state["history"][-1]["loss"] < state["history"][0]["loss"]
    saved = read_checkpoint(tmp_path, FORMAT)
    assert saved["val"] == state["val"] and saved["rank_digests"] == [weights_digest(task.model)]
    assert saved["git"] == git_revision() and saved["git_revision"] == revision_label(saved["git"])
    columns, rows = read_scalars(tmp_path / SCALARS_NAME)
    assert columns == ["step", "loss", "val/mse"]
    assert [r["step"] for r in rows] == [2, 4, 6, 8, 10, 12]  # one row per logged step
    assert [r["step"] for r in rows if "val/mse" in r] == [4, 8, 12]
    assert rows[-1]["val/mse"] == state["val"]["mse"] and rows[0]["loss"] == state["history"][0]["loss"]


def test_interrupted_run_resumes_bit_exactly_with_the_same_curves(tmp_path):
    _, whole = run(tmp_path / "whole")
    with pytest.raises(TrainingStopped):
        run(tmp_path / "cut", stop_at_step=6)  # last checkpoint: step 4; rows 5-6 are redone
    assert read_checkpoint(tmp_path / "cut", FORMAT)["step"] == 4
    task, resumed = run(tmp_path / "cut")
    for name, value in whole["model"].items():
        assert torch.equal(value, resumed["model"][name]), name
    assert whole["history"] == resumed["history"] and whole["evals"] == resumed["evals"]
    assert read_scalars(tmp_path / "whole" / SCALARS_NAME) == read_scalars(tmp_path / "cut" / SCALARS_NAME)
    # a finished run is returned as is, without building or evaluating
    task, again = run(tmp_path / "cut")
    assert again["history"] == resumed["history"] and task.evaluations == 0


def test_changed_config_is_refused_and_non_semantic_keys_may_change(tmp_path):
    with pytest.raises(TrainingStopped):
        run(tmp_path, stop_at_step=4)
    with pytest.raises(ValueError, match=r"different config \(lr\)"):
        run(tmp_path, config={"lr": 0.2, "out_dir": str(tmp_path)})
    _, state = run(tmp_path, config={"lr": 0.1, "out_dir": "elsewhere"})
    assert state["finished"]
    with pytest.raises(ValueError, match="not an altr checkpoint"):
        read_checkpoint(tmp_path, "altr-other/1")


def test_environment_file_records_versions_and_no_machine_paths(tmp_path):
    import numpy

    run(tmp_path, seed=3)  # not the default seed, so the file shows the run's own
    env = json.loads((tmp_path / "environment.json").read_text())
    for key in ("python", "torch", "numpy", "altr", "device", "torch_threads", "git", "seed", "ranks", "cpu", "cpu_count"):
        assert key in env, key
    assert env["seed"] == 3 and env["ranks"] == 1 and env["device"] == "cpu"
    assert env["torch"] == torch.__version__ and env["numpy"] == numpy.__version__
    assert env["git"] == git_revision() and env["torch_threads"] == torch.get_num_threads()
    assert set(env["git"]) == {"revision", "dirty"} and env["git"]["dirty"] in (True, False, None)

    def strings(value: Any) -> list[str]:
        if isinstance(value, dict):
            return [s for v in value.values() for s in strings(v)]
        return [value] if isinstance(value, str) else []

    assert not [s for s in strings(env) if str(Path.home()) in s or str(tmp_path) in s or s.startswith("/")]


def test_revision_label_marks_dirty_trees():
    assert revision_label({"revision": "abc", "dirty": True}) == "abc+dirty"
    assert revision_label({"revision": "abc", "dirty": False}) == "abc"
    assert revision_label({"revision": "unknown", "dirty": None}) == "unknown"


def tensorboard_scalars(log_dir: Path) -> dict[str, list[tuple[int, float]]]:
    """{tag: [(step, value), ...]} of the TensorBoard event files under `log_dir`."""
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    events = EventAccumulator(str(log_dir))
    events.Reload()
    return {tag: [(e.step, e.value) for e in events.Scalars(tag)] for tag in events.Tags()["scalars"]}


def test_scalar_log_keeps_its_columns_and_writes_tensorboard_events(tmp_path):
    with ScalarLog(tmp_path, ["loss", "epoch"], tensorboard=True) as log:
        log.write(1, {"loss": 0.5, "epoch": 0})
        log.write(2, {"loss": float("nan")})  # kept in the CSV; TensorBoard gets finite values only
        log.write(3, {"loss": 0.25, "epoch": 1})
        with pytest.raises(KeyError, match="not among"):
            log.write(4, {"accuracy": 1.0})
    assert (tmp_path / SCALARS_NAME).read_text().splitlines() == ["step,loss,epoch", "1,0.5,0", "2,nan,", "3,0.25,1"]
    assert tensorboard_scalars(tmp_path / TENSORBOARD_DIR) == {"loss": [(1, 0.5), (3, 0.25)],
                                                               "epoch": [(1, 0.0), (3, 1.0)]}
    with pytest.raises(ValueError, match="unique"):
        ScalarLog(tmp_path / "bad", ["loss", "loss"], tensorboard=False)


def test_without_tensorboard_only_the_csv_is_written(tmp_path, monkeypatch):
    import altr.training.scalars as scalars

    monkeypatch.setattr(scalars, "tensorboard_available", lambda: False)
    with ScalarLog(tmp_path, ["loss", "val/mse"]) as log:
        log.write(1, {"loss": 1.0})
        log.write(2, {"loss": 0.75, "val/mse": 0.125})
    assert read_scalars(tmp_path / SCALARS_NAME) == (["step", "loss", "val/mse"],
                                                     [{"step": 1.0, "loss": 1.0},
                                                      {"step": 2.0, "loss": 0.75, "val/mse": 0.125}])
    assert not (tmp_path / TENSORBOARD_DIR).exists()
