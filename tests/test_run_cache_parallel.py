"""Processes sharing a run cache: `RunCache.runs` splits independent runs between them (fake
trainers, no training). The trainers here are module-level classes so that spawned processes
can unpickle them."""

from __future__ import annotations

import multiprocessing
import os
import subprocess
import sys
import time
from pathlib import Path

from test_tables import FakeConfig, FakeTrainer

from paper_tables.run_cache import RunCache, config_key

TRAINED_BY = "trained_by"  # in each run directory: the pid of every process that trained it


def trained_by(run_dir: Path) -> list[int]:
    return [int(line) for line in (run_dir / TRAINED_BY).read_text().split()]


def wait_for(condition, what: str, timeout_s: float = 20.0) -> None:
    deadline = time.monotonic() + timeout_s
    while not condition():
        if time.monotonic() > deadline:
            raise TimeoutError(f"gave up after {timeout_s} s waiting for {what}")
        time.sleep(0.02)


class RendezvousTrainer:
    """FakeTrainer's results, after writing the training process's pid into the run directory
    and waiting until `processes` processes have each started a run. A process that is kept
    waiting on another's lock never starts one, so the wait times out (and the run fails)
    unless the processes really train at the same time."""

    def __init__(self, meeting: Path, processes: int = 2, run_s: float = 0.1):
        self.meeting, self.processes, self.run_s = meeting, processes, run_s

    def __call__(self, cfg: FakeConfig):
        with (cfg.out_dir / TRAINED_BY).open("a") as handle:
            handle.write(f"{os.getpid()}\n")
        self.meeting.mkdir(parents=True, exist_ok=True)
        (self.meeting / str(os.getpid())).touch()
        wait_for(lambda: len(list(self.meeting.iterdir())) >= self.processes,
                 f"{self.processes} processes to train at once")
        time.sleep(self.run_s)
        return FakeTrainer()(cfg)


def configs(root: Path, n: int) -> list[tuple[FakeConfig, str]]:
    return [(FakeConfig(data_dir=root / "world", out_dir=root / "pending", seed=seed), f"seed{seed}")
            for seed in range(n)]


# ------------------------------------------------------------------------ RunCache.runs


def test_runs_returns_what_sequential_runs_return_and_reuses_finished_runs(tmp_path):
    items = configs(tmp_path, 4)
    items.append((items[1][0], "seed1 again"))  # a key asked for twice is trained once
    results = {}
    for way in ("sequential", "batched"):
        trainer = FakeTrainer()
        cache = RunCache(tmp_path / way, train_fn=trainer)
        RunCache(tmp_path / way, train_fn=trainer).run(*items[2])  # finished before
        records = [cache.run(cfg, label) for cfg, label in items] if way == "sequential" else cache.runs(items)
        assert cache.used == records
        results[way] = ([(r.key, r.label, r.reused, r.val_auc) for r in records], len(trainer.calls))
    assert results["batched"] == results["sequential"]
    reused = [r[2] for r in results["batched"][0]]
    assert reused == [False, False, True, False, True] and results["batched"][1] == 4


def ask_for_runs(root: Path, meeting: Path, n: int) -> None:
    """One of the processes of the test below."""
    RunCache(root / "runs", train_fn=RendezvousTrainer(meeting)).runs(configs(root, n))


def test_two_processes_asking_for_the_same_runs_split_them_and_train_each_once(tmp_path):
    context = multiprocessing.get_context("spawn")
    processes = [context.Process(target=ask_for_runs, args=(tmp_path, tmp_path / "meeting", 4)) for _ in range(2)]
    for process in processes:
        process.start()
    for process in processes:
        process.join(timeout=60)
    assert [p.exitcode for p in processes] == [0, 0], "a process failed (a timed-out rendezvous: no split)"
    trainers = [trained_by(tmp_path / "runs" / config_key(cfg, tmp_path / "runs")) for cfg, _ in configs(tmp_path, 4)]
    assert all(len(pids) == 1 for pids in trainers), f"each run trained once: {trainers}"
    assert {pids[0] for pids in trainers} == {p.pid for p in processes}, "both processes trained"


class KillsTheOwnerFirst:
    """FakeTrainer that, on its first run, kills `owner` (the process holding another run's
    lock), and logs the seeds it trains in order."""

    def __init__(self, owner: subprocess.Popen):
        self.owner, self.seeds = owner, []

    def __call__(self, cfg: FakeConfig):
        self.seeds.append(cfg.seed)
        if self.owner.poll() is None:
            self.owner.kill()
            self.owner.wait()
        return FakeTrainer()(cfg)


def test_a_run_whose_owner_died_unfinished_is_trained_by_the_second_pass(tmp_path):
    items = configs(tmp_path, 2)
    root = tmp_path / "runs"
    owned = config_key(items[0][0], root)
    root.mkdir()
    (root / owned).mkdir()
    (root / owned / "model.pt").write_bytes(b"half")  # what the owner left: no run.json
    hold = "import fcntl, sys, time; f = open(sys.argv[1], 'a'); fcntl.flock(f, fcntl.LOCK_EX); print(1, flush=True); time.sleep(60)"
    owner = subprocess.Popen([sys.executable, "-c", hold, str(root / f"{owned}.lock")], stdout=subprocess.PIPE)
    try:
        assert owner.stdout is not None and owner.stdout.readline().strip() == b"1", "the owner holds the lock"
        trainer = KillsTheOwnerFirst(owner)
        records = RunCache(root, train_fn=trainer).runs(items)
    finally:
        owner.kill()
        owner.wait()
    assert trainer.seeds == [1, 0], "the owned run is skipped first, then trained once its owner is gone"
    assert [r.key for r in records] == [owned, config_key(items[1][0], root)]
    assert not any(r.reused for r in records)
