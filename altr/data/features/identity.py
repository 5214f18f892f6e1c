"""Which feature build a run read, and whether two runs read the same one.

A run records its features' identity (release.json's "features"): the source, the sha256 of
the cache's keys and bytes (`digest`), and a `fingerprint` that survives floating-point noise:
the keys' digest and four (D,) sums over every row (of x, x^2, |x|, and x weighted by a
pseudo-random sign per viewpoint and a weight per view, so that swapped viewpoints change
it). Equal digests are the same build. Unequal digests whose sums agree to
`FINGERPRINT_RTOL` of sum |x| are the same features up to rounding, such as the last bits that
a BLAS kernel or a thread count left in a build made before the word grid of
`altr.data.features.grounded`.

Measured on the real 'sight' features (10,567 viewpoints x 36 views x 260; largest sum |x|
1.2e6), as deviation over that scale: builds under 4 OpenBLAS kernels x 1-2 threads without
the grid 1e-13; with the grid against without 3.6e-9; one value moved by 0.1 1e-7; two
viewpoints' rows swapped 2.2e-4; the object words looked up in the train+val vocabulary 0.29.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping, Sequence
from typing import Any

import numpy as np

from altr.data.orientation import N_VIEWS

FINGERPRINT_FORMAT = "altr-feature-fingerprint/1"
# 30x the word grid's effect, a million times below a changed vocabulary (module docstring).
FINGERPRINT_RTOL = 1e-7
_SUMS = ("sum", "sum_of_squares", "signed_sum", "sum_of_abs")


def key_sign(scan: str, viewpoint: str) -> float:
    """+1 or -1, fixed by the key's sha256: the signed sum's weight of a viewpoint's rows."""
    return 1.0 if hashlib.sha256(f"{scan}/{viewpoint}".encode()).digest()[0] & 1 else -1.0


# Distinct weights per view, so a row moved to another view of its panorama changes the sum.
VIEW_WEIGHTS = 1.0 + np.arange(N_VIEWS, dtype=np.float64) / N_VIEWS


def fingerprint(keyed_rows: Iterable[tuple[Sequence[tuple[str, str]], np.ndarray]], dim: int) -> dict[str, Any]:
    """The fingerprint of (key, (n, 36, dim) rows) chunks, keys in the store's row order."""
    keys: list[str] = []
    sums = {name: np.zeros(dim, dtype=np.float64) for name in _SUMS}
    for chunk_keys, rows in keyed_rows:
        x = np.asarray(rows, dtype=np.float64)
        signs = np.array([key_sign(s, v) for s, v in chunk_keys])
        keys.extend(f"{s}/{v}" for s, v in chunk_keys)
        sums["sum"] += x.sum(axis=(0, 1))
        sums["sum_of_squares"] += (x * x).sum(axis=(0, 1))
        sums["signed_sum"] += (x * signs[:, None, None] * VIEW_WEIGHTS[None, :, None]).sum(axis=(0, 1))
        sums["sum_of_abs"] += np.abs(x).sum(axis=(0, 1))
    keys_digest = hashlib.sha256(json.dumps(sorted(keys)).encode()).hexdigest()
    return {"format": FINGERPRINT_FORMAT, "keys": keys_digest, "rows": len(keys),
            **{name: [float(f"{v:.12g}") for v in values] for name, values in sums.items()}}


def fingerprint_difference(a: Mapping[str, Any], b: Mapping[str, Any]) -> str | None:
    """None when two fingerprints are the same features up to rounding, else what differs."""
    if a.get("format") != FINGERPRINT_FORMAT or b.get("format") != FINGERPRINT_FORMAT:
        return f"fingerprint formats {a.get('format')!r} and {b.get('format')!r}"
    if a["keys"] != b["keys"]:
        return f"different viewpoints ({a['rows']} and {b['rows']} rows, keys digest {a['keys'][:12]} vs {b['keys'][:12]})"
    widths = {np.asarray(a[name]).size for name in _SUMS} | {np.asarray(b[name]).size for name in _SUMS}
    if len(widths) > 1:
        return f"feature widths {sorted(widths)}"
    # Rounding moves a sum by at most a few ulps of sum |x| (of sum x^2 for the squares), so
    # that is the scale, not the sum itself, whose cancellations would magnify the noise.
    linear_scale = max(float(np.max(a["sum_of_abs"])), float(np.max(b["sum_of_abs"])), 1e-30)
    square_scale = max(float(np.max(a["sum_of_squares"])), float(np.max(b["sum_of_squares"])), 1e-30)
    for name in _SUMS:
        scale = square_scale if name == "sum_of_squares" else linear_scale
        deviation = float(np.abs(np.asarray(a[name]) - np.asarray(b[name])).max()) / scale
        if deviation > FINGERPRINT_RTOL:
            return f"{name} differs by {deviation:.1e} of its scale (rounding stays below {FINGERPRINT_RTOL:.0e})"
    return None


def build_difference(a: Mapping[str, Any] | None, b: Mapping[str, Any] | None) -> str | None:
    """None when two recorded feature identities (release.json's "features") are the same
    features, else why not. An unrecorded identity differs from everything."""
    if not a or not b:
        return "a run without a recorded feature build"
    if a.get("source") != b.get("source"):
        return f"sources {a.get('source')!r} and {b.get('source')!r}"
    if a.get("digest") == b.get("digest"):
        return None
    if not a.get("fingerprint") or not b.get("fingerprint"):
        return (f"digests {str(a.get('digest'))[:12]} and {str(b.get('digest'))[:12]}, and no fingerprint to "
                "tell rounding from a change")
    reason = fingerprint_difference(a["fingerprint"], b["fingerprint"])
    return None if reason is None else f"digests {a['digest'][:12]} and {b['digest'][:12]}: {reason}"
