"""`python -m altr.reproduce`: table registry, shared run cache, REPORT.md (fake trainer)."""

from __future__ import annotations

import pytest
from test_tables import FakeTrainer, fake_config

from altr import reproduce
from paper_tables import TABLES
from paper_tables.common import TableOptions
from paper_tables.run_cache import RunCache


@pytest.fixture()
def options(tmp_path) -> TableOptions:
    return TableOptions(data_dir=tmp_path / "world", out=tmp_path / "results",
                        cache_dir=tmp_path / "results" / "runs", scale="smoke")


def test_registry_lists_the_implemented_tables_and_rejects_unknown_keys():
    assert {"1", "3", "fig3"} <= set(TABLES)
    assert reproduce.parse_tables("3, 1") == ["3", "1"]
    with pytest.raises(ValueError, match="'7'"):
        reproduce.parse_tables("1,7")
    for key in TABLES:  # every registered module has the interface reproduce relies on
        module = reproduce.table_module(key)
        assert callable(module.run) and callable(module.main) and module.NAME


def test_reproduce_trains_shared_runs_once_and_reports_paper_beside_ours(options):
    trainer = FakeTrainer()
    cache = RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config)
    outcomes = reproduce.reproduce(options, ["1", "3"], cache, echo=False)
    assert [o.error for o in outcomes] == [None, None]
    assert len(trainer.calls) == 9
    report = reproduce.report_markdown(outcomes, options, cache, total_s=1.0)
    assert "Table 1: negative-mining" in report and "Table 3: pre-training tasks" in report
    assert "| CMA+NVS | 84.0 |" in report, "paper's number printed beside ours"
    assert "CMA+NVS > CMA > NVS" in report and "## Pre-training runs" in report
    runs_table = report.split("## Pre-training runs")[1]
    assert runs_table.count("| cma/PS+PR+RW/seed0 |") == 1, "the shared run is listed once"
    assert runs_table.count("\n| ") == 1 + 9, "header + 7 Table 1 runs + NVS + CMA+NVS"
    assert (options.out / "table1" / "table1.csv").is_file()
    assert (options.out / "table3" / "environment.json").is_file()


class RequestLog(RunCache):
    """The run cache, logging the labels of each request."""

    def runs(self, items):
        self.requests = [*getattr(self, "requests", []), [label for _, label in items]]
        return super().runs(items)


def test_reproduce_asks_for_every_independent_run_at_once_before_the_tables(options):
    cache = RequestLog(options.cache_dir, train_fn=FakeTrainer(), make_config=fake_config)
    reproduce.reproduce(options, ["1", "3"], cache, echo=False)
    first = cache.requests[0]
    assert len(first) == len(set(first)) == 9, "7 Table 1 runs + Table 3's NVS and CMA+NVS, the shared one once"
    assert {"cma/PS/seed0", "nvs/PS+PR+RW/seed0", "cma+nvs/PS+PR+RW/seed0"} <= set(first)
    # The agent tables add the speaker, first (the longest), and their warm starts once.
    labels = [label for _, label in reproduce.independent_runs(options, ["1", "3", "4", "5"], cache)]
    assert labels[0] == "speaker/seed0" and len(labels) == len(set(labels)) == 10


def test_a_failing_table_is_reported_and_does_not_stop_the_others(options):
    def trainer(cfg):
        if "nvs" in cfg.tasks:
            raise RuntimeError("NVS exploded")
        return FakeTrainer()(cfg)

    cache = RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config)
    outcomes = reproduce.reproduce(options, ["3", "1"], cache, echo=False)
    assert outcomes[0].result is None and "NVS exploded" in outcomes[0].error
    assert outcomes[1].result is not None
    report = reproduce.report_markdown(outcomes, options, cache, total_s=1.0)
    assert "## Table 3: FAILED" in report and "NVS exploded" in report


def test_command_line_rejects_unknown_tables_and_missing_data_dirs(tmp_path, capsys):
    with pytest.raises(SystemExit) as exit_info:
        reproduce.main(["--tables", "1,9", "--out", str(tmp_path)])
    assert exit_info.value.code == 2 and "'9'" in capsys.readouterr().err
    with pytest.raises(SystemExit) as exit_info:
        reproduce.main(["--data-dir", str(tmp_path / "nowhere"), "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert exit_info.value.code == 2 and "no connectivity/ directory" in err and "accepted forms" in err


def test_scale_defaults_to_the_2_5_hour_real_scale_on_data_that_is_not_generated(tmp_path):
    from paper_tables.common import REAL_DATA_SCALE, scale_argument

    (tmp_path / "connectivity").mkdir()  # a data directory as parse_args checks it
    options, _, _ = reproduce.parse_args(["--data-dir", str(tmp_path), "--out", str(tmp_path / "out")])
    assert options.scale == REAL_DATA_SCALE == "real_quick"
    assert scale_argument(None, "real") == "real_quick"
    assert scale_argument(None, "embedded:default") == scale_argument(None, "embedded:smoke") == "default"
    assert scale_argument("smoke", "real") == "smoke"  # an explicit --scale wins


def test_report_plots_and_links_the_curves_of_runs_that_logged_scalars(options):
    import matplotlib.image

    from altr.training import ScalarLog

    def trainer(cfg):
        result = FakeTrainer()(cfg)
        if "nvs" in cfg.tasks:  # only these runs leave a scalars.csv beside their checkpoint
            with ScalarLog(cfg.out_dir, ["loss", "val_auc/val_seen"], tensorboard=False) as log:
                log.write(1, {"loss": 1.0})
                log.write(2, {"loss": 0.5, "val_auc/val_seen": 0.7})
        return result

    cache = RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config)
    outcomes = reproduce.reproduce(options, ["3"], cache, echo=False)
    report = reproduce.report_markdown(outcomes, options, cache, total_s=1.0)
    runs = report.split("## Pre-training runs")[1]
    linked = [r for r in cache.used if "nvs" in r.label.lower()]
    assert linked
    for record in cache.used:
        png = options.out / "curves" / f"{record.key}.png"
        if record in linked:
            assert f"[png](curves/{record.key}.png)" in runs
            assert matplotlib.image.imread(png).ndim == 3
        else:
            assert not png.exists()


def test_report_embeds_the_figures_and_times_each_stage(options):
    from paper_tables.common import TableResult

    trainer = FakeTrainer()
    cache = RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config)
    outcomes = reproduce.reproduce(options, ["1", "3"], cache, echo=False)
    figure = options.out / "figure9" / "figure9.png"
    figure.parent.mkdir(parents=True)
    figure.write_bytes(b"png")
    drawn = TableResult(name="figure9", title="Figure 9", columns=["x"], rows=[{"x": 1}],
                        files={"png": figure, "csv": figure.with_suffix(".csv")})
    outcomes.append(reproduce.TableOutcome("fig9", drawn, None, 1.0))
    report = reproduce.report_markdown(outcomes, options, cache, total_s=1000.0)
    assert "![fig9: figure9](figure9/figure9.png)" in report
    assert report.count("![") == 1, "only figures are embedded"
    stages = report.split("## Wall time per stage")[1].split("\n## ")[0]
    assert len(cache.used) > len({r.key for r in cache.used}), "Table 3 reuses Table 1's all-negatives run"
    trained = sum(r.wall_s for r in {r.key: r for r in cache.used}.values())
    assert f"| pre-training | 9 | 9 | 0 | {trained:.1f} |" in stages
    assert "| agents | 0 | 0 | 0 | 0 |" in stages
    assert f"| {1000.0 - trained:.1f} |" in stages, "the rest of the time is the tables' own"
    cached = RunCache(options.cache_dir, train_fn=trainer, make_config=fake_config)
    again = reproduce.report_markdown(reproduce.reproduce(options, ["1", "3"], cached, echo=False), options, cached,
                                      total_s=5.0)
    assert "| pre-training | 9 | 0 | 9 | 0 |" in again.split("## Wall time per stage")[1]
    # the header: the command, the seeds, and that this report was rebuilt from cached runs
    header = reproduce.report_markdown(reproduce.reproduce(options, ["1"], cached, echo=False), options, cached,
                                       total_s=5.0, command="python -m altr.reproduce --tables 1").split("\n## ")[0]
    assert "- command: `python -m altr.reproduce --tables 1`" in header
    assert f"seeds {', '.join(map(str, options.all_seeds()))}" in header
    assert "9 of them found in the run cache (trained before this report), 0 trained for it" in header
    assert "- runs: 9, trained at " in header
