"""Scripts that regenerate the paper's tables and figures, one module per table.

Each module defines NAME (its output file stem), TITLE and `run(options, cache) ->
TableResult` (paper_tables.common), plus `main(argv)` for `python -m paper_tables.<module>`.
`python -m altr.reproduce` runs the modules listed in TABLES in order; a new table plugs in
with one line here. DEFAULT_TABLES are the paper's; the others (our ablations) run when
asked for with --tables.
"""

TABLES: dict[str, str] = {
    "1": "paper_tables.table1_negative_mining",
    "2": "paper_tables.table2_ranked_augmentation",
    "3": "paper_tables.table3_tasks",
    "fig3": "paper_tables.figure3_alignment",
    "4": "paper_tables.table4_leaderboard",
    "5": "paper_tables.table5_agent_pretraining",
    "6": "paper_tables.table6_encoders",
    "fig4": "paper_tables.figure4_trajectories",
    "ablation": "paper_tables.ablation_pretrain",
    "ws": "paper_tables.warm_start",
}
DEFAULT_TABLES: tuple[str, ...] = ("1", "2", "3", "fig3", "4", "5", "6", "fig4")
