"""The git revision of the checkout and the CPU it runs on, with the standard library only:
`paper_tables.timed_job` records them for a whole job (`make run`) before the virtual
environment that the job installs exists. `altr.training.provenance` builds on these."""

from __future__ import annotations

import functools
import platform
import subprocess
from pathlib import Path
from typing import Any

from altr.paths import REPO_ROOT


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


def cpu_model() -> str:
    """The CPU model named by /proc/cpuinfo (Linux), else platform.processor(), else "unknown"."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"
