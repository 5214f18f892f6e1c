"""`docs/results/README.md`: one entry per results directory, saying what it holds, the
command that made it, and, read from its files, the scale, the seeds and the revisions that
trained its runs. A directory without an entry in `ENTRIES` (or an entry without a directory)
is an error, so the index cannot fall behind the folder.

    python -m paper_tables.results_index [--check]
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import dataclass
from pathlib import Path

from altr.paths import REPO_ROOT
from paper_tables.generated import write_or_check

RESULTS = REPO_ROOT / "docs" / "results"
# What a clone carries under docs/results/ (tracked files), and the rule that keeps it there.
BUDGET_MB = 300
WEIGHT_POLICY = (f"Weight budget: the tracked files under docs/results/ stay below {BUDGET_MB} MB (a test checks it). "
                 "Weights (checkpoint.pt, a pre-training's encoders/) are kept for the first seed of a row that the "
                 "README's verdict table or a study manifest (study.json) names, unless the manifest marks the row "
                 "`\"weights\": false` (a grid point), and for every pre-training (the input "
                 "of a warm start); every other run is released with its results files, curve and release.json "
                 "(`python -m altr.agents release RUN --no-weights`, which `python -m paper_tables.study train` does).")
FIGURE_POLICY = ("Figures: every figure3.png and figure4.png is drawn by today's plotting code from the files committed "
                 "beside it (the alignment matrices, the example episodes and their counts): "
                 "`python -m paper_tables.redraw FOLDER` draws them again, and a test checks that the committed ones "
                 "are what it draws. A run's learning-curve PNG (curves/<run>.png) is drawn from its scalars.csv, "
                 "which lives in the run cache and is not committed, so it keeps the plotting of its reproduction.")
JOBS_POLICY = ("Whole jobs: jobs.json records the latest successful `make run` and `make test` timed by "
               "`python3 -m paper_tables.timed_job -- COMMAND`; docs/measured-times.md lists them beside every "
               "release's wall time.")


@dataclass(frozen=True)
class Entry:
    holds: str
    command: str
    supersedes: str = ""


ENTRIES: dict[str, Entry] = {
    "real-plasticity": Entry(
        "Why the warm start loses: RCM without pre-training, warm-started from CMA+NVS (9 PS negatives of 10) as "
        "pre-trained, and under three plasticity controls (norm-matched, shrink-and-perturb, relative rates), every "
        "run with its learning curve (curve.csv) and encoder diagnostics; views whose object names read the train "
        "vocabulary only. The rows, seeds and comparisons are declared in study.json; `python -m paper_tables.study "
        "status` lists what is released, VERDICT.md and curves.png come from `python -m paper_tables.study verdict`.",
        "python -m paper_tables.study train ROW --seed S --runs-dir RUNS"),
    "real-transfer": Entry(
        "The transfer test on the line-of-sight agents: real-scale CMA+NVS and CMA pre-training on the same views, "
        "RCM warm-started from CMA+NVS under the warm-start recipes, over seeds, and the paired verdicts "
        "(VERDICT.md, from `python -m paper_tables.transfer_verdict`). The rows (each with the paper's row of the "
        "same setting), seeds and comparisons are declared in study.json; the cold rows are the releases of "
        "real-agents-line-of-sight. Its views named objects with the trainval vocabulary, before releases recorded "
        "their feature build, so new runs go to real-plasticity.",
        "python -m altr.agents train --agent rcm --scale real --data-dir real --out RUN --seed S --warm-start both "
        "--pretrained PRETRAIN_RUN --recipe RECIPE",
        "real-agents (its warm-start verdict was on the earlier agents)"),
    "real-agents-line-of-sight": Entry(
        "RCM (3 seeds) and the Speaker-Follower (2 seeds) without pre-training on the line-of-sight views, with "
        "weights, and the ablation runs of the agent changes (seed 0).",
        "python -m altr.agents train --agent rcm|sf --scale real --data-dir real --out RUN --seed S",
        "real-agents (as the no-pre-training baselines)"),
    "real-agents": Entry(
        "The earlier agents (grounded views, decision before the state update, 5,000 steps): RCM without "
        "pre-training and ALTR over 2 seeds, Table 6 and Figure 4 at seed 0.",
        "python -m altr.reproduce --data-dir real --scale real --seed 0 --seeds 0,1 --tables ws,4,fig4"),
    "real-augmented": Entry(
        "Table 2 (RCM on CMA-ranked speaker data, 2 seeds) and Table 4 (ALTR on train + augmented data) at the "
        "real scale, earlier agents.",
        "python -m altr.reproduce --data-dir real --scale real --seeds 0,1 --tables 2,4"),
    "real-quick": Entry(
        "Tables 1 and 3, Figure 3 and the pre-training ablation over 3 seeds at real_quick (half an epoch).",
        "python -m altr.reproduce --data-dir real --scale real_quick --seeds 0,1,2 --tables 1,3,fig3,ablation"),
    "real-quick-all": Entry(
        "Every table and figure in one command at real_quick, seed 0 (earlier agents and grounded views).",
        "python -m altr.reproduce --data-dir real --jobs 2"),
    "real-scale": Entry(
        "CMA+NVS and PS-only CMA pre-training at the real scale on the grounded views (seed 0), and Figure 3 "
        "from them.",
        "python -m altr.pretrain --scale real --tasks cma,nvs --negatives ps,pr,rw --data-dir real --seed 0 --out RUN"),
    "embedded-default": Entry(
        "Every table and figure on the generated world, seed 0 (what `make run` writes).",
        "make run"),
}


def _json_files(folder: Path) -> list[dict]:
    out = []
    for path in sorted(folder.rglob("*.json")):
        if path.name.startswith("results_") or ".results_" in path.name:
            continue  # official results files: trajectories, no provenance
        try:
            data = json.loads(path.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError):
            continue
        if isinstance(data, dict):
            out.append(data)
    return out


def provenance(folder: Path) -> dict[str, list]:
    """Scales, seeds and training revisions named by the JSON files under `folder`."""
    scales, seeds, revisions = set(), set(), set()
    for data in _json_files(folder):
        config: dict = data["config"] if isinstance(data.get("config"), dict) else {}
        for source in (data, config):
            if isinstance(source.get("scale"), str):
                scales.add(source["scale"])
        for seed in [data.get("seed"), config.get("seed"), *(data.get("seeds") or [])]:
            if isinstance(seed, int):
                seeds.add(seed)
        for revision in (data.get("git_revision"), data.get("trained_at_git")):
            if isinstance(revision, str):
                revisions.add(revision[:7] + ("+dirty" if revision.endswith("+dirty") else ""))
        for run in data.get("runs") or []:
            git = run.get("git") if isinstance(run, dict) else None
            if isinstance(git, dict) and git.get("revision"):
                revisions.add(git["revision"][:7] + ("+dirty" if git.get("dirty") else ""))
    return {"scales": sorted(scales), "seeds": sorted(seeds), "revisions": sorted(revisions)}


def tracked_megabytes() -> float:
    """The size of the files git tracks under docs/results/, in MB."""
    import subprocess

    listed = subprocess.run(["git", "ls-files", "-z", "--", str(RESULTS)], cwd=REPO_ROOT, check=True,
                            capture_output=True).stdout.decode().split("\0")
    return sum((REPO_ROOT / name).stat().st_size for name in listed if name and (REPO_ROOT / name).is_file()) / 1e6


def directories() -> list[str]:
    return sorted(p.name for p in RESULTS.iterdir() if p.is_dir())


def build() -> str:
    present = set(directories())
    missing, stale = sorted(present - set(ENTRIES)), sorted(set(ENTRIES) - present)
    if missing or stale:
        raise ValueError(f"docs/results: directories without an entry in paper_tables.results_index.ENTRIES "
                         f"{missing}; entries without a directory {stale}")
    lines = ["# Results", "",
             "Every directory of measured results, newest study first. Generated by "
             "`python -m paper_tables.results_index` (a test checks it); scale, seeds and training revisions are "
             "read from each directory's JSON files. Commands name placeholders in capitals (RUN: an output "
             "directory of your choice).", "", WEIGHT_POLICY, "", FIGURE_POLICY, "", JOBS_POLICY, ""]
    for name, entry in ENTRIES.items():
        facts = provenance(RESULTS / name)
        lines += [f"## [{name}]({name}/)", "", entry.holds, "",
                  f"- command: `{entry.command}`",
                  f"- scale: {', '.join(facts['scales']) or '-'}; seeds: {', '.join(map(str, facts['seeds'])) or '-'}",
                  f"- trained at: {', '.join(facts['revisions']) or '-'}"]
        if entry.supersedes:
            lines.append(f"- supersedes: {entry.supersedes}")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m paper_tables.results_index", description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="exit 1 when docs/results/README.md is not current")
    args = parser.parse_args(argv)
    try:
        text = build()
    except ValueError as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return write_or_check(RESULTS / "README.md", text, "python -m paper_tables.results_index", check=args.check)


if __name__ == "__main__":
    sys.exit(main())
