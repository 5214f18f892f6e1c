"""docs/measured-times.md is what paper_tables.measured_times makes of the releases."""

from __future__ import annotations

import json

import paper_tables.measured_times as measured


def test_the_committed_table_is_current():
    assert measured.main(["--check"]) == 0


def test_each_release_gives_its_minutes_and_machine_and_kinds_are_summarised(tmp_path):
    for name, wall, machine in (("rcm-seed0", 600, {"cpu": "Some CPU", "cpu_count": 2, "torch_threads": 1}),
                                ("rcm-seed1", 1800, None), ("rcm-seed2", None, None)):
        run = tmp_path / "study" / name
        run.mkdir(parents=True)
        record = {"git_revision": "0123456789", "step": 3000, "command": "python -m altr.agents train | x",
                  **({"wall_s": wall} if wall else {}), **({"machine": machine} if machine else {})}
        (run / "release.json").write_text(json.dumps(record))
        (run / "config.json").write_text(json.dumps({"agent": "rcm", "scale": "real"}))
    text = measured.build(tmp_path)
    assert "| rcm agent real, 3000 steps | 2 | 20 | 10-30 |" in text
    assert "| 10 | 0123456 | Some CPU, 2 cores, 1 thread(s) | `python -m altr.agents train \\| x` |" in text
    assert "[study/rcm-seed2](results/study/rcm-seed2/) | rcm agent real, 3000 steps | - | 0123456 | - |" in text
