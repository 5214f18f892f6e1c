"""docs/measured-times.md is what paper_tables.measured_times makes of the releases."""

from __future__ import annotations

import json

import paper_tables.measured_times as measured
from altr.agents.config import AgentConfig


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
        # seed 1 started from another preset with overrides that add up to `real`: it is a `real` run
        config = AgentConfig.preset("real", agent="rcm").to_dict() | {"scale": "real_quick" if name == "rcm-seed1" else "real"}
        if name == "rcm-seed2":
            config["max_steps"] = 10
        (run / "config.json").write_text(json.dumps(config))
    text = measured.build(tmp_path)
    assert "| rcm agent real, 3000 steps | 2 | 20 | 10-30 |" in text
    assert "| rcm agent real, 3000 steps | `real` | 10 | 0123456 | Some CPU, 2 cores, 1 thread(s) | `python -m altr.agents train \\| x` |" in text
    assert "[study/rcm-seed1](results/study/rcm-seed1/) | rcm agent real, 3000 steps | `real` | 30 |" in text
    assert "[study/rcm-seed2](results/study/rcm-seed2/) | rcm agent real, 3000 steps | `real` + `max_steps=10` | - | 0123456 | - |" in text
