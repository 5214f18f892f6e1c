"""Training curves as a picture: the losses and the validation metrics of one run's
`scalars.csv` against the step, as a PNG (matplotlib's Agg backend, no display needed)."""

from __future__ import annotations

from pathlib import Path

from altr.training.scalars import read_scalars


def plot_scalars(csv_path: str | Path, png_path: str | Path, title: str = "") -> Path:
    """Left: every loss column; right: every column with a "/" (validation metrics, e.g.
    "val_auc/val_seen"). Returns `png_path`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns, rows = read_scalars(csv_path)
    losses = [c for c in columns if c.startswith("loss")]
    metrics = [c for c in columns if "/" in c]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), constrained_layout=True)
    for ax, names, label in ((axes[0], losses, "loss"), (axes[1], metrics, "validation")):
        for name in names:
            points = [(r["step"], r[name]) for r in rows if name in r]
            if points:
                steps, values = zip(*points, strict=True)
                ax.plot(steps, values, marker="o" if len(points) < 20 else None, markersize=3, label=name)
        ax.set_xlabel("step")
        ax.set_ylabel(label)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    if title:
        fig.suptitle(title, fontsize=9)
    png_path = Path(png_path)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=100)
    plt.close(fig)
    return png_path
