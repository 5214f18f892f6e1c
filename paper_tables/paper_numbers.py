"""The paper's published numbers, as data (Huang, Jain et al., ICCV 2019, Section 7).

Every table script prints these beside our numbers; nothing here is ever used as a result.
AUC and SR/SPL are percentages, PL and NE metres, exactly as printed in the paper. Tables
2, 4, 5 and 6 are recorded now so that the agent tables (a later issue) only add a script.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import Any

# Table 1: CMA training on each combination of negative-mining strategies, evaluated on
# validation pairs whose negatives are PR and RW only. The paper prints a single AUC column;
# Section 7 ("Training on Auxiliary Tasks") and Table 3's CMA row (72.0, identical to the
# all-negatives row here) show it is validation unseen.
TABLE1_VAL_UNSEEN_AUC: MappingProxyType[frozenset[str], float] = MappingProxyType(
    {
        frozenset({"ps"}): 64.5,
        frozenset({"pr"}): 60.5,
        frozenset({"rw"}): 63.1,
        frozenset({"ps", "pr"}): 72.1,
        frozenset({"pr", "rw"}): 66.0,
        frozenset({"ps", "rw"}): 70.8,
        frozenset({"ps", "pr", "rw"}): 72.0,
    }
)
# The paper's row order (Table 1), written as the negatives tuple a PretrainConfig takes.
TABLE1_ROWS: tuple[tuple[str, ...], ...] = (
    ("ps",),
    ("pr",),
    ("rw",),
    ("ps", "pr"),
    ("pr", "rw"),
    ("ps", "rw"),
    ("ps", "pr", "rw"),
)

# Table 3: AUC (PR + RW validation negatives) by pre-training task; key = tasks tuple.
TABLE3_AUC: MappingProxyType[tuple[str, ...], MappingProxyType[str, float]] = MappingProxyType(
    {
        ("cma",): MappingProxyType({"val_seen": 82.6, "val_unseen": 72.0}),
        ("nvs",): MappingProxyType({"val_seen": 63.0, "val_unseen": 62.1}),
        ("cma", "nvs"): MappingProxyType({"val_seen": 84.0, "val_unseen": 79.2}),
    }
)

# Table 2: RCM agent trained on the top / bottom 1% and 2% of the Fried augmented data as
# ranked by the CMA model. Key (fraction %, "top"|"bottom") -> split -> metric.
TABLE2_AGENT_ON_RANKED_AUG = MappingProxyType(
    {
        (1, "top"): {"val_seen": {"PL": 11.1, "NE": 8.5, "SR": 21.2, "SPL": 17.6},
                     "val_unseen": {"PL": 11.2, "NE": 8.5, "SR": 20.4, "SPL": 16.6}},
        (1, "bottom"): {"val_seen": {"PL": 10.7, "NE": 9.0, "SR": 16.3, "SPL": 13.1},
                        "val_unseen": {"PL": 10.8, "NE": 8.9, "SR": 15.4, "SPL": 14.1}},
        (2, "top"): {"val_seen": {"PL": 11.7, "NE": 7.9, "SR": 25.5, "SPL": 21.0},
                     "val_unseen": {"PL": 11.3, "NE": 8.2, "SR": 22.3, "SPL": 18.5}},
        (2, "bottom"): {"val_seen": {"PL": 14.5, "NE": 9.1, "SR": 17.7, "SPL": 12.7},
                        "val_unseen": {"PL": 11.4, "NE": 8.4, "SR": 17.5, "SPL": 14.1}},
    }
)

# Table 4: R2R test leaderboard (single run, no beam search, no pre-exploration).
TABLE4_TEST = MappingProxyType(
    {
        "Random": {"PL": 9.89, "NE": 9.79, "SR": 13.2, "SPL": 12.0},
        "Seq-to-Seq": {"PL": 8.13, "NE": 7.85, "SR": 20.4, "SPL": 18.0},
        "Look Before You Leap": {"PL": 9.15, "NE": 7.53, "SR": 25.3, "SPL": 23.0},
        "Speaker-Follower": {"PL": 14.8, "NE": 6.62, "SR": 35.0, "SPL": 28.0},
        "Self-Monitoring": {"PL": 18.0, "NE": 5.67, "SR": 48.0, "SPL": 35.0},
        "Reinforced Cross-Modal": {"PL": 12.0, "NE": 6.12, "SR": 43.1, "SPL": 38.0},
        "The Regretful Agent": {"PL": 13.7, "NE": 5.69, "SR": 48.0, "SPL": 40.0},
        "ALTR (Ours)": {"PL": 10.3, "NE": 5.49, "SR": 48.0, "SPL": 45.0},
    }
)

# Table 5: agent ablation by pre-training task. Key (agent, cma, nvs) -> split -> metric.
TABLE5_TASK_ABLATION = MappingProxyType(
    {
        ("speaker_follower", False, False): {
            "val_seen": {"PL": 15.9, "NE": 4.90, "SR": 51.9, "SPL": 43.0},
            "val_unseen": {"PL": 15.6, "NE": 6.40, "SR": 36.0, "SPL": 29.0}},
        ("speaker_follower", True, False): {
            "val_seen": {"PL": 14.9, "NE": 5.04, "SR": 50.2, "SPL": 39.2},
            "val_unseen": {"PL": 16.8, "NE": 5.85, "SR": 39.1, "SPL": 26.8}},
        ("speaker_follower", False, True): {
            "val_seen": {"PL": 16.5, "NE": 5.12, "SR": 48.7, "SPL": 34.9},
            "val_unseen": {"PL": 18.0, "NE": 6.30, "SR": 34.9, "SPL": 20.9}},
        ("speaker_follower", True, True): {
            "val_seen": {"PL": 11.3, "NE": 4.06, "SR": 60.8, "SPL": 55.9},
            "val_unseen": {"PL": 14.6, "NE": 6.06, "SR": 40.0, "SPL": 31.2}},
        ("rcm", False, False): {
            "val_seen": {"PL": 13.7, "NE": 4.48, "SR": 55.3, "SPL": 47.9},
            "val_unseen": {"PL": 14.8, "NE": 6.00, "SR": 41.1, "SPL": 32.7}},
        ("rcm", True, False): {
            "val_seen": {"PL": 10.2, "NE": 5.10, "SR": 51.8, "SPL": 49.0},
            "val_unseen": {"PL": 9.5, "NE": 5.81, "SR": 44.8, "SPL": 42.0}},
        ("rcm", False, True): {
            "val_seen": {"PL": 19.5, "NE": 6.53, "SR": 34.6, "SPL": 20.8},
            "val_unseen": {"PL": 18.8, "NE": 6.79, "SR": 33.7, "SPL": 20.6}},
        ("rcm", True, True): {
            "val_seen": {"PL": 13.2, "NE": 4.68, "SR": 55.8, "SPL": 52.7},
            "val_unseen": {"PL": 9.8, "NE": 5.61, "SR": 46.1, "SPL": 43.0}},
    }
)

# Table 5's published reference rows (the agents as their own papers report them, no beam
# search); "-" in the paper is None here. Key agent -> split -> metric.
TABLE5_PUBLISHED = MappingProxyType(
    {
        "speaker_follower": {"val_seen": {"PL": None, "NE": 3.36, "SR": 66.4, "SPL": None},
                             "val_unseen": {"PL": None, "NE": 6.62, "SR": 35.5, "SPL": None}},
        "rcm": {"val_seen": {"PL": 12.1, "NE": 3.25, "SR": 67.6, "SPL": None},
                "val_unseen": {"PL": 15.0, "NE": 6.01, "SR": 40.6, "SPL": None}},
    }
)

# Table 6: RCM agent, which encoders are warm-started. Key (image, language) -> split -> metric.
TABLE6_ENCODER_ABLATION = MappingProxyType(
    {
        (False, False): {"val_seen": {"PL": 13.7, "NE": 4.48, "SR": 55.3, "SPL": 47.9},
                         "val_unseen": {"PL": 14.8, "NE": 6.00, "SR": 41.1, "SPL": 32.7}},
        (True, False): {"val_seen": {"PL": 15.9, "NE": 5.05, "SR": 50.6, "SPL": 38.2},
                        "val_unseen": {"PL": 14.9, "NE": 5.94, "SR": 42.5, "SPL": 33.1}},
        (False, True): {"val_seen": {"PL": 13.8, "NE": 4.68, "SR": 56.3, "SPL": 46.6},
                        "val_unseen": {"PL": 13.5, "NE": 5.66, "SR": 43.9, "SPL": 35.8}},
        (True, True): {"val_seen": {"PL": 13.2, "NE": 4.68, "SR": 55.8, "SPL": 52.7},
                       "val_unseen": {"PL": 9.8, "NE": 5.61, "SR": 46.1, "SPL": 43.0}},
    }
)

# Figure 3 (qualitative): the paper's claim, checked by figure3_alignment.py.
FIGURE3_CLAIM = (
    "all-negatives CMA model: visible diagonal alignment; PS-only model: no clear alignment "
    "(except maybe towards the end of the sequences)"
)


def paper_row(reference: Mapping[str, Any]) -> Mapping[str, Any]:
    """The paper's row that a study manifest names: {"table": 5, "agent": "rcm" or
    "speaker_follower", "cma": bool, "nvs": bool} (by pre-training task) or {"table": 6,
    "image": bool, "language": bool} (RCM, by warm-started encoder)."""
    fields = {5: ("agent", "cma", "nvs"), 6: ("image", "language")}
    table = reference.get("table")
    if table not in fields or set(reference) != {"table", *fields[table]}:
        wanted = " or ".join(f"table {t} with {', '.join(names)}" for t, names in fields.items())
        raise ValueError(f"paper reference {dict(reference)!r}: expected {wanted}")
    key = tuple(reference[name] for name in fields[table])
    rows = TABLE5_TASK_ABLATION if table == 5 else TABLE6_ENCODER_ABLATION
    if key not in rows:
        raise ValueError(f"paper reference {dict(reference)!r}: Table {table} has no such row (rows: {list(rows)})")
    return rows[key]
