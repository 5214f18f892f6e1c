"""The augmented instruction set: the analogue of speaker-generated R2R data, with known
quality.

Each extra path gets one instruction from the same grammar, then (for most of them) a known
corruption. Start and stop stay faithful except where said; `quality` is the fraction of
segments (moves and the stop) that still describe this path, so an alignment model's ranking
of the set can be checked against the truth:
- "none": faithful (quality 1);
- "substitute:k/m": k of the m middle moves replaced by moves of another path in the house;
- "shuffle:m": the m middle moves in a different order (those left in place count as faithful);
- "wrong_stop": the stop describes another path's goal;
- "other_path": the whole instruction belongs to another path in the same house (quality 0).
"""

from __future__ import annotations

import random

from altr.data.generate.grammar import DETAILS, assemble, move_segment, segments, stop_segment
from altr.data.generate.house import House
from altr.data.generate.route import Route

CORRUPTIONS = (("none", 0.25), ("substitute", 0.3), ("shuffle", 0.2), ("wrong_stop", 0.1), ("other_path", 0.15))


def _pick(rng: random.Random) -> str:
    roll, total = rng.random(), 0.0
    for name, weight in CORRUPTIONS:
        total += weight
        if roll < total:
            return name
    return CORRUPTIONS[-1][0]


def _route_rooms(route: Route) -> set[int]:
    return {m.room_from for m in route.moves} | {m.room_to for m in route.moves} | {route.stop.room}


def _telling_moves(route: Route, donor: Route) -> list:
    """Donor moves that say something this route does not: another room or a landmark."""
    rooms = _route_rooms(route)
    names = {lm.name for m in route.moves for lm in m.landmarks}
    if route.stop.landmark is not None:
        names.add(route.stop.landmark.name)
    out = []
    for move in donor.moves[1:]:
        new_room = move.room_to != move.room_from and move.room_to not in rooms
        new_landmark = any(lm.name not in names for lm in move.landmarks)
        if new_room or new_landmark:
            out.append(move)
    return out


def corrupted_instruction(
    rng: random.Random, house: House, route: Route, donors: list[Route]
) -> tuple[str, float, str]:
    """(instruction, quality, corruption) for one augmented path; `donors` are routes of
    other paths in the same house."""
    detail = rng.choice(DETAILS)
    clauses = segments(rng, house, route, detail)
    n = len(clauses)
    middle = list(range(1, n - 1))
    kind = _pick(rng)
    if kind == "shuffle" and len(middle) < 2:
        kind = "substitute"
    if kind == "substitute" and not middle:
        kind = "wrong_stop"
    rooms = _route_rooms(route)
    far = [d for d in donors if d.stop.room not in rooms] or donors
    if kind == "other_path":
        donor = rng.choice(far)
        return assemble(rng, segments(rng, house, donor, detail)), 0.0, "other_path"
    if kind == "wrong_stop":
        donor = rng.choice(far)
        clauses[-1] = stop_segment(rng, house, donor.stop, detail)
        return assemble(rng, clauses), (n - 1) / n, "wrong_stop"
    if kind == "substitute":
        pool = [m for d in donors for m in _telling_moves(route, d)]
        if pool:
            k = rng.randint(1, len(middle))
            original = clauses[:]
            for index in rng.sample(middle, k):
                clauses[index] = move_segment(rng, house, rng.choice(pool), False, detail)
            return assemble(rng, clauses), _faithful(original, clauses), f"substitute:{k}/{len(middle)}"
        kind = "none" if len(middle) < 2 else "shuffle"
    if kind == "shuffle":
        original = clauses[:]
        if len({clauses[i] for i in middle}) > 1:
            order = middle[:]
            while [clauses[i] for i in order] == [clauses[i] for i in middle]:
                rng.shuffle(order)
            clauses = [clauses[0]] + [clauses[i] for i in order] + [clauses[-1]]
            return assemble(rng, clauses), _faithful(original, clauses), f"shuffle:{len(middle)}"
    return assemble(rng, clauses), 1.0, "none"


def _faithful(original: list[str], changed: list[str]) -> float:
    """Fraction of segments that still say what the path's own segment says."""
    return sum(a == b for a, b in zip(original, changed, strict=True)) / len(original)
