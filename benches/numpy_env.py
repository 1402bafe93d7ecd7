"""A numpy peer of turbo's environment: the same 1-DOF NREL 5-MW model (case A), vectorised over
envs with numpy only. It exists to give turbo's environment benchmarks (``bench_envs.py``) a fair
yardstick measured in the same run; it is not part of the package.

The model follows ``crates/plant`` step for step:

- Wind: a per-env IEC 61400-1 Kaimal record (class B, 10.5 m/s, hub 90 m) drawn at every
  (auto)reset by random phases on the Kaimal amplitudes and an inverse real FFT, periodic, one
  sample per step boundary (``episode_steps + 1`` samples). Or one given record for every episode.
- Measurement: true wind plus white noise (sigma 0.1 m/s) through the causal 5th-order Butterworth
  low-pass at 0.25 Hz, fs = 40 Hz, as second-order sections in direct form II transposed, started
  in the steady state of the first measured sample. SciPy designs the sections (at construction
  only); the state update is numpy, vectorised over envs.
- Actuators: action ``[pitch rate, torque rate]`` in [-1, 1] times the rate limits, rate clipped
  (NaN counts as 0), then the pitch clipped to 0..90 deg and the torque to 0..47,402.91 N m.
- Aerodynamics: bilinear lookup of Cq and Ct in turbo's own Cp/Ct/Cq surface (tsr 0.5..30 step
  0.05, pitch -2..28 deg step 0.5, clamped at the edges, except that above the top ratio the
  loads are those at the top ratio in the wind omega R / 30), at the true wind at the start of the
  step.
- Drivetrain: explicit Euler on ``J domega/dt = tau_aero - N tau_gen``, ``J = J_rotor + N^2 J_gen``,
  speed floored at 0; electrical power ``eta N tau_gen`` times the step's mean speed.
- Reward r1 with ``P* = min(eta rho A Cp_max u^3 / 2, P_rated)`` on the filtered wind (>= 1 W), the
  tip-speed ratio on the true wind at the end of the step.
- Episodes truncate after ``episode_steps`` (4000 of 0.025 s); Gymnasium's NEXT_STEP autoreset:
  the step after the last one ignores its action and returns the first observation of a new
  episode, reward 0.

Vectorisation choices (what makes it a fair peer rather than a strawman): every per-step array is
preallocated and updated with in-place ufuncs (``out=``); the wind is stored time-major so each
step reads one contiguous row; the lookup brackets are computed arithmetically on the uniform
axes, and the four corners of each table come from per-cell tables (``a``, ``b - a``, ``c``,
``d - c``) gathered with one index array; multiplications by filter coefficients equal to 1 and
terms with coefficients equal to 0 are skipped. Case A has no termination, so every sub-env of a
batch truncates on the same step: one step counter serves the batch (a peer with termination
would need a per-env index and a gather of the wind). Sub-envs share one random generator for
phases and noise (turbo gives each sub-env its own ChaCha stream; the statistics are the same, the
draws are not). Random phases are drawn as points on the unit circle (a pair of normals over its
norm), as turbo does.

Agreement with turbo (checked by ``bench_envs.py`` before it times anything): on a shared wind record
with noise 0 and the same actions, rotor speed, power, tip-speed ratio, thrust, pitch and torque are
equal to turbo's bit for bit, across autoresets. The filtered wind (hence P* and the reward) differs
by about 1e-13 relative: SciPy and turbo pair the Butterworth's poles and zeros into different
sections (same transfer function, different rounding, amplified by poles near z = 1).

Outputs match turbo's Gymnasium vector env: fresh float32 observations ``[u_filtered, omega]``,
fresh rewards and flags, and an info dict of fresh float64 arrays (``INFO_CHANNELS``).
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any

import numpy as np
import numpy.typing as npt

# np.clip is a Python wrapper around the clip ufunc (about 1 us of overhead per call at small
# sizes); use the ufunc itself where numpy exposes it.
_clip: Any = getattr(getattr(getattr(np, "_core", None), "umath", None), "clip", None) or np.clip

_F64 = npt.NDArray[np.float64]

INFO_CHANNELS = (
    "power",
    "tsr",
    "rotor_speed",
    "pitch",
    "torque",
    "thrust",
    "aero_torque",
    "wind",
    "wind_filtered",
)

# NREL 5-MW (Jonkman et al. 2009), as in crates/plant/src/params.rs.
NREL5MW = {
    "rotor_inertia": 38_759_227.0,
    "generator_inertia": 534.116,
    "gearbox_ratio": 97.0,
    "generator_efficiency": 0.944,
    "rated_power": 5.0e6,
    "max_torque": 47_402.91,
    "max_torque_rate": 15_000.0,
    "min_pitch": 0.0,
    "max_pitch": math.radians(90.0),
    "max_pitch_rate": math.radians(8.0),
    "air_density": 1.225,
    "radius": 63.0,
}


@dataclasses.dataclass(frozen=True)
class Tables:
    """A Cp/Ct/Cq surface on uniform axes (tsr along rows, pitch in rad along columns) and the
    rotor's pitch-0 optimum."""

    tsr: npt.NDArray[np.float64]
    pitch_rad: npt.NDArray[np.float64]
    ct: npt.NDArray[np.float64]
    cq: npt.NDArray[np.float64]
    tsr_opt: float
    cp_max: float


@functools.cache
def turbo_tables() -> Tables:
    """turbo's own surface, computed by turbo's BEM on the grid its ``EnvSpec`` uses (tsr 0.5..30 step
    0.05, pitch -2..28 deg step 0.5, 10.5 m/s), and the optimum ``EnvSpec`` reports, so that both
    environments look up identical tables. Needs turbo only here, at construction."""
    from turbo.bem import Rotor
    from turbo.plant import EnvSpec

    tsr: _F64 = 2.0 + 0.05 * np.arange(-30, 561, dtype=np.float64)
    pitch_deg: _F64 = -2.0 + 0.5 * np.arange(61, dtype=np.float64)
    surf = Rotor.nrel5mw().surface(tsr=tsr, pitch_deg=pitch_deg, wind_speed_m_s=10.5)
    tsr_opt, cp_max = EnvSpec(case="A").optimum
    # Rust's f64::to_radians and numpy's deg2rad both multiply by pi / 180.
    pitch_rad = np.deg2rad(pitch_deg).astype(np.float64)
    return Tables(tsr, pitch_rad, np.asarray(surf.ct), np.asarray(surf.cq), tsr_opt, cp_max)


def butter_sos(order: int = 5, cutoff_hz: float = 0.25, fs_hz: float = 40.0) -> npt.NDArray[np.float64]:
    """SciPy's Butterworth low-pass sections ``[b0, b1, b2, 1, a1, a2]``. turbo designs the same
    filter but pairs and orders the sections differently: the transfer function is the same,
    the rounding is not (up to a few 1e-13 relative in the output, the poles lying near z = 1)."""
    from scipy.signal import butter

    return np.asarray(butter(order, cutoff_hz, fs=fs_hz, output="sos"), dtype=np.float64)


class _Axis:
    """A uniform grid axis, bracketed as turbo's ``Axis::bracket`` does: ``t = clamp((x - x0) / step,
    0, n - 1)``, ``i = min(floor(t), n - 2)``, fraction ``t - i``."""

    def __init__(self, values: npt.NDArray[np.float64]) -> None:
        n = values.size
        step = (values[-1] - values[0]) / (n - 1)
        if not np.all(np.abs(np.diff(values) - step) <= 1e-9 * step):
            raise ValueError("the peer needs uniform axes")
        self.x0 = float(values[0])
        self.inv = 1.0 / step
        self.n = n

    def bracket(
        self, x: npt.NDArray[np.float64], frac: npt.NDArray[np.float64], idx: npt.NDArray[np.intp]
    ) -> None:
        """Writes the interval indices of ``x`` into ``idx`` and the fractions into ``frac``
        (in place; ``frac`` may be ``x``)."""
        np.subtract(x, self.x0, out=frac)
        frac *= self.inv
        _clip(frac, 0.0, self.n - 1.0, out=frac)
        np.copyto(idx, frac, casting="unsafe")
        np.minimum(idx, self.n - 2, out=idx)
        frac -= idx


class NumpyBatchEnv:
    """``num_envs`` turbines in numpy arrays, stepped together, NEXT_STEP autoreset.

    ``wind``: ``None`` for a new Kaimal record per episode and env, or an array of
    ``episode_steps + 1`` samples (m/s, one per step boundary) used by every env and episode.
    """

    def __init__(
        self,
        num_envs: int,
        seed: int = 0,
        *,
        tables: Tables | None = None,
        wind: npt.ArrayLike | None = None,
        episode_steps: int = 4000,
        dt: float = 0.025,
        noise_sigma: float = 0.1,
        wind_mean: float = 10.5,
        reference_intensity: float = 0.14,
        hub_height: float = 90.0,
        tsr_weight: float = 1.0,
        power_weight: float = 1.0,
        params: dict[str, float] | None = None,
        synthesis_chunk: int = 512,
    ) -> None:
        if num_envs < 1:
            raise ValueError("num_envs must be >= 1")
        n = self.num_envs = int(num_envs)
        self.episode_steps = int(episode_steps)
        self.dt = float(dt)
        self.noise_sigma = float(noise_sigma)
        self.tables = tables if tables is not None else turbo_tables()
        self.info_channels = INFO_CHANNELS
        p = dict(NREL5MW, **(params or {}))
        self.p = p
        r = p["radius"]
        ngb = p["gearbox_ratio"]
        rho = p["air_density"]
        self._r = r
        self._ngb = ngb
        self._eta = p["generator_efficiency"]
        self._dt_over_j = self.dt / (p["rotor_inertia"] + ngb * ngb * p["generator_inertia"])
        # 0.5 rho pi R^2 (times u^2 gives the dynamic force scale), evaluated left to right as in Rust.
        self._qa_const = 0.5 * rho * math.pi * r * r
        t = self.tables
        area = math.pi * r * r
        self._tsr_opt = float(t.tsr_opt)
        self._pstar_const = self._eta * 0.5 * rho * area * t.cp_max
        self._rated = p["rated_power"]
        self._wt = float(tsr_weight)
        self._wp = float(power_weight)
        # powi as Rust expands it: repeated multiplication.
        r5, opt3 = r * r * r * r * r, t.tsr_opt * t.tsr_opt * t.tsr_opt
        self._region2_k = 0.5 * rho * math.pi * r5 * t.cp_max / opt3 / (ngb * ngb * ngb)
        self._pitch_lim = (p["min_pitch"], p["max_pitch"], p["max_pitch_rate"])
        self._torque_lim = (0.0, p["max_torque"], p["max_torque_rate"])

        # Lookup: per-cell corner tables a, b - a, c, d - c (flat index i * n_pitch + j), as turbo's
        # CpSurface::lookup computes lo = a + fy (b - a), hi = c + fy (d - c), lo + fx (hi - lo).
        self._ax_tsr = _Axis(np.asarray(t.tsr, dtype=np.float64))
        self._tsr_top = float(t.tsr[-1])
        self._ax_pitch = _Axis(np.asarray(t.pitch_rad, dtype=np.float64))
        npitch = self._ax_pitch.n
        self._npitch = npitch

        def corners(tab: npt.NDArray[np.float64]) -> list[npt.NDArray[np.float64]]:
            f = np.ascontiguousarray(tab, dtype=np.float64).ravel()
            pad = np.concatenate([f, np.zeros(npitch + 1)])
            a, b = f, pad[1 : f.size + 1]
            c, d = pad[npitch : npitch + f.size], pad[npitch + 1 : npitch + 1 + f.size]
            return [a.copy(), b - a, c.copy(), d - c]

        self._cq_tab = corners(t.cq)
        self._ct_tab = corners(t.ct)

        # Filter sections, with the operations each needs (coefficients 1 and 0 skipped).
        self._sos = butter_sos(5, 0.25, 1.0 / self.dt)
        ns = self._sos.shape[0]
        self._z = np.zeros((ns, 2, n))
        self._y = np.zeros((ns, n))

        # Wind: time-major (episode_steps + 1, n), one contiguous row per step.
        self._steps1 = self.episode_steps + 1
        self._wind = np.empty((self._steps1, n))
        self._given_wind = None
        if wind is not None:
            w = np.asarray(wind, dtype=np.float64)
            if w.shape != (self._steps1,):
                raise ValueError(f"wind must have {self._steps1} samples, got shape {w.shape}")
            self._given_wind = w
        self._chunk = int(synthesis_chunk)
        nk = self.episode_steps  # samples of the periodic record
        if wind is None:
            sigma = reference_intensity * (0.75 * wind_mean + 5.6)
            lv = 8.1 * 0.7 * min(hub_height, 60.0) / wind_mean
            df = 1.0 / (nk * self.dt)
            f = np.arange(nk // 2 + 1) * df
            psd = 4.0 * sigma**2 * lv / (1.0 + 6.0 * f * lv) ** (5.0 / 3.0)
            amps = np.sqrt(2.0 * psd * df)
            amps[0] = 0.0
            if nk % 2 == 0:
                amps[-1] = 0.0
            # The inverse real FFT doubles each bin: each gets amp / 2.
            self._half_amps = 0.5 * amps
            self._wind_mean = float(wind_mean)
        self._low_wind = False  # some sample <= 0.01 m/s: the aerodynamics need the no-load mask

        # State and scratch (1-D, contiguous).
        self._omega = np.empty(n)
        self._pitch = np.empty(n)
        self._torque = np.empty(n)
        self._wf = np.empty(n)  # filtered wind (the observation)
        self._s = [np.empty(n) for _ in range(8)]
        self._i_tsr = np.empty(n, dtype=np.intp)
        self._i_pitch = np.empty(n, dtype=np.intp)
        self._above = np.empty(n, dtype=bool)
        self._u_at = np.empty(n)
        self._k = 0
        self._needs_reset = False
        self._seed(seed)
        self._reset_all()

    # ------------------------------------------------------------------ reset

    def _seed(self, seed: int | None) -> None:
        # SFC64: numpy's fastest bit generator (about 15 % faster normals than PCG64 here).
        self._rng = np.random.Generator(np.random.SFC64(seed))

    def _synthesise(self) -> None:
        """New Kaimal records for every env, into the time-major wind array."""
        if self._given_wind is not None:
            self._wind[...] = self._given_wind[:, None]
            self._low_wind = bool(self._given_wind.min() <= 0.01)
            return
        nk = self.episode_steps
        nf = self._half_amps.size
        w = self._wind
        low = np.inf
        for c0 in range(0, self.num_envs, self._chunk):
            c1 = min(c0 + self._chunk, self.num_envs)
            # Uniform phases as points on the unit circle: a pair of normals over its norm
            # (cheaper than cos and sin of uniform angles; turbo samples the unit circle too).
            spec = self._rng.standard_normal((c1 - c0, 2 * nf)).view(np.complex128)
            r = np.abs(spec)
            np.maximum(r, 1e-300, out=r)
            np.divide(self._half_amps, r, out=r)
            spec *= r
            # norm="forward": no 1/n on the inverse, x_k = sum_j amp_j cos(2 pi j k / n + phi_j).
            x = np.fft.irfft(spec, n=nk, axis=1, norm="forward")
            x += self._wind_mean
            low = min(low, float(x.min()))
            w[:nk, c0:c1] = x.T
            w[nk, c0:c1] = x[:, 0]
        self._low_wind = low <= 0.01

    def _reset_all(self) -> None:
        self._synthesise()
        u0 = self._wind[0]
        np.multiply(u0, self._tsr_opt, out=self._omega)
        np.divide(self._omega, self._r, out=self._omega)
        np.maximum(self._omega, 0.0, out=self._omega)
        t = self._torque
        np.multiply(self._omega, self._ngb, out=t)
        np.multiply(t, t, out=t)
        t *= self._region2_k
        _clip(t, 0.0, self._torque_lim[1], out=t)
        self._pitch.fill(min(max(0.0, self._pitch_lim[0]), self._pitch_lim[1]))
        x = self._measure(0, self._wf)
        # Steady state of each section for the constant input x (scipy's sosfilt_zi * x).
        v = x
        for s, (b0, b1, b2, _, a1, a2) in enumerate(self._sos):
            y = self._y[s]
            np.multiply(v, b0 + b1 + b2, out=y)
            y /= 1.0 + a1 + a2
            z0, z1 = self._z[s]
            np.multiply(v, b2, out=z1)
            z1 -= a2 * y
            np.multiply(v, b0, out=z0)
            np.subtract(y, z0, out=z0)
            v = y
        # turbo starts the observation at the measured sample itself.
        self._k = 0
        self._needs_reset = False

    def _measure(self, k: int, out: npt.NDArray[np.float64]) -> npt.NDArray[np.float64]:
        """True wind at step boundary k plus white noise, into ``out``."""
        if self.noise_sigma > 0.0:
            self._rng.standard_normal(out=out)
            out *= self.noise_sigma
            out += self._wind[k]
        else:
            np.copyto(out, self._wind[k])
        return out

    def reset(self, seed: int | None = None) -> tuple[npt.NDArray[np.float32], dict[str, Any]]:
        if seed is not None:
            self._seed(seed)
        self._reset_all()
        return self._obs(), {}

    def _obs(self) -> npt.NDArray[np.float32]:
        obs = np.empty((self.num_envs, 2), dtype=np.float32)
        obs[:, 0] = self._wf
        obs[:, 1] = self._omega
        return obs

    # ------------------------------------------------------------------- step

    def _filter(self, x: npt.NDArray[np.float64]) -> None:
        """One sample through the cascade (direct form II transposed), result in ``self._wf``."""
        tmp = self._s[7]
        v = x
        for s, (b0, b1, b2, _, a1, a2) in enumerate(self._sos):
            y = self._y[s]
            z0, z1 = self._z[s]
            # y = b0 v + z0
            if b0 == 1.0:
                np.add(v, z0, out=y)
            else:
                np.multiply(v, b0, out=y)
                y += z0
            # z0 = b1 v - a1 y + z1
            np.multiply(y, a1, out=tmp)
            if b1 == 1.0:
                np.subtract(v, tmp, out=z0)
            else:
                np.multiply(v, b1, out=z0)
                z0 -= tmp
            z0 += z1
            # z1 = b2 v - a2 y
            if a2 == 0.0:
                np.multiply(v, b2, out=z1)
            else:
                np.multiply(y, a2, out=tmp)
                if b2 == 0.0:
                    np.negative(tmp, out=z1)
                elif b2 == 1.0:
                    np.subtract(v, tmp, out=z1)
                else:
                    np.multiply(v, b2, out=z1)
                    z1 -= tmp
            v = y
        np.copyto(self._wf, v)

    def _actuate(self, a: _F64, x: _F64, lim: tuple[float, float, float], s: _F64) -> None:
        """Rate-limited, range-clipped actuator: ``x <- clip(x + clip(a rate) dt)``."""
        lo, hi, rate = lim
        np.multiply(a, rate, out=s)
        _clip(s, -rate, rate, out=s)
        s *= self.dt
        s += x
        _clip(s, lo, hi, out=x)

    def _lookup(
        self, tab: list[_F64], k: npt.NDArray[np.intp], fx: _F64, fy: _F64, out: _F64, tmp: _F64
    ) -> None:
        """Bilinear value in cells ``k`` at fractions ``fx`` (tsr) and ``fy`` (pitch), into ``out``."""
        a, ba, c, dc = (t[k] for t in tab)
        ba *= fy
        ba += a  # lo
        dc *= fy
        dc += c  # hi
        np.subtract(dc, ba, out=tmp)
        tmp *= fx
        np.add(ba, tmp, out=out)

    def step(
        self, actions: npt.ArrayLike
    ) -> tuple[npt.NDArray[np.float32], _F64, npt.NDArray[np.bool_], npt.NDArray[np.bool_], dict[str, _F64]]:
        """``(obs, rewards, terminated, truncated, info)``, fresh arrays, as turbo's vector env."""
        n = self.num_envs
        if self._needs_reset:
            self._reset_all()
            info = np.zeros((len(INFO_CHANNELS), n))
            ch = dict(zip(INFO_CHANNELS, info))
            np.copyto(ch["rotor_speed"], self._omega)
            np.copyto(ch["pitch"], self._pitch)
            np.copyto(ch["torque"], self._torque)
            np.copyto(ch["wind"], self._wind[0])
            np.copyto(ch["wind_filtered"], self._wf)
            return self._obs(), np.zeros(n), np.zeros(n, dtype=bool), np.zeros(n, dtype=bool), ch
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (n, 2):
            raise ValueError(f"actions must have shape ({n}, 2), got {a.shape}")
        if np.isnan(a).any():
            a = np.where(np.isnan(a), 0.0, a)
        s0, s1, s2, s3, s4, s5, s6, _ = self._s
        k = self._k
        u0, u1 = self._wind[k], self._wind[k + 1]
        info = np.empty((len(INFO_CHANNELS), n))
        (power, tsr_out, omega_out, pitch_out, torque_out, thrust, aero_torque, wind_out, wf_out) = info

        # Actuators move first.
        self._actuate(a[:, 0], self._pitch, self._pitch_lim, s0)
        self._actuate(a[:, 1], self._torque, self._torque_lim, s0)
        omega, pitch = self._omega, self._pitch

        # Aerodynamics at (u0, omega, pitch): brackets on the uniform axes, bilinear Cq and Ct.
        np.divide(self._r, u0, out=s0)
        s0 *= omega  # tsr
        # Above the top ratio the loads are those at the top ratio in the wind omega R / top.
        above, u_at = self._above, self._u_at
        np.greater(s0, self._tsr_top, out=above)
        np.copyto(u_at, u0)
        if above.any():
            np.multiply(omega, self._r / self._tsr_top, out=u_at, where=above)
            np.minimum(s0, self._tsr_top, out=s0)
        it, ip = self._i_tsr, self._i_pitch
        self._ax_tsr.bracket(s0, s0, it)  # s0: fx
        self._ax_pitch.bracket(pitch, s1, ip)  # s1: fy
        it *= self._npitch
        it += ip  # cell
        self._lookup(self._cq_tab, it, s0, s1, s2, s3)  # cq
        self._lookup(self._ct_tab, it, s0, s1, s3, s4)  # ct
        np.multiply(u_at, self._qa_const, out=s4)
        s4 *= u_at  # q_a
        np.multiply(s4, s3, out=thrust)
        s4 *= self._r
        np.multiply(s4, s2, out=aero_torque)
        if self._low_wind:
            calm = u0 <= 0.01
            thrust[calm] = 0.0
            aero_torque[calm] = 0.0

        # Drivetrain: explicit Euler, then the step's mean speed for the power.
        np.multiply(self._torque, self._ngb, out=s5)  # N tau_g
        np.subtract(aero_torque, s5, out=s6)
        s6 *= self._dt_over_j
        s6 += omega
        np.maximum(s6, 0.0, out=s6)  # w1
        np.add(omega, s6, out=s2)
        s2 *= 0.5
        np.multiply(s5, self.dt, out=power)
        power *= s2
        power *= self._eta
        power /= self.dt
        self._omega, self._s[6] = s6, omega
        omega = s6

        # Measurement, filter, tip-speed ratio on the true wind, reward.
        self._filter(self._measure(k + 1, s0))
        wf = self._wf
        np.maximum(u1, 0.1, out=s1)
        np.divide(self._r, s1, out=s1)
        np.multiply(omega, s1, out=tsr_out)
        np.maximum(wf, 0.0, out=s1)
        np.multiply(s1, s1, out=s2)
        s2 *= s1
        s2 *= self._pstar_const
        np.minimum(s2, self._rated, out=s2)
        np.maximum(s2, 1.0, out=s2)  # P*
        np.subtract(power, s2, out=s3)
        np.abs(s3, out=s3)
        s3 *= self._wp
        s3 /= s2
        rew = np.subtract(tsr_out, self._tsr_opt)
        np.abs(rew, out=rew)
        rew *= -self._wt
        rew /= self._tsr_opt
        rew -= s3

        np.copyto(omega_out, omega)
        np.copyto(pitch_out, pitch)
        np.copyto(torque_out, self._torque)
        np.copyto(wind_out, u1)
        np.copyto(wf_out, wf)
        self._k = k + 1
        done = self._k >= self.episode_steps
        self._needs_reset = done
        trunc = np.full(n, done)
        return self._obs(), rew, np.zeros(n, dtype=bool), trunc, dict(zip(INFO_CHANNELS, info))
