"""Spaces and info shared by the single and the vector environment."""

from __future__ import annotations

import numpy as np
from gymnasium import spaces

from turbo.plant import EnvSpec


def observation_space(spec: EnvSpec) -> spaces.Box:
    """float32 Box of the observation, channel by channel (``spec.observation_channels``).

    The bounds are physical envelopes, wide enough for any wind a user supplies: wind +-100 m/s,
    rotor speed 0..100 rad/s, pitch 0..90 deg, torque 0..max, tsr 0..1000.
    """
    bounds = {
        "wind_filtered": (-100.0, 100.0),
        "wind_raw": (-100.0, 100.0),
        "rotor_speed": (0.0, 100.0),
        "pitch": (0.0, np.pi / 2),
        "torque": (0.0, spec.max_torque_nm),
        "tsr": (0.0, 1000.0),
    }
    low, high = zip(*(bounds[c] for c in spec.observation_channels))
    return spaces.Box(
        low=np.array(low, dtype=np.float32), high=np.array(high, dtype=np.float32), dtype=np.float32
    )


def action_space() -> spaces.Box:
    """float32 Box [-1, 1]^2: pitch rate and generator-torque rate as fractions of the limits."""
    return spaces.Box(low=-1.0, high=1.0, shape=(2,), dtype=np.float32)
