"""`python -m altr.bench NAME [options]`: run one benchmark (each prints a table)."""

from __future__ import annotations

import importlib
import sys

# name -> module with `main(argv: list[str]) -> int`; add a benchmark with one line here.
BENCHMARKS = {
    "agents": "altr.bench.agents",
    "core": "altr.bench.core",
    "mining": "altr.bench.mining",
    "train": "altr.bench.train",
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in BENCHMARKS:
        names = ", ".join(sorted(BENCHMARKS))
        print(f"usage: python -m altr.bench {{{names}}} [options]", file=sys.stderr)
        return 0 if argv and argv[0] in ("-h", "--help") else 2
    module = importlib.import_module(BENCHMARKS[argv[0]])
    return int(module.main(argv[1:]) or 0)


if __name__ == "__main__":
    sys.exit(main())
