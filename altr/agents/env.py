"""A batched panoramic environment over the navigation graphs (no simulator).

An episode is an R2R instruction: scan, start viewpoint, start heading and (outside the test
split) the goal. At every step each agent sees

- the 36 view features (36, D) of its viewpoint and their orientations relative to its
  heading (the package's view convention, `altr.data.orientation`: the heading on arrival,
  the R2R item's `heading` at t = 0);
- its candidates (the navigable directions, from the batched native call
  `altr_core.World.candidates`): the view each falls in, its orientation
  [sin d, cos d, sin e, cos e] (d = heading relative to the agent's, e = elevation), its
  distance, padded to the widest agent with a mask;
- the teacher action: the next hop of a shortest path to the goal, or STOP at the goal.

Actions are `STOP` (-1) or a candidate column k. Moving to candidate k sets the agent's
heading to the direction of that move (so the next step's views are relative to the arrival
heading, as in pre-training). An episode ends when the agent stops or after `max_steps`
moves (the step limit; the agent then stands where it is, as if it had stopped).

Rewards are Eq. 14, from `altr_core.step_rewards` over the finished trajectories
(`rewards()`): one reward per action, r_t = d(s_t, g) - d(s_{t+1}, g) for a move and the
success indicator 1[d(s_T, g) < 3 m] for the final STOP (the official SR's strict test). An episode cut by the step limit
took no STOP: its last move's reward also receives the terminal success indicator, so the
return of every episode includes it.

Everything per step is arrays over the batch; the only per-agent Python work is building the
string lists the native calls take.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

import altr_core
from altr.data.orientation import relative_view_orientations
from altr.eval.metrics import SUCCESS_DISTANCE

HEADING_DECIMALS = 4  # 0.0001 rad in results files: no metric reads headings, they only cost bytes
STOP = -1


@dataclass(frozen=True)
class Episode:
    """What the environment needs of one instruction; `goal` None for the test split."""

    instr_id: str
    scan: str
    start: str
    heading: float
    goal: str | None = None

    @classmethod
    def from_instruction(cls, instruction, with_goal: bool = True) -> Episode:
        """From an `altr.data.Instruction` (goal = the reference path's last viewpoint)."""
        path = instruction.path
        return cls(instruction.instr_id, instruction.scan, path[0], float(instruction.heading),
                   path[-1] if with_goal else None)


@dataclass
class Observation:
    """One step of B agents; K = the widest candidate list of the batch."""

    features: np.ndarray  # (B, 36, D) float32 views of each agent's viewpoint
    orientations: np.ndarray  # (B, 36, 4) float32, relative to each agent's heading
    candidate_view: np.ndarray  # (B, K) int64 view index of each candidate (0 where padded)
    candidate_orientation: np.ndarray  # (B, K, 4) float32 [sin d, cos d, sin e, cos e]
    candidate_distance: np.ndarray  # (B, K) float32 metres
    candidate_mask: np.ndarray  # (B, K) bool
    teacher: np.ndarray | None  # (B,) int64 candidate column or STOP; None without goals
    active: np.ndarray  # (B,) bool: still acting (not stopped, under the step limit)
    step: int


class FeatureLookup:
    """(scan, viewpoint index) -> (36, D) features, through a `FeatureTable`: with the table in
    memory, one array gather per step (each scan's table rows are laid end to end once, so an
    agent's row is `base[scan] + viewpoint index`)."""

    def __init__(self, table, world: altr_core.World):
        self.table = table
        self.world = world
        self.dim = int(table.dim)
        self._base: dict[str, int] = {}
        self._rows = np.zeros(0, dtype=np.int64)

    def base(self, scan: str) -> int:
        """Offset of `scan`'s viewpoints in the concatenated row table."""
        if scan not in self._base:
            vps = self.world.viewpoints(scan)
            if self.table.array is not None:
                missing = [vp for vp in vps if (scan, vp) not in self.table.index]
                if missing:
                    raise KeyError(f"no features for viewpoint {missing[0]!r} of scan {scan!r}")
                rows = np.array([self.table.index[(scan, vp)] for vp in vps], dtype=np.int64)
            else:
                rows = np.zeros(len(vps), dtype=np.int64)
            self._base[scan] = len(self._rows)
            self._rows = np.concatenate([self._rows, rows])
        return self._base[scan]

    def get(self, bases: np.ndarray, scans: Sequence[str], indices: np.ndarray) -> np.ndarray:
        """(B, 36, D) features of viewpoint indices[b] of scans[b] (bases[b] = base(scans[b]))."""
        if self.table.array is not None:
            return self.table.array[self._rows[bases + indices]]
        vps = [[self.world.viewpoints(s)[i]] for s, i in zip(scans, indices.tolist(), strict=True)]
        return self.table.gather(list(scans), vps, 1)[:, 0]


class PanoramicEnv:
    """`reset(episodes) -> Observation`, `step(actions) -> Observation`; `trajectories()` in
    the official results format and `rewards()` (Eq. 14) once the batch is done."""

    def __init__(self, world: altr_core.World, table, *, max_steps: int = 20,
                 success_distance: float = SUCCESS_DISTANCE):
        if max_steps < 1:
            raise ValueError(f"max_steps must be at least 1, got {max_steps}")
        self.world = world
        self.lookup = FeatureLookup(table, world)
        self.max_steps = max_steps
        self.success_distance = success_distance
        self.episodes: list[Episode] = []
        self._viewpoints: dict[str, list[str]] = {}
        self._distances: dict[str, np.ndarray] = {}

    def _ids(self, scan: str) -> list[str]:
        if scan not in self._viewpoints:
            self._viewpoints[scan] = self.world.viewpoints(scan)
        return self._viewpoints[scan]

    # ---------------------------------------------------------------- episode control
    def reset(self, episodes: Sequence[Episode]) -> Observation:
        if not episodes:
            raise ValueError("PanoramicEnv.reset: no episodes")
        goals = [e.goal for e in episodes]
        if any(g is None for g in goals) and any(g is not None for g in goals):
            raise ValueError("PanoramicEnv.reset: either every episode has a goal or none has")
        self.episodes = list(episodes)
        self.scans = [e.scan for e in episodes]
        self.goals = None if goals[0] is None else [str(g) for g in goals]
        for e in episodes:
            try:
                self.world.index_of(e.scan, e.start)
                if e.goal is not None:
                    self.world.index_of(e.scan, e.goal)
            except KeyError as err:
                raise KeyError(f"episode {e.instr_id}: {err.args[0]}") from None
        self.here = [e.start for e in episodes]
        self.index = np.array([self.world.index_of(e.scan, e.start) for e in episodes], dtype=np.int64)
        self.bases = np.array([self.lookup.base(s) for s in self.scans], dtype=np.int64)
        self.heading = np.array([e.heading for e in episodes], dtype=np.float64)
        self.active = np.ones(len(episodes), dtype=bool)
        self.stopped = np.zeros(len(episodes), dtype=bool)
        self.t = 0
        self.paths: list[list[str]] = [[e.start] for e in episodes]
        self.visited: list[set[int]] = [{int(i)} for i in self.index]  # viewpoint indices stood on
        self.headings: list[list[float]] = [[float(e.heading)] for e in episodes]
        self.n_actions = np.zeros(len(episodes), dtype=np.int64)
        return self._observe()

    def candidates(self, scans: list[str], viewpoints: list[str], headings: list[float]):
        """The batched candidate lookup (`altr_core.World.candidates`; the benchmark swaps in a
        pure-Python one to measure what the native call saves)."""
        return self.world.candidates(scans, viewpoints, headings)

    def _observe(self) -> Observation:
        cand = self.candidates(self.scans, self.here, self.heading.tolist())
        self._cand = cand
        mask = cand.mask
        orient = np.empty((*mask.shape, 4), dtype=np.float32)
        orient[..., 0] = np.sin(cand.heading)
        orient[..., 1] = np.cos(cand.heading)
        orient[..., 2] = np.sin(cand.elevation)
        orient[..., 3] = np.cos(cand.elevation)
        orient *= mask[..., None]
        teacher = None
        if self.goals is not None:
            teacher = self.world.teacher_actions(self.scans, self.here, self.goals)
            teacher[~self.active] = STOP
        return Observation(
            features=self.lookup.get(self.bases, self.scans, self.index),
            orientations=relative_view_orientations(self.heading),
            candidate_view=np.where(mask, cand.view_index, 0),
            candidate_orientation=orient,
            candidate_distance=cand.distance.astype(np.float32),
            candidate_mask=mask,
            teacher=teacher,
            active=self.active.copy(),
            step=self.t,
        )

    def step(self, actions: np.ndarray) -> Observation:
        """Apply one action per agent (ignored for agents no longer active)."""
        actions = np.asarray(actions, dtype=np.int64)
        if actions.shape != (len(self.episodes),):
            raise ValueError(f"PanoramicEnv.step: expected {len(self.episodes)} actions, got shape {actions.shape}")
        if not self.active.any():
            raise RuntimeError("PanoramicEnv.step: every episode of the batch is over; call reset")
        mask = self._cand.mask
        width = mask.shape[1]
        act = self.active
        in_range = (actions >= 0) & (actions < width)
        valid = actions == STOP
        if width:
            valid |= in_range & mask[np.arange(len(actions)), np.clip(actions, 0, width - 1)]
        bad = act & ~valid
        if bad.any():
            b = int(np.flatnonzero(bad)[0])
            raise ValueError(f"PanoramicEnv.step: agent {b} ({self.episodes[b].instr_id}) chose action "
                             f"{int(actions[b])}, not STOP and not one of its {int(mask[b].sum())} candidates")
        self.n_actions[act] += 1
        stop = act & (actions == STOP)
        self.stopped |= stop
        move = act & ~stop
        for b in np.flatnonzero(move).tolist():
            k = int(actions[b])
            self.index[b] = self._cand.index[b, k]
            self.heading[b] = self._cand.absolute_heading[b, k]
            self.here[b] = self._ids(self.scans[b])[self.index[b]]
            self.visited[b].add(int(self.index[b]))
            self.paths[b].append(self.here[b])
            self.headings[b].append(float(self.heading[b]))
        self.t += 1
        moves = np.array([len(p) - 1 for p in self.paths])
        self.active = act & ~stop & (moves < self.max_steps)
        return self._observe()

    def candidate_visited(self) -> np.ndarray:
        """(B, K) bool: candidate k of agent b leads to a viewpoint b has already stood on
        (the revisit rule of greedy decoding, AgentConfig.stop_on_revisit)."""
        cand = self._cand
        out = np.zeros(cand.mask.shape, dtype=bool)
        for b, visited in enumerate(self.visited):
            out[b] = cand.mask[b] & np.isin(cand.index[b], list(visited))
        return out

    @property
    def done(self) -> bool:
        return not self.active.any()

    # ---------------------------------------------------------------- results
    def trajectories(self) -> list[dict]:
        """The official results format: {"instr_id", "trajectory": [[viewpoint, heading,
        elevation], ...]} (heading = the agent's heading on arrival in radians, rounded to
        HEADING_DECIMALS places, elevation 0)."""
        return [{"instr_id": e.instr_id, "trajectory": [[vp, round(h, HEADING_DECIMALS), 0.0]
                                                         for vp, h in zip(p, hs, strict=True)]}
                for e, p, hs in zip(self.episodes, self.paths, self.headings, strict=True)]

    def final_distances(self) -> np.ndarray:
        """(B,) geodesic distance in metres from each agent's current viewpoint to its goal."""
        if self.goals is None:
            raise ValueError("distances to the goal need goals (this batch has none: the test split?)")
        out = np.empty(len(self.episodes))
        for b, (scan, goal) in enumerate(zip(self.scans, self.goals, strict=True)):
            if scan not in self._distances:
                self._distances[scan] = self.world.distances(scan)
            out[b] = self._distances[scan][self.index[b], self.world.index_of(scan, goal)]
        return out

    def success(self) -> np.ndarray:
        """(B,) bool: the agent stands within `success_distance` of its goal."""
        return self.final_distances() < self.success_distance

    def rewards(self) -> np.ndarray:
        """(B, longest number of actions) float64 Eq. 14 rewards aligned with the actions each
        agent took (zeros after its last action); see the module docstring for the step limit."""
        if self.goals is None:
            raise ValueError("rewards need goals (this batch has none: the test split?)")
        core = altr_core.step_rewards(self.world, self.scans, self.paths, self.goals,
                                      success_distance=self.success_distance)
        out = np.zeros((len(self.episodes), int(self.n_actions.max(initial=0))), dtype=np.float64)
        for b, n in enumerate(self.n_actions.tolist()):
            states = len(self.paths[b])
            row = core[b, :states].copy()
            if not self.stopped[b] and n:  # cut by the step limit: fold the terminal reward in
                row[n - 1] += row[states - 1]
            out[b, :n] = row[:n]
        return out
