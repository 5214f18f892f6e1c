"""A speaker baseline that generates nothing: "copy the nearest train instruction".

For each path it returns an instruction of the train path most similar in shape:

1. the same number of moves (edges), if any train path has it; else the nearest number
   (the smaller one first when two are equally near), compared on their common first moves;
2. among those, the smallest sum over moves of |turn_t(query) - turn_t(train)|, where turn_t
   is the heading of move t relative to the arrival heading at its viewpoint (the R2R item's
   `heading` at the start: the turn the follower makes there, `PathGeometry`'s convention),
   and each difference is wrapped into [0, pi];
3. ties (the 3 instructions of one path always tie) go to the smallest instr id, compared as
   the numbers (path_id, k) of "<path_id>_<k>".

It reads neither the views nor the house, only the turn sequence, so its BLEU-4 is what a
speaker earns for the route-shape words ("turn left", "go straight") and R2R's style alone.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from altr.data.orientation import PathGeometry
from altr.data.records import Instruction
from altr.speaker.batches import PathLike


def wrap(angle: np.ndarray) -> np.ndarray:
    """Angles wrapped into (-pi, pi]."""
    return np.pi - np.mod(np.pi - angle, 2.0 * np.pi)


def turn_angles(geometry: PathGeometry, item: PathLike) -> np.ndarray:
    """(edges,) turn of each move relative to the arrival heading, radians in (-pi, pi]."""
    arrival = geometry.arrival_headings(item.scan, item.path, float(item.heading))
    headings = np.array([h for h, _ in geometry.moves(item.scan, item.path)], dtype=np.float64)
    return wrap(headings - arrival[:-1])


def instr_order(instr_id: str) -> tuple[int, int]:
    """(path_id, k) of "<path_id>_<k>" (a non-numeric id sorts by its text after these)."""
    head, _, tail = instr_id.rpartition("_")
    try:
        return int(head), int(tail)
    except ValueError:
        return 2**62, 0  # after every numeric id (R2R's are all numeric)


class NearestTrainInstruction:
    """Index of the train instructions by route shape; `pick(path)` is the baseline."""

    def __init__(self, train: Sequence[Instruction], geometry: PathGeometry):
        if not train:
            raise ValueError("NearestTrainInstruction: no train instructions")
        self.geometry = geometry
        ordered = sorted(train, key=lambda i: (instr_order(i.instr_id), i.instr_id))
        shapes: dict[int, list[tuple[Instruction, np.ndarray]]] = {}
        for instruction in ordered:
            turns = turn_angles(geometry, instruction)
            shapes.setdefault(len(turns), []).append((instruction, turns))
        self.groups = {m: ([i for i, _ in rows], np.stack([t for _, t in rows]) if m else np.zeros((len(rows), 0)))
                       for m, rows in shapes.items()}

    def pick(self, item: PathLike) -> Instruction:
        turns = turn_angles(self.geometry, item)
        m = len(turns)
        moves = min(self.groups, key=lambda n: (abs(n - m), n))
        instructions, table = self.groups[moves]
        common = min(m, moves)
        cost = np.abs(wrap(table[:, :common] - turns[None, :common])).sum(axis=1)
        return instructions[int(np.argmin(cost))]  # argmin: the first minimum, i.e. the smallest id

    def pick_all(self, items: Sequence[PathLike]) -> list[Instruction]:
        return [self.pick(item) for item in items]
