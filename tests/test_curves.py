"""Training curves a reader can compare: one panel per unit, AUC in percent, and the switch
from behaviour cloning to policy gradient marked."""

from __future__ import annotations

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


def test_the_policy_gradient_switch_is_found_and_the_png_written(tmp_path):
    rows = ["step,loss,pg_fraction,val_metrics/val_unseen/SR,val_metrics/val_unseen/PL",
            "10,2.0,0,,", "20,1.5,0,30.0,9.0", "30,1.2,0.5,,", "40,1.0,1,35.0,9.5"]
    csv = tmp_path / "scalars.csv"
    csv.write_text("\n".join(rows) + "\n")
    from altr.training.scalars import read_scalars

    assert phase_switch(read_scalars(csv)[1]) == 30.0
    png = plot_scalars(csv, tmp_path / "curves.png", title="run")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
