"""Visual features behind one interface: `store.get(scan, viewpoint)` -> float32 (36, D) in
the view order of `altr.data.orientation`, memory-mapped from a converted cache under
`altr.paths.cache_dir()/features/`. Sources: "objects" (REVERIE annotations + room labels),
"tsv" (ResNet-152 TSV), "hdf5" (HAMT / DUET). `FeatureTable` holds the views of a set of scans for batching."""

from altr.data.features.objects import ObjectFeatureConfig
from altr.data.features.registry import FEATURE_SOURCES, open_features, register_feature_source
from altr.data.features.store import FeatureStore, MemmapFeatureStore
from altr.data.features.table import FeatureTable

__all__ = [
    "FEATURE_SOURCES",
    "FeatureStore",
    "FeatureTable",
    "MemmapFeatureStore",
    "ObjectFeatureConfig",
    "open_features",
    "register_feature_source",
]
