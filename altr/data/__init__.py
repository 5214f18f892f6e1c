"""R2R data formats: splits, vocabulary, word vectors, visual features, the embedded world.

See `altr.data.dataset.DataDir` for the directory layout, `altr.data.locate` for the names
every command's `--data-dir` accepts (DIR, `real`, `embedded:<size>`), and
`python -m altr.data --help` for the command line (generate / check / features).
"""

from altr.data.dataset import DataDir, embedded_data_dir
from altr.data.features.table import FeatureTable
from altr.data.locate import DATA_DIR_HELP, data_dir_argument, data_dir_label, resolve_data_dir
from altr.data.orientation import view_orientations
from altr.data.records import Instruction, PathRecord, RecordError
from altr.data.vocab import Vocab, tokenize

__all__ = [
    "DATA_DIR_HELP",
    "DataDir",
    "FeatureTable",
    "Instruction",
    "PathRecord",
    "RecordError",
    "Vocab",
    "data_dir_argument",
    "data_dir_label",
    "embedded_data_dir",
    "resolve_data_dir",
    "tokenize",
    "view_orientations",
]
