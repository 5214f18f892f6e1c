"""`python -m altr.data check DATA_DIR`: validate a directory in the R2R layout and summarise it.

Problems (each names the file and record) make the check fail:
- a split file that does not parse, a duplicate path_id, an unknown scan or viewpoint;
- a path that is not a walk in its graph (consecutive viewpoints must be neighbours);
- split scans that leak: val_seen scans must be training scans, val_unseen / test scans (and
  the scans of augmented data) must not be;
- a path viewpoint without visual features (the inputs of the "objects" source, or the given
  feature store); for the "objects" source also a path viewpoint's annotation file that does
  not parse, and a missing or malformed room index (regions/);
- a missing or malformed vocabulary, a malformed word-vector pair in glove/.
Warnings (reported, not failing): e.g. a vocabulary file that is not the train-split rebuild.
"""

from __future__ import annotations

import statistics
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from altr.data.dataset import DataDir
from altr.data.features.objects import parse_bbox_file, read_room_index, read_room_labels
from altr.data.features.store import FeatureStore
from altr.data.glove import find_word_vector_sources, read_npy_vectors
from altr.data.records import PathRecord
from altr.data.vocab import Vocab, tokenize

MAX_LISTED = 25  # problems printed in full; the rest are counted


@dataclass
class CheckReport:
    root: Path
    problems: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def ok(self) -> bool:
        return not self.problems


def _summary(values: list[float]) -> dict[str, float]:
    if not values:
        return {"n": 0}
    return {
        "n": len(values),
        "mean": statistics.fmean(values),
        "min": min(values),
        "max": max(values),
    }


class _Graphs:
    """Per-scan viewpoint index, distances and degrees, computed once per scan."""

    def __init__(self, dd: DataDir):
        self.dd = dd
        self.world = dd.world
        self.scans = set(self.world.scans)
        self._index: dict[str, dict[str, int]] = {}
        self._distances: dict[str, np.ndarray] = {}

    def index(self, scan: str) -> dict[str, int]:
        if scan not in self._index:
            self._index[scan] = {vp: i for i, vp in enumerate(self.world.viewpoints(scan))}
        return self._index[scan]

    def distances(self, scan: str) -> np.ndarray:
        if scan not in self._distances:
            self._distances[scan] = np.asarray(self.world.distances(scan))
        return self._distances[scan]

    def degrees(self, scan: str) -> np.ndarray:
        """Neighbours per viewpoint (World.edges lists each undirected edge once)."""
        edges = np.asarray(self.world.edges(scan), dtype=np.int64).reshape(-1)
        return np.bincount(edges, minlength=len(self.index(scan)))

    def first_non_edge(self, scan: str, path: list[str]) -> int | None:
        """None if World.is_walk accepts `path` (known viewpoints), else the index i of the
        first step path[i] -> path[i+1] it rejects: is_walk decides pair by pair too, so
        asking it about the single steps finds the culprit without a second notion of edge."""
        if self.world.is_walk(scan, path):
            return None
        return next(
            i
            for i in range(len(path) - 1)
            if not self.world.is_walk(scan, [path[i], path[i + 1]])
        )


def _check_split(
    name: str, records: list[PathRecord], graphs: _Graphs, report: CheckReport, file: Path
) -> dict[str, Any]:
    edges: list[int] = []
    metres: list[float] = []
    tokens: list[int] = []
    detours = 0
    start_only = all(len(r.path) == 1 for r in records)
    for i, record in enumerate(records):
        where = f"{file}: record {i} (path_id {record.path_id})"
        tokens.extend(len(tokenize(text)) for text in record.instructions)
        if record.scan not in graphs.scans:
            report.problems.append(f"{where}: unknown scan {record.scan!r} (no connectivity graph)")
            continue
        index = graphs.index(record.scan)
        unknown = [vp for vp in record.path if vp not in index]
        if unknown:
            report.problems.append(
                f"{where}: viewpoint {unknown[0]!r} is not an included viewpoint of scan {record.scan!r}"
            )
            continue
        if start_only:
            continue
        bad = graphs.first_non_edge(record.scan, record.path)
        if bad is not None:
            report.problems.append(
                f"{where}: path is not a walk in scan {record.scan!r}: step {bad}: "
                f"{record.path[bad]!r} -> {record.path[bad + 1]!r} is not an edge"
            )
            continue
        edges.append(len(record.path) - 1)
        length = graphs.world.path_length(record.scan, record.path)
        metres.append(length)
        d = graphs.distances(record.scan)[index[record.path[0]], index[record.path[-1]]]
        detours += bool(length > d + 1e-6)
    return {
        "paths": len(records),
        "instructions": sum(len(r.instructions) for r in records),
        "scans": len({r.scan for r in records}),
        "start_only": start_only,
        "path_edges": _summary([float(e) for e in edges]),
        "path_metres": _summary(metres),
        "paths_not_shortest": detours,
        "instruction_tokens": _summary([float(t) for t in tokens]),
    }


def _check_scans(scans: dict[str, set[str]], report: CheckReport) -> None:
    train = scans.get("train")
    if train is None:
        return
    if "val_seen" in scans and not scans["val_seen"] <= train:
        extra = sorted(scans["val_seen"] - train)
        report.problems.append(
            f"R2R_val_seen.json: {len(extra)} scans are not training scans, e.g. {extra[0]!r}"
        )
    for name in sorted(scans):
        unseen_kind = name.startswith("val_unseen") or name.startswith("test")
        if unseen_kind and scans[name] & train:
            shared = sorted(scans[name] & train)
            report.problems.append(
                f"R2R_{name}.json: {len(shared)} scans are also training scans, e.g. {shared[0]!r}"
            )
    held_out = set().union(*(s for n, s in scans.items() if n.startswith(("val_unseen", "test"))))
    if "aug" in scans and scans["aug"] & held_out:
        leak = sorted(scans["aug"] & held_out)
        report.problems.append(
            f"R2R_aug.json: {len(leak)} scans are held-out (val_unseen/test) scans, e.g. {leak[0]!r}"
        )


def _check_features(
    dd: DataDir,
    splits: dict[str, list[PathRecord]],
    store: FeatureStore | None,
    report: CheckReport,
) -> None:
    needed = sorted({(r.scan, vp) for records in splits.values() for r in records for vp in r.path})
    if store is not None:
        missing = [key for key in needed if key not in store]
        label = repr(store)
        report.stats["features"] = {"source": label, "dim": store.dim, "viewpoints": len(store)}
    else:
        bbox_dir = dd.root / "REVERIE" / "BBox"
        regions_dir = dd.root / "regions"
        rooms_path = regions_dir / "house_panos_gt.json"
        if not bbox_dir.is_dir() or not rooms_path.is_file():
            report.problems.append(
                f"{dd.root}: no visual features: need REVERIE/BBox/ and regions/ for the 'objects' source (or pass --source)"
            )
            return
        present = {
            name[: -len(".json")]
            for name in (p.name for p in bbox_dir.iterdir())
            if name.endswith(".json")
        }
        missing = [(s, v) for s, v in needed if f"{s}_{v}" not in present]
        # parse what the objects source will read for the path viewpoints (~1 ms a file), so a
        # broken file fails here, naming it, rather than in the first feature build
        for scan, vp in needed:
            if f"{scan}_{vp}" in present:
                try:
                    parse_bbox_file(bbox_dir / f"{scan}_{vp}.json", vp)
                except (OSError, ValueError) as err:
                    report.problems.append(str(err))
        try:
            rooms = read_room_index(regions_dir, len(read_room_labels(regions_dir)))
        except (OSError, ValueError) as err:
            report.problems.append(str(err))
            rooms = None
        if rooms is not None:
            no_room = [(s, v) for s, v in needed if v not in rooms.get(s, {})]
            if no_room:
                report.problems.append(
                    f"{rooms_path}: no room label for {len(no_room)} path viewpoints, e.g. scan {no_room[0][0]!r} viewpoint {no_room[0][1]!r}"
                )
        label = f"objects inputs ({bbox_dir})"
        report.stats["features"] = {"source": label, "annotation_files": len(present)}
    if missing:
        scan, vp = missing[0]
        report.problems.append(
            f"{label}: no features for {len(missing)} path viewpoints, e.g. scan {scan!r} viewpoint {vp!r}"
        )
    report.stats["features"]["path_viewpoints_covered"] = len(needed) - len(missing)


def _check_vocab(dd: DataDir, report: CheckReport) -> None:
    path = dd.r2r_dir / "train_vocab.txt"
    if not path.is_file():
        report.problems.append(f"{path}: vocabulary file not found")
        return
    try:
        vocab = Vocab.load(path)
    except ValueError as err:
        report.problems.append(str(err))
        return
    report.stats["vocab_size"] = len(vocab)
    if "train" in dd.split_names():
        try:
            rebuilt = Vocab.build(t for r in dd.split("train") for t in r.instructions)
        except ValueError:
            return  # the split problem is reported already
        if set(rebuilt.tokens) != set(vocab.tokens):
            report.warnings.append(
                f"{path}: differs from the train-split rebuild (min_count 5): "
                f"{len(set(vocab.tokens) - set(rebuilt.tokens))} extra, {len(set(rebuilt.tokens) - set(vocab.tokens))} missing tokens"
            )
    for source in find_word_vector_sources(dd.root / "glove"):
        if source.suffix == ".npy":
            try:
                rows = read_npy_vectors(source)
            except (ValueError, OSError) as err:
                report.problems.append(str(err))
                continue
            report.stats.setdefault("word_vectors", {})[source.name] = len(rows)


def _graph_stats(graphs: _Graphs) -> dict[str, Any]:
    nodes = [len(graphs.index(scan)) for scan in sorted(graphs.scans)]
    degrees = [int(d) for scan in sorted(graphs.scans) for d in graphs.degrees(scan)]
    return {
        "houses": len(nodes),
        "nodes": sum(nodes),
        "nodes_per_house": _summary([float(n) for n in nodes]),
        "mean_degree": statistics.fmean(degrees) if degrees else 0.0,
        "isolated_nodes": sum(1 for d in degrees if d == 0),
    }


def check_data_dir(
    root: Path | str, source: str | None = None, path: Path | str | None = None
) -> CheckReport:
    """Validate `root`; `source`/`path` name a feature store to check coverage against
    (default: the inputs of the "objects" source)."""
    dd = DataDir(root)
    report = CheckReport(root=dd.root)
    try:
        graphs = _Graphs(dd)
    except (OSError, ValueError) as err:
        report.problems.append(f"{dd.connectivity_dir}: {err}")
        return report
    report.stats["graphs"] = _graph_stats(graphs)
    names = dd.split_names()
    if "train" not in names:
        report.problems.append(
            f"{dd.split_path('train')}: training split not found (present: {names})"
        )
    splits: dict[str, list[PathRecord]] = {}
    for name in names:
        try:
            splits[name] = dd.split(name)
        except (OSError, ValueError) as err:
            report.problems.append(str(err))
    report.stats["splits"] = {
        name: _check_split(name, records, graphs, report, dd.split_path(name))
        for name, records in splits.items()
    }
    _check_scans({name: {r.scan for r in records} for name, records in splits.items()}, report)
    store = None
    if source is not None:
        try:
            store = dd.features(source, path)
        except (OSError, ValueError, KeyError) as err:
            report.problems.append(f"features ({source}): {err}")
            return report
    _check_features(dd, splits, store, report)
    _check_vocab(dd, report)
    return report


def _fmt(summary: dict[str, float], digits: int = 1) -> str:
    if not summary.get("n"):
        return "-"
    return f"{summary['mean']:.{digits}f} (min {summary['min']:.{digits}f}, max {summary['max']:.{digits}f})"


def format_report(report: CheckReport) -> str:
    stats = report.stats
    lines = [f"data directory: {report.root}"]
    if "graphs" in stats:
        g = stats["graphs"]
        lines.append(
            f"graphs: {g['houses']} houses, {g['nodes']} viewpoints, nodes per house {_fmt(g['nodes_per_house'])}, "
            f"mean degree {g['mean_degree']:.2f}, {g['isolated_nodes']} viewpoints without edges"
        )
    for name, s in stats.get("splits", {}).items():
        line = f"split {name}: {s['paths']} paths, {s['instructions']} instructions, {s['scans']} scans"
        if s["start_only"]:
            line += " (start viewpoints only)"
        else:
            line += f"; path edges {_fmt(s['path_edges'])}, metres {_fmt(s['path_metres'], 2)}, {s['paths_not_shortest']} not shortest"
        lines.append(line + f"; instruction tokens {_fmt(s['instruction_tokens'])}")
    if "vocab_size" in stats:
        lines.append(f"vocabulary: {stats['vocab_size']} tokens")
    for name, n in stats.get("word_vectors", {}).items():
        lines.append(f"word vectors: glove/{name}: {n} rows")
    if "features" in stats:
        f = stats["features"]
        lines.append(
            f"features: {f['source']}: covers {f.get('path_viewpoints_covered', 0)} path viewpoints"
        )
    lines.extend(f"warning: {w}" for w in report.warnings)
    for problem in report.problems[:MAX_LISTED]:
        lines.append(f"PROBLEM: {problem}")
    if len(report.problems) > MAX_LISTED:
        lines.append(f"... and {len(report.problems) - MAX_LISTED} more problems")
    kinds = Counter(p.split(":")[0] for p in report.problems)
    lines.append(
        "OK" if report.ok else f"FAILED: {len(report.problems)} problems in {len(kinds)} files"
    )
    return "\n".join(lines)
