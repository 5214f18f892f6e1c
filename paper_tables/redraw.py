"""Draw a results folder's figures again from the files it commits, with today's plotting code
and without training anything:

    python -m paper_tables.redraw docs/results/real-quick-all [--data-dir real] [--check]

- figure3/figure3.png from figure3_alignment_{all,ps}.csv (each matrix with its tokens and
  path viewpoints, as figure3_alignment wrote them);
- figure4/figure4.png from figure4_examples.json (the panels' episodes and paths) and
  figure4.csv (the outcome counts of the title), over the world of the folder's data
  directory (its environment.json's, else --data-dir).

`--check` draws into a temporary folder and compares the pixels with the committed PNG
(exit 1 when a figure differs), so a plotting change that leaves a committed figure stale is
seen. The learning-curve PNGs (curves/<run>.png) are drawn from each run's scalars.csv, which
lives in the run cache and is not committed: they are not redrawn here.
"""

from __future__ import annotations

import argparse
import csv
import functools
import json
import sys
import tempfile
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from paper_tables import figure3_alignment, figure4_trajectories

# Mean absolute difference of two drawings' pixels (RGBA in [0, 1]) below which they are the
# same figure. With the pinned matplotlib (requirements.txt, its own bundled FreeType) today's
# code redraws a figure to the same pixels (0); measured on real-quick's Figure 3, one letter
# changed in a panel title moves 8e-4, one panel's matrix raised by 1% of its largest value 7e-5.
SAME_PIXELS = 1e-5


def figure3_panels(folder: Path) -> list[tuple[str, np.ndarray, list[str], list[str]]]:
    """(title, A, tokens, viewpoints) per model, read from figure3_alignment_<model>.csv."""
    panels = []
    for model, _ in figure3_alignment.MODELS:
        path = folder / f"{figure3_alignment.NAME}_alignment_{model}.csv"
        if not path.is_file():
            raise FileNotFoundError(f"{path}: no alignment matrix to draw figure 3 from")
        with path.open() as handle:
            rows = list(csv.reader(handle))
        header, body = rows[0], rows[1:]
        if header[0] != "token" or not all(c.startswith("step") and ":" in c for c in header[1:]):
            raise ValueError(f"{path}: expected the columns token, step<i>:<viewpoint>..., got {header[:3]}...")
        viewpoints = [c.split(":", 1)[1] for c in header[1:]]
        matrix = np.array([[float(v) for v in row[1:]] for row in body])
        panels.append((figure3_alignment.PANEL_TITLES[model], matrix, [row[0] for row in body], viewpoints))
    return panels


def redraw_figure3(folder: Path, out: Path) -> Path:
    return figure3_alignment.plot_alignment(figure3_panels(folder), out / f"{figure3_alignment.NAME}.png")


@functools.cache
def world_of(data_dir: str) -> Any:
    """The graphs of `data_dir`, read once however many folders are drawn on them."""
    from altr.data import DataDir
    from altr.data.locate import resolve_data_dir

    return DataDir(resolve_data_dir(data_dir)).world


def redraw_figure4(folder: Path, out: Path, data_dir: str) -> Path:
    name = figure4_trajectories.NAME
    examples_path, counts_path = folder / f"{name}_examples.json", folder / f"{name}.csv"
    for path in (examples_path, counts_path):
        if not path.is_file():
            raise FileNotFoundError(f"{path}: figure 4 is drawn from it")
    examples = json.loads(examples_path.read_text())
    with counts_path.open() as handle:
        counts = {row["outcome"]: int(row["episodes"]) for row in csv.DictReader(handle)}
    if unknown := sorted(set(figure4_trajectories.OUTCOMES) ^ set(counts)):
        raise ValueError(f"{counts_path}: outcomes {unknown} do not match {figure4_trajectories.OUTCOMES}")
    return figure4_trajectories.plot(world_of(data_dir), examples, out / f"{name}.png", counts)


def folder_data_dir(figure_folder: Path, default: str) -> str:
    """The data directory the figure was made on: its environment.json's, else `default`."""
    environment = figure_folder / "environment.json"
    if environment.is_file():
        return str(json.loads(environment.read_text()).get("data_dir") or default)
    return default


def pixel_difference(a: Path, b: Path) -> float:
    """Mean absolute difference of two PNGs' pixels; infinity when their sizes differ."""
    import matplotlib.image

    if a.read_bytes() == b.read_bytes():  # the usual case, without decoding either
        return 0.0
    first, second = matplotlib.image.imread(a), matplotlib.image.imread(b)
    if first.shape != second.shape:
        return float("inf")
    return float(np.abs(first.astype(np.float64) - second.astype(np.float64)).mean())


def redraw(results: Path, out: Path, data_dir: str = "real") -> list[tuple[Path, Path]]:
    """Draw every figure `results` commits the inputs of into `out` (same layout); returns
    (committed PNG, drawn PNG) pairs. A folder with no figure is an error."""
    drawn = []
    figure3 = results / figure3_alignment.NAME
    if (figure3 / f"{figure3_alignment.NAME}_alignment_all.csv").is_file():
        drawn.append((figure3 / f"{figure3_alignment.NAME}.png", redraw_figure3(figure3, out / figure3.name)))
    figure4 = results / figure4_trajectories.NAME
    if (figure4 / f"{figure4_trajectories.NAME}_examples.json").is_file():
        drawn.append((figure4 / f"{figure4_trajectories.NAME}.png",
                      redraw_figure4(figure4, out / figure4.name, folder_data_dir(figure4, data_dir))))
    if not drawn:
        raise FileNotFoundError(f"{results}: neither figure3/ nor figure4/ holds the files a figure is drawn from")
    return drawn


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_tables.redraw", description=__doc__.split("\n\n")[0])
    parser.add_argument("results", type=Path, nargs="+", help="results folders (e.g. docs/results/real-quick-all)")
    parser.add_argument("--data-dir", default="real", help="the data directory where a figure does not record one")
    parser.add_argument("--check", action="store_true", help="compare with the committed PNGs, write nothing")
    args = parser.parse_args(argv)
    stale = []
    try:
        for results in args.results:
            if args.check:
                with tempfile.TemporaryDirectory() as scratch:
                    for committed, drawn in redraw(results, Path(scratch), args.data_dir):
                        difference = pixel_difference(committed, drawn)
                        print(f"{committed}: pixel difference {difference:.2e}")
                        if not difference < SAME_PIXELS:
                            stale.append(committed)
            else:
                for _, drawn in redraw(results, results, args.data_dir):
                    print(f"drew {drawn}")
    except (FileNotFoundError, ValueError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    if stale:
        print("stale (python -m paper_tables.redraw FOLDER draws them again): " + ", ".join(map(str, stale)),
              file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
