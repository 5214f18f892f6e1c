"""The README's verdict rows on the transfer claims, written from verdict.json (the output of
`python -m paper_tables.transfer_verdict`) between the README's `<!-- verdict table -->`
markers, so the first screen can never disagree with the paired comparisons behind it.

Each row names the paper's claim, the paper's number, and the comparisons of verdict.json that
judge it (by their rows A and B); the cell shows each comparison's SPL difference with its
hierarchical interval, and the verdict is theirs when they agree ("fails; holds" otherwise, in
order). The baselines' rows show the cold agents' mean val-unseen SR / SPL over their seeds and
whether they reach the paper's.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

from altr.paths import REPO_ROOT
from paper_tables.generated import with_marked

README = REPO_ROOT / "README.md"


@dataclass(frozen=True)
class Claim:
    text: str
    paper: str
    pairs: tuple[tuple[str, str, str], ...]  # (label, row A, row B)
    bold: bool = False


CLAIMS = (
    Claim("ALTR: RCM warm-started from CMA+NVS beats RCM without (SPL)", "+10.3",
          (("the paper's recipe", "rcm-both-paper", "rcm-none"),
           ("every parameter at the cold rate", "rcm-both-same-lr", "rcm-none"),
           ("that, from pre-training with 9 PS negatives of 10", "rcm-ps9-same-lr", "rcm-none")), bold=True),
    Claim("Speaker-Follower warm-started from CMA+NVS beats it without (SPL)", "+2.2",
          (("the paper's recipe", "sf-both-paper", "sf-none"),
           ("every parameter at the cold rate", "sf-both-same-lr", "sf-none"),
           ("that, from pre-training with 9 PS negatives of 10", "sf-ps9-same-lr", "sf-none"))),
    Claim("Table 4: ALTR on R2R train + augmented pairs beats RCM (SPL)", "45.0 vs 38.0 (test)",
          (("against the cold RCM on the same pairs", "rcm-both-same-lr-aug", "rcm-none-aug"),)),
    Claim("Table 5: CMA+NVS beats CMA alone and NVS alone (RCM, SPL)", "+1.0, +22.4",
          (("CMA alone", "rcm-both-same-lr", "rcm-cma-same-lr"), ("NVS alone", "rcm-both-same-lr", "rcm-nvs-same-lr"))),
    Claim("Table 6: both encoders beat either alone (RCM, SPL)", "43.0 > 35.8, 33.1",
          (("the language encoder alone", "rcm-both-same-lr", "rcm-language-same-lr"),
           ("the visual encoder alone", "rcm-both-same-lr", "rcm-visual-same-lr"))),
    Claim("Frozen encoders: CMA+NVS beats random (RCM, SPL; not in the paper)", "-",
          (("", "rcm-both-frozen", "rcm-none-frozen"),)),
)
# The cold agents against the paper's numbers (Table 5's rows without pre-training, val unseen).
BASELINES = (("RCM without pre-training, SR / SPL", "rcm-none", ("SR", "SPL"), (41.1, 32.7)),
             ("Speaker-Follower without pre-training, SR", "sf-none", ("SR",), (35.5,)))


def _runs(comparison: dict, side: str) -> list[str]:
    return [Path(p).name for p in comparison[f"runs_{side}"]]


def _find(verdict: dict, a: str, b: str) -> dict:
    rows = verdict["rows"]
    for c in verdict["comparisons"]:
        if _runs(c, "a") == rows.get(a) and _runs(c, "b") == rows.get(b):
            return c
    raise KeyError(f"verdict.json has no comparison of {a} against {b}")


def _row_mean(verdict: dict, row: str, key: str) -> tuple[float, int]:
    """A row's mean val-unseen `key` and its seed count, from a comparison it takes part in."""
    for c in verdict["comparisons"]:
        for side in ("a", "b"):
            if _runs(c, side) == verdict["rows"].get(row):
                return c[side][f"{key}_mean"], c[side]["seeds"]
    raise KeyError(f"verdict.json has no comparison with {row}")


def table(verdict: dict) -> str:
    lines = ["| paper claim (val unseen) | paper | ours | verdict |", "|---|---|---|---|"]
    for text, row, keys, paper in BASELINES:
        means = [_row_mean(verdict, row, k) for k in keys]
        reaches = all(m >= p for (m, _), p in zip(means, paper, strict=True))
        lines.append(f"| {text} | {' / '.join(str(p) for p in paper)} | {' / '.join(f'{m:.1f}' for m, _ in means)} "
                     f"({means[0][1]} seeds) | {'reaches it' if reaches else 'falls short'} |")
    for claim in CLAIMS:
        found = [(label, _find(verdict, a, b)) for label, a, b in claim.pairs]
        cells = []
        for label, c in found:
            spl = c["SPL_difference"]
            cells.append(f"{label + ' ' if label else ''}{spl['mean']:+.1f} [{spl['low']:+.1f}, {spl['high']:+.1f}]")
        seeds = {(c["a"]["seeds"], c["b"]["seeds"]) for _, c in found}
        seed_note = (f" ({seeds.pop()[0]} seeds against {found[0][1]['b']['seeds']})" if len(seeds) == 1
                     else " (" + "; ".join(f"{c['a']['seeds']} against {c['b']['seeds']}" for _, c in found) + " seeds)")
        verdicts = [c["verdict"] for _, c in found]
        judged = verdicts[0] if len(set(verdicts)) == 1 else "; ".join(verdicts)
        ours = "; ".join(cells) + seed_note
        if claim.bold:
            lines.append(f"| **{claim.text}** | **{claim.paper}** | **{ours}** | **{judged}** |")
        else:
            lines.append(f"| {claim.text} | {claim.paper} | {ours} | {judged} |")
    return "\n".join(lines)


def readme_with_verdicts(verdict_path: Path, readme: Path = README) -> tuple[str, str]:
    """(the README as it is, the README with its verdict rows from `verdict_path`)."""
    doc = readme.read_text()
    return doc, with_marked(doc, "verdict table", table(json.loads(verdict_path.read_text())), readme)
