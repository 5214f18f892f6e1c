"""Training curves as a picture: the losses and the validation metrics of one run's
`scalars.csv` against the step, as a PNG (matplotlib's Agg backend, no display needed)."""

from __future__ import annotations

from pathlib import Path

from altr.training.scalars import read_scalars

PERCENT_METRICS = ("SR", "SPL", "OSR", "nDTW", "SDTW", "CLS", "swapped_SR", "swapped_SPL")
METRE_METRICS = ("PL", "NE")
# panel -> (y label, does a column belong to it, factor that brings it to the label's unit)
PANELS = (
    ("loss", "loss", lambda c: c.startswith("loss"), 1.0),
    ("percent", "SR, SPL, ... (%)", lambda c: "/" in c and c.rsplit("/", 1)[1] in PERCENT_METRICS, 1.0),
    ("metres", "PL, NE (m)", lambda c: "/" in c and c.rsplit("/", 1)[1] in METRE_METRICS, 1.0),
    ("auc", "AUC (%)", lambda c: c.startswith("val_auc/"), 100.0),  # stored as a fraction
    ("bleu", "BLEU-4", lambda c: "bleu" in c, 1.0),
)


def curve_panels(columns: list[str]) -> list[tuple[str, str, list[str], float]]:
    """The panels a run's columns fill, one per unit: (key, y label, columns, factor)."""
    out = []
    for key, label, belongs, factor in PANELS:
        names = [c for c in columns if belongs(c)]
        if names:
            out.append((key, label, names, factor))
    return out


def phase_switch(rows: list[dict]) -> float | None:
    """The first logged step after which policy-gradient batches ran (agents), if any."""
    for row in rows:
        if row.get("pg_fraction", 0) and row["pg_fraction"] > 0:
            return float(row["step"])
    return None


def plot_scalars(csv_path: str | Path, png_path: str | Path, title: str = "") -> Path:
    """One panel per unit (loss; SR/SPL in %; PL/NE in m; AUC in %; BLEU) against the step,
    the legend beside the data, and the switch from behaviour cloning to policy-gradient
    batches marked on every panel. Returns `png_path`."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    columns, rows = read_scalars(csv_path)
    panels = curve_panels(columns)
    if not panels:
        raise ValueError(f"{csv_path}: no loss or metric column to plot")
    switch = phase_switch(rows)
    fig, axes = plt.subplots(1, len(panels), figsize=(4.2 * len(panels), 3.4), constrained_layout=True,
                             squeeze=False)
    for ax, (_, label, names, factor) in zip(axes[0], panels, strict=True):
        for name in names:
            points = [(r["step"], factor * r[name]) for r in rows if name in r]
            if points:
                steps, values = zip(*points, strict=True)
                ax.plot(steps, values, marker="o" if len(points) < 20 else None, markersize=3,
                        label=name.replace("val_metrics/", ""))
        if switch is not None:
            ax.axvline(switch, color="grey", linestyle=":", linewidth=1, label="policy gradient from here")
        ax.set_xlabel("step")
        ax.set_ylabel(label)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=6, loc="upper left", bbox_to_anchor=(0.0, -0.18), ncol=2, frameon=False)
    if title:
        fig.suptitle(title, fontsize=9)
    png_path = Path(png_path)
    png_path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png_path, dpi=100)
    plt.close(fig)
    return png_path
