"""The command line of one table script (`python -m paper_tables.<table>`): the options of
paper_tables.common, the run cache of --cache, then the table printed and its files listed.
Apart from common.py so that the run cache, which reads common's options, is not imported
back by it."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from paper_tables.common import TableResult, parse_table_options
from paper_tables.run_cache import RunCache


def table_main(argv: Sequence[str] | None, name: str, module: str, title: str, run: Any) -> TableResult:
    """The command line of one table script: parse the options, `run(options, cache)` with
    the run cache of --cache, print the table and the files written."""
    options = parse_table_options(argv, name, module, title)
    result = run(options, RunCache(options.cache_dir, fresh=options.fresh))
    print(result.markdown())
    print("wrote " + ", ".join(str(path) for path in result.files.values()))
    return result
