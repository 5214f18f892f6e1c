"""HDF5 feature files of HAMT / DUET: one dataset per viewpoint, key "{scan}_{viewpoint}",
shape (36, D). Converted once into the memory-mapped cache of `store.py` (shapes and finite
values checked for every dataset), because an open h5py handle does not survive the fork of a
data-loader worker and per-dataset reads are slow."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from altr.data.features.store import CacheWriter, MemmapFeatureStore
from altr.data.orientation import N_VIEWS


def split_key(key: str, where: str) -> tuple[str, str]:
    scan, sep, viewpoint = key.partition("_")
    if not sep or not scan or not viewpoint:
        raise ValueError(f"{where}: dataset key {key!r} is not of the form '<scan>_<viewpoint>'")
    return scan, viewpoint


def write_hdf5(path: Path, rows: dict[tuple[str, str], np.ndarray]) -> None:
    """Write features in the HAMT / DUET layout."""
    import h5py

    with h5py.File(path, "w") as handle:
        for (scan, viewpoint), features in rows.items():
            handle.create_dataset(
                f"{scan}_{viewpoint}", data=np.asarray(features, dtype=np.float32)
            )


def convert_hdf5(path: Path, final: Path, progress: bool = False) -> MemmapFeatureStore:
    import h5py
    from tqdm import tqdm

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: HDF5 feature file not found")
    try:
        handle = h5py.File(path, "r")
    except OSError as err:
        raise ValueError(f"{path}: not a readable HDF5 file ({err})") from None
    with handle, CacheWriter(final, source="hdf5") as writer:
        names = sorted(handle.keys())
        if not names:
            raise ValueError(f"{path}: no datasets")
        dim = None
        for name in names:
            where = f"{path}: dataset {name!r}"
            split_key(name, where)
            dataset = handle[name]
            if not isinstance(dataset, h5py.Dataset):
                raise ValueError(f"{where}: is a group, expected a ({N_VIEWS}, D) dataset")
            shape = dataset.shape
            if len(shape) != 2 or shape[0] != N_VIEWS or (dim is not None and shape[1] != dim):
                expected = f"({N_VIEWS}, {dim})" if dim is not None else f"({N_VIEWS}, D)"
                raise ValueError(f"{where}: wrong feature shape {shape}, expected {expected}")
            if dataset.dtype.kind not in "iuf":  # strings, bools, compound: not features
                raise ValueError(
                    f"{where}: holds {dataset.dtype} values, expected float ({N_VIEWS}, D) features"
                )
            dim = shape[1]
        assert dim is not None
        array = writer.allocate(len(names), dim)
        keys = []
        for i, name in enumerate(
            tqdm(names, unit="viewpoint", desc=f"converting {path.name}", disable=not progress)
        ):
            try:
                features = np.asarray(handle[name][()], dtype=np.float32)
            except (TypeError, ValueError, OSError) as err:
                raise ValueError(f"{path}: dataset {name!r}: unreadable as float32 ({err})") from None
            if not np.isfinite(features).all():
                view = int(np.flatnonzero(~np.isfinite(features).all(axis=1))[0])
                raise ValueError(
                    f"{path}: dataset {name!r}: non-finite feature value (NaN or inf) in view {view}"
                )
            array[i] = features
            keys.append(split_key(name, path.name))
        meta = {"input": str(path.resolve()), "rows": len(keys), "dim": dim}
        return writer.commit(keys, meta)
