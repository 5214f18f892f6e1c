"""Training curves a reader can compare: one panel per unit, AUC in percent, and the switch
from behaviour cloning to policy gradient marked."""

from __future__ import annotations

import matplotlib.image
import numpy as np

from altr.training.curves import curve_panels, phase_switch, plot_scalars


def test_columns_are_grouped_by_unit():
    columns = ["step", "loss", "loss_cma", "val_auc/val_seen", "val_metrics/val_unseen/SR",
               "val_metrics/val_unseen/swapped_SPL", "val_metrics/val_unseen/PL", "val_metrics/val_unseen/NE",
               "episodes_per_s"]
    panels = {key: (names, factor) for key, _, names, factor in curve_panels(columns)}
    assert panels["loss"] == (["loss", "loss_cma"], 1.0)
    assert panels["percent"][0] == ["val_metrics/val_unseen/SR", "val_metrics/val_unseen/swapped_SPL"]
    assert panels["metres"][0] == ["val_metrics/val_unseen/PL", "val_metrics/val_unseen/NE"]
    assert panels["auc"] == (["val_auc/val_seen"], 100.0)  # a fraction in the CSV, percent on the axis
    assert set(panels) == {"loss", "percent", "metres", "auc"}


def drawn_figures(monkeypatch) -> list:
    """The figures plot_scalars saves, kept open to read back what it drew (it closes them)."""
    from matplotlib.figure import Figure

    saved, save = [], Figure.savefig

    def keep(self, *args, **kwargs):
        saved.append(self)
        return save(self, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", keep)
    return saved


def curves(ax) -> dict[str, tuple[list[float], list[float]]]:
    return {line.get_label(): (list(line.get_xdata()), list(line.get_ydata())) for line in ax.get_lines()}


SWITCH_LINE = "policy gradient from here"


def test_each_panel_draws_its_columns_and_the_policy_gradient_switch(tmp_path, monkeypatch):
    rows = ["step,loss,pg_fraction,val_metrics/val_unseen/SR,val_metrics/val_unseen/PL,val_auc/val_seen",
            "10,2.0,0,,,", "20,1.5,0,30.0,9.0,0.5", "30,1.2,0.5,,,", "40,1.0,1,35.0,9.5,0.625"]
    csv = tmp_path / "scalars.csv"
    csv.write_text("\n".join(rows) + "\n")
    from altr.training.scalars import read_scalars

    assert phase_switch(read_scalars(csv)[1]) == 30.0  # the first step with pg_fraction > 0
    figures = drawn_figures(monkeypatch)
    png = plot_scalars(csv, tmp_path / "curves.png", title="run")
    (figure,) = figures
    assert [ax.get_ylabel() for ax in figure.axes] == ["loss", "SR, SPL, ... (%)", "PL, NE (m)", "AUC (%)"]
    loss, percent, metres, auc = (curves(ax) for ax in figure.axes)
    assert loss["loss"] == ([10, 20, 30, 40], [2.0, 1.5, 1.2, 1.0])
    assert percent["val_unseen/SR"] == ([20, 40], [30.0, 35.0]), "steps without a value are left out"
    assert metres["val_unseen/PL"] == ([20, 40], [9.0, 9.5])
    assert auc["val_auc/val_seen"] == ([20, 40], [50.0, 62.5]), "AUC drawn in percent"
    for panel in (loss, percent, metres, auc):
        assert panel[SWITCH_LINE][0] == [30.0, 30.0], "the switch marked on every panel"
    image = matplotlib.image.imread(png)
    assert image.shape[:2] == (340, 4 * 420), "one 4.2 x 3.4 inch panel per unit at 100 dpi"
    assert len(np.unique(image.reshape(-1, image.shape[-1]), axis=0)) > 10, "something is drawn"


def test_a_run_without_policy_gradient_has_no_switch_line(tmp_path, monkeypatch):
    csv = tmp_path / "scalars.csv"
    csv.write_text("step,loss,pg_fraction\n10,2.0,0\n20,1.5,0\n")
    figures = drawn_figures(monkeypatch)
    plot_scalars(csv, tmp_path / "curves.png")
    (figure,) = figures
    assert list(curves(figure.axes[0])) == ["loss"]
