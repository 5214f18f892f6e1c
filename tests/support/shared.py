"""What a test needs from beside the checkout (the real R2R data, the paper's LaTeX source):
absent, the test skips, except in CI (CI=true), where the absence is a failure, so that CI
cannot pass by skipping the checks it exists to run."""

from __future__ import annotations

import os
from pathlib import Path

import pytest


def in_ci() -> bool:
    return os.environ.get("CI", "").lower() in ("1", "true", "yes")


def require_shared(found: Path | None, missing: str) -> Path:
    """`found` if it exists; else skip (fail in CI) with the message `missing`."""
    if found is None or not found.exists():
        if in_ci():
            pytest.fail(f"{missing} -- required in CI")
        pytest.skip(missing)
    return found
