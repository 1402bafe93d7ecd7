"""Spaces and info shared by the single and the vector environment."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from gymnasium import spaces

from turbo.errors import ConfigError, InputError
from turbo.plant import EnvSpec


def observation_space(spec: EnvSpec) -> spaces.Box:
    """float32 Box of the observation, channel by channel (``spec.observation_channels``).

    The bounds are physical envelopes, wide enough for any wind a user supplies: wind +-100 m/s,
    rotor speed 0..100 rad/s, pitch 0..90 deg, torque 0..max, tsr 0..1000; the motion channels:
    generator speed +-100 rad/s, azimuth 0..2 pi, tower-top deflections +-50 m, velocities
    +-50 m/s, accelerations +-1000 m/s^2, the nacelle's +-1000 rad/s^2 and blade-root moments
    +-1e10 N m.
    """
    bounds = {
        "wind_filtered": (-100.0, 100.0),
        "wind_raw": (-100.0, 100.0),
        "rotor_speed": (0.0, 100.0),
        "pitch": (0.0, np.pi / 2),
        "torque": (0.0, spec.max_torque_nm),
        "tsr": (0.0, 1000.0),
        "generator_speed_lss": (-100.0, 100.0),
        "azimuth": (0.0, 2 * np.pi),
        "TTDspFA": (-50.0, 50.0),
        "TTDspSS": (-50.0, 50.0),
        "YawBrTVxp": (-50.0, 50.0),
        "YawBrTVyp": (-50.0, 50.0),
        "YawBrTAxp": (-1000.0, 1000.0),
        "YawBrTAyp": (-1000.0, 1000.0),
        "NcIMURAys": (-1000.0, 1000.0),
        "RootMyc1": (-1e10, 1e10),
        "RootMyc2": (-1e10, 1e10),
        "RootMyc3": (-1e10, 1e10),
        "YawBrTVxp_est": (-1000.0, 1000.0),
    }
    low, high = zip(*(bounds[c] for c in spec.observation_channels))
    return spaces.Box(
        low=np.array(low, dtype=np.float32), high=np.array(high, dtype=np.float32), dtype=np.float32
    )


def action_space() -> spaces.Box:
    """float32 Box [-1, 1]^2: pitch rate and generator-torque rate as fractions of the limits."""
    return spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)


def info_selection(info_channels: Sequence[str] | None) -> tuple[tuple[str, ...], tuple[int, ...]]:
    """The info channels a step reports and their rows in the plant's info: every channel
    (``EnvSpec.info_channels()``) with None, none (an empty info dict, which Gymnasium allows,
    and the step builds no info) with ``[]``."""
    every = EnvSpec.info_channels()
    if info_channels is None:
        return tuple(every), tuple(range(len(every)))
    if isinstance(info_channels, str):
        raise ConfigError(f"info_channels must be a list of channel names, got the string {info_channels!r}")
    unknown = [c for c in info_channels if c not in every]
    if unknown:
        raise ConfigError(f"info_channels: unknown channels {unknown}; the channels are {every}")
    names = tuple(dict.fromkeys(info_channels))
    return names, tuple(every.index(c) for c in names)


def check_render_mode(render_mode: str | None) -> None:
    """Gymnasium's convention for ``render_mode``: None, or one of the env's ``render_modes``
    (turbo's envs render nothing, so only None)."""
    if render_mode is not None:
        raise InputError(
            f"render_mode={render_mode!r}: turbo's envs have no render modes (metadata['render_modes'] "
            "is empty); draw a step log with turbo.plots.episode instead"
        )
