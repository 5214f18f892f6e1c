"""Shared fixtures. Tests that need the real R2R data (../shared/data or $ALTR_DATA) skip
when it is absent, except in CI (CI=true), where its absence is a failure (support.shared,
the rule for everything tests read from beside the checkout)."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
from support.shared import require_shared

from altr.paths import shared_data_dir


def _require_real_data() -> Path:
    return require_shared(shared_data_dir(), "real R2R data not found (set ALTR_DATA or place it at ../shared/data)")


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


def _shared_dir(tmp_path_factory) -> Path:
    """A folder every worker of this pytest run shares: the run's base temporary folder under
    pytest-xdist (each worker's own is inside it), the session's own without it."""
    base = tmp_path_factory.getbasetemp()
    return base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base


@pytest.fixture(scope="session")
def smoke_data_dir(tmp_path_factory) -> Path:
    """A freshly generated smoke world (R2R layout), once per pytest run: the workers share
    it, so that runs trained on it are the same runs for the run cache (which keys on the
    data folder). Tests read it and never write into it."""
    from altr.data.generate import generate_world
    from paper_tables.run_cache import _locked

    root = _shared_dir(tmp_path_factory) / "smoke-world"
    with _locked(root.with_name("smoke-world.lock")):
        made = root / "generated-world.txt"  # written last: a world left half-written is made again
        if not made.is_file():
            shutil.rmtree(root, ignore_errors=True)
            root.mkdir(parents=True)
            made.write_text(str(generate_world(root, "smoke", seed=0)))
        return Path(made.read_text())


@pytest.fixture(scope="session")
def smoke_run_cache(tmp_path_factory) -> Path:
    """One run cache for the whole pytest run (paper_tables.run_cache; its locks let workers
    share it): a test that runs table scripts at the smoke scale on `smoke_data_dir` reuses
    the runs another test has already trained, instead of training them again."""
    return _shared_dir(tmp_path_factory) / "smoke-run-cache"


# `make test` runs the suite on parallel workers (pytest-xdist, one test file per worker at a
# time). The files that take longest go first, so that no worker starts one of them near the
# end while the others sit idle; the rest keep their order.
LONGEST_FILES_FIRST = ("test_reproduce_smoke.py", "test_agent_tables.py", "test_agents.py", "test_tables_smoke.py",
                       "test_generate.py", "test_agents_ddp.py", "test_pretrain_ddp.py", "test_pretrain.py")


def pytest_collection_modifyitems(items):
    rank = {name: i for i, name in enumerate(LONGEST_FILES_FIRST)}
    items.sort(key=lambda item: rank.get(item.path.name, len(rank)))
