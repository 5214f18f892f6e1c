"""paper_tables.paper_numbers is the paper: every number it holds is read back from the
paper's LaTeX source (../shared/paper/altr-iccv2019.tex) table by table, row by row."""

from __future__ import annotations

import re

import pytest
from support.shared import require_shared

from altr.paths import REPO_ROOT
from paper_tables import paper_numbers as pn

PAPER = REPO_ROOT.parent / "shared" / "paper" / "altr-iccv2019.tex"
METRICS = ("PL", "NE", "SR", "SPL")


@pytest.fixture(scope="module")
def tex() -> str:
    # The real data's rule (tests/conftest.py): skipped when absent, a failure in CI.
    return require_shared(PAPER, f"{PAPER}: the paper's source is not beside the checkout").read_text()


def table_rows(tex: str, label: str) -> list[list[str]]:
    """The cells of each data row of the table labelled `label`, LaTeX markup removed
    (marks as "y"/"n", "-" kept, multirow cells as their text)."""
    end = tex.index(f"\\label{{{label}}}")
    start = tex.rindex("\\begin{tabular}", 0, end)
    body = tex[start:tex.index("\\end{tabular}", start)]
    rows = []
    for raw in body.split("\\\\"):
        raw = re.sub(r"\\(cmidrule|Xhline|hline)(\([^)]*\))?(\{[^}]*\})*", "", raw)
        raw = re.sub(r"\\multirow\{[^}]*\}\{[^}]*\}\{([^}]*)\}", r"\1", raw)
        raw = re.sub(r"\\textbf\{([^}]*)\}", r"\1", raw).replace("\\cmark", "y").replace("\\xmark", "n")
        raw = re.sub(r"~?\\cite\{[^}]*\}|\[[-0-9.]+em\]", "", raw)
        cells = [c.strip() for c in raw.split("&")]
        if len(cells) > 1 and any(re.fullmatch(r"-?[0-9]+\.[0-9]+", c) for c in cells):
            rows.append(cells)
    return rows


def number(cell: str) -> float | None:
    return None if cell == "-" else float(cell)


def test_table1(tex):
    rows = table_rows(tex, "tab:sampling-strategy")
    got = {frozenset(k for k, mark in zip(("ps", "pr", "rw"), row[:3], strict=True) if mark == "y"): float(row[3])
           for row in rows}
    assert got == dict(pn.TABLE1_VAL_UNSEEN_AUC) and len(rows) == len(pn.TABLE1_ROWS)


def test_table2(tex):
    got, size = {}, None
    for row in table_rows(tex, "tab:r2r-small-dataset"):
        size = int(row[0].rstrip("\\%")) if row[0] else size
        values = [float(c) for c in row[2:]]
        got[(size, row[1].lower())] = {"val_seen": dict(zip(METRICS, values[:4], strict=True)),
                                       "val_unseen": dict(zip(METRICS, values[4:], strict=True))}
    assert got == dict(pn.TABLE2_AGENT_ON_RANKED_AUG)


def test_table3(tex):
    names = {"{\\taskcma}": ("cma",), "{\\tasknvs}": ("nvs",), "{\\taskcma} + {\\tasknvs}": ("cma", "nvs")}
    got = {names[row[0]]: {"val_seen": float(row[1]), "val_unseen": float(row[2])}
           for row in table_rows(tex, "tab:task1_task2")}
    assert got == {k: dict(v) for k, v in pn.TABLE3_AUC.items()}


def test_table4(tex):
    got = {row[0]: dict(zip(METRICS, map(float, row[1:]), strict=True)) for row in table_rows(tex, "tab:test_submission")}
    assert got == dict(pn.TABLE4_TEST)


def test_table5_and_its_published_reference_rows(tex):
    agents = {"Speaker-Follower (Ours)": "speaker_follower", "RCM (Ours)": "rcm"}
    published = {"Speaker-Follower": "speaker_follower", "RCM": "rcm"}
    ours, references, agent = {}, {}, None
    for row in table_rows(tex, "tab:task-ablation"):
        values = [number(c) for c in row[3:]]
        splits = {"val_seen": dict(zip(METRICS, values[:4], strict=True)),
                  "val_unseen": dict(zip(METRICS, values[4:], strict=True))}
        if row[0] in published:
            references[published[row[0]]] = splits
            continue
        agent = agents.get(row[0], agent)
        ours[(agent, row[1] == "y", row[2] == "y")] = splits
    assert ours == dict(pn.TABLE5_TASK_ABLATION)
    assert references == dict(pn.TABLE5_PUBLISHED)


def test_table6(tex):
    got = {(row[0] == "y", row[1] == "y"): {"val_seen": dict(zip(METRICS, map(float, row[2:6]), strict=True)),
                                            "val_unseen": dict(zip(METRICS, map(float, row[6:]), strict=True))}
           for row in table_rows(tex, "tab:encoder-ablation")}
    assert got == dict(pn.TABLE6_ENCODER_ABLATION)
