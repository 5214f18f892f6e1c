"""`python -m altr.bench mining`: negative mining for every R2R train path (4,675; paper
setting 4 PS / 3 RW / 3 PR, 5 m), `altr_core.mine_negatives` against the pure-Python
`altr.bench.reference_mining` with the same semantics and algorithm.

Both must return the same number of negatives of each kind for each path (the counts are
exact: fewer than asked only where none exist), so the two rows time the same job. (That
each output meets every guarantee is the tests' job: tests/test_mining_real.py checks both
on the same split with the independent checker in tests/support.) Each row is the best of `--repeats`
calls (the same number for both, so that neither side gets more chances at a quiet moment of
a shared machine; `--python-repeats` overrides it for the Python row). Each row gives wall
time and process CPU time (all threads); on a machine shared with other jobs the CPU-time
ratio is the stable one, the wall-time ratio is what a user waits.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import altr_core
from altr.bench.reference_mining import mine_negatives_reference
from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir

SETTING: dict[str, Any] = {"ps": 4, "rw": 3, "pr": 3, "min_distance": 5.0}


def timed(fn: Callable[[], Any], repeats: int) -> tuple[float, float, Any]:
    """Best wall seconds and best process CPU seconds over `repeats` calls, last result."""
    wall, cpu, result = math.inf, math.inf, None
    for _ in range(max(1, repeats)):
        del result  # free the previous output outside the timed region
        result = None
        start, start_cpu = time.perf_counter(), time.process_time()
        result = fn()
        wall = min(wall, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return wall, cpu, result


def run(data_dir: Path, split: str, repeats: int, python_repeats: int, threads: int | None,
        seed: int) -> dict:
    world = altr_core.load_world(data_dir / "connectivity")
    records = json.loads((data_dir / "R2R" / f"R2R_{split}.json").read_text())
    positives = [(r["scan"], r["path"]) for r in records]
    rust_s, rust_cpu_s, rust = timed(
        lambda: altr_core.mine_negatives(world, positives, seed=seed, threads=threads, **SETTING),
        repeats,
    )
    python_s, python_cpu_s, python = timed(
        lambda: mine_negatives_reference(world, positives, seed=seed, **SETTING), python_repeats
    )
    if [(i, k) for i, k, _ in rust] != [(i, k) for i, k, _ in python]:
        raise AssertionError("altr_core and the Python reference return different counts")
    return {
        "split": split,
        "positives": len(positives),
        "negatives": len(rust),
        "threads": threads if threads is not None else f"all ({os.cpu_count()} CPUs)",
        "rust_s": rust_s,
        "rust_cpu_s": rust_cpu_s,
        "python_s": python_s,
        "python_cpu_s": python_cpu_s,
        "speedup_wall": python_s / rust_s,
        "speedup_cpu": python_cpu_s / rust_cpu_s,
        "load_average": os.getloadavg()[0],
    }


def format_report(result: dict) -> str:
    lines = [
        f"negative mining, R2R {result['split']}: {result['positives']:,} paths -> "
        f"{result['negatives']:,} negatives (4 PS / 3 RW / 3 PR, 5 m)",
        f"{'implementation':<30} {'wall (ms)':>10} {'x':>7} {'CPU (ms)':>10} {'x':>7}",
    ]
    lines.append("-" * len(lines[1]))
    rows = (
        (f"altr_core ({result['threads']} threads)", result["rust_s"], result["rust_cpu_s"]),
        ("pure Python reference", result["python_s"], result["python_cpu_s"]),
    )
    for name, wall, cpu in rows:
        lines.append(
            f"{name:<30} {1e3 * wall:>10.1f} {wall / result['rust_s']:>6.1f}x"
            f" {1e3 * cpu:>10.1f} {cpu / result['rust_cpu_s']:>6.1f}x"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m altr.bench mining", description=__doc__)
    parser.add_argument("--data-dir", type=data_dir_argument, default="real",
                        help=f"{DATA_DIR_HELP} (default: real)")
    parser.add_argument("--split", default="train")
    parser.add_argument("--repeats", type=int, default=5, help="best of N (default 5)")
    parser.add_argument("--python-repeats", type=int, default=None,
                        help="best of N for the Python row (default: --repeats)")
    parser.add_argument("--threads", type=int, default=2,
                        help="altr_core threads (default 2, the target machine; 0: all cores)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--json", type=Path, default=None, help="also write the result here")
    args = parser.parse_args(argv)
    data_dir = resolve_data_dir(args.data_dir)
    threads = args.threads or None
    python_repeats = args.repeats if args.python_repeats is None else args.python_repeats
    result = run(data_dir, args.split, args.repeats, python_repeats, threads, args.seed)
    print(f"load average {result['load_average']:.2f} ({os.cpu_count()} CPUs)")
    print(format_report(result))
    if args.json:
        args.json.write_text(json.dumps(result, indent=2))
    return 0
