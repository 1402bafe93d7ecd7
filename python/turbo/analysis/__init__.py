"""Analysis of rollouts: rainflow counting and damage-equivalent loads (`rainflow`), grouped
statistics with confidence intervals and spreads over seeds (`stats`), and the seed's results
tables with the speed constraint, the winds and the spreads (`tables`).

>>> import numpy as np
>>> from turbo.analysis import damage_equivalent_load
>>> t = np.linspace(0.0, 10.0, 401)
>>> round(damage_equivalent_load(np.cos(2 * np.pi * t), duration_s=10.0), 6)
2.0
"""

from __future__ import annotations

from turbo.analysis.rainflow import CycleCounts, count_cycles, damage_equivalent_load, reversals
from turbo.analysis.stats import SeedSpread, mean_ci, mean_pm, seed_spread, spread_text, summarise
from turbo.analysis.tables import (
    extras_table,
    format_side_by_side,
    format_speed_table,
    format_table,
    seed_stats_table,
    seed_table_a,
    seed_table_b,
    side_by_side_a,
    side_by_side_b,
    speed_table,
    spread_table,
    table_a,
    table_b,
    to_markdown,
    wind_table,
)

__all__ = [
    "CycleCounts",
    "SeedSpread",
    "count_cycles",
    "damage_equivalent_load",
    "extras_table",
    "format_side_by_side",
    "format_speed_table",
    "format_table",
    "mean_ci",
    "mean_pm",
    "reversals",
    "seed_spread",
    "seed_stats_table",
    "seed_table_a",
    "seed_table_b",
    "side_by_side_a",
    "side_by_side_b",
    "speed_table",
    "spread_table",
    "spread_text",
    "summarise",
    "table_a",
    "table_b",
    "to_markdown",
    "wind_table",
]
