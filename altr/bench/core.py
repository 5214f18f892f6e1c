"""`python -m altr.bench core`: the native graph core against networkx, scipy and plain Python
on the 90 real navigation graphs.

Rows, timed side by side in one run (best of `--repeats`, networkx once by default since it
takes seconds):
- all-pairs shortest paths over every scan: `altr_core._native._bench_all_pairs_checksum`
  (the shortest-path part of `load_world`, without JSON parsing) vs networkx `all_pairs_dijkstra_path_length`
  vs scipy `csgraph.shortest_path` (Dijkstra), each from prebuilt graphs; the sums of finite
  distances must agree;
- the eight metrics of the val_seen random agent (1,021 episodes): `altr_core.episode_metrics`
  vs a plain Python loop over the same precomputed distance matrices; the means must agree.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

import altr_core
from altr.data.locate import DATA_DIR_HELP, data_dir_argument, resolve_data_dir
from altr.eval import episode_scores, load_results, match_results, split_episodes
from altr_core._native import _bench_all_pairs_checksum


def best_time(fn: Callable[[], Any], repeats: int) -> tuple[tuple[float, float], Any]:
    """Fastest of `repeats` calls as (wall seconds, process CPU seconds over all threads) and
    the last result. CPU time is what to compare on a machine shared with other jobs."""
    wall, cpu, result = math.inf, math.inf, None
    for _ in range(max(1, repeats)):
        start, start_cpu = time.perf_counter(), time.process_time()
        result = fn()
        wall = min(wall, time.perf_counter() - start)
        cpu = min(cpu, time.process_time() - start_cpu)
    return (wall, cpu), result


def edge_lengths(world: altr_core.World, scan: str) -> tuple[np.ndarray, np.ndarray]:
    positions, edges = world.positions(scan), world.edges(scan)
    return edges, np.linalg.norm(positions[edges[:, 0]] - positions[edges[:, 1]], axis=1)


def networkx_apsp(graphs: list[Any]) -> float:
    import networkx as nx

    total = 0.0
    for g in graphs:
        for _, row in nx.all_pairs_dijkstra_path_length(g):
            total += sum(row.values())
    return total


def scipy_apsp(matrices: list[Any]) -> float:
    from scipy.sparse.csgraph import shortest_path

    total = 0.0
    for m in matrices:
        d = shortest_path(m, method="D", directed=False)
        total += float(d[np.isfinite(d)].sum())
    return total


def python_metrics(world: altr_core.World, episodes: list[Any], paths: list[list[str]]) -> dict:
    """The eight metrics in plain Python (the usual evaluator loop), distances precomputed."""
    tables = {}
    for scan in {e.scan for e in episodes}:
        index = {v: i for i, v in enumerate(world.viewpoints(scan))}
        edges, lengths = edge_lengths(world, scan)
        weight = {}
        for (a, b), w in zip(edges.tolist(), lengths.tolist(), strict=True):
            weight[a, b] = weight[b, a] = w
        tables[scan] = (index, weight, world.distances(scan).tolist())
    sums = dict.fromkeys(("PL", "NE", "SR", "OSR", "SPL", "nDTW", "SDTW", "CLS"), 0.0)
    for episode, path in zip(episodes, paths, strict=True):
        index, weight, dist = tables[episode.scan]
        p = [index[v] for v in path]
        r = [index[v] for v in episode.path]
        goal = r[-1]

        def length(nodes: list[int], weight: dict = weight) -> float:
            return sum(weight[a, b] for a, b in zip(nodes, nodes[1:], strict=False) if a != b)

        pl, ne = length(p), dist[p[-1]][goal]
        sp = dist[r[0]][goal]
        success = ne < 3.0
        collapsed = [v for k, v in enumerate(p) if k == 0 or v != p[k - 1]]
        table = [[math.inf] * (len(r) + 1) for _ in range(len(collapsed) + 1)]
        table[0][0] = 0.0
        for i in range(1, len(collapsed) + 1):
            for j in range(1, len(r) + 1):
                best = min(table[i - 1][j], table[i][j - 1], table[i - 1][j - 1])
                table[i][j] = dist[collapsed[i - 1]][r[j - 1]] + best
        ndtw = math.exp(-table[-1][-1] / (len(r) * 3.0))
        pc = sum(math.exp(-min(dist[u][v] for v in collapsed) / 3.0) for u in r) / len(r)
        epl = pc * length(r)
        denominator = epl + abs(epl - pl)
        sums["PL"] += pl
        sums["NE"] += ne
        sums["SR"] += success
        sums["OSR"] += min(dist[v][goal] for v in p) < 3.0
        sums["SPL"] += success * sp / max(pl, sp)
        sums["nDTW"] += ndtw
        sums["SDTW"] += success * ndtw
        sums["CLS"] += pc * (epl / denominator if denominator > 0 else 1.0)
    return {k: v / len(episodes) for k, v in sums.items()}


def run(data_dir: Path, repeats: int, networkx_repeats: int) -> list[dict]:
    import networkx as nx
    import scipy.sparse as sp

    load_s, world = best_time(lambda: altr_core.load_world(data_dir / "connectivity"), 3)
    graphs, matrices = [], []
    for scan in world.scans:
        edges, lengths = edge_lengths(world, scan)
        n = len(world.viewpoints(scan))
        g = nx.Graph()
        g.add_nodes_from(range(n))
        g.add_weighted_edges_from(
            zip(edges[:, 0].tolist(), edges[:, 1].tolist(), lengths.tolist(), strict=True)
        )
        graphs.append(g)
        matrices.append(sp.csr_matrix((lengths, (edges[:, 0], edges[:, 1])), shape=(n, n)))

    rust_s, rust_sum = best_time(lambda: _bench_all_pairs_checksum(world), repeats)
    nx_s, nx_sum = best_time(lambda: networkx_apsp(graphs), networkx_repeats)
    sc_s, sc_sum = best_time(lambda: scipy_apsp(matrices), repeats)
    for name, total in (("networkx", nx_sum), ("scipy", sc_sum)):
        if not math.isclose(total, rust_sum, rel_tol=1e-9):
            raise AssertionError(f"{name} distances sum to {total}, altr_core to {rust_sum}")

    episodes = split_episodes(data_dir, "val_seen")
    fixture = data_dir / "eval_fixtures" / "val_seen_random_agent.json"
    paths = match_results(episodes, load_results(fixture), split="val_seen")
    m_rust_s, scores = best_time(lambda: episode_scores(world, episodes, paths), repeats)
    m_py_s, py = best_time(lambda: python_metrics(world, episodes, paths), repeats)
    rust_means = {
        "PL": scores["path_length"].mean(),
        "SPL": scores["spl"].mean(),
        "nDTW": scores["ndtw"].mean(),
        "CLS": scores["cls"].mean(),
    }
    for key, value in rust_means.items():
        if not math.isclose(value, py[key], rel_tol=1e-9):
            raise AssertionError(f"{key}: altr_core {value} vs Python {py[key]}")

    apsp = "APSP, 90 scans"
    metrics = "metrics, val_seen random (1,021 ep.)"

    def row(task: str, impl: str, times: tuple[float, float], base: tuple[float, float]) -> dict:
        return {
            "task": task,
            "impl": impl,
            "wall_s": times[0],
            "cpu_s": times[1],
            "wall_ratio": times[0] / base[0],
            "cpu_ratio": times[1] / base[1] if base[1] > 0 else math.nan,
        }

    return [
        row("load_world (JSON + APSP)", "altr_core", load_s, load_s),
        row(apsp, "altr_core", rust_s, rust_s),
        row(apsp, "networkx", nx_s, rust_s),
        row(apsp, "scipy csgraph", sc_s, rust_s),
        row(metrics, "altr_core", m_rust_s, m_rust_s),
        row(metrics, "pure Python", m_py_s, m_rust_s),
    ]


def format_table(rows: list[dict]) -> str:
    header = (
        f"{'task':<38} {'implementation':<15} {'wall ms':>9} {'x altr_core':>11}"
        f" {'cpu ms':>9} {'x altr_core':>11}"
    )
    lines = [header, "-" * len(header)]
    for r in rows:
        lines.append(
            f"{r['task']:<38} {r['impl']:<15} {1e3 * r['wall_s']:>9.2f} {r['wall_ratio']:>10.1f}x"
            f" {1e3 * r['cpu_s']:>9.2f} {r['cpu_ratio']:>10.1f}x"
        )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m altr.bench core", description=__doc__)
    parser.add_argument("--data-dir", type=data_dir_argument, default="real",
                        help=f"{DATA_DIR_HELP} (default: real)")
    parser.add_argument("--repeats", type=int, default=20, help="best of N (default 20)")
    parser.add_argument("--networkx-repeats", type=int, default=1)
    parser.add_argument("--json", type=Path, default=None, help="also write the rows here")
    args = parser.parse_args(argv)
    data_dir = resolve_data_dir(args.data_dir)
    rows = run(data_dir, args.repeats, args.networkx_repeats)
    threads = os.environ.get("RAYON_NUM_THREADS", f"all ({os.cpu_count()} CPUs)")
    print(f"altr_core threads: {threads}; load average {os.getloadavg()[0]:.2f}")
    print(format_table(rows))
    if args.json:
        args.json.write_text(json.dumps({"threads": threads, "rows": rows}, indent=2))
    return 0
