"""Step logs as OpenFAST's ASCII output (``.out``), for the field's tools: pCrunch and openfast_io
read them as they read OpenFAST's own.

`OPENFAST_CHANNELS` is the one table from a step log's columns (SI units) to OpenFAST's channel
names and units; `write_out` writes one episode: eight header lines (a description on the fifth,
the tab-separated channel names on the seventh and their units in parentheses on the eighth, as
OpenFAST writes them), then one tab-separated row per step.

>>> import pathlib, tempfile
>>> from turbo.envs.evaluation import play, zero_policy
>>> from turbo.plant import EnvSpec
>>> spec = EnvSpec(plant="structural", episode_steps=40, channels=["pitch", "torque"])
>>> log, _ = play(spec, zero_policy, [3], label="none")
>>> path = write_out(log, pathlib.Path(tempfile.mkdtemp()) / "none.out", gearbox_ratio=spec.params.gearbox_ratio)
>>> from openfast_io.FAST_output_reader import load_ascii_output
>>> data, info = load_ascii_output(path)
>>> info["attribute_names"][:3], info["attribute_units"][:3], data.shape[0]
(['Time', 'Wind1VelX', 'RotSpeed'], ['s', 'm/s', 'rpm'], 40)
"""

from __future__ import annotations

import math
import pathlib
from collections.abc import Sequence

import numpy as np
import polars as pl

from turbo.atomic_io import write_atomic
from turbo.errors import InputError

__all__ = ["OPENFAST_CHANNELS", "write_out"]

_RPM = 30.0 / math.pi
_DEG = 180.0 / math.pi

#: Step-log column -> (OpenFAST channel, its unit, the factor from the log's SI value). The
#: generator speed's factor also takes the gearbox ratio (`write_out`).
OPENFAST_CHANNELS: dict[str, tuple[str, str, float]] = {
    "time": ("Time", "s", 1.0),
    "wind": ("Wind1VelX", "m/s", 1.0),
    "rotor_speed": ("RotSpeed", "rpm", _RPM),
    "generator_speed_lss": ("GenSpeed", "rpm", _RPM),
    "pitch": ("BldPitch1", "deg", _DEG),
    "torque": ("GenTq", "kN-m", 1e-3),
    "power": ("GenPwr", "kW", 1e-3),
    "aero_power": ("RtAeroPwr", "W", 1.0),
    "thrust": ("RtAeroFxh", "N", 1.0),
    "aero_torque": ("RtAeroMxh", "N-m", 1.0),
    "tsr": ("RtTSR", "-", 1.0),
    "TwrBsMyt": ("TwrBsMyt", "kN-m", 1e-3),
    "TwrBsMxt": ("TwrBsMxt", "kN-m", 1e-3),
    "LSShftTq": ("LSShftTq", "kN-m", 1e-3),
    "TTDspFA": ("TTDspFA", "m", 1.0),
    "TTDspSS": ("TTDspSS", "m", 1.0),
    "YawBrTAxp": ("YawBrTAxp", "m/s^2", 1.0),
    "YawBrTAyp": ("YawBrTAyp", "m/s^2", 1.0),
    "Q_DrTr": ("Q_DrTr", "rad", 1.0),
    "RootMxb1": ("RootMxb1", "kN-m", 1e-3),
    "RootMyb1": ("RootMyb1", "kN-m", 1e-3),
}


def write_out(
    log: pl.DataFrame,
    path: str | pathlib.Path,
    *,
    gearbox_ratio: float,
    description: str | None = None,
    channels: Sequence[str] | None = None,
) -> pathlib.Path:
    """Writes one episode of a step log (`turbo.envs.evaluation.play`'s) as an OpenFAST ASCII
    output file; returns its path.

    Args:
        log: the episode's rows (one ``controller`` and ``eval_seed``).
        path: the ``.out`` file (replaced atomically).
        gearbox_ratio: for ``GenSpeed`` (the log's generator speed is the low-speed shaft's).
        description: the header's description line; default: the controller and wind.
        channels: the log columns to write (`OPENFAST_CHANNELS` keys); default: every one the
            log has.

    Raises:
        InputError: the log holds several episodes or none, or a channel it lacks.
    """
    keys = [k for k in ("controller", "train_seed", "eval_seed") if k in log.columns]
    if log.height == 0 or (keys and log.select(keys).n_unique() != 1):
        raise InputError("write_out writes one episode: filter the log to one controller and wind first")
    wanted = [c for c in OPENFAST_CHANNELS if c in log.columns] if channels is None else list(channels)
    unknown = [c for c in wanted if c not in OPENFAST_CHANNELS or c not in log.columns]
    if unknown or "time" not in wanted:
        raise InputError(f"channels {unknown or ['time']} are not OpenFAST channels of this log")
    columns = []
    for c in wanted:
        factor = OPENFAST_CHANNELS[c][2] * (gearbox_ratio if c == "generator_speed_lss" else 1.0)
        columns.append(log[c].cast(pl.Float64).to_numpy() * factor)
    data = np.column_stack(columns)
    if not np.isfinite(data).all():
        raise InputError("the log has a non-finite value; OpenFAST's readers take finite numbers only")
    first = log.row(0, named=True)
    text = description or " ".join(
        f"{k} {first[k]}"
        for k in ("controller", "eval_seed", "wind_file")
        if k in first and first[k] is not None
    )
    header = [
        "turbo step log, written as OpenFAST's ASCII output",
        "",
        "",
        "",
        text,
        "",
        "\t".join(OPENFAST_CHANNELS[c][0] for c in wanted),
        "\t".join(f"({OPENFAST_CHANNELS[c][1]})" for c in wanted),
    ]
    rows = "\n".join("\t".join(f"{v:.9g}" for v in row) for row in data)
    out = pathlib.Path(path)
    write_atomic(out, lambda f: f.write(("\n".join(header) + "\n" + rows + "\n").encode()))
    return out
