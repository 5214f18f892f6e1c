"""The random agent, the floor the trained agents are compared with: at every step it takes
STOP or one of the candidates uniformly at random (seeded), under the same step limit."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from altr.agents.env import STOP, Episode, PanoramicEnv


def random_trajectories(env: PanoramicEnv, instructions: Sequence, *, seed: int = 0,
                        batch_size: int = 64) -> list[dict]:
    """One random walk per instruction, in the official results format."""
    rng = np.random.Generator(np.random.PCG64(seed))
    out: list[dict] = []
    for start in range(0, len(instructions), batch_size):
        obs = env.reset([Episode.from_instruction(i, with_goal=False) for i in instructions[start : start + batch_size]])
        while not env.done:
            choices = obs.candidate_mask.sum(1) + 1  # STOP + the candidates
            pick = np.floor(rng.random(len(choices)) * choices).astype(np.int64)
            obs = env.step(np.where(pick == 0, STOP, pick - 1))
        out.extend(env.trajectories())
    return out
