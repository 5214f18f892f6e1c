"""One feature build on every machine, and the identity runs record of it."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from altr.data.features.grounded import WordSpace
from altr.data.features.identity import build_difference, fingerprint, fingerprint_difference
from altr.data.vocab import SPECIALS, Vocab

REPO = Path(__file__).resolve().parent.parent


def _fingerprint(keys, array):
    return fingerprint(iter([(keys[:3], array[:3]), (keys[3:], array[3:])]), array.shape[2])


@pytest.fixture
def rows():
    keys = [("scan", f"vp{i}") for i in range(7)]
    return keys, np.random.default_rng(0).normal(size=(7, 36, 5)).astype(np.float32)


def test_rounding_noise_is_the_same_features_and_a_change_is_not(rows):
    keys, array = rows
    reference = _fingerprint(keys, array)
    noisy = array.astype(np.float64) * (1 + 1e-12)
    assert fingerprint_difference(reference, _fingerprint(keys, noisy)) is None
    swapped = array[[1, 0, 2, 3, 4, 5, 6]]
    assert "signed_sum differs" in fingerprint_difference(reference, _fingerprint(keys, swapped))
    moved = array.copy()
    moved[4, 10, 2] += 0.5
    assert "differs" in fingerprint_difference(reference, _fingerprint(keys, moved))
    other_keys = [*keys[:-1], ("scan", "elsewhere")]
    assert "different viewpoints" in fingerprint_difference(reference, _fingerprint(other_keys, array))


def test_a_build_is_the_same_by_digest_or_by_fingerprint(rows):
    keys, array = rows
    identity = {"source": "sight", "digest": "a" * 64, "fingerprint": _fingerprint(keys, array)}
    assert build_difference(identity, dict(identity)) is None
    assert build_difference(identity, {**identity, "digest": "b" * 64}) is None
    assert "sources" in build_difference(identity, {**identity, "source": "objects"})
    assert "no fingerprint" in build_difference(identity, {"source": "sight", "digest": "b" * 64})
    assert "without a recorded" in build_difference(identity, None)


def test_the_word_space_does_not_keep_the_last_bits_of_its_projection():
    # LAPACK's SVD differs in its last bits between BLAS kernels and thread counts; the word
    # grid must absorb that, or builds differ between machines.
    vectors = np.random.default_rng(1).normal(size=(len(SPECIALS) + 40, 12))
    vocab = Vocab([*SPECIALS, *(f"w{i}" for i in range(40))])
    reference = WordSpace(vocab, vectors, components=4).vectors
    jittered = WordSpace(vocab, vectors * (1 + 1e-14), components=4).vectors
    assert np.array_equal(reference, jittered)


BUILD = """
from altr.data import DataDir
from altr.data.features.sight import open_sight_features
print(open_sight_features(DataDir({root!r})).content_digest())
"""


def test_real_sight_features_are_one_build_whatever_the_blas_kernel_or_threads(real_data_dir, tmp_path):
    # Before the word grid these two gave different digests (as did Haswell at 1 and 2 threads).
    cpuinfo = Path("/proc/cpuinfo")
    second = "Haswell" if cpuinfo.is_file() and "avx2" in cpuinfo.read_text() else "Nehalem"
    digests = set()
    for core_type, threads in [("Sandybridge", "1"), (second, "2")]:
        env = {**os.environ, "ALTR_CACHE": str(tmp_path / f"{core_type}-{threads}"), "OPENBLAS_CORETYPE": core_type,
               "OPENBLAS_NUM_THREADS": threads, "OMP_NUM_THREADS": threads}
        done = subprocess.run([sys.executable, "-c", BUILD.format(root=str(real_data_dir))], env=env, cwd=REPO,
                              capture_output=True, text=True, check=True)
        digests.add(done.stdout.strip().splitlines()[-1])
    assert len(digests) == 1, digests


def test_a_cache_keeps_its_fingerprint_and_recomputes_one_of_another_format(rows, tmp_path):
    import json

    from altr.data.features.store import FINGERPRINT_NAME, CacheWriter

    keys, array = rows
    with CacheWriter(tmp_path / "cache", source="test") as writer:
        writer.allocate(len(keys), array.shape[2])[:] = array
        store = writer.commit(keys, {})
    first = store.identity()["fingerprint"]
    assert fingerprint_difference(first, _fingerprint(keys, array)) is None
    kept = tmp_path / "cache" / FINGERPRINT_NAME
    assert json.loads(kept.read_text()) == first
    kept.write_text(json.dumps({**first, "format": "older", "sum": [0.0]}))
    assert store.fingerprint() == first
