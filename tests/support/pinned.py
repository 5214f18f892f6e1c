"""Pinned training: the smoke runs the test modules already train (their module fixtures) must
train as they did when pinned_runs/<kind>.json was recorded: the same training curve (every
logged scalar except the wall-clock ones, at every logged step) and the same final weights (the
L2 norm of each top-level module), each within the tolerance stated below. A refactor of the
configs, the launcher or the training loop must leave them unchanged; a change that means to
alter training records them again, and says so in its commit:

    ALTR_UPDATE_PINNED=1 python -m pytest -p no:xdist -k pinned tests/test_agents.py \\
        tests/test_pretrain.py tests/test_speaker.py

Why tolerances and not the bitwise digest of the weights: the bits depend on the CPU's kernels.
On one machine the AVX-512, AVX2 and portable ATen kernels (ATEN_CPU_CAPABILITY=avx2/default)
and 2 torch threads instead of 1 gave four different digests of each of the four runs, so a
digest pinned on one CPU fails on a newcomer's. The tolerances sit between that noise and the
smallest change to training we tried (learning rate x 1.01; also seed 1, grad_clip 4 for 5):

- The training curve: the runs agree to 5e-8 (relative) at every step, except that pre-training,
  the longest run, is chaotic: its gap grows about tenfold every 50 steps (6e-7 at step 100,
  2e-4 at 200, 1e-2 at 290). The tolerance therefore doubles every 30 steps, from 1e-5
  (agents, speaker) or 1e-4 (pre-training) at step 0: at least ten times the gap measured at
  every step. The changes tried moved the curve by 5e-4 (agents), 4e-4 (speaker) and 1.2e-3
  (pre-training) or more, most of it already at the first logged step.
- The final weights: Adam scales each gradient by its own running size, so a parameter whose
  true gradient is (nearly) zero takes full steps on rounding noise. The NVS target score
  (pre-training; the softmax over the views ignores its bias) moved by 1.2e-2 of its norm, the
  agents' visual query by 1.1e-4, every other module by under 4e-3 (pre-training) and 1e-6.
  The norms guard what the curve cannot see (the weights saved are the weights trained); the
  curve is the fine check.
"""

from __future__ import annotations

import json
import math
import os
from collections import defaultdict
from dataclasses import dataclass
from pathlib import Path

import torch

RECORDS = Path(__file__).with_name("pinned_runs")  # <kind>.json, written by ALTR_UPDATE_PINNED=1
WALL_CLOCK = ("_per_s", "_s", "_share")  # suffixes of logged timings (pairs_per_s, model_s, env_share)
SIGNIFICANT_DIGITS = 7  # float32 resolution: the rounding adds under 1e-7, below every tolerance


@dataclass(frozen=True)
class Tolerance:
    curve_at_start: float  # relative, of every logged scalar at step 0
    curve_doubling_steps: float  # the curve's tolerance doubles every this many steps
    module_norms: float  # relative, of each module's final weight norm

    def curve_at(self, step: float) -> float:
        return self.curve_at_start * 2.0 ** (step / self.curve_doubling_steps)


_SHORT_RUN = Tolerance(curve_at_start=1e-5, curve_doubling_steps=30, module_norms=2e-3)
TOLERANCES = {
    "pretrain": Tolerance(curve_at_start=1e-4, curve_doubling_steps=30, module_norms=0.1),  # tests/test_pretrain.py smoke_run
    "rcm": _SHORT_RUN,  # tests/test_agents.py rcm_run
    "sf": _SHORT_RUN,  # tests/test_agents.py sf_run
    "speaker": _SHORT_RUN,  # tests/test_speaker.py tiny_run
}


def _rounded(value: float) -> float | None:
    """None for NaN (a scalar with nothing to average at that step, such as RCM's success
    before its first policy-gradient batch), which JSON cannot hold."""
    return None if math.isnan(value) else float(f"{value:.{SIGNIFICANT_DIGITS}g}")


def training_summary(run_dir: Path) -> dict:
    """What is pinned of a finished run: its logged curve and its modules' weight norms."""
    state = torch.load(Path(run_dir) / "checkpoint.pt", map_location="cpu", weights_only=False)
    curve = [{name: _rounded(value) for name, value in entry.items() if not name.endswith(WALL_CLOCK)}
             for entry in state["history"]]
    squares: dict[str, float] = defaultdict(float)
    for name, tensor in state["model"].items():
        if tensor.is_floating_point():
            squares[name.split(".")[0]] += float(tensor.double().square().sum())
    return {"curve": curve, "module_norms": {name: _rounded(math.sqrt(s)) for name, s in squares.items()}}


def _close(got: float | None, pinned: float | None, rtol: float) -> bool:
    if got is None or pinned is None:
        return got is pinned
    return math.isclose(got, pinned, rel_tol=rtol, abs_tol=1e-12)  # zeros (pg_fraction) stay zeros


def assert_pinned(kind: str, run_dir: Path) -> None:
    got, record = training_summary(run_dir), RECORDS / f"{kind}.json"
    if os.environ.get("ALTR_UPDATE_PINNED"):
        record.parent.mkdir(exist_ok=True)
        record.write_text(json.dumps(got, indent=1) + "\n")
        print(f"pinned {kind}: recorded {record}")
        return
    pinned, tolerance = json.loads(record.read_text()), TOLERANCES[kind]
    steps = [entry["step"] for entry in got["curve"]]
    assert steps == [entry["step"] for entry in pinned["curve"]], f"{kind}: logged at other steps ({steps})"
    for now, then in zip(got["curve"], pinned["curve"], strict=True):
        assert set(now) == set(then), f"{kind}: other logged scalars ({sorted(set(now) ^ set(then))})"
        rtol = tolerance.curve_at(then["step"])
        moved = {name: (now[name], then[name]) for name in then if not _close(now[name], then[name], rtol)}
        assert not moved, f"{kind}: the training curve moved at step {then['step']} (now, pinned): {moved}"
    assert set(got["module_norms"]) == set(pinned["module_norms"]), f"{kind}: other modules"
    moved = {name: (got["module_norms"][name], norm) for name, norm in pinned["module_norms"].items()
             if not _close(got["module_norms"][name], norm, tolerance.module_norms)}
    assert not moved, f"{kind}: the final weights moved (module norm now, pinned): {moved}"
