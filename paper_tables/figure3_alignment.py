"""Figure 3: the alignment matrix A = H^X (H^V)^T (Eq. 7) of one instruction-path pair for a
CMA model trained with all negatives and one trained with PS negatives only.

    python -m paper_tables.figure3_alignment [--data-dir DIR] [--split val_unseen] [--index 0]

The paper claims a diagonal pattern for all negatives and none for PS only. We measure it:
diagonality(A) = Pearson correlation between a token's position and the path step it aligns
with most (argmax over the row); 1 is a perfect monotone diagonal, about 0 no pattern.
Besides the plotted pair we average it over the first --n-pairs pairs of the split, since a
single pair is anecdotal. A second measure does not depend on argmaxes: the interaction
share of A (altr.pretrain.diagnostics.interaction_share), the part of A's variance that is
neither a token effect nor a step effect; a token-independent A (every token picks the same
step) has share 0. Without --index the plotted pair is the first of the split whose path has
6 or 7 viewpoints, long enough for a diagonal to show.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import SimpleNamespace
from typing import Any

import numpy as np

from paper_tables.common import (
    RESULTS_DIR,
    OrderingCheck,
    TableOptions,
    TableResult,
    add_common_arguments,
    features_spec,
    resolve_data_dir,
    resolve_device,
    scale_argument,
    write_csv,
    write_table,
)
from paper_tables.paper_numbers import FIGURE3_CLAIM
from paper_tables.run_cache import RunCache, run_entry

NAME = "figure3"
TITLE = "Figure 3: cross-modal alignment, all negatives vs PS only (CMA training)"
COLUMNS = ["model", "diagonality_shown_pair", "diagonality_mean", "diagonality_std",
           "interaction_share_shown_pair", "interaction_share_mean", "n_pairs", "run_key"]
PLOT_STEPS = (6, 7)  # path lengths (viewpoints) a plotted pair is picked from
MODELS: tuple[tuple[str, tuple[str, ...]], ...] = (("all", ("ps", "pr", "rw")), ("ps", ("ps",)))
PANEL_TITLES = {"all": "(a) trained with PS, PR, RW negatives", "ps": "(b) PS negatives only"}
FIGSIZE = (13.0, 7.0)
DPI = 100

AlignmentFn = Callable[[Path, Path, str, int], tuple[np.ndarray, list[str], list[str]]]


def check_alignment_matrix(matrix: Any, what: str) -> np.ndarray:
    array = np.asarray(matrix, dtype=np.float64)
    if array.ndim != 2 or array.shape[0] < 2 or array.shape[1] < 2:
        raise ValueError(f"{what}: alignment matrix must be [n_tokens >= 2, n_steps >= 2], "
                         f"got shape {array.shape}")
    if not np.isfinite(array).all():
        raise ValueError(f"{what}: alignment matrix has non-finite entries")
    return array


def diagonality(matrix: Any) -> float:
    """Pearson correlation of token position with its argmax path step. When every token
    aligns best with the same step there is no diagonal at all and the correlation is
    undefined; we return 0.0 for it (documented convention, not a silent fallback)."""
    array = check_alignment_matrix(matrix, "diagonality")
    best_step = array.argmax(axis=1).astype(np.float64)
    position = np.arange(array.shape[0], dtype=np.float64)
    if best_step.std() == 0.0:
        return 0.0
    return float(np.corrcoef(position, best_step)[0, 1])


def plot_alignment(panels: Sequence[tuple[str, np.ndarray, Sequence[str], Sequence[str]]],
                   path: Path, figsize: tuple[float, float] = FIGSIZE, dpi: int = DPI) -> Path:
    """One heatmap per (title, A, tokens, viewpoints): tokens down, path steps across,
    darker = higher alignment as in the paper; dots mark each token's argmax step."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, len(panels), figsize=figsize, dpi=dpi, squeeze=False,
                             layout="constrained")
    # One colour scale for every panel, so that darkness compares across them
    arrays = [check_alignment_matrix(matrix, title) for title, matrix, _, _ in panels]
    vmin, vmax = min(float(a.min()) for a in arrays), max(float(a.max()) for a in arrays)
    for ax, array, (title, _, tokens, viewpoints) in zip(axes[0], arrays, panels, strict=True):
        if array.shape != (len(tokens), len(viewpoints)):
            raise ValueError(f"{title}: A has shape {array.shape} but there are {len(tokens)} "
                             f"tokens and {len(viewpoints)} viewpoints")
        image = ax.imshow(array, cmap="Greys", aspect="auto", interpolation="nearest", vmin=vmin, vmax=vmax)
        ax.plot(array.argmax(axis=1), np.arange(array.shape[0]), "o", color="tab:red",
                markersize=3, label="argmax step")
        ax.set_title(f"{title}\ndiagonality {diagonality(array):+.2f}", fontsize=10)
        ax.set_xlabel("path step (viewpoint)")
        ax.set_ylabel("instruction token")
        ax.set_xticks(range(len(viewpoints)),
                      [f"{i}\n{vp[:6]}" for i, vp in enumerate(viewpoints)], fontsize=6)
        ax.set_yticks(range(len(tokens)), list(tokens), fontsize=max(3, min(7, 400 // len(tokens))))
        ax.legend(loc="lower right", fontsize=7)
    fig.colorbar(image, ax=list(axes[0]), shrink=0.8, label="A (Eq. 7), one scale for all panels")
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=dpi)  # no bbox_inches="tight": the pixel size stays figsize * dpi
    plt.close(fig)
    return path


def write_matrix_csv(path: Path, matrix: np.ndarray, tokens: Sequence[str],
                     viewpoints: Sequence[str]) -> None:
    columns = ["token"] + [f"step{i}:{vp}" for i, vp in enumerate(viewpoints)]
    rows = [{"token": tok, **{c: float(v) for c, v in zip(columns[1:], row, strict=True)}}
            for tok, row in zip(tokens, matrix, strict=True)]
    write_csv(path, columns, rows)


def _default_alignment_fn(device: str) -> AlignmentFn:
    """altr.pretrain.alignment_matrix, with each model and data directory loaded once rather
    than once per pair (it accepts a loaded Pretrained and a DataDir)."""
    from altr.data import DataDir
    from altr.pretrain import alignment_matrix, load_pretrained

    models: dict[str, Any] = {}
    worlds: dict[str, Any] = {}

    def align(checkpoint: Path, data_dir: Path, split: str, index: int):
        model = models.get(str(checkpoint))
        if model is None:
            model = models[str(checkpoint)] = load_pretrained(checkpoint, device)
        data = worlds.get(str(data_dir))
        if data is None:
            data = worlds[str(data_dir)] = DataDir(data_dir)
        return alignment_matrix(model, data, split, index, device=device)

    return align


def _count_pairs(data_dir: Path, split: str) -> int:
    from altr.data import DataDir

    return len(DataDir(data_dir).instructions(split))


def _path_lengths(data_dir: Path, split: str) -> list[int]:
    from altr.data import DataDir

    return [len(ins.path) for ins in DataDir(data_dir).instructions(split)]


def default_pair(lengths: Sequence[int]) -> int:
    """The first pair whose path has PLOT_STEPS viewpoints (else the longest path's pair)."""
    for i, n in enumerate(lengths):
        if n in PLOT_STEPS:
            return i
    if not lengths:
        raise ValueError("figure 3: the split has no instruction-path pairs")
    return int(np.argmax(lengths))


def run(options: TableOptions, cache: RunCache, split: str = "val_unseen", index: int | None = None,
        n_pairs: int = 20, alignment_fn: AlignmentFn | None = None,
        count_pairs: Callable[[Path, str], int] = _count_pairs,
        path_lengths: Callable[[Path, str], Sequence[int]] = _path_lengths,
        checkpoints: dict[str, Path] | None = None) -> TableResult:
    """`checkpoints` ({"all": run, "ps": run}) plots finished runs given by hand (e.g. longer
    real-data runs) instead of training the two table rows through the cache."""
    from altr.pretrain.metrics import interaction_share

    start = time.perf_counter()
    options.out.mkdir(parents=True, exist_ok=True)
    align = alignment_fn or _default_alignment_fn(options.device)
    if index is None:
        index = default_pair(path_lengths(options.data_dir, split))
    available = count_pairs(options.data_dir, split)
    if not 0 <= index < available:
        raise IndexError(f"figure 3: --index {index} out of range for {split} "
                         f"({available} instruction-path pairs)")
    n_pairs = min(n_pairs, available)
    records, panels, rows = {}, [], []
    for model, negatives in MODELS:
        if checkpoints is not None:
            record: Any = SimpleNamespace(checkpoint=Path(checkpoints[model]), key=Path(checkpoints[model]).name)
        else:
            record = cache.pretrain(options, ("cma",), negatives,
                                    label=f"cma/{'+'.join(n.upper() for n in negatives)}")
        records[model] = record
        matrix, tokens, viewpoints = align(record.checkpoint, options.data_dir, split, index)
        matrix = check_alignment_matrix(matrix, f"{model} model, {split}[{index}]")
        panels.append((PANEL_TITLES[model], matrix, tokens, viewpoints))
        np.save(options.out / f"{NAME}_alignment_{model}.npy", matrix)
        write_matrix_csv(options.out / f"{NAME}_alignment_{model}.csv", matrix, tokens,
                         viewpoints)
        matrices = [align(record.checkpoint, options.data_dir, split, i)[0] for i in range(n_pairs)]
        scores = [diagonality(m) for m in matrices]
        shares = [interaction_share(m) for m in matrices]
        rows.append({"model": model, "diagonality_shown_pair": diagonality(matrix),
                     "diagonality_mean": float(np.mean(scores)),
                     "diagonality_std": float(np.std(scores)),
                     "interaction_share_shown_pair": interaction_share(matrix),
                     "interaction_share_mean": float(np.nanmean(shares)), "n_pairs": n_pairs,
                     "run_key": record.key})
    png = plot_alignment(panels, options.out / f"{NAME}.png")
    checks = []
    for column, what in (("diagonality_mean", "more diagonal (mean diagonality)"),
                         ("interaction_share_mean", "more token-specific (mean interaction share)")):
        means = {row["model"]: row[column] for row in rows}
        margin = means["all"] - means["ps"]
        checks.append(OrderingCheck(claim=f"all-negatives A {what} than PS-only A", split=split,
                                    paper_holds=True, ours_holds=margin > 0, paper_margin=float("nan"),
                                    ours_margin=margin, margin_format="+.2f"))
    tokens = panels[0][2]
    result = TableResult(
        name=NAME, title=TITLE, columns=COLUMNS, rows=rows, checks=checks,
        notes=[f"paper: {FIGURE3_CLAIM}",
               f"shown pair: {split}[{index}], {len(tokens)} tokens: "
               f"\"{' '.join(tokens)}\"",
               "diagonality = Pearson correlation of token position with argmax path step "
               f"(0 when every token picks the same step); mean/std over {split}[0:{n_pairs}]; "
               "interaction share = the share of A's variance that is neither a token nor a "
               "step effect (0 when every token ranks the steps alike)",
               f"heatmap: {png.name}; matrices: {NAME}_alignment_{{all,ps}}.npy/.csv"],
        runs=[] if checkpoints is not None else [run_entry(r) for r in records.values()],
        wall_s=time.perf_counter() - start)
    write_table(result, options)
    result.files["png"] = png
    return result


def main(argv: Sequence[str] | None = None) -> TableResult:
    parser = argparse.ArgumentParser(prog="python -m paper_tables.figure3_alignment",
                                     description=TITLE)
    add_common_arguments(parser)
    parser.add_argument("--split", default="val_unseen")
    parser.add_argument("--index", type=int, default=None,
                        help="which pair of the split to plot (default: the first whose path has "
                             "6 or 7 viewpoints)")
    parser.add_argument("--n-pairs", type=int, default=20,
                        help="pairs averaged for the diagonality statistic")
    parser.add_argument("--all-run", type=Path, default=None,
                        help="a finished run (trained with all negatives) to plot instead of training one")
    parser.add_argument("--ps-run", type=Path, default=None,
                        help="a finished run trained with PS negatives only (with --all-run)")
    args = parser.parse_args(argv)
    if (args.all_run is None) != (args.ps_run is None):
        parser.error("--all-run and --ps-run go together")
    options = TableOptions(data_dir=resolve_data_dir(args.data_dir),
                           out=(args.out or RESULTS_DIR / NAME).resolve(),
                           cache_dir=(args.cache or RESULTS_DIR / "runs").resolve(),
                           scale=scale_argument(args.scale, args.data_dir), seed=args.seed,
                           device=resolve_device(args.device), fresh=args.fresh,
                           features=features_spec(args.features))
    given = None if args.all_run is None else {"all": args.all_run, "ps": args.ps_run}
    result = run(options, RunCache(options.cache_dir, fresh=options.fresh), split=args.split,
                 index=args.index, n_pairs=args.n_pairs, checkpoints=given)
    print(result.markdown())
    print(f"wrote {result.files['png']}, {result.files['csv']}")
    return result


if __name__ == "__main__":
    main()
