"""The embedded world: a deterministic generator of synthetic houses, paths and instructions
written in exactly the layout of the real R2R data directory (connectivity/, R2R/, regions/,
REVERIE/BBox/, glove/), plus an augmented instruction set of known quality (R2R/R2R_aug.json).

    from altr.data.generate import generate_world
    root = generate_world("/tmp/world", size="smoke", seed=0)

Imports only numpy, the standard library and altr_core, so it works before the rest of
altr.data does.
"""

import hashlib
from pathlib import Path

from altr.data.generate.sizes import SIZES, WorldSize, get_size
from altr.data.generate.world import build_houses, generate_world


def generator_fingerprint() -> str:
    """A short hash of this package's source: a cached world is reused only while the code
    that generated it is unchanged."""
    digest = hashlib.sha256()
    for source in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(source.name.encode())
        digest.update(source.read_bytes())
    return digest.hexdigest()[:12]


__all__ = ["SIZES", "WorldSize", "build_houses", "generate_world", "generator_fingerprint", "get_size"]
