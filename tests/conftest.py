"""Shared fixtures. Tests that need the real R2R data (../shared/data or $ALTR_DATA) skip
when it is absent, except in CI (CI=true), where its absence is a failure."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

from altr.paths import shared_data_dir


def _require_real_data() -> Path:
    found = shared_data_dir()
    if found is None:
        message = "real R2R data not found (set ALTR_DATA or place it at ../shared/data)"
        if os.environ.get("CI", "").lower() in ("1", "true", "yes"):
            pytest.fail(message + " -- required in CI")
        pytest.skip(message)
    return found


@pytest.fixture(scope="session", autouse=True)
def _caches_in_a_temporary_directory(tmp_path_factory):
    """altr's caches (generated worlds, converted feature stores) go to one temporary folder
    per session instead of ~/.cache/altr, so no test writes outside a temporary directory;
    subprocesses inherit it through the environment."""
    before = os.environ.get("ALTR_CACHE")
    os.environ["ALTR_CACHE"] = str(tmp_path_factory.mktemp("altr-cache"))
    yield
    if before is None:
        os.environ.pop("ALTR_CACHE", None)
    else:
        os.environ["ALTR_CACHE"] = before


@pytest.fixture(scope="session")
def real_data_dir() -> Path:
    """Root of the real R2R data (connectivity/, R2R/, glove/, regions/, REVERIE/, ...)."""
    return _require_real_data()


@pytest.fixture(scope="session")
def real_world(real_data_dir):
    """All 90 real navigation graphs, loaded once per session."""
    import altr_core

    return altr_core.load_world(real_data_dir / "connectivity")


@pytest.fixture(scope="session")
def smoke_data_dir(tmp_path_factory) -> Path:
    """A freshly generated smoke world (R2R layout), once per session."""
    from altr.data.generate import generate_world

    return Path(generate_world(tmp_path_factory.mktemp("smoke"), "smoke", seed=0))
