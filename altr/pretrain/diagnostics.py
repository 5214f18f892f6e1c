"""Diagnostics that tell whether a pre-trained score reads the instruction, printed by every
run and kept in its results (issue: real-data alignment).

- AUC per negative kind: positives against PS, PR or RW negatives separately. PS negatives
  (other reference paths of the split in the same house) look like real paths, so no score
  that ignores the instruction can tell them from positives; PR and RW can be told apart by
  path shape alone once turns are visible.
- Within-instruction AUC: the probability that a positive outscores a negative *of its own
  instruction* (ties half), averaged over instructions; the pooled AUC also rewards scores
  that merely rank instructions against each other.
- Language-free control: the PR+RW AUC when every pair's instruction is replaced by the
  instruction of another path of the split. What survives is the share of the score that
  needs no language.
- The loss floor: the loss of the best constant predictor, to compare the final training
  loss with (a run that ends at its floor learned nothing).
- Interaction share of A: Eq. 7's matrix decomposed as grand mean + token effect + step
  effect + interaction (two-way layout, one value per cell); the share of the variance in the
  interaction. A token-independent A (every token picks the same step) has share 0.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from altr.pretrain.metrics import (
    HEADLINE_KINDS,
    auc_by_kind,
    pooled_auc,
    within_instruction_auc,
)


def shuffled_instruction_order(groups: Sequence, seed: int) -> list[int]:
    """For each group, the index of the group whose instruction it will read: a seeded
    permutation in which no group reads an instruction of its own path."""
    n = len(groups)
    if n < 2:
        raise ValueError("the language-free control needs at least two instructions")
    order = list(np.random.Generator(np.random.PCG64(seed)).permutation(n))
    for i in range(n):
        if groups[order[i]].paths[0] == groups[i].paths[0]:
            for j in range(n):  # swap with the first partner that fixes both ends
                if (groups[order[j]].paths[0] != groups[i].paths[0]
                        and groups[order[i]].paths[0] != groups[j].paths[0]):
                    order[i], order[j] = order[j], order[i]
                    break
    return order


def validation_report(model, groups: Sequence, table, kind: str, device, geometry=None, *, seed: int = 0) -> dict:
    """Every diagnostic of one validation split (see the module docstring), as plain floats."""
    import dataclasses

    from altr.pretrain.scoring import score_group_pairs

    scored = score_group_pairs(model, groups, table, kind, device, geometry, interaction=True)
    s, y, k = scored.scores, scored.labels, scored.kinds
    kinds_present = sorted(set(k) - {"pos"})
    report: dict = {
        "auc": pooled_auc(s, y, k, HEADLINE_KINDS),
        "auc_by_kind": auc_by_kind(s, y, k),
        "within_instruction_auc": within_instruction_auc(s, y, k, scored.group_sizes, HEADLINE_KINDS),
        "within_instruction_auc_by_kind": {
            kind_: within_instruction_auc(s, y, k, scored.group_sizes, [kind_]) for kind_ in kinds_present},
        "n_instructions": len(groups),
        "n_pairs": int(len(s)),
    }
    if kind == "cma":
        order = shuffled_instruction_order(groups, seed)
        swapped = [dataclasses.replace(g, token_ids=groups[order[i]].token_ids) for i, g in enumerate(groups)]
        control = score_group_pairs(model, swapped, table, kind, device, geometry)
        report["shuffled_instruction_auc"] = pooled_auc(control.scores, control.labels, control.kinds,
                                                        HEADLINE_KINDS)
        report["interaction_share"] = float(np.mean(scored.interaction_shares)) if scored.interaction_shares else math.nan
    return report


def format_report(split: str, report: dict) -> str:
    """One line per split for the console."""
    by_kind = " ".join(f"{k.upper()} {100 * v:.1f}" for k, v in report["auc_by_kind"].items())
    line = (f"{split}: AUC(PR+RW) {100 * report['auc']:.1f} | by kind {by_kind} | "
            f"within-instruction {100 * report['within_instruction_auc']:.1f}")
    if "shuffled_instruction_auc" in report:
        line += (f" | shuffled instructions {100 * report['shuffled_instruction_auc']:.1f}"
                 f" | interaction share of A {100 * report['interaction_share']:.1f}%")
    return line
