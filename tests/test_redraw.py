"""The committed figures are what today's plotting code draws from the files committed beside
them (paper_tables.redraw), and a figure drawn from other numbers is seen as stale."""

from __future__ import annotations

import csv
import shutil

import pytest

from altr.paths import REPO_ROOT
from paper_tables import redraw

RESULTS = REPO_ROOT / "docs" / "results"
# Every results folder that commits a figure's inputs (figure3/ alignment matrices,
# figure4/ example episodes); the real ones are drawn over the real houses.
REAL_FOLDERS = ("real-quick", "real-scale", "real-quick-all", "real-agents", "real-transfer")


def test_every_folder_with_figure_inputs_is_checked():
    with_inputs = {p.parent.parent.name for p in RESULTS.glob("*/figure3/figure3_alignment_all.csv")}
    with_inputs |= {p.parent.parent.name for p in RESULTS.glob("*/figure4/figure4_examples.json")}
    assert with_inputs == {*REAL_FOLDERS, "embedded-default"}


def test_the_committed_figures_are_what_todays_plotting_draws(real_data_dir):
    folders = [str(RESULTS / name) for name in (*REAL_FOLDERS, "embedded-default")]
    assert redraw.main([*folders, "--check"]) == 0


def test_a_figure_drawn_from_other_numbers_is_stale(tmp_path, capsys):
    folder = tmp_path / "results"
    shutil.copytree(RESULTS / "real-quick" / "figure3", folder / "figure3")
    assert redraw.main([str(folder), "--check"]) == 0
    matrix = folder / "figure3" / "figure3_alignment_ps.csv"
    with matrix.open() as handle:
        rows = list(csv.reader(handle))
    rows[1:] = [[row[0], *(str(-float(v)) for v in row[1:])] for row in rows[1:]]  # the matrix negated
    with matrix.open("w", newline="") as handle:
        csv.writer(handle).writerows(rows)
    assert redraw.main([str(folder), "--check"]) == 1
    assert "stale" in capsys.readouterr().err
    matrix.write_text("token,turn\nleft,1.0\n")
    assert redraw.main([str(folder), "--check"]) == 2
    assert "expected the columns token, step<i>:<viewpoint>" in capsys.readouterr().err
    matrix.unlink()
    assert redraw.main([str(folder), "--check"]) == 2
    assert "figure3_alignment_ps.csv: no alignment matrix" in capsys.readouterr().err


def test_the_pixel_difference_tells_one_drawing_from_another(tmp_path):
    committed = RESULTS / "real-quick" / "figure3" / "figure3.png"
    assert redraw.pixel_difference(committed, committed) == 0.0
    other = RESULTS / "real-scale" / "figure3" / "figure3.png"
    assert redraw.pixel_difference(committed, other) > 10 * redraw.SAME_PIXELS
    with pytest.raises(FileNotFoundError, match="neither figure3/ nor figure4/"):
        redraw.redraw(tmp_path, tmp_path / "out")
