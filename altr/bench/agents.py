"""Navigation-agent throughput: episodes per second and the environment's share of a
training step, with the native batched candidate lookup (`altr_core.World.candidates`) and,
side by side, a pure-Python lookup over the same graphs (positions and adjacency read once,
one Python loop per neighbour per step, as VLN code without a core does).

    python -m altr.bench agents [--data-dir embedded:smoke] [--agent rcm] [--steps 20] [--batch 32]
        [--scale real_quick] [--set text_hidden=256 ...]

Two measurements per lookup: (1) environment only: teacher-forced episodes through the
environment (no model), episodes per second; (2) training: `--steps` training steps of the
navigator of `--scale` (`AgentTask`, its features and tower sizes, `--set` overriding any
field), episodes per second on one thread and the environment's share of the step.
"""

from __future__ import annotations

import argparse
import math
import time
from types import SimpleNamespace

import numpy as np

from altr.agents.env import Episode, PanoramicEnv


class PythonCandidatesEnv(PanoramicEnv):
    """The environment with its candidate lookup done in plain Python."""

    def _graph(self, scan: str):
        cache = self.__dict__.setdefault("_py_graphs", {})
        if scan not in cache:
            ids = self.world.viewpoints(scan)
            pos = self.world.positions(scan).tolist()
            adj: dict[int, list[int]] = {i: [] for i in range(len(ids))}
            for a, b in self.world.edges(scan).tolist():
                adj[a].append(b)
                adj[b].append(a)
            cache[scan] = ({vp: i for i, vp in enumerate(ids)}, pos, {i: sorted(n) for i, n in adj.items()})
        return cache[scan]

    def candidates(self, scans, viewpoints, headings):
        rows = []
        for scan, vp, heading in zip(scans, viewpoints, headings, strict=True):
            index, pos, adj = self._graph(scan)
            here = pos[index[vp]]
            row = []
            for j in adj[index[vp]]:
                dx, dy, dz = (pos[j][k] - here[k] for k in range(3))
                h = math.atan2(dx, dy) % (2 * math.pi)
                e = math.atan2(dz, math.hypot(dx, dy))
                rel = (h - heading) % (2 * math.pi)
                rel = rel - 2 * math.pi if rel > math.pi else rel
                level = min(2, max(0, int(math.floor(e / (math.pi / 6) + 0.5)) + 1))
                view = 12 * level + int(math.floor(h / (math.pi / 6) + 0.5)) % 12
                row.append((j, rel, h, e, math.sqrt(dx * dx + dy * dy + dz * dz), view))
            rows.append(row)
        width = max((len(r) for r in rows), default=0)
        shape = (len(rows), width)
        out = SimpleNamespace(index=np.full(shape, -1, np.int64), heading=np.zeros(shape),
                              absolute_heading=np.zeros(shape), elevation=np.zeros(shape),
                              distance=np.zeros(shape), view_index=np.full(shape, -1, np.int64),
                              mask=np.zeros(shape, bool))
        for b, row in enumerate(rows):
            for k, (j, rel, h, e, d, view) in enumerate(row):
                out.index[b, k], out.heading[b, k], out.absolute_heading[b, k] = j, rel, h
                out.elevation[b, k], out.distance[b, k], out.view_index[b, k], out.mask[b, k] = e, d, view, True
        return out


def env_only(env: PanoramicEnv, instructions, batch: int, rounds: int) -> float:
    """Teacher-forced episodes per second through the environment alone."""
    start, episodes = time.perf_counter(), 0
    for r in range(rounds):
        chunk = [instructions[(r * batch + i) % len(instructions)] for i in range(batch)]
        obs = env.reset([Episode.from_instruction(i) for i in chunk])
        while not env.done:
            assert obs.teacher is not None
            obs = env.step(obs.teacher)
        episodes += len(chunk)
    return episodes / (time.perf_counter() - start)


def lookup_us(env: PanoramicEnv, instructions, batch: int, repeats: int = 200) -> float:
    """Microseconds per batched candidate lookup of `batch` start viewpoints."""
    chunk = [instructions[i % len(instructions)] for i in range(batch)]
    scans, vps, headings = [i.scan for i in chunk], [i.path[0] for i in chunk], [i.heading for i in chunk]
    env.candidates(scans, vps, headings)
    start = time.perf_counter()
    for _ in range(repeats):
        env.candidates(scans, vps, headings)
    return 1e6 * (time.perf_counter() - start) / repeats


def training(cfg, env_class, steps: int) -> tuple[float, float]:
    from altr.agents.trainer import AgentTask
    from altr.training import Distributed, torch_threads

    with torch_threads(cfg.threads):
        return _training(AgentTask(cfg, Distributed("cpu")), env_class, steps)


def _training(task, env_class, steps: int) -> tuple[float, float]:
    task.build(None)
    old = task.agent_data.env
    task.agent_data.env = env_class(old.world, old.lookup.table, max_steps=old.max_steps)
    totals = {"episodes": 0.0, "step_s": 0.0, "env_s": 0.0}
    for _ in range(steps):
        row = task.train_step()
        for k in totals:
            totals[k] += row[k]
    return totals["episodes"] / totals["step_s"], totals["env_s"] / totals["step_s"]


def main(argv: list[str] | None = None) -> int:
    from altr.agents.config import AgentConfig
    from altr.data import DataDir, FeatureTable, resolve_data_dir
    from altr.data.locate import DATA_DIR_HELP, data_dir_argument

    parser = argparse.ArgumentParser(prog="python -m altr.bench agents", description=__doc__.split("\n\n")[0])
    parser.add_argument("--data-dir", type=data_dir_argument, default="embedded:smoke", help=DATA_DIR_HELP)
    parser.add_argument("--agent", choices=("sf", "rcm"), default="sf")
    parser.add_argument("--steps", type=int, default=10)
    parser.add_argument("--batch", type=int, default=32)
    parser.add_argument("--rounds", type=int, default=10)
    parser.add_argument("--scale", default="smoke", help="the AgentConfig preset whose navigator is timed")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="any other AgentConfig field")
    args = parser.parse_args(argv)
    import json

    overrides = {}
    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            parser.error(f"--set expects KEY=VALUE, got {item!r}")
        try:
            overrides[key] = json.loads(value)
        except json.JSONDecodeError:
            overrides[key] = value
    root = resolve_data_dir(args.data_dir)
    data = DataDir(root)
    instr = data.instructions("train")
    base = AgentConfig.preset(args.scale, agent=args.agent, **overrides)
    table = FeatureTable(data.features(base.feature_source, base.feature_path or None), data.world,
                         sorted({i.scan for i in instr}), 1024)
    rows = []
    for name, cls in (("native", PanoramicEnv), ("python", PythonCandidatesEnv)):
        env = cls(data.world, table, max_steps=20)
        env_only(env, instr, args.batch, 1)  # warm the caches
        eps_env = env_only(env, instr, args.batch, args.rounds)
        cfg = AgentConfig.preset(args.scale, agent=args.agent, data_dir=str(root), out_dir="unused", progress=False,
                                 batch_size=args.batch, val_splits=(), threads=1, **overrides)
        eps_train, share = training(cfg, cls, args.steps)
        rows.append((name, eps_env, eps_train, share, lookup_us(env, instr, args.batch)))
    print(f"agents benchmark on {root} ({args.agent}, scale {args.scale} {overrides or ''}, {base.feature_source} "
          f"features, towers text {base.text_hidden}x{base.text_layers}/{base.text_out} visual "
          f"{base.visual_hidden}x{base.visual_layers}, batch {args.batch}, {args.steps} training steps, one thread)")
    print(f"{'candidates':<11} {'lookup us/batch':>16} {'env-only eps/s':>15} {'training eps/s':>15} {'env share':>10}")
    for name, eps_env, eps_train, share, us in rows:
        print(f"{name:<11} {us:>16.1f} {eps_env:>15.1f} {eps_train:>15.1f} {100 * share:>9.1f}%")
    native, python = rows
    print(f"native / python: lookup {python[4] / native[4]:.2f}x faster, env-only {native[1] / python[1]:.2f}x, "
          f"training {native[2] / python[2]:.2f}x; "
          f"environment share {100 * native[3]:.1f}% (native) vs {100 * python[3]:.1f}% (python)")
    return 0
