"""The kinds of negative paths mined for an instruction (paper Sec. 4.1), in the one order the
whole package uses: `altr_core.mine_negatives` returns them in this order, a training group
holds its negatives in this order (so changing it would change training numbers), and
configs list their chosen kinds in it.

- "ps": path substitution, another instruction's path in the same scan;
- "rw": random walk from the same start, ending >= min_distance from the positive's goal;
- "pr": partial reordering, the positive with an interior stretch shuffled.
"""

NEGATIVE_KINDS: tuple[str, ...] = ("ps", "rw", "pr")


def canonical_order(kinds: tuple[str, ...] | list[str]) -> tuple[str, ...]:
    """`kinds` (known, without repeats) in NEGATIVE_KINDS order; others are left as given
    so that validation can name them."""
    if len(set(kinds)) != len(kinds) or not set(kinds) <= set(NEGATIVE_KINDS):
        return tuple(kinds)
    return tuple(k for k in NEGATIVE_KINDS if k in kinds)
