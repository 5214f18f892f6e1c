"""What every paper-table script shares: its options, the ordering checks that compare our
numbers with the paper's claims, and the writers for the CSV / markdown / environment files.

The ordering checks are pure functions over plain dicts, so they are tested on synthetic
numbers; a claim such as "CMA+NVS > CMA > NVS" is written as the pairs it implies,
(("cma+nvs", "cma"), ("cma", "nvs")), each read "first beats second".
"""

from __future__ import annotations

import argparse
import csv
import io
import json
import math
import os
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from altr.data.locate import (
    DATA_DIR_HELP,
    EMBEDDED_PREFIX,
    data_dir_argument,
    data_dir_label,
    resolve_data_dir,
)
from altr.paths import REPO_ROOT
from altr.training import resolve_device as resolve_device  # noqa: F401
from altr.training.launcher import FEATURES_HELP, default_scale, features_argument
from altr.training.provenance import environment as run_environment
from altr.training.provenance import git_revision as git_revision  # noqa: F401  (run_cache's)

RESULTS_DIR = REPO_ROOT / "results"
SPLITS = ("val_seen", "val_unseen")
DEFAULT_DATA_DIR = "embedded:default"
# --scale when none is given on data that is not a generated world (the real R2R data);
# the rule itself is altr.training.launcher.default_scale.
REAL_DATA_SCALE = "real_quick"


@dataclass(frozen=True)
class TableOptions:
    """Resolved command-line options of one table script (or of `altr.reproduce`)."""

    data_dir: Path
    out: Path
    cache_dir: Path
    scale: str = "default"
    seed: int = 0
    device: str = "cpu"
    fresh: bool = False  # retrain even when the run cache holds a matching run
    seeds: tuple[int, ...] = ()  # tables that judge claims over seeds train each row per seed
    augmented: Path | None = None  # the user's augmented R2R file, instead of our speaker's
    features: str = ""  # --features SOURCE[:PATH] for every stage ("" = each preset's own)

    def feature_overrides(self) -> dict[str, str]:
        """The feature fields every stage's config takes from --features (none when not given)."""
        from altr.training.launcher import feature_fields

        return feature_fields(self.features) if self.features else {}

    def all_seeds(self) -> tuple[int, ...]:
        """The seeds a table trains each row with: `seeds`, or just `seed`."""
        return self.seeds or (self.seed,)


def add_common_arguments(parser: argparse.ArgumentParser) -> None:
    from altr.pretrain.config import PRESETS

    parser.add_argument("--data-dir", type=data_dir_argument, default=DEFAULT_DATA_DIR,
                        help=f"{DATA_DIR_HELP} (default: %(default)s)")
    parser.add_argument("--scale", default=None, choices=tuple(PRESETS),
                        help="budget of every stage (default: 'default' on a generated world, "
                             f"'{REAL_DATA_SCALE}' on other data)")
    parser.add_argument("--features", type=features_argument, metavar="SOURCE[:PATH]",
                        help=f"{FEATURES_HELP}; every stage (default: each scale's own)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--seeds", type=parse_seeds, default=(),
                        help="comma-separated seeds: Tables 1 and 3 pre-train every row once per seed, "
                             "Tables 5 and 6 train every agent once per seed (warm starting from the "
                             "pre-training at --seed); all report mean and spread (default: --seed only)")
    parser.add_argument("--out", type=Path, default=None,
                        help="output directory (default: results/<table>/ in the repository)")
    parser.add_argument("--cache", type=Path, default=None,
                        help="run cache directory (default: results/runs/ in the repository)")
    parser.add_argument("--device", default="auto", help="torch device, or 'auto'")
    parser.add_argument("--fresh", action="store_true", help="retrain even if cached")
    parser.add_argument("--augmented", type=Path, default=None,
                        help="an augmented instruction set in the R2R JSON format (e.g. Fried et al.'s "
                             "R2R_literal_speaker_data_augmentation_paths.json) for Table 2 and ALTR's "
                             "training data, instead of the one our speaker writes (default)")


def parse_table_options(argv: Sequence[str] | None, table: str, module: str,
                        description: str) -> TableOptions:
    """The options of a single table script; its outputs go to `--out` or results/<table>/."""
    parser = argparse.ArgumentParser(prog=f"python -m {module}", description=description)
    add_common_arguments(parser)
    args = parser.parse_args(argv)
    return TableOptions(
        data_dir=resolve_data_dir(args.data_dir),
        out=(args.out or RESULTS_DIR / table).resolve(),
        cache_dir=(args.cache or RESULTS_DIR / "runs").resolve(),
        scale=scale_argument(args.scale, args.data_dir),
        seed=args.seed,
        device=resolve_device(args.device),
        fresh=args.fresh,
        seeds=args.seeds,
        augmented=augmented_argument(args.augmented),
        features=features_spec(args.features),
    )


def scale_argument(scale: str | None, data_dir: str) -> str:
    """--scale, else the default of the data named by --data-dir (altr.training.launcher's one
    rule: "default" for a generated world, REAL_DATA_SCALE for any other data)."""
    if scale is not None:
        return scale
    if str(data_dir).startswith(EMBEDDED_PREFIX):
        return "default"
    return default_scale(resolve_data_dir(data_dir))


def features_spec(fields: dict[str, str] | None) -> str:
    """The --features fields back as their spec ("" when not given), paths absolute."""
    if not fields:
        return ""
    return fields["feature_source"] + (f":{fields['feature_path']}" if fields["feature_path"] else "")


def augmented_argument(path: Path | None) -> Path | None:
    """--augmented resolved, or an error naming it when it is not a file."""
    if path is None:
        return None
    if not path.is_file():
        raise SystemExit(f"error: --augmented {path}: no such file")
    return path.resolve()


def parse_seeds(spec: str) -> tuple[int, ...]:
    try:
        seeds = tuple(int(s) for s in spec.split(",") if s.strip())
    except ValueError:
        raise argparse.ArgumentTypeError(f"--seeds must be comma-separated integers, got {spec!r}") from None
    if not seeds or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"--seeds needs distinct integers, got {spec!r}")
    return seeds


def mean_and_spread(values: Sequence[float]) -> tuple[float, float]:
    """Mean and sample standard deviation (0 for a single value) of per-seed numbers."""
    if not values:
        raise ValueError("mean_and_spread: no values")
    mean = sum(values) / len(values)
    if len(values) == 1:
        return mean, 0.0
    return mean, math.sqrt(sum((v - mean) ** 2 for v in values) / (len(values) - 1))


def per_seed_auc(records: Mapping[Any, Sequence[Any]], name_of) -> list[dict[str, dict[str, float]]]:
    """[{split: {row name: AUC %}} for each seed] of {row key: [run record per seed]}, the
    seeds in the order trained; `name_of(row key)` names a row."""
    n_seeds = len(next(iter(records.values())))
    return [{split: {name_of(key): as_percent(runs[i].val_auc[split], f"{name_of(key)} {split}")
                     for key, runs in records.items()} for split in SPLITS} for i in range(n_seeds)]


def add_seed_columns(row: dict[str, Any], name: str, per_seed: Sequence[Mapping[str, Mapping[str, float]]],
                     ours: dict[str, dict[str, float]]) -> None:
    """ours_<split> (mean over seeds) and ours_<split>_sd (sample sd) of row `name`, also
    recorded in ours[split][name] for the ordering checks."""
    for split in SPLITS:
        mean, spread = mean_and_spread([values[split][name] for values in per_seed])
        ours[split][name] = row[f"ours_{split}"] = mean
        row[f"ours_{split}_sd"] = spread


def seed_verdicts(claim_pairs: Sequence[tuple[str, str]], per_seed: Sequence[Mapping[str, float]]) -> str:
    """'k of n seeds' for which an ordering claim holds, for the notes of a table."""
    held = sum(ordering_holds(values, claim_pairs) for values in per_seed)
    return f"{held} of {len(per_seed)} seeds"


# ----------------------------------------------------------------------------- orderings


@dataclass(frozen=True)
class OrderingCheck:
    """One claim of the paper, tested on the paper's numbers and on ours.

    `margin` is min(first - second) over the claim's pairs: positive when the claim holds,
    and how close it came otherwise (small margins on a small world are noise)."""

    claim: str
    split: str
    paper_holds: bool
    ours_holds: bool
    paper_margin: float  # nan where the paper's claim is qualitative (Figure 3)
    ours_margin: float
    margin_format: str = "+.1f"


def ordering_margin(values: Mapping[str, float], pairs: Sequence[tuple[str, str]]) -> float:
    """min over pairs (a, b) of values[a] - values[b]; the claim "a beats b for every pair"
    holds exactly when this is > 0 (ties do not count as beating)."""
    if not pairs:
        raise ValueError("an ordering claim needs at least one (better, worse) pair")
    margins = []
    for better, worse in pairs:
        for name in (better, worse):
            if name not in values:
                raise KeyError(f"ordering check: no value for {name!r} (have {sorted(values)})")
            if not math.isfinite(values[name]):
                raise ValueError(f"ordering check: value for {name!r} is {values[name]}")
        margins.append(values[better] - values[worse])
    return min(margins)


def ordering_holds(values: Mapping[str, float], pairs: Sequence[tuple[str, str]]) -> bool:
    return ordering_margin(values, pairs) > 0.0


def chain(*names: str) -> tuple[tuple[str, str], ...]:
    """`chain("a", "b", "c")` is the claim a > b > c as pairs ((a, b), (b, c))."""
    if len(names) < 2:
        raise ValueError("a chain needs at least two names")
    return tuple(zip(names[:-1], names[1:], strict=False))


def check_ordering(claim: str, split: str, pairs: Sequence[tuple[str, str]],
                   paper: Mapping[str, float], ours: Mapping[str, float]) -> OrderingCheck:
    paper_margin = ordering_margin(paper, pairs)
    ours_margin = ordering_margin(ours, pairs)
    return OrderingCheck(claim=claim, split=split, paper_holds=paper_margin > 0,
                         ours_holds=ours_margin > 0, paper_margin=paper_margin,
                         ours_margin=ours_margin)


# ------------------------------------------------------------------------------- results


@dataclass
class TableResult:
    """A finished table: rows are dicts over `columns` (numbers as floats, percentages for
    AUC), plus the ordering checks, free-text notes and the runs it used."""

    name: str
    title: str
    columns: list[str]
    rows: list[dict[str, Any]]
    checks: list[OrderingCheck] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    runs: list[dict[str, Any]] = field(default_factory=list)
    files: dict[str, Path] = field(default_factory=dict)
    wall_s: float = 0.0
    # A narrower view for the markdown (e.g. "ours (paper)" cells); the CSV keeps `columns`.
    markdown_columns: list[str] | None = None
    markdown_rows: list[dict[str, Any]] | None = None

    def markdown(self) -> str:
        return render_markdown(self)


def format_cell(value: Any) -> str:
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.1f}"
    if value is None:
        return "-"
    return str(value)


def markdown_table(columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> str:
    lines = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    for row in rows:
        lines.append("| " + " | ".join(format_cell(row.get(c)) for c in columns) + " |")
    return "\n".join(lines)


def _verdict(holds: bool, margin: float, margin_format: str) -> str:
    if math.isnan(margin):
        return f"{format_cell(holds)} (qualitative)"
    return f"{format_cell(holds)} ({margin:{margin_format}})"


def checks_markdown(checks: Sequence[OrderingCheck]) -> str:
    rows = [{"claim": c.claim, "split": c.split,
             "paper holds": _verdict(c.paper_holds, c.paper_margin, c.margin_format),
             "ours holds": _verdict(c.ours_holds, c.ours_margin, c.margin_format)}
            for c in checks]
    return markdown_table(["claim", "split", "paper holds", "ours holds"], rows)


def render_markdown(result: TableResult, heading_level: int = 2) -> str:
    columns, rows = result.columns, result.rows
    if result.markdown_columns is not None and result.markdown_rows is not None:
        columns, rows = result.markdown_columns, result.markdown_rows
    parts = [f"{'#' * heading_level} {result.title}", "", markdown_table(columns, rows)]
    if result.checks:
        parts += ["", "Orderings claimed by the paper (in brackets: the smallest winning gap; "
                  "negative when the claim fails):", "", checks_markdown(result.checks)]
    if result.notes:
        parts += [""] + [f"- {note}" for note in result.notes]
    if result.runs:
        parts += ["", "Runs: " + ", ".join(
            f"{r['label']} {r['wall_s']:.0f} s{' (cached)' if r['reused'] else ''}"
            for r in result.runs)]
    return "\n".join(parts) + "\n"


def atomic_write_text(path: Path, text: str) -> None:
    """Write `text` to `path` through a temporary file and a rename, so a killed run leaves
    either the old file or the new one, never half a table."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def write_csv(path: Path, columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> None:
    """Numbers are written at full precision (the markdown rounds, the CSV does not)."""
    handle = io.StringIO(newline="")
    writer = csv.DictWriter(handle, fieldnames=list(columns), extrasaction="raise")
    writer.writeheader()
    for row in rows:
        writer.writerow({c: ("" if row.get(c) is None else row.get(c)) for c in columns})
    atomic_write_text(path, handle.getvalue())


def environment(options: TableOptions) -> dict[str, Any]:
    """`altr.training.environment` of this process plus the table options; paths are named
    without machine paths (data by its `--data-dir` form, the run cache relative to out)."""
    return {
        **run_environment(options.device),
        "seed": options.seed,
        "seeds": list(options.all_seeds()),
        "scale": options.scale,
        "data_dir": data_dir_label(options.data_dir),
        "run_cache": _relative(options.cache_dir, options.out),
    }


def _relative(path: Path, start: Path) -> str:
    try:
        return os.path.relpath(Path(path).resolve(), Path(start).resolve())
    except ValueError:  # another drive (Windows)
        return Path(path).name


def write_table(result: TableResult, options: TableOptions) -> TableResult:
    """Write <out>/<name>.csv, <name>.md and environment.json (with wall time per run)."""
    out = options.out
    out.mkdir(parents=True, exist_ok=True)
    csv_path, md_path, env_path = (out / f"{result.name}.csv", out / f"{result.name}.md",
                                   out / "environment.json")
    write_csv(csv_path, result.columns, result.rows)
    atomic_write_text(md_path, result.markdown())
    env = environment(options)
    runs = [{**run, "checkpoint": _relative(run["checkpoint"], out)} if "checkpoint" in run else run
            for run in result.runs]
    env.update(table=result.name, table_wall_s=result.wall_s, runs=runs)
    atomic_write_text(env_path, json.dumps(env, indent=2, sort_keys=True, default=str) + "\n")
    result.files.update(csv=csv_path, markdown=md_path, environment=env_path)
    return result


def as_percent(auc: float, what: str) -> float:
    """The trainer reports AUC in [0, 1]; tables use the paper's percentages."""
    if not (math.isfinite(auc) and 0.0 <= auc <= 1.0):
        raise ValueError(f"{what}: AUC {auc!r} is not a number in [0, 1]")
    return 100.0 * auc
