"""Controls that make "the agent reads the instruction" a number: the same episodes with each
instruction swapped for one of another path in the same house (start, goal and house kept,
so only the words stop matching the route), and the text-free agent (AgentConfig.text_input
"none", trained and evaluated with an empty instruction).

An agent that ignores language scores the same on swapped instructions; one that follows
them falls towards the text-free agent's level."""

from __future__ import annotations

import dataclasses
from collections import defaultdict
from collections.abc import Sequence

import numpy as np

SWAP_SEED = 0


def swapped_within_house(instructions: Sequence, seed: int = SWAP_SEED) -> list:
    """A copy of `instructions` (altr.data.Instruction) in which each one's text comes from an
    instruction of another path of the same scan, drawn by a seeded permutation per scan (a
    scan whose instructions all describe one path keeps its texts: nothing else to swap in)."""
    by_scan: dict[str, list[int]] = defaultdict(list)
    for k, ins in enumerate(instructions):
        by_scan[ins.scan].append(k)
    texts = [ins.text for ins in instructions]
    rng = np.random.Generator(np.random.PCG64(seed))
    for scan in sorted(by_scan):
        members = by_scan[scan]
        donors = rng.permutation(len(members))
        for position, k in enumerate(members):
            # the first donor at or after the drawn one (cyclically) that describes another path
            for shift in range(len(members)):
                donor = members[donors[(position + shift) % len(members)]]
                if instructions[donor].path_id != instructions[k].path_id:
                    texts[k] = instructions[donor].text
                    break
    return [dataclasses.replace(ins, text=text) for ins, text in zip(instructions, texts, strict=True)]
