"""The episode summary's schema, in one place.

The columns are named once, in Rust (``EpisodeSummary::columns``, `crates/plant/src/summary.rs`),
and read from there: `turbo.plant.rollout`'s summaries have ``controller``, ``seed``,
``episode`` and `COLUMNS`; `turbo.plant.summarise` gives `COLUMNS` for step logs of any policy
(`ROLLOUT_ONLY` NaN); the evaluations' summaries (`turbo.experiments.evaluate.summarise`) have
`EVALUATION_COLUMNS`.

>>> from turbo.summary import COLUMNS, EVALUATION_COLUMNS
>>> "capture_fraction" in COLUMNS and "flap_del_nm" in EVALUATION_COLUMNS
True
"""

from __future__ import annotations

from turbo._core import EnvSpec

__all__ = [
    "CAMPAIGN_DELS",
    "COLUMNS",
    "EPISODE_KEYS",
    "EVALUATION_COLUMNS",
    "FLAP_DEL",
    "INPUTS",
    "ROLLOUT_ONLY",
    "STRUCTURAL_DELS",
]

#: Every summary's columns, in order (after a frame's key columns).
COLUMNS: tuple[str, ...] = tuple(EnvSpec.summary_columns())
#: The columns only a native rollout fills: the energies the plant integrates over its substeps.
ROLLOUT_ONLY: tuple[str, ...] = tuple(EnvSpec.rollout_only_columns())
#: The step-log columns a summary reads: the reward, info channels and the episode's start.
INPUTS: tuple[str, ...] = tuple(EnvSpec.summary_inputs())
#: The columns that name an episode in the evaluations' step logs and summaries.
EPISODE_KEYS: tuple[str, ...] = ("controller", "train_seed", "eval_seed")
#: The blade-root flapwise damage-equivalent load, N m (rainflow; added in Python).
FLAP_DEL = "flap_del_nm"
#: The structural plant's damage-equivalent loads, N m, by the step-log channel each counts
#: (rainflow, Wöhler m = 4, 1-Hz equivalent; added in Python, NaN on the rigid plant).
STRUCTURAL_DELS: dict[str, str] = {
    "tower_base_my_del_nm": "TwrBsMyt",
    "tower_base_mx_del_nm": "TwrBsMxt",
    "shaft_torque_del_nm": "LSShftTq",
}
#: The DELs of a DLC 1.2 campaign (`turbo.experiments.campaign`), N m, by the channel each counts:
#: `STRUCTURAL_DELS` and the blade-root moments (Wöhler m = 10), 1-Hz equivalents.
CAMPAIGN_DELS: dict[str, str] = {
    **STRUCTURAL_DELS,
    "blade_root_my_del_nm": "RootMyb1",
    "blade_root_mx_del_nm": "RootMxb1",
}
#: The evaluations' summaries: the keys, `COLUMNS` but `ROLLOUT_ONLY`, `FLAP_DEL` and
#: `STRUCTURAL_DELS`.
EVALUATION_COLUMNS: tuple[str, ...] = (
    *EPISODE_KEYS,
    *(c for c in COLUMNS if c not in ROLLOUT_ONLY),
    FLAP_DEL,
    *STRUCTURAL_DELS,
)
