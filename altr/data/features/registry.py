"""Name -> constructor registry of feature sources ("objects", "tsv", "hdf5"). A source opens
(building once if needed) a `FeatureStore` for a data directory; new sources register
themselves with `@register_feature_source(name)` instead of growing an if/else chain."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from altr.data.features.store import (
    INDEX_NAME,
    FeatureStore,
    MemmapFeatureStore,
    features_cache_root,
    file_fingerprint,
)

if TYPE_CHECKING:
    from altr.data.features.source import DataSource

# (data dir, path or None, progress, options) -> store
FeatureSource = Callable[..., FeatureStore]
FEATURE_SOURCES: dict[str, FeatureSource] = {}


def register_feature_source(name: str) -> Callable[[FeatureSource], FeatureSource]:
    def register(constructor: FeatureSource) -> FeatureSource:
        if name in FEATURE_SOURCES:
            raise ValueError(f"feature source {name!r} is already registered")
        FEATURE_SOURCES[name] = constructor
        return constructor

    return register


def open_features(
    dd: DataSource,
    source: str = "objects",
    path: Path | str | None = None,
    progress: bool = False,
    **options: Any,
) -> FeatureStore:
    """The feature store of `source` for `dd`; converted into the cache on first use."""
    try:
        constructor = FEATURE_SOURCES[source]
    except KeyError:
        raise KeyError(
            f"unknown feature source {source!r}; known: {sorted(FEATURE_SOURCES)}"
        ) from None
    return constructor(dd, None if path is None else Path(path), progress=progress, **options)


def _converted(
    kind: str, path: Path | None, progress: bool, convert: Callable[..., MemmapFeatureStore]
) -> MemmapFeatureStore:
    if path is None:
        raise ValueError(f"feature source {kind!r} needs the path of the {kind.upper()} file")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: {kind.upper()} feature file not found")
    final = features_cache_root() / f"{kind}-{path.stem}-{file_fingerprint(path)}"
    if (final / INDEX_NAME).is_file():
        return MemmapFeatureStore(final)
    return convert(path, final, progress=progress)


@register_feature_source("objects")
def _objects(
    dd: DataSource, path: Path | None, progress: bool = False, **options: Any
) -> FeatureStore:
    from altr.data.features.objects import open_object_features

    if path is not None:
        raise ValueError("the 'objects' source is built from the data directory; it takes no path")
    return open_object_features(dd, progress=progress, **options)


@register_feature_source("tsv")
def _tsv(dd: DataSource, path: Path | None, progress: bool = False) -> FeatureStore:
    from altr.data.features.tsv import convert_tsv

    return _converted("tsv", path, progress, convert_tsv)


@register_feature_source("hdf5")
def _hdf5(dd: DataSource, path: Path | None, progress: bool = False) -> FeatureStore:
    from altr.data.features.hdf5 import convert_hdf5

    return _converted("hdf5", path, progress, convert_hdf5)


@register_feature_source("grounded")
def _grounded(dd: DataSource, path: Path | None, progress: bool = False, **options: Any) -> FeatureStore:
    from altr.data.features.grounded import open_grounded_features

    if path is not None:
        raise ValueError("the 'grounded' source is built from the data directory; it takes no path")
    return open_grounded_features(dd, progress=progress, **options)


@register_feature_source("sight")
def _sight(dd: DataSource, path: Path | None, progress: bool = False, **options: Any) -> FeatureStore:
    from altr.data.features.sight import open_sight_features

    if path is not None:
        raise ValueError("the 'sight' source is built from the data directory; it takes no path")
    return open_sight_features(dd, progress=progress, **options)
