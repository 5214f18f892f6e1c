"""The study as data (paper_tables.study): a manifest's rows trained and released by name, the
status of every row, the verdict of its comparisons (with curves), and the refusals: an
unknown row, a warm row before its pre-training, rows built on different features."""

from __future__ import annotations

import json

import numpy as np
import pytest

from altr.eval.compare import compare_runs
from paper_tables import study as study_cli
from paper_tables.study_verdict import write_verdict

SMOKE_AGENT = ["--scale", "smoke", "--set", "progress=false", "--set", "steps=30", "--set", "eval_every=15",
               "--set", "curve_instructions=8", "--set", "val_splits=val_seen,val_unseen",
               "--set", "val_max_instructions=0"]  # the verdict scores every val-unseen instruction


@pytest.fixture(scope="module")
def trained_study(smoke_data_dir, tmp_path_factory):
    folder = tmp_path_factory.mktemp("study")
    manifest = {
        "title": "smoke study", "data": str(smoke_data_dir),
        "pretrain_args": ["--scale", "smoke", "--set", "progress=false", "--set", "steps=20"],
        "agent_args": SMOKE_AGENT,
        "rows": {"pretrain": {"kind": "pretrain", "args": ["--tasks", "cma,nvs"], "seeds": [0]},
                 "cold": {"label": "no pre-training", "args": ["--agent", "rcm"], "seeds": [0, 1]},
                 "warm": {"label": "norm-matched", "pretrained": "pretrain", "seeds": [0],
                          "args": ["--agent", "rcm", "--warm-start", "both", "--recipe", "norm-matched"]}},
        "comparisons": [{"a": "warm", "b": "cold", "claim": "warm beats cold", "curves": True}],
        "selections": [{"name": "the better row", "among": ["cold", "warm"]}]}
    (folder / "study.json").write_text(json.dumps(manifest))
    study = study_cli.load_study(folder)
    runs = tmp_path_factory.mktemp("runs")
    with pytest.raises(FileNotFoundError, match="not released yet"):
        study_cli.train_row(study, "warm", 0, runs)
    for row, seed in (("pretrain", 0), ("cold", 0), ("cold", 1), ("warm", 0)):
        study_cli.train_row(study, row, seed, runs)
    return study


def test_rows_are_trained_and_released_by_name_with_their_commands(trained_study):
    folder = trained_study.folder
    released = sorted(p.parent.name for p in folder.glob("*/release.json"))
    assert released == ["cold-seed0", "cold-seed1", "pretrain-seed0", "warm-seed0"]
    record = json.loads((folder / "warm-seed0" / "release.json").read_text())
    assert "--recipe norm-matched" in record["command"] and "--seed 0" in record["command"]
    assert "--out RUN" in record["command"] and "pretrain-seed0" in record["command"]
    assert (folder / "cold-seed0" / "checkpoint.pt").is_file() and not (folder / "cold-seed1" / "checkpoint.pt").exists()
    lines = study_cli.status_lines(trained_study)
    assert any(line.startswith("cold") and "released [0, 1]" in line for line in lines)


def test_the_verdict_is_the_paired_comparison_of_the_releases(trained_study, smoke_data_dir):
    assert write_verdict(trained_study) == 0
    folder = trained_study.folder
    numbers = json.loads((folder / "verdict.json").read_text())
    result = numbers["comparisons"][0]
    direct = compare_runs([folder / "warm-seed0"], [folder / "cold-seed0", folder / "cold-seed1"], "val_unseen",
                          smoke_data_dir)
    assert result["SPL_difference"] == direct["SPL_difference"] and result["verdict"] == direct["verdict"]
    assert set(result["crossover"]) >= {"step", "low", "high", "still_leading"}
    assert result["mean_over_run"]["until_step"] == 30
    assert (folder / "curves.png").is_file() and "warm beats cold" in (folder / "VERDICT.md").read_text()
    selection = numbers["selections"][0]
    means = {n: float(np.mean(numbers["rows"][n]["val_seen/SPL"])) for n in ("cold", "warm")}
    assert selection["chosen"] == max(means, key=means.get) and selection["split"] == "val_seen"
    assert f"the better row: **{selection['chosen']}**" in (folder / "VERDICT.md").read_text()
    assert write_verdict(trained_study, check=True) == 0
    (folder / "VERDICT.md").write_text("stale\n")
    assert write_verdict(trained_study, check=True) == 1
    write_verdict(trained_study)


def test_rows_built_on_other_features_are_not_compared(trained_study):
    path = trained_study.folder / "warm-seed0" / "release.json"
    original = path.read_text()
    record = json.loads(original)
    features = record["features"]
    try:
        # Another digest with the same fingerprint: the same features up to rounding, compared.
        path.write_text(json.dumps({**record, "features": {**features, "digest": "0" * 64}}))
        assert write_verdict(trained_study) == 0
        moved = {**features["fingerprint"], "signed_sum": [v + 1.0 for v in features["fingerprint"]["signed_sum"]]}
        path.write_text(json.dumps({**record, "features": {**features, "digest": "0" * 64, "fingerprint": moved}}))
        with pytest.raises(ValueError, match="read different features.*signed_sum differs"):
            write_verdict(trained_study)
        with pytest.raises(ValueError, match="this machine builds other .* features than the study's runs read"):
            study_cli.train_row(trained_study, "cold", 0, trained_study.folder / "never-trained")
    finally:
        path.write_text(original)
        write_verdict(trained_study)


def test_a_manifest_that_names_a_missing_row_is_refused(tmp_path):
    (tmp_path / "study.json").write_text(json.dumps({
        "rows": {"cold": {"args": [], "seeds": [0]}},
        "comparisons": [{"a": "warm", "b": "cold"}]}))
    with pytest.raises(ValueError, match="'warm', which is not a row"):
        study_cli.load_study(tmp_path)
    (tmp_path / "study.json").write_text(json.dumps({"rows": {"cold": {"args": [], "seeds": []}}}))
    with pytest.raises(ValueError, match="seeds must be a non-empty list"):
        study_cli.load_study(tmp_path)
    assert study_cli.main(["--study", str(tmp_path / "nowhere"), "status"]) == 2
    (tmp_path / "study.json").write_text(json.dumps({
        "rows": {"cold": {"args": [], "seeds": [0]}},
        "selections": [{"among": ["cold"], "split": "val_unseen"}]}))
    with pytest.raises(ValueError, match="chooses on val_unseen"):
        study_cli.load_study(tmp_path)
    (tmp_path / "study.json").write_text(json.dumps({
        "rows": {"cold": {"args": [], "seeds": [0]}},
        "selections": [{"among": ["cold"], "metric": "spl"}]}))
    with pytest.raises(ValueError, match="chooses on val_seen spl; a row records val_seen SR and SPL"):
        study_cli.load_study(tmp_path)


def test_a_selection_restricted_to_seeds_weighs_the_rows_at_those_seeds_only(tmp_path):
    from paper_tables.study_verdict import choose

    (tmp_path / "study.json").write_text(json.dumps({
        "rows": {"five": {"args": [], "seeds": [0, 1, 2]}, "grid": {"args": [], "seeds": [0]}},
        "selections": [{"name": "at seed 0", "among": ["five", "grid"], "seeds": [0]},
                       {"name": "over all", "among": ["five", "grid"]}]}))
    study = study_cli.load_study(tmp_path)
    rows = {"five": {"seeds": [0, 1, 2], "val_seen/SPL": [30.0, 40.0, 50.0]}, "grid": {"seeds": [0], "val_seen/SPL": [35.0]}}
    at_seed_0, over_all = choose(study, rows)
    assert at_seed_0["chosen"] == "grid" and at_seed_0["candidates"]["five"] == {"mean": 30.0, "seeds": 1}
    assert at_seed_0["only_seeds"] == [0] and over_all["chosen"] == "five" and "only_seeds" not in over_all
    (tmp_path / "study.json").write_text(json.dumps({
        "rows": {"five": {"args": [], "seeds": [0]}}, "selections": [{"among": ["five"], "seeds": "0"}]}))
    with pytest.raises(ValueError, match="selection 0 seeds must be a list of integers"):
        study_cli.load_study(tmp_path)


def test_a_warm_row_starts_from_the_pretraining_seed_it_names(tmp_path):
    rows = {"pretrain": {"kind": "pretrain", "args": [], "seeds": [0, 1]},
            "warm": {"pretrained": "pretrain", "args": [], "seeds": [0]},
            "warm-p1": {"pretrained": "pretrain", "pretrained_seed": 1, "args": [], "seeds": [0]}}
    (tmp_path / "study.json").write_text(json.dumps({"rows": rows}))
    study = study_cli.load_study(tmp_path)
    for name, source in (("warm", "pretrain-seed0"), ("warm-p1", "pretrain-seed1")):
        command = study.command(study.rows[name], 0, tmp_path / "run")
        assert command[command.index("--pretrained") + 1] == str(tmp_path / source)
    with pytest.raises(FileNotFoundError, match="warm-starts from pretrain-seed1, which is not released yet"):
        study_cli.train_row(study, "warm-p1", 0, tmp_path / "runs")
    rows["warm-p1"]["pretrained_seed"] = 2
    (tmp_path / "study.json").write_text(json.dumps({"rows": rows}))
    with pytest.raises(ValueError, match="seed 2 of 'pretrain', which plans seeds \\[0, 1\\]"):
        study_cli.load_study(tmp_path)


def test_the_committed_study_verdict_is_what_its_releases_give(real_data_dir):
    assert study_cli.main(["verdict", "--check"]) == 0


def test_a_rows_before_commands_run_first_and_its_release_goes_where_its_template_says(tmp_path, monkeypatch):
    """`before` runs ahead of the row's command with {runs_dir} filled in, the release.json
    records both, and a `release` template puts the release outside the study folder."""
    rows = {"aug": {"args": ["--set", "train_data={runs_dir}/speaker-seed0/pairs.json"], "seeds": [0, 1],
                    "release": "../baselines/aug-{seed}",
                    "before": [["-m", "altr.speaker", "train", "--out", "{runs_dir}/speaker-seed0"]]}}
    (tmp_path / "study").mkdir()
    (tmp_path / "study" / "study.json").write_text(json.dumps({"rows": rows, "data": "smoke"}))
    study = study_cli.load_study(tmp_path / "study")
    ran: list[list[str]] = []
    monkeypatch.setattr(study_cli.subprocess, "run", lambda command, check: ran.append(command))
    runs = tmp_path / "runs"
    out = study_cli.train_row(study, "aug", 1, runs)
    assert out == tmp_path / "study" / "../baselines/aug-1"
    speaker, train, release = ran
    assert speaker[1:] == ["-m", "altr.speaker", "train", "--out", f"{runs}/speaker-seed0"]
    assert f"train_data={runs}/speaker-seed0/pairs.json" in train and train[train.index("--out") + 1] == str(runs / "aug-seed1")
    assert release[release.index("--out") + 1] == str(out) and "--no-weights" in release  # not the row's first seed
    recorded = release[release.index("--trained-by") + 1]
    assert recorded.startswith("python -m altr.speaker train --out speaker-seed0 && python -m altr.agents train ")
    assert "--out RUN" in recorded and str(runs) not in recorded


def test_a_row_marked_without_weights_releases_even_its_first_seed_without_them(tmp_path, monkeypatch):
    rows = {"cold": {"args": [], "seeds": [0, 1]}, "grid": {"args": [], "seeds": [0], "weights": False}}
    (tmp_path / "study.json").write_text(json.dumps({"rows": rows, "data": "smoke"}))
    study = study_cli.load_study(tmp_path)
    ran: list[list[str]] = []
    monkeypatch.setattr(study_cli.subprocess, "run", lambda command, check: ran.append(command))
    monkeypatch.setattr(study_cli, "check_feature_build", lambda study: None)
    study_cli.train_row(study, "cold", 0, tmp_path / "runs")
    study_cli.train_row(study, "grid", 0, tmp_path / "runs")
    first_seed_release, grid_release = ran[1], ran[3]
    assert "--no-weights" not in first_seed_release and "--no-weights" in grid_release
    for spec, message in (({"kind": "pretrain", "weights": False}, "a pre-training is released with its weights"),
                          ({"weights": "no"}, "weights must be true or false")):
        (tmp_path / "study.json").write_text(json.dumps({"rows": {"row": {"args": [], "seeds": [0], **spec}}}))
        with pytest.raises(ValueError, match=message):
            study_cli.load_study(tmp_path)


def test_a_release_template_needs_the_seed_and_new_runs_need_a_recorded_feature_build(tmp_path):
    for template in ("cold", "cold-{bogus}", "cold-{0}"):
        (tmp_path / "study.json").write_text(json.dumps({"rows": {"cold": {"seeds": [0], "release": template}}}))
        with pytest.raises(ValueError, match="release must be a path with \\{seed\\}"):
            study_cli.load_study(tmp_path)
    (tmp_path / "study.json").write_text(json.dumps({"rows": {"cold": {"seeds": [0, 1]}}}))
    (tmp_path / "cold-seed0").mkdir()
    (tmp_path / "cold-seed0" / "release.json").write_text(json.dumps({"val_metrics": {}}))  # made before "features"
    with pytest.raises(ValueError, match="cold-seed0: released without a recorded feature build"):
        study_cli.train_row(study_cli.load_study(tmp_path), "cold", 1, tmp_path / "runs")


def test_a_study_with_its_own_verdict_writer_runs_it(tmp_path):
    writer = ["-c", "import sys; sys.exit(3 if '--check' in sys.argv else 0)"]
    (tmp_path / "study.json").write_text(json.dumps({"rows": {"cold": {"seeds": [0]}}, "verdict_command": writer}))
    assert study_cli.main(["--study", str(tmp_path), "verdict"]) == 0
    assert study_cli.main(["--study", str(tmp_path), "verdict", "--check"]) == 3


@pytest.mark.parametrize("folder", ["real-plasticity", "real-transfer"])
def test_the_seeds_of_a_released_row_are_one_run_apart_from_the_seed(folder):
    """Every seed of a row has the same identity but for its seed: read from the configs, the
    rows group as the manifest declares them."""
    from altr.agents.config import AgentConfig
    from altr.paths import REPO_ROOT

    study = study_cli.load_study(REPO_ROOT / "docs" / "results" / folder)
    for row in study.rows.values():
        released = [path for _, path in study.released(row)]
        if row.kind != "agent" or len(released) < 2:
            continue
        fields = [AgentConfig.from_json(path / "config.json").semantic_dict() for path in released]
        assert [f.pop("seed") for f in fields] == [s for s, _ in study.released(row)], row.name
        assert all(f == fields[0] for f in fields), row.name
