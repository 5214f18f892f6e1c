"""Processes sharing a run cache: `RunCache.runs` splits independent runs between them, and
`python -m altr.reproduce --jobs N` uses that to train N runs at once (fake trainers, no
training). The trainers here are module-level classes so that spawned processes can unpickle
them."""

from __future__ import annotations

import functools
import multiprocessing
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from test_tables import FakeConfig, FakeTrainer, fake_config

from altr import reproduce
from altr.training.runs import run_identity
from paper_tables.run_cache import RunCache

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
        with (Path(cfg.out_dir) / TRAINED_BY).open("a") as handle:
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


def test_fresh_retrains_runs_recorded_before_the_session_and_reuses_those_of_the_session(tmp_path):
    (old, _), (new, _) = configs(tmp_path, 2)
    trainer = FakeTrainer()
    before = RunCache(tmp_path / "runs", train_fn=trainer).run(old, "old")
    session_start = time.time() - 50  # the old record is dated 100 s ago, the new one now
    os.utime(before.run_dir / "run.json", (session_start - 50, session_start - 50))
    RunCache(tmp_path / "runs", train_fn=trainer, fresh=True, fresh_since=session_start).run(new, "other process")
    cache = RunCache(tmp_path / "runs", train_fn=trainer, fresh=True, fresh_since=session_start)
    assert [r.reused for r in cache.runs([(old, "old"), (new, "new")])] == [False, True]
    assert len(trainer.calls) == 3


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
    trainers = [trained_by(tmp_path / "runs" / run_identity(cfg, tmp_path / "runs")) for cfg, _ in configs(tmp_path, 4)]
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
    owned = run_identity(items[0][0], root)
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
    assert [r.key for r in records] == [owned, run_identity(items[1][0], root)]
    assert not any(r.reused for r in records)


# ------------------------------------------------------------------- altr.reproduce --jobs


def reproduce_argv(tmp_path: Path, name: str, jobs: int) -> list[str]:
    (tmp_path / "world" / "connectivity").mkdir(parents=True, exist_ok=True)
    return ["--data-dir", str(tmp_path / "world"), "--scale", "smoke", "--tables", "1,3", "--device", "cpu",
            "--out", str(tmp_path / name), "--cache", str(tmp_path / name / "runs"), "--jobs", str(jobs)]


def test_jobs_2_splits_the_runs_and_writes_the_tables_of_jobs_1(tmp_path, capsys):
    alone = functools.partial(RunCache, train_fn=FakeTrainer(), make_config=fake_config)
    assert reproduce.main(reproduce_argv(tmp_path, "jobs1", 1), make_cache=alone) == 0
    capsys.readouterr()
    together = functools.partial(RunCache, train_fn=RendezvousTrainer(tmp_path / "meeting"), make_config=fake_config)
    assert reproduce.main(reproduce_argv(tmp_path, "jobs2", 2), make_cache=together) == 0
    for table in ("table1", "table3"):
        csv1 = (tmp_path / "jobs1" / table / f"{table}.csv").read_text()
        assert (tmp_path / "jobs2" / table / f"{table}.csv").read_text() == csv1
    runs = tmp_path / "jobs2" / "runs"
    trainers = [trained_by(d) for d in runs.iterdir() if d.is_dir()]
    assert len(trainers) == 9 and all(len(pids) == 1 for pids in trainers), "each run trained once"
    assert len({pids[0] for pids in trainers}) == 2, "the worker trained some of the runs"
    report = (tmp_path / "jobs2" / "REPORT.md").read_text()
    assert "with --jobs 2" in report and "Workers that failed" not in report
    assert not (tmp_path / "jobs2" / reproduce.WORKERS_DIR).exists(), "the workers' scratch directory is removed"
    out = capsys.readouterr().out
    assert out.count("Table 1: negative-mining") == 1, "only the main process prints its tables"


class CrashesInTheWorker:
    """FakeTrainer in the main process, which waits until the worker has crashed; the worker
    dies (exit status 3) in its first run, holding that run's lock."""

    def __init__(self, marker: Path):
        self.marker = marker

    def __call__(self, cfg: FakeConfig):
        if multiprocessing.parent_process() is not None:
            print("the worker's trainer crashes on purpose", file=sys.stderr, flush=True)
            self.marker.touch()
            os._exit(3)
        wait_for(self.marker.exists, "the worker to crash")
        return FakeTrainer()(cfg)


def test_a_failed_worker_is_reported_and_the_main_process_tables_are_kept(tmp_path, capsys):
    make_cache = functools.partial(RunCache, train_fn=CrashesInTheWorker(tmp_path / "crashed"),
                                   make_config=fake_config)
    assert reproduce.main(reproduce_argv(tmp_path, "out", 2), make_cache=make_cache) == 0
    for table, rows in (("table1", 7), ("table3", 3)):
        assert len((tmp_path / "out" / table / f"{table}.csv").read_text().splitlines()) == 1 + rows
    report = (tmp_path / "out" / "REPORT.md").read_text()
    for text in (report, capsys.readouterr().err):
        assert "worker 1 failed (exit status 3)" in text and "crashes on purpose" in text
    assert "## Table 1: FAILED" not in report and "## Table 3: FAILED" not in report


class StopsTheMainProcess:
    """The worker's first run writes its pid and trains for a minute; the main process's first
    run waits for that pid, then is interrupted (KeyboardInterrupt, or SIGTERM to itself)."""

    def __init__(self, pid_file: Path, how: str):
        self.pid_file, self.how = pid_file, how

    def __call__(self, cfg: FakeConfig):
        if multiprocessing.parent_process() is not None:
            self.pid_file.write_text(str(os.getpid()))
            time.sleep(60)
        wait_for(self.pid_file.exists, "the worker to start training")
        if self.how == "SIGTERM":
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(10)  # the handler interrupts this
        raise KeyboardInterrupt


@pytest.mark.parametrize("how", ["KeyboardInterrupt", "SIGTERM"])
def test_interrupting_the_main_process_stops_its_workers(tmp_path, how):
    pid_file = tmp_path / "worker.pid"
    make_cache = functools.partial(RunCache, train_fn=StopsTheMainProcess(pid_file, how), make_config=fake_config)
    handler = signal.getsignal(signal.SIGTERM)
    with pytest.raises(KeyboardInterrupt if how == "KeyboardInterrupt" else SystemExit):
        reproduce.main(reproduce_argv(tmp_path, "out", 2), make_cache=make_cache)
    with pytest.raises(ProcessLookupError):  # stopped and reaped, not left training
        os.kill(int(pid_file.read_text()), 0)
    assert signal.getsignal(signal.SIGTERM) == handler
    assert not (tmp_path / "out" / reproduce.WORKERS_DIR).exists()


def test_jobs_must_be_positive(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        reproduce.main(reproduce_argv(tmp_path, "out", 0))
    assert exit_info.value.code == 2 and "--jobs must be at least 1" in capsys.readouterr().err


def test_a_failed_worker_is_described_by_its_exit_status_and_the_end_of_its_output(tmp_path):
    log = tmp_path / "worker.log"
    log.write_text("step 1\rstep 2\rstep 3\nTraceback: boom\n")
    assert reproduce._output_tail(log) == "step 3\nTraceback: boom", "a progress bar shows its last state"
    log.write_text("start\n" + "x" * 5000)
    assert reproduce._output_tail(log) == "x" * reproduce.LOG_TAIL_CHARS
    assert reproduce.WorkerFailure(2, -9, "boom").describe() == "worker 2 failed (killed by signal 9); the end of its output:\nboom"
    assert reproduce.WorkerFailure(1, 3, "").describe().startswith("worker 1 failed (exit status 3)")
