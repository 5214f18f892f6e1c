"""Where a result came from: the git revision of the checkout (with a dirty flag, from
`altr.origin`) and the environment a run used (versions, device, threads). Every checkpoint,
run directory and results table records these, through the functions here and nowhere else."""

from __future__ import annotations

import importlib.metadata
import json
import os
import platform
import time
from pathlib import Path
from typing import Any

from altr.origin import cpu_model, git_revision, revision_label

# git_revision and revision_label are altr.origin's, kept importable from here for the loop.
__all__ = ["ENVIRONMENT_NAME", "MACHINE_FIELDS", "device_name", "environment", "git_revision", "machine_record",
           "revision_label", "write_environment"]

ENVIRONMENT_NAME = "environment.json"


def device_name(device: str) -> str:
    """`device`, with the GPU's model name for CUDA devices."""
    import torch

    if device.startswith("cuda") and torch.cuda.is_available():
        return f"{device} ({torch.cuda.get_device_name(device)})"
    return device


def environment(device: str) -> dict[str, Any]:
    """Versions, device, torch threads and git revision of this process. No machine paths:
    the file is meant to be committed beside results."""
    import numpy
    import torch

    try:
        altr_version = importlib.metadata.version("altr")
    except importlib.metadata.PackageNotFoundError:
        altr_version = "not installed"
    return {
        "python": platform.python_version(),
        "platform": platform.platform(),
        # Bit-exact results are promised on one machine; another CPU model may pick other
        # floating-point kernels, so the model is recorded beside every result.
        "cpu": cpu_model(),
        "cpu_count": os.cpu_count(),
        "torch": torch.__version__,
        "numpy": numpy.__version__,
        "altr": altr_version,
        "torch_threads": torch.get_num_threads(),
        "device": device_name(device),
        "git": git_revision(),
        "written_at": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
    }


def write_environment(path: Path, device: str, **extra: Any) -> dict[str, Any]:
    """Write `environment(device)` plus `extra` as JSON to `path`; return what was written."""
    env = {**environment(device), **extra}
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(env, indent=2, sort_keys=True, default=str) + "\n")
    return env


MACHINE_FIELDS = ("cpu", "cpu_count", "device", "torch_threads")


def machine_record(run_dir: str | Path) -> dict[str, Any]:
    """{"machine": the CPU, cores, device and thread count a run's environment.json names},
    for a release to say where its wall time was measured; {} for a run without one."""
    path = Path(run_dir) / ENVIRONMENT_NAME
    if not path.is_file():
        return {}
    environment = json.loads(path.read_text())
    return {"machine": {k: environment[k] for k in MACHINE_FIELDS if k in environment}}
