"""One way to name data in every command: `--data-dir DIR | real | embedded:<size>` through
`altr.data.resolve_data_dir`, and one clear usage error listing the forms for anything else."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from altr.data import data_dir_label, resolve_data_dir
from altr.paths import REPO_ROOT

BAD_FORMS = ["embedded:huge", "embedded:", "no/such/dir", ""]


def test_resolver_accepts_each_form(smoke_data_dir, real_data_dir):
    assert resolve_data_dir(str(smoke_data_dir)) == smoke_data_dir.resolve()
    assert resolve_data_dir(smoke_data_dir) == smoke_data_dir.resolve()
    assert resolve_data_dir("real") == real_data_dir
    embedded = resolve_data_dir("embedded:smoke")
    assert (embedded / "connectivity").is_dir()
    assert embedded.is_relative_to(os.environ["ALTR_CACHE"])  # the session's temporary cache
    assert resolve_data_dir("embedded:smoke") == embedded  # generated once
    assert data_dir_label(embedded) == "embedded:smoke" and data_dir_label(real_data_dir) == "real"
    assert data_dir_label(REPO_ROOT / "results") == "results"


@pytest.mark.parametrize("spec", BAD_FORMS)
def test_resolver_errors_list_the_accepted_forms(spec):
    with pytest.raises((ValueError, FileNotFoundError), match="accepted forms: DIR .*'real'.*'embedded:<smoke"):
        resolve_data_dir(spec)


def _mains():
    from altr.agents.__main__ import main as agents_main
    from altr.bench import agents as bench_agents
    from altr.bench import core as bench_core
    from altr.bench import mining as bench_mining
    from altr.bench import train as bench_train
    from altr.data.__main__ import main as data_main
    from altr.eval.__main__ import main as eval_main
    from altr.pretrain.__main__ import main as pretrain_main
    from altr.reproduce import main as reproduce_main

    return {
        "altr.data check": lambda spec: data_main(["check", "--data-dir", spec]),
        "altr.eval": lambda spec: eval_main(["results.json", "--split", "val_seen", "--data-dir", spec]),
        "altr.pretrain": lambda spec: pretrain_main(["--data-dir", spec, "--out", "unused"]),
        "altr.agents train": lambda spec: agents_main(["train", "--agent", "sf", "--data-dir", spec, "--out", "unused"]),
        "altr.agents evaluate": lambda spec: agents_main(["evaluate", "run", "--split", "val_seen", "--data-dir", spec,
                                                          "--results", "r.json"]),
        "altr.bench agents": lambda spec: bench_agents.main(["--data-dir", spec]),
        "altr.bench core": lambda spec: bench_core.main(["--data-dir", spec]),
        "altr.bench mining": lambda spec: bench_mining.main(["--data-dir", spec]),
        "altr.bench train": lambda spec: bench_train.main(["--data-dir", spec]),
        "altr.reproduce": lambda spec: reproduce_main(["--data-dir", spec]),
    }


@pytest.mark.parametrize("command", sorted(_mains()))
@pytest.mark.parametrize("spec", ["embedded:huge", "no/such/dir"])
def test_every_command_rejects_a_bad_form_with_a_usage_error(command, spec, capsys):
    with pytest.raises(SystemExit) as exit_info:
        _mains()[command](spec)
    err = capsys.readouterr().err
    assert exit_info.value.code == 2, err
    assert "--data-dir" in err and "accepted forms" in err and "Traceback" not in err


def test_data_check_takes_each_form(smoke_data_dir, real_data_dir, capsys):
    from altr.data.__main__ import main

    assert main(["check", "embedded:smoke"]) == 0
    assert main(["check", "--data-dir", str(smoke_data_dir)]) == 0
    assert main(["check", "--data-dir", "real"]) == 0
    assert "train" in capsys.readouterr().out
    with pytest.raises(SystemExit):
        main(["check"])  # no data directory at all


def test_eval_takes_real_and_dir(real_data_dir, capsys):
    from altr.eval.__main__ import main

    fixture = real_data_dir / "eval_fixtures" / "val_seen_random_agent.json"
    assert main([str(fixture), "--split", "val_seen", "--data-dir", "real"]) == 0
    by_name = json.loads(capsys.readouterr().out)
    assert main([str(fixture), "--split", "val_seen", "--data-dir", str(real_data_dir)]) == 0
    assert json.loads(capsys.readouterr().out) == by_name


def test_bench_mining_runs_on_an_embedded_world(capsys):
    from altr.bench import mining

    assert mining.main(["--data-dir", "embedded:smoke", "--repeats", "1", "--threads", "1"]) == 0
    assert "altr_core" in capsys.readouterr().out


def test_pretrain_command_trains_on_an_embedded_world(tmp_path):
    # The command the README shows, in a fresh process (tiny sizes, a few steps).
    out = tmp_path / "run"
    command = [sys.executable, "-m", "altr.pretrain", "--data-dir", "embedded:smoke", "--scale", "smoke",
               "--out", str(out), "--steps", "2", "--set", "batch_instructions=4", "--set", "log_every=1",
               "--set", "checkpoint_every=2", "--set", "val_max_instructions=4", "--set", "progress=false",
               "--set", "text_hidden=8", "--set", "text_out=8", "--set", "visual_hidden=8",
               "--set", "attn_dim=8", "--set", "cross_dim=8"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    summary = json.loads(done.stdout)
    assert set(summary["val_auc"]) == {"val_seen", "val_unseen"}
    assert Path(summary["config"]["data_dir"]).is_relative_to(os.environ["ALTR_CACHE"])
    assert (out / "checkpoint.pt").is_file() and (out / "scalars.csv").is_file()
