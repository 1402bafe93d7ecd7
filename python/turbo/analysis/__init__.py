"""Analysis of rollouts: rainflow counting and damage-equivalent loads (`rainflow`), grouped
statistics with confidence intervals (`stats`), and the seed's results tables (`tables`).

>>> import numpy as np
>>> from turbo.analysis import damage_equivalent_load
>>> t = np.linspace(0.0, 10.0, 401)
>>> round(damage_equivalent_load(np.cos(2 * np.pi * t), duration_s=10.0), 6)
2.0
"""

from __future__ import annotations

from turbo.analysis.rainflow import CycleCounts, count_cycles, damage_equivalent_load, reversals
from turbo.analysis.stats import mean_pm, summarise
from turbo.analysis.tables import (
    extras_table,
    format_table,
    seed_table_a,
    seed_table_b,
    side_by_side_a,
    side_by_side_b,
    table_a,
    table_b,
    to_markdown,
)

__all__ = [
    "CycleCounts",
    "count_cycles",
    "damage_equivalent_load",
    "extras_table",
    "format_table",
    "mean_pm",
    "reversals",
    "seed_table_a",
    "seed_table_b",
    "side_by_side_a",
    "side_by_side_b",
    "summarise",
    "table_a",
    "table_b",
    "to_markdown",
]
