"""Naming a data directory the same way in every command (`--data-dir`):

- `DIR`: a directory in the R2R layout (it must hold `connectivity/`);
- `real`: the real R2R data, `$ALTR_DATA`, else `../shared/data` beside the checkout;
- `embedded:<smoke|default|large>`: a generated world, made once into the cache
  (`altr.data.embedded_data_dir`).

`resolve_data_dir` turns a spec into the directory; `data_dir_argument` is an argparse `type`
that checks a spec without generating anything (so a wrong form is a usage error that lists
the accepted forms, and a bad argument elsewhere on the line costs no world generation); and
`data_dir_label` goes back from a directory to the spec that names it without machine paths
(for files written beside results).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from altr.data.dataset import WORLD_SIZES, embedded_data_dir
from altr.paths import REPO_ROOT, cache_dir, shared_data_dir

EMBEDDED_PREFIX = "embedded:"
DATA_DIR_FORMS = (
    "DIR (a directory in the R2R layout, with connectivity/), "
    "'real' (the real R2R data: $ALTR_DATA, else ../shared/data beside the checkout), "
    f"'embedded:<{'|'.join(WORLD_SIZES)}>' (a generated world, cached)"
)
DATA_DIR_HELP = f"data directory: {DATA_DIR_FORMS}"


def resolve_data_dir(spec: str | Path) -> Path:
    """The directory named by `spec` (see the module docstring). ValueError for a malformed
    `embedded:` spec, FileNotFoundError when the named data is not there; both messages
    list the accepted forms."""
    return _resolve(spec, generate=True)


def _resolve(spec: str | Path, generate: bool) -> Path:
    if isinstance(spec, Path):
        return _directory(str(spec))
    if spec.startswith(EMBEDDED_PREFIX):
        size = spec[len(EMBEDDED_PREFIX):]
        if size not in WORLD_SIZES:
            raise ValueError(f"data directory {spec!r}: unknown embedded world size {size!r}; "
                             f"accepted forms: {DATA_DIR_FORMS}")
        return embedded_data_dir(size) if generate else Path(spec)
    if spec == "real":
        found = shared_data_dir()
        if found is None:
            raise FileNotFoundError("data directory 'real': no real R2R data found (set ALTR_DATA or "
                                    f"place it at ../shared/data); accepted forms: {DATA_DIR_FORMS}")
        return found
    return _directory(spec)


def _directory(spec: str) -> Path:
    if not spec:
        raise ValueError(f"data directory: empty name; accepted forms: {DATA_DIR_FORMS}")
    path = Path(spec).expanduser().resolve()
    if not (path / "connectivity").is_dir():
        raise FileNotFoundError(f"data directory {spec!r}: no connectivity/ directory in {path}; "
                                f"accepted forms: {DATA_DIR_FORMS}")
    return path


def data_dir_argument(spec: str) -> str:
    """An argparse `type` for `--data-dir`: `spec` itself once it names data that
    `resolve_data_dir` will find (a wrong form is a usage error, exit status 2); the caller
    resolves it after parsing."""
    try:
        _resolve(spec, generate=False)
    except (ValueError, OSError) as err:
        raise argparse.ArgumentTypeError(str(err)) from None
    return spec


def data_dir_label(path: str | Path) -> str:
    """A name for `path` without machine paths: `embedded:<size>` for a cached generated
    world, `real` for the real data, a path relative to the checkout when inside it, else
    the directory's own name."""
    path = Path(path).resolve()
    worlds = (cache_dir() / "worlds").resolve()
    if path.parent == worlds:
        size = path.name.split("-", 1)[0]
        if size in WORLD_SIZES:
            return f"{EMBEDDED_PREFIX}{size}"
    real = shared_data_dir()
    if real is not None and path == real.resolve():
        return "real"
    if path.is_relative_to(REPO_ROOT):
        return str(path.relative_to(REPO_ROOT))
    return path.name
