"""Where a result came from: the git revision of the checkout (with a dirty flag) and the
environment a run used (versions, device, threads). Every checkpoint, run directory and
results table records these, through the functions here and nowhere else."""

from __future__ import annotations

import functools
import importlib.metadata
import json
import os
import platform
import subprocess
import time
from pathlib import Path
from typing import Any

from altr.paths import REPO_ROOT

ENVIRONMENT_NAME = "environment.json"


def _git(*args: str) -> str:
    return subprocess.run(["git", "-C", str(REPO_ROOT), *args], capture_output=True, text=True,
                          check=True, timeout=10).stdout.strip()


@functools.lru_cache(maxsize=1)
def _cached_revision() -> tuple[str, bool | None]:
    try:
        head = _git("rev-parse", "HEAD")
        dirty = _git("status", "--porcelain", "--untracked-files=no")
    except (OSError, subprocess.SubprocessError):
        return "unknown", None
    return (head or "unknown"), bool(dirty)


def git_revision(*, refresh: bool = False) -> dict[str, Any]:
    """{"revision": HEAD of the checkout altr runs from (or "unknown"), "dirty": whether
    tracked files have uncommitted changes (None when git is unavailable)}. Read once per
    process (a run does not change its own code); `refresh=True` reads git again."""
    if refresh:
        _cached_revision.cache_clear()
    revision, dirty = _cached_revision()
    return {"revision": revision, "dirty": dirty}


def revision_label(git: dict[str, Any] | None = None) -> str:
    """The revision as one string: "<sha>", or "<sha>+dirty" for a tree with local changes."""
    git = git_revision() if git is None else git
    return f"{git['revision']}+dirty" if git.get("dirty") else str(git["revision"])


def device_name(device: str) -> str:
    """`device`, with the GPU's model name for CUDA devices."""
    import torch

    if device.startswith("cuda") and torch.cuda.is_available():
        return f"{device} ({torch.cuda.get_device_name(device)})"
    return device


def cpu_model() -> str:
    """The CPU model named by /proc/cpuinfo (Linux), else platform.processor(), else "unknown"."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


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
