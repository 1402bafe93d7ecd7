"""Blade Element Momentum aerodynamics: airfoils, rotors, operating points and Cp surfaces.

The solver is Ning's guaranteed-convergence BEM (residual in the inflow angle, bracketed
Brent root find) with CCBlade's option set: Prandtl tip and hub loss, Buhl's high-induction
correction, wake rotation and drag in the induction on or off, precone, tilt, yaw, power-law
shear and azimuthal averaging over sectors. SI units; pitch, twist and azimuth in degrees.

>>> import numpy as np
>>> from turbo.bem import Rotor, CpSurface
>>> rotor = Rotor.nrel5mw()
>>> op = rotor.evaluate(wind_speed_m_s=10.5, rotor_speed_rad_s=1.2583, pitch_deg=0.0)
>>> round(op.aero_power_w / 1e6, 2), round(op.ct, 3)
(4.23, 0.779)
>>> op.nodes.shape
(17, 13)
>>> surf = rotor.surface(tsr=np.arange(2, 14.01, 0.5), pitch_deg=np.arange(-2, 24.01, 1.0))
>>> surf.cp.shape
(25, 27)
>>> cp, tsr, pitch = surf.cp_max
>>> round(cp, 4), tsr, pitch
(0.478, 7.5, 0.0)
>>> float(surf.cp_at(7.5, 0.0)) == cp
True

Polar fits (``polar_fit=``): ``"smoothing"`` (default) is FITPACK's smoothing cubic over alpha
in radians with CCBlade's smoothing (s = 0.005 for cl, 0.0005 for cd), which reproduces
CCBlade's surfaces; ``"cubic"`` and ``"linear"`` interpolate the table points exactly.
"""

from __future__ import annotations

from turbo._core import Airfoil, BladeLoads, CpSurface, OperatingPoint, Rotor

__all__ = ["Airfoil", "BladeLoads", "CpSurface", "OperatingPoint", "Rotor"]
