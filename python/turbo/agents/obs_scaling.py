"""The DDPG agent's fixed affine observation scaling, per channel of turbo's env."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import numpy.typing as npt

from turbo.errors import ConfigError

__all__ = ["CHANNEL_SCALING", "TSR_SCALE", "ObsScaling"]

F32 = npt.NDArray[np.float32]

#: ``(offset, scale)`` per observation channel of turbo's env on the NREL 5-MW, around the seed's
#: operating point: 10.5 m/s mean wind with a turbulence std of about 1.5 m/s, rated rotor speed
#: 12.1 rpm = 1.267 rad/s, region-2 generator torque, pitch near 0. On another turbine
#: (`ObsScaling.sized`) the wind, speed and torque entries scale with it.
CHANNEL_SCALING: dict[str, tuple[float, float]] = {
    "wind_filtered": (10.5, 1.5),  # m/s
    "wind_raw": (10.5, 1.5),  # m/s
    "rotor_speed": (1.267, 0.1),  # rad/s
    "pitch": (0.0, 0.05),  # rad (about 3 deg)
    "torque": (38_000.0, 4_000.0),  # N m, generator (high-speed shaft)
    "generator_speed_lss": (1.267, 0.1),  # rad/s, as the rotor's
    "azimuth": (np.pi, np.pi),  # rad
    # The structural plant's, rounded from two 600-s baseline episodes in the seed's wind
    # (means 0.30 and -0.04 m, stds 0.10, 0.02 m, 0.29 and 0.07 m/s^2); velocities and the
    # nacelle's pitch acceleration follow from them at the tower's 0.33 Hz and slope.
    "TTDspFA": (0.3, 0.1),  # m
    "TTDspSS": (-0.04, 0.02),  # m
    "YawBrTVxp": (0.0, 0.14),  # m/s
    "YawBrTVyp": (0.0, 0.035),  # m/s
    "YawBrTAxp": (0.0, 0.3),  # m/s^2
    "YawBrTAyp": (0.0, 0.07),  # m/s^2
    "NcIMURAys": (0.0, 0.005),  # rad/s^2
    # The OpenFAST references' steady 10.5 m/s mean of RootMyb1 (9.1 MN m) and its swing.
    "RootMyc1": (9e6, 3e6),  # N m
    "RootMyc2": (9e6, 3e6),  # N m
    "RootMyc3": (9e6, 3e6),  # N m
    # The accelerometer's leaky integral: the true velocity's scale.
    "YawBrTVxp_est": (0.0, 0.14),  # m/s
}
#: The ``tsr`` channel's scale, around the rotor's own optimum (`ObsScaling.for_channels`).
TSR_SCALE = 0.5


@dataclass(frozen=True)
class ObsScaling:
    """Fixed affine observation scaling ``s = (obs - offset) / scale``, one entry per channel."""

    offset: tuple[float, ...]
    scale: tuple[float, ...]

    def __post_init__(self) -> None:
        if len(self.offset) != len(self.scale) or not self.offset:
            raise ConfigError(
                f"obs_offset ({len(self.offset)}) and obs_scale ({len(self.scale)}) "
                "need equal, non-zero lengths"
            )
        finite = all(math.isfinite(o) for o in self.offset)
        if not finite or not all(math.isfinite(s) and s > 0 for s in self.scale):
            raise ConfigError(
                f"obs_offset must be finite, obs_scale finite and > 0; got {self.offset}, {self.scale}"
            )

    @classmethod
    def for_channels(cls, channels: Sequence[str], *, tsr_opt: float | None = None) -> ObsScaling:
        """`CHANNEL_SCALING` of each channel, ``(tsr_opt, TSR_SCALE)`` for ``tsr`` (the env's
        optimum, `turbo.plant.EnvSpec.optimum`), and (0, 1) for a channel it does not know."""
        if "tsr" in channels and tsr_opt is None:
            raise ConfigError(
                "the 'tsr' channel's scaling needs the rotor's optimal tip-speed ratio (tsr_opt)"
            )
        known = {**CHANNEL_SCALING, "tsr": (tsr_opt or 0.0, TSR_SCALE)}
        pairs = [known.get(c, (0.0, 1.0)) for c in channels]
        return cls(tuple(p[0] for p in pairs), tuple(p[1] for p in pairs))

    @classmethod
    def sized(
        cls, channels: Sequence[str], *, tsr_opt: float | None, ratios: tuple[float, float, float]
    ) -> ObsScaling:
        """`for_channels` sized for another turbine: the wind entries times ``ratios[0]`` (its
        region-2.5 wind over the NREL 5-MW's), the rotor speed's times ``ratios[1]`` (rated
        speed) and the torque's times ``ratios[2]`` (rated generator torque). With ratios of
        exactly 1 (the built-in 5-MW) it is `for_channels` bit for bit."""
        base = cls.for_channels(channels, tsr_opt=tsr_opt)
        wind, speed, torque = ratios
        by = {
            "wind_filtered": wind,
            "wind_raw": wind,
            "rotor_speed": speed,
            "generator_speed_lss": speed,
            "torque": torque,
        }
        factors = [by.get(c, 1.0) for c in channels]
        return cls(
            tuple(o * f for o, f in zip(base.offset, factors, strict=True)),
            tuple(s * f for s, f in zip(base.scale, factors, strict=True)),
        )

    @property
    def dim(self) -> int:
        return len(self.offset)

    def __call__(self, obs: npt.NDArray[Any]) -> F32:
        """Scaled observations ``(n, dim)`` float32 from raw ones ``(n, dim)``."""
        return np.asarray((obs - np.asarray(self.offset)) / np.asarray(self.scale), dtype=np.float32)
