"""Files the repository commits but a script writes (indexes, tables): write them, or check
that the committed copy is what the script makes now."""

from __future__ import annotations

import sys
from pathlib import Path


def write_or_check(target: Path, text: str, command: str, *, check: bool) -> int:
    """Write `text` to `target` (0), or with `check` compare: 1 and a message naming `command`
    when the committed file differs."""
    if check:
        if not target.is_file() or target.read_text() != text:
            print(f"{target}: not current; run `{command}`", file=sys.stderr)
            return 1
        return 0
    target.write_text(text)
    print(f"wrote {target}")
    return 0


def with_marked(doc: str, marker: str, text: str, path: Path) -> str:
    """`doc` (the text of `path`) with `text` between its `<!-- MARKER -->` and
    `<!-- end MARKER -->` lines; ValueError naming `path` when either is missing."""
    start, end = f"<!-- {marker} -->", f"<!-- end {marker} -->"
    if start not in doc or end not in doc:
        raise ValueError(f"{path}: no {start} ... {end} markers")
    return doc[: doc.index(start) + len(start)] + "\n" + text + "\n" + doc[doc.index(end):]
