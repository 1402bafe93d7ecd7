"""turbo: a wind-turbine control laboratory.

The Rust core (`turbo._core`, private) does the physics; this package is its Python face.

>>> import turbo
>>> rotor = turbo.bem.Rotor.nrel5mw()
>>> round(rotor.evaluate(wind_speed_m_s=10.5, rotor_speed_rad_s=1.2583, pitch_deg=0.0).cp, 3)
0.478
"""

from __future__ import annotations

from turbo import bem, envs, errors, plant, turbines
from turbo._core import __version__
from turbo.errors import TurboError

__all__ = ["TurboError", "__version__", "bem", "envs", "errors", "plant", "turbines"]
