"""Hardening: no abort, panic, hang or NaN from any input of the native core.

Each case of issue 13 (items 1, 2, 4-8 and the native part of 11) gives a typed turbo error or a
finite result. Cases that could abort the interpreter (huge allocations) or hang run in a
subprocess with a timeout.
"""

from __future__ import annotations

import math
import pathlib
import re
import subprocess
import sys
import textwrap
import warnings
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from turbo import errors
from turbo._core import (
    NativePolicy,
    butter_lowpass,
    kaimal_psd,
    lowpass,
    setpoint_actions,
    summarise_episode,
)
from turbo.bem import Airfoil, CpSurface, Rotor
from turbo.plant import BatchEnv, EnvSpec, TurbineParams, WindSeries, rollout

DATA = pathlib.Path(__file__).parent / "data"
AD15 = (DATA / "DU25_A17.ad15.dat").read_text()
BLADE = (DATA / "NRELOffshrBsline5MW_AeroDyn_blade.dat").read_text()
ROSCO = (DATA / "rosco_Cp_Ct_Cq.NREL5MW.txt").read_text()
PROPERTY = settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def with_value(text: str, key: str, value: object) -> str:
    """`text` with the value of its first `value  key` line replaced."""
    out, n = re.subn(rf"^(\s*)\S+(\s+{key}\b)", rf"\g<1>{value}\g<2>", text, count=1, flags=re.M)
    assert n == 1, key
    return out


def run_isolated(code: str, timeout: float = 60.0) -> subprocess.CompletedProcess[str]:
    """Runs `code` in a fresh interpreter (an abort there cannot take the test run down)."""
    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=timeout,
        check=False,
    )


def assert_raises_in_subprocess(code: str, error: str, timeout: float = 60.0) -> None:
    """`code` must exit 0 after catching `turbo.errors.<error>`, within `timeout` seconds."""
    wrapped = f"""
import sys
from turbo import errors
try:
{textwrap.indent(textwrap.dedent(code), "    ")}
except errors.{error} as e:
    print("CAUGHT", type(e).__name__, e)
    sys.exit(0)
print("NO ERROR")
sys.exit(3)
"""
    p = run_isolated(wrapped, timeout)
    assert p.returncode == 0, f"exit {p.returncode}: {p.stdout}{p.stderr}"
    assert f"CAUGHT {error}" in p.stdout or "CAUGHT" in p.stdout, p.stdout


# Items 1 and 2: sizes read from files or arguments, checked before allocation.


@pytest.mark.parametrize("count", ["1000000000", "9223372036854775807"])
def test_huge_polar_and_blade_counts_are_parse_errors(tmp_path: pathlib.Path, count: str) -> None:
    for key in ("NumTabs", "NumAlf"):
        p = tmp_path / f"{key}.dat"
        p.write_text(with_value(AD15, key, count))
        assert_raises_in_subprocess(
            f"from turbo.bem import Airfoil\nAirfoil.from_file({str(p)!r})", "ParseError"
        )
    blade = tmp_path / "blade.dat"
    blade.write_text(with_value(BLADE, "NumBlNds", count))
    code = f"""
from turbo.bem import Rotor
Rotor.from_aerodyn({str(blade)!r}, [{str(DATA / "DU25_A17.ad15.dat")!r}] * 8, hub_radius=1.5)
"""
    assert_raises_in_subprocess(code, "ParseError")


def test_error_messages_of_huge_counts_name_the_file_and_line(tmp_path: pathlib.Path) -> None:
    p = tmp_path / "tabs.dat"
    p.write_text(with_value(AD15, "NumTabs", 1000000000))
    with pytest.raises(errors.ParseError, match=rf"^{re.escape(str(p))}:\d+: NumTabs = 1000000000"):
        Airfoil.from_file(p)


def test_aerodyn13_with_a_huge_table_count_and_one_column(tmp_path: pathlib.Path) -> None:
    p = tmp_path / "a13.dat"
    p.write_text("title\ntitle\n9223372036854775808 tables\n" + "1\n" * 11 + "0\n1\n2\n")
    with pytest.raises(errors.ParseError, match=rf"^{re.escape(str(p))}:3:"):
        Airfoil.from_file(p)


@pytest.mark.parametrize("num_envs", [10**11, 2**64 - 1, 100_001])
def test_native_policy_with_a_huge_batch(num_envs: int) -> None:
    code = f"""
from turbo._core import NativePolicy
from turbo.plant import EnvSpec
NativePolicy(EnvSpec(channels=["pitch", "torque"], episode_steps=10), "pi", {num_envs})
"""
    assert_raises_in_subprocess(code, "OutOfRangeError")


def test_internal_error_is_a_turbo_error() -> None:
    assert issubclass(errors.InternalError, errors.TurboError)
    assert issubclass(errors.InternalError, RuntimeError)
    assert "InternalError" in errors.__all__


# Item 4: inputs that hung the fits and the sector loop.


@pytest.mark.parametrize("cl", [1e200, 1e308])
def test_huge_lift_is_refused_quickly(tmp_path: pathlib.Path, cl: float) -> None:
    alpha = np.linspace(-10.0, 15.0, 8).tolist()
    lift = np.linspace(-0.5, 1.2, 8).tolist()
    lift[3] = cl
    drag = [0.01] * 8
    code = f"""
import numpy as np
from turbo.bem import Airfoil
lift = np.linspace(-0.5, 1.2, 8); lift[3] = {cl!r}
Airfoil.from_table(np.linspace(-10.0, 15.0, 8), lift, np.full(8, 0.01))
"""
    assert_raises_in_subprocess(code, "PolarError", timeout=30)
    csv = tmp_path / "big.csv"
    csv.write_text(
        "alpha_deg,cl,cd\n" + "".join(f"{a!r},{c!r},{d!r}\n" for a, c, d in zip(alpha, lift, drag))
    )
    assert_raises_in_subprocess(
        f"from turbo.bem import Airfoil\nAirfoil.from_file({str(csv)!r})", "PolarError", 30
    )
    lines = AD15.splitlines(keepends=True)
    i = next(k for k, ln in enumerate(lines) if re.search(r"\bNumAlf\b", ln))
    row = next(
        k for k in range(i + 1, len(lines)) if lines[k].strip() and not lines[k].lstrip().startswith("!")
    )
    fields = lines[row].split()
    lines[row] = " ".join([fields[0], repr(cl), *fields[2:]]) + "\n"
    ad15 = tmp_path / "big.dat"
    ad15.write_text("".join(lines))
    assert_raises_in_subprocess(
        f"from turbo.bem import Airfoil\nAirfoil.from_file({str(ad15)!r})", "TurboError", 30
    )
    ad13 = tmp_path / "big13.dat"
    rows = "".join(f"{a!r} {c!r} {d!r}\n" for a, c, d in zip(alpha, lift, drag))
    ad13.write_text("title\ntitle\n1 tables\n" + "1\n" * 11 + rows)
    assert_raises_in_subprocess(
        f"from turbo.bem import Airfoil\nAirfoil.from_file({str(ad13)!r})", "TurboError", 30
    )


def test_a_trillion_sectors_is_refused_quickly() -> None:
    code = "from turbo.bem import Rotor\nRotor.nrel5mw(n_sectors=10**12).evaluate(10.0, 1.0)"
    assert_raises_in_subprocess(code, "OutOfRangeError", timeout=30)


# Item 5: NaN or inf into the state.


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        (dict(dt_s=1e-300), "^dt_s = 1e-300 is out of range: 1e-4 to 1 s$"),
        (dict(weight_power=1e308), "^weight_power = 1e308 is out of range: 0 to 1e6$"),
        (dict(noise_sigma_m_s=1e308), "^noise_sigma_m_s = 1e308 is out of range: 0 to 10 m/s$"),
        (dict(noise_sigma_m_s=-2.5), "^noise_sigma_m_s = -2.5 is out of range"),  # `{}` where short
    ],
)
def test_env_spec_refuses_extreme_values(kwargs: dict[str, float], match: str) -> None:
    # Values far from 1 print in exponent form (Rust's `{}` writes 1e308 as 309 digits).
    with pytest.raises(errors.OutOfRangeError, match=match):
        EnvSpec(episode_steps=10, **kwargs)  # type: ignore[arg-type]


def test_env_spec_names_a_huge_mean_wind(tmp_path: pathlib.Path) -> None:
    # The turbine's range is checked before the Kaimal wind's own, so the error names the keyword
    # (not Kaimal's mean_m_s), in EnvSpec and in a config's [env].
    match = r"wind_mean_m_s = 1e200 m/s is outside the turbine's operating range, cut-in 3 to cut-out 25 m/s"
    with pytest.raises(errors.ConfigError, match="^" + match):
        EnvSpec(episode_steps=10, wind_mean_m_s=1e200)
    import turbo.experiments
    from turbo.experiments.config import load_config

    shipped = pathlib.Path(turbo.experiments.__file__).parent / "configs" / "case_a.toml"
    p = tmp_path / "huge.toml"
    p.write_text(re.sub(r"^wind_mean_m_s = .*$", "wind_mean_m_s = 1e200", shipped.read_text(), flags=re.M))
    with pytest.raises(errors.ConfigError, match=re.escape(str(p)) + ".*" + match):
        load_config(p)


@pytest.mark.parametrize("speed", [1e300, -8.0, 0.0, 100.5])
def test_steady_wind_outside_its_range(speed: float) -> None:
    with pytest.raises(errors.OutOfRangeError, match=r"0 < u <= 100 m/s"):
        WindSeries.steady(speed)


def test_in_range_extremes_stay_finite() -> None:
    for speed in (0.05, 100.0):
        env = BatchEnv(EnvSpec(wind=WindSeries.steady(speed), episode_steps=20, initial="optimum"), 1)
        obs = env.reset(seed=0)
        for _ in range(20):
            obs, reward, _, _, info = env.step(np.ones((1, 2)))
            assert np.isfinite(obs).all() and np.isfinite(reward).all() and np.isfinite(info).all()
    env = BatchEnv(EnvSpec(weight_power=1e6, noise_sigma_m_s=10.0, dt_s=1e-4, episode_steps=20), 1)
    env.reset(seed=0)
    obs, reward, *_ = env.step(-np.ones((1, 2)))
    assert np.isfinite(obs).all() and np.isfinite(reward).all()


# Item 6: non-finite tables and parameters.


def test_cp_surface_with_nan_cp() -> None:
    axis = np.array([1.0, 2.0])
    with pytest.raises(errors.NonFiniteError, match="cp"):
        CpSurface(axis, axis, np.full((2, 2), np.nan), np.zeros((2, 2)), np.zeros((2, 2)))


def _rosco_with(section: str, value: str) -> str:
    lines = ROSCO.splitlines(keepends=True)
    i = next(k for k, ln in enumerate(lines) if ln.startswith("#") and section in ln)
    k = next(j for j in range(i + 1, len(lines)) if lines[j].strip())
    fields = lines[k].split()
    lines[k] = " ".join([value, *fields[1:]]) + "\n"
    return "".join(lines)


@pytest.mark.parametrize(("section", "value"), [("Power", "nan"), ("Thrust", "inf"), ("Torque", "1e999")])
def test_rosco_tables_with_non_finite_values(tmp_path: pathlib.Path, section: str, value: str) -> None:
    p = tmp_path / "cp.txt"
    p.write_text(_rosco_with(section, value))
    with pytest.raises(errors.ParseError, match=rf"^{re.escape(str(p))}:\d+: values must be finite"):
        CpSurface.load(p)


@pytest.mark.parametrize("wind", ["0", "-5"])
def test_rosco_tables_with_a_bad_wind_speed(tmp_path: pathlib.Path, wind: str) -> None:
    p = tmp_path / "cp.txt"
    p.write_text(_rosco_with("Wind speed", wind))
    with pytest.raises(errors.OutOfRangeError, match=rf"^{re.escape(str(p))}:\d+: wind_speed_m_s"):
        CpSurface.load(p)


@pytest.mark.parametrize(
    ("key", "value", "error"),
    [
        ("generator_inertia_kg_m2", "inf", errors.NonFiniteError),
        ("rotor_inertia_kg_m2", "-1.0", errors.OutOfRangeError),
        ("air_density_kg_m3", "1e308", errors.OutOfRangeError),
    ],
)
def test_turbine_parameters_out_of_range_name_the_line(
    tmp_path: pathlib.Path, key: str, value: str, error: type[Exception]
) -> None:
    text = TurbineParams.nrel5mw().to_toml()
    line = next(k for k, ln in enumerate(text.splitlines()) if ln.startswith(key)) + 1
    p = tmp_path / "params.toml"
    p.write_text(re.sub(rf"^{key} = .*$", f"{key} = {value}", text, flags=re.M))
    with pytest.raises(error, match=rf"^{re.escape(str(p))}:{line}: {key}"):
        TurbineParams.load(p)


def test_kaimal_with_a_huge_mean() -> None:
    with pytest.raises(errors.OutOfRangeError, match="mean_m_s"):
        WindSeries.kaimal(mean_m_s=1e308)
    assert np.isfinite(WindSeries.kaimal(mean_m_s=50.0, turbulence_class="A").speed).all()


# Item 7: the BEM and the filter at extreme finite inputs.


@pytest.mark.parametrize(("u", "w", "pitch"), [(1e154, 1.0, 0.0), (5e-324, 0.0, 40.0), (10.0, 1e300, 0.0)])
def test_bem_at_extreme_operating_points(rotor: Rotor, u: float, w: float, pitch: float) -> None:
    with pytest.raises(errors.OutOfRangeError):
        rotor.evaluate(u, w, pitch)


def test_surface_and_lowpass_at_extremes(rotor: Rotor) -> None:
    with pytest.raises(errors.OutOfRangeError, match="wind_speed_m_s"):
        rotor.surface(np.array([2.0, 3.0]), np.array([0.0, 1.0]), wind_speed_m_s=1e308)
    with pytest.raises(errors.OutOfRangeError, match="fs_hz"):
        lowpass(np.ones(10), cutoff_hz=1e9, fs_hz=1e308)
    with pytest.raises(errors.OutOfRangeError, match="cutoff_hz"):
        lowpass(np.ones(10), cutoff_hz=1e-12, fs_hz=40.0)


# Item 8 and file errors after parsing.


@pytest.mark.parametrize(
    ("name", "text", "reader"),
    [
        ("cut.csv", "time_s,wind_speed_m_s\n0,10.24\n1,1", WindSeries.from_csv),
        ("cut.wnd", "! time speed\n0 10.24\n10 1", WindSeries.from_uniform_wind),
    ],
)
def test_truncated_wind_files(tmp_path: pathlib.Path, name: str, text: str, reader: object) -> None:
    p = tmp_path / name
    p.write_text(text)
    with pytest.raises(errors.WindFileError, match=rf"{re.escape(str(p))}: line 3: .*truncated"):
        reader(p)  # type: ignore[operator]
    p.write_text(text + "\n")
    assert reader(p).speed[-1] == 1.0  # type: ignore[operator]


def test_short_rows_and_bad_samples_name_the_line(tmp_path: pathlib.Path) -> None:
    p = tmp_path / "short.csv"
    p.write_text("time_s,wind_speed_m_s,direction_deg\n0,9,0\n1,11\n")
    with pytest.raises(errors.WindFileError, match="line 3: expected 3 fields"):
        WindSeries.from_csv(p)
    p.write_text("time_s,wind_speed_m_s\n0,9\n1,nan\n")
    with pytest.raises(
        errors.WindFileError, match=rf"{re.escape(str(p))}: line 3: wind speed must be finite"
    ):
        WindSeries.from_csv(p)
    polar = tmp_path / "short.csv"
    polar.write_text("alpha_deg,cl,cd,cm\n-5,0.1,0.01,0\n0,0.2,0.01\n5,0.5,0.01,0\n")
    with pytest.raises(errors.ParseError, match=rf"^{re.escape(str(polar))}:3:"):
        Airfoil.from_file(polar)


def test_polar_checks_after_parsing_name_the_file(tmp_path: pathlib.Path) -> None:
    p = tmp_path / "re0.dat"
    p.write_text(with_value(AD15, "Re", "0"))
    with pytest.raises(errors.ParseError, match=rf"^{re.escape(str(p))}:\d+: .*Re = 0"):
        Airfoil.from_file(p)
    case = tmp_path / "case004.csv"
    case.write_text("alpha_deg,cl,cd\n2,0.3,0.01\n8,0.9,0.01\n15,1.2,0.02\n")
    with pytest.raises(errors.PolarError, match=rf"^{re.escape(str(case))}: polar case004: Viterna"):
        Airfoil.from_file(case)


# Item 11, native part: NativePolicy.


SPEC = EnvSpec(channels=["pitch", "torque"], episode_steps=40)


@pytest.mark.parametrize("name", ["baseline", "pi", "linear"])
def test_native_policy_refuses_non_finite_w(name: str) -> None:
    with pytest.raises(errors.ConfigError, match="w must be finite"):
        NativePolicy(SPEC, name, 1, w=[math.inf, 0.0, 0.0, 0.0])


def test_native_policy_actions_are_clipped() -> None:
    policy = NativePolicy(SPEC, "linear", 2, w=[-50.0, 40.0, 30.0, -20.0])
    env = BatchEnv(SPEC, 2)
    obs = env.reset(seed=0)
    policy.reset(obs)
    seen = []
    for _ in range(40):
        a = policy.act(obs)
        seen.append(a)
        assert np.isfinite(a).all() and (np.abs(a) <= 1.0).all()
        obs, *_ = env.step(a)
    assert np.max(np.abs(seen)) == 1.0  # the gains are large: the clip is reached


# Properties: a typed turbo error or a finite result, never a panic, an abort or NaN.

floats = st.floats(allow_nan=True, allow_infinity=True)
wide = st.one_of(floats, st.floats(-200.0, 200.0), st.sampled_from([0.0, 5e-324, 1e-300, 1e154, 1e308]))


def _evaluate_property(rotor: Rotor, u: float, w: float, pitch: float) -> None:
    try:
        op = rotor.evaluate(u, w, pitch)
    except errors.TurboError:
        return
    assert all(math.isfinite(v) for v in (op.aero_power_w, op.thrust_n, op.torque_nm, op.cp, op.ct))


@PROPERTY
@given(u=wide, w=wide, pitch=wide)
def test_property_rotor_evaluate(rotor: Rotor, u: float, w: float, pitch: float) -> None:
    _evaluate_property(rotor, u, w, pitch)


@PROPERTY
@given(u=wide, tsr=st.floats(0.0, 30.0), pitch=st.floats(-10.0, 90.0))
def test_property_rotor_surface(rotor: Rotor, u: float, tsr: float, pitch: float) -> None:
    try:
        s = rotor.surface(np.array([tsr, tsr + 0.5]), np.array([pitch, pitch + 1.0]), wind_speed_m_s=u)
    except errors.TurboError:
        return
    assert np.isfinite(s.cp).all() and np.isfinite(s.ct).all()


@PROPERTY
@given(cutoff=wide, fs=wide, x=st.floats(-1e6, 1e6))
def test_property_lowpass(cutoff: float, fs: float, x: float) -> None:
    try:
        y = lowpass(np.full(16, x), cutoff_hz=cutoff, fs_hz=fs)
    except errors.TurboError:
        return
    assert np.isfinite(y).all()


@PROPERTY
@given(cl=st.lists(wide, min_size=6, max_size=6), cd=st.floats(0.0, 2.0))
def test_property_airfoil_from_table(cl: list[float], cd: float) -> None:
    try:
        af = Airfoil.from_table(np.linspace(-12.0, 14.0, 6), np.array(cl), np.full(6, cd))
    except errors.TurboError:
        return
    values = af.evaluate(np.linspace(-180.0, 180.0, 37))
    assert all(np.isfinite(v).all() for v in values)


@PROPERTY
@given(speed=wide)
def test_property_wind_series(speed: float) -> None:
    try:
        w = WindSeries.steady(speed)
    except errors.TurboError:
        return
    assert 0.0 < w.at(3.0) <= 100.0


def _env_property(**kwargs: float) -> None:
    try:
        spec = EnvSpec(episode_steps=4, wind_record_s=None, **kwargs)  # type: ignore[arg-type]
    except errors.TurboError:
        return
    try:
        env = BatchEnv(spec, 1)
        obs = env.reset(seed=0)
    except errors.OutOfRangeError as e:
        # A high mean's first gust can lie past the baseline's steady states (the trim): typed.
        assert "trim wind speed" in str(e)
        return
    assert np.isfinite(obs).all()
    for a in (1.0, -1.0, 0.3, 0.0):
        obs, reward, _, _, info = env.step(np.full((1, 2), a))
        assert np.isfinite(obs).all() and np.isfinite(reward).all() and np.isfinite(info).all()


@PROPERTY
@given(mean=wide, dt=wide, weight=wide, noise=wide)
def test_property_env_spec(mean: float, dt: float, weight: float, noise: float) -> None:
    _env_property(wind_mean_m_s=mean, dt_s=dt, weight_power=weight, noise_sigma_m_s=noise)


@pytest.mark.slow
@settings(max_examples=2000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(u=wide, w=wide, pitch=wide)
def test_property_rotor_evaluate_long(rotor: Rotor, u: float, w: float, pitch: float) -> None:
    _evaluate_property(rotor, u, w, pitch)


@pytest.mark.slow
@settings(max_examples=1000, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(mean=wide, dt=wide, weight=wide, noise=wide)
def test_property_env_spec_long(mean: float, dt: float, weight: float, noise: float) -> None:
    _env_property(wind_mean_m_s=mean, dt_s=dt, weight_power=weight, noise_sigma_m_s=noise)


# Item 11, conversions: pyo3's TypeError / OverflowError / ValueError become turbo errors whose
# message starts with the argument's name (`turbo.errors.InputError.add_note`).

_SPEC = EnvSpec(channels=["pitch", "torque"], episode_steps=10, wind_record_s=None)


def _stepped(actions: object) -> None:
    env = BatchEnv(_SPEC, 1)
    env.reset(seed=0)
    env.step(actions)  # type: ignore[arg-type]


@pytest.mark.parametrize(
    ("call", "error", "head"),
    [
        (lambda: BatchEnv(_SPEC, -1), errors.OutOfRangeError, "num_envs: -1 is out of range"),
        (lambda: BatchEnv(_SPEC, 1, seed=2**64), errors.OutOfRangeError, "seed: 18446744073709551616"),
        (lambda: BatchEnv(_SPEC, 1).reset(seed=-3), errors.OutOfRangeError, "seed: -3"),
        (lambda: BatchEnv(_SPEC, 1.5), errors.ArgumentError, "num_envs: expected a non-negative"),  # type: ignore[arg-type]
        (lambda: WindSeries.kaimal(seed=-1), errors.OutOfRangeError, "seed: -1"),
        (lambda: NativePolicy(_SPEC, "pi", -1), errors.OutOfRangeError, "num_envs: -1"),
        (
            lambda: NativePolicy(_SPEC, "linear", 1, w=[1.0, 2.0, 3.0]),
            errors.ShapeError,
            "w: expected 4 numbers, got 3",
        ),
        (
            lambda: NativePolicy(_SPEC, "pi", 1, state_scale="ab"),
            errors.ArgumentError,
            "state_scale: expected",
        ),  # type: ignore[arg-type]
        (lambda: rollout(_SPEC, "pi", [0, -1]), errors.OutOfRangeError, "seeds: entry 1: -1"),
        (lambda: rollout(_SPEC, "pi", [0], episodes=[2**64]), errors.OutOfRangeError, "episodes: entry 0"),
        (lambda: EnvSpec(episode_steps=-1), errors.OutOfRangeError, "episode_steps: -1"),
        (lambda: lowpass(np.ones(4), order=-1), errors.OutOfRangeError, "order: -1"),
        (
            lambda: lowpass(np.zeros(3, dtype=complex)),
            errors.ArgumentError,
            "x: expected an array of real numbers",
        ),
        (lambda: lowpass(np.ones((2, 2))), errors.ShapeError, "x: expected a 1-D array"),
        (
            lambda: Airfoil.from_table(np.zeros((2, 3)), np.zeros(3), np.zeros(3)),
            errors.ShapeError,
            "alpha_deg: expected a 1-D array",
        ),
        (
            lambda: Airfoil.from_table(np.zeros(3), np.array(["a", "b", "c"]), np.zeros(3)),
            errors.ArgumentError,
            "cl:",
        ),  # type: ignore[arg-type]
        (lambda: _stepped(np.zeros(2)), errors.ShapeError, "actions: expected a 2-D array"),
        (lambda: _stepped(np.zeros((3, 2))), errors.ShapeError, "actions must have shape (1, 2)"),
        (lambda: _stepped([["a", "b"]]), errors.ArgumentError, "actions: expected an array of real numbers"),
    ],
)
def test_conversion_errors_are_typed_and_name_the_argument(
    call: object, error: type[Exception], head: str
) -> None:
    with pytest.raises(error) as caught:
        call()  # type: ignore[operator]
    assert str(caught.value).startswith(head), str(caught.value)


def test_other_real_dtypes_and_sequences_are_cast() -> None:
    alpha, cl, cd = np.linspace(-10.0, 15.0, 11), np.linspace(-0.8, 1.4, 11), np.full(11, 0.01)
    want = Airfoil.from_table(alpha, cl, cd).evaluate([0.0, 5.0])
    for a in (alpha.astype(np.float32).astype(np.float64), alpha):
        got = Airfoil.from_table(a, cl.tolist(), cd.astype(np.float32))  # type: ignore[arg-type]
        np.testing.assert_allclose(got.evaluate([0.0, 5.0])[0], want[0], rtol=1e-5)
    np.testing.assert_array_equal(lowpass(list(range(8))), lowpass(np.arange(8.0)))  # type: ignore[arg-type]
    np.testing.assert_array_equal(lowpass(np.arange(16.0)[::2]), lowpass(np.arange(0.0, 16.0, 2.0)))
    envs = [BatchEnv(_SPEC, 1), BatchEnv(_SPEC, 1)]
    for env in envs:
        env.reset(seed=0)
    a = np.array([[0.25, -0.5]])
    np.testing.assert_array_equal(envs[0].step(a)[0], envs[1].step(a.astype(np.float32))[0])


_dtypes = st.sampled_from(["float64", "float32", "int64", "uint8", "bool", "complex128", "object", "U3"])


@st.composite
def _any_array(draw: st.DrawFn) -> object:
    """An array of any dtype and 0 to 3 dimensions, or a list, or a scalar."""
    shape = draw(st.lists(st.integers(0, 4), max_size=3))
    values = draw(st.lists(wide, min_size=int(np.prod(shape)), max_size=int(np.prod(shape))))
    dtype = draw(_dtypes)
    with warnings.catch_warnings(), np.errstate(all="ignore"):
        warnings.simplefilter("ignore")
        try:
            a = np.array(values, dtype=dtype).reshape(shape)
        except (OverflowError, ValueError):
            a = np.array(values).reshape(shape)
    return draw(st.sampled_from([a, a.tolist(), a.T, a.reshape(-1)[::-1]]))


def _finite_input(x: object) -> bool:
    try:
        return bool(np.isfinite(np.asarray(x, dtype=float)).all())
    except (TypeError, ValueError):
        return False


def _typed_or_finite(call: object, *inputs: object) -> None:
    """`call` raises a turbo error, or returns arrays that are finite where ``inputs`` are."""
    try:
        out = call()  # type: ignore[operator]
    except errors.TurboError:
        return
    if all(_finite_input(x) for x in inputs):
        for v in out if isinstance(out, tuple) else (out,):
            assert np.isfinite(np.asarray(v, dtype=float)).all()


@PROPERTY
@given(x=_any_array(), order=st.one_of(st.integers(-3, 12), st.sampled_from([2**64, -(2**63)])))
def test_property_lowpass_arguments(x: object, order: int) -> None:
    _typed_or_finite(lambda: lowpass(x, order=order), x)  # type: ignore[arg-type]


@PROPERTY
@given(alpha=_any_array(), cl=_any_array(), cd=_any_array())
def test_property_airfoil_table_arguments(alpha: object, cl: object, cd: object) -> None:
    _typed_or_finite(lambda: Airfoil.from_table(alpha, cl, cd).evaluate([0.0, 90.0]))  # type: ignore[arg-type]


@PROPERTY
@given(
    num_envs=st.one_of(st.integers(-2, 3), st.sampled_from([2**63, 2**64, 10**11])),
    seed=st.one_of(st.integers(-2, 3), st.sampled_from([2**63, 2**64, -(2**70)])),
    actions=_any_array(),
)
def test_property_batch_arguments(num_envs: int, seed: int, actions: object) -> None:
    def call() -> object:
        env = BatchEnv(_SPEC, num_envs, seed=seed)
        env.reset(seed=seed)
        obs, reward, _, _, info = env.step(actions)  # type: ignore[arg-type]
        return obs, reward, info

    _typed_or_finite(call)


@PROPERTY
@given(
    name=st.sampled_from(["pi", "baseline", "linear", "none", "x"]),
    num_envs=st.one_of(st.integers(-2, 3), st.sampled_from([2**64, 10**11])),
    w=st.one_of(st.none(), st.lists(wide, max_size=5), st.text(max_size=4)),
    scale=st.one_of(st.none(), st.lists(wide, max_size=3)),
    obs=_any_array(),
)
def test_property_native_policy_arguments(
    name: str, num_envs: int, w: object, scale: object, obs: object
) -> None:
    def call() -> object:
        policy = NativePolicy(_SPEC, name, num_envs, w=w, state_scale=scale)  # type: ignore[arg-type]
        policy.reset(obs)  # type: ignore[arg-type]
        a = policy.act(obs)  # type: ignore[arg-type]
        assert (np.abs(a) <= 1.0).all()
        return a

    _typed_or_finite(call)


# Found by the second fuzz pass (scripts/fuzz/fuzz_pass.py).


@pytest.mark.parametrize("controller", ["baseline", "pi", "linear"])
def test_native_policy_refuses_observations_the_plant_cannot_make(controller: str) -> None:
    # baseline's gain schedule with an observed pitch of -1.2e16 rad panicked in `clamp`.
    w = [0.1, 0.0, 0.0, 0.1] if controller == "linear" else None
    policy = NativePolicy(_SPEC, controller, 1, w=w)
    obs = np.full((1, 4), -1.22649809e16)
    with pytest.raises(errors.OutOfRangeError, match="observed"):
        policy.reset(obs)
    with pytest.raises(errors.OutOfRangeError, match="observed"):
        policy.act(obs)
    good = BatchEnv(_SPEC, 1).reset(seed=0)
    policy.reset(good)
    assert (np.abs(policy.act(good)) <= 1.0).all()


@PROPERTY
@given(obs=st.lists(wide, min_size=4, max_size=4), controller=st.sampled_from(["baseline", "pi", "linear"]))
def test_property_native_policy_observations(obs: list[float], controller: str) -> None:
    def call() -> object:
        w = [0.1, 0.0, 0.0, 0.1] if controller == "linear" else None
        policy = NativePolicy(_SPEC, controller, 1, w=w)
        policy.reset(np.array([obs]))
        a = policy.act(np.array([obs]))
        assert (np.abs(a) <= 1.0).all()
        return a

    _typed_or_finite(call)


def test_blade_with_an_absurd_chord_names_the_file(tmp_path: pathlib.Path) -> None:
    # The fuzz pass: a chord of 9223372036854775807 m loaded and the BEM found no bracket.
    lines = BLADE.splitlines(keepends=True)
    i = next(k for k, ln in enumerate(lines) if ln.lstrip().startswith("1.0250000E+01"))
    lines[i] = lines[i].replace("4.5570000E+00", "9223372036854775807")
    p = tmp_path / "blade.dat"
    p.write_text("".join(lines))
    with pytest.raises(errors.GeometryError, match=rf"^{re.escape(str(p))}.*chord"):
        Rotor.from_aerodyn(p, [DATA / "DU25_A17.ad15.dat"] * 8, hub_radius=1.5)


def test_unknown_env_keywords_are_config_errors() -> None:
    import gymnasium as gym
    import turbo  # noqa: F401  (registers the envs)

    with pytest.raises(errors.ConfigError, match="unknown EnvSpec keyword.*bogus"):
        gym.make("turbo/NREL5MW-v0", bogus=1.0)
    with pytest.raises(errors.ConfigError, match="unknown EnvSpec keyword.*bogus"):
        gym.make_vec("turbo/NREL5MW-v0", num_envs=2, vectorization_mode="vector_entry_point", bogus=1.0)


def test_a_vanishing_air_density_is_refused(rotor: Rotor) -> None:
    # The fuzz pass: air_density_kg_m3 = 5e-324 passed "> 0" and gave Cp = 0 / 0 = NaN.
    for rho in (5e-324, 0.05):
        with pytest.raises(errors.OutOfRangeError, match="air_density_kg_m3"):
            rotor.with_options(air_density_kg_m3=rho).evaluate(10.0, 1.2)
    op = rotor.with_options(air_density_kg_m3=0.1).evaluate(10.0, 1.2)
    assert math.isfinite(op.cp) and op.cp > 0.0


def test_reproduce_with_too_many_workers_is_a_usage_error(tmp_path: pathlib.Path) -> None:
    from click.testing import CliRunner
    from turbo.cli import main

    r = CliRunner().invoke(main, ["reproduce", "--workers", str(2**64), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2, r.output
    assert "--workers" in r.output and "Traceback" not in r.output


@pytest.mark.parametrize(
    ("call", "head"),
    [
        (lambda r: r.evaluate("x", 1.0), "wind_speed_m_s: expected a number, got str"),
        (lambda r: r.evaluate(10.0, None), "rotor_speed_rad_s: expected a number"),
        (lambda r: r.blade_loads(10.0, 1.0, 0.0, None), "azimuth_deg: expected a number"),
        (
            lambda r: TurbineParams.nrel5mw().replace(max_rotor_speed_rad_s=""),
            "max_rotor_speed_rad_s: expected a number",
        ),
    ],
)
def test_numbers_of_the_wrong_type_name_the_argument(rotor: Rotor, call: object, head: str) -> None:
    # The fuzz pass: pyo3's "must be real number, not str" TypeError, which named nothing.
    with pytest.raises(errors.ArgumentError) as caught:
        call(rotor)  # type: ignore[operator]
    assert str(caught.value).startswith(head), str(caught.value)
    assert isinstance(caught.value, TypeError)


_AIRFOIL = str(pathlib.Path(__file__).parent / "data" / "DU25_A17.ad15.dat")
_TABLE = (np.linspace(-10.0, 15.0, 6), np.linspace(-0.5, 1.2, 6), np.full(6, 0.01))


def _two_node_rotor(airfoils: Any = None, hub_radius: Any = 1.0, tip_radius: Any = 4.0) -> Any:
    """A rotor of two nodes at r = 2 and 3 m, with the arguments under test."""
    foils = [Airfoil.from_table(*_TABLE)] if airfoils is None else airfoils
    return Rotor(
        np.array([2.0, 3.0]),
        np.ones(2),
        np.zeros(2),
        foils,
        [0, 0],
        hub_radius=hub_radius,
        tip_radius=tip_radius,
    )


# Every float argument of the native module, as (the call with that argument replaced, its name,
# whether None is its default): pyo3's own "must be real number, not str" named none of them.
_OPTIONAL = {"hub_height_m", "wind_record_s", "trip_speed_rad_s", "residual_torque_nm"}


def _env_with(key: str) -> object:
    return lambda v: EnvSpec(episode_steps=10, **{key: v})


def _kaimal_with(key: str) -> object:
    return lambda v: WindSeries.kaimal(**{"duration_s": 10.0, key: v})


_FLOAT_ARGUMENTS: list[tuple[object, str, bool]] = [
    *[
        (_env_with(k), k, k in _OPTIONAL)
        for k in [
            "dt_s",
            "noise_sigma_m_s",
            "wind_mean_m_s",
            "hub_height_m",
            "wind_record_s",
            "weight_tsr",
            "weight_power",
            "weight_loads",
            "trip_speed_rad_s",
            "weight_overspeed",
            "trip_penalty",
            "residual_pitch_deg",
            "residual_torque_nm",
            "weibull_shape",
        ]
    ],
    *[(_kaimal_with(k), k, False) for k in ["mean_m_s", "hub_height_m", "duration_s", "dt_s"]],
    (_kaimal_with("rotor_radius_m"), "rotor_radius_m", True),
    (lambda v: kaimal_psd(np.ones(2), mean_m_s=10.0, rotor_radius_m=v), "rotor_radius_m", True),
    (lambda v: kaimal_psd(np.ones(2), mean_m_s=v), "mean_m_s", False),
    (lambda v: kaimal_psd(np.ones(2), mean_m_s=10.0, hub_height_m=v), "hub_height_m", False),
    (lambda v: WindSeries.steady(v), "speed_m_s", False),
    (lambda v: WindSeries.step(8.0, v, 1.0), "after_m_s", False),
    (lambda v: WindSeries.ramp(8.0, 9.0, v, 2.0), "start_s", False),
    (lambda v: WindSeries.steady(8.0).at(v), "t_s", False),
    (lambda v: lowpass(np.ones(4), cutoff_hz=v), "cutoff_hz", False),
    (lambda v: lowpass(np.ones(4), fs_hz=v), "fs_hz", False),
    (lambda v: butter_lowpass(2, v, 40.0), "cutoff_hz", False),
    (lambda v: butter_lowpass(2, 1.0, v), "fs_hz", False),
    (lambda v: Airfoil.from_file(_AIRFOIL, cd_max=v), "cd_max", False),
    (lambda v: Airfoil.from_table(*_TABLE, reynolds=v), "reynolds", True),
    (lambda v: Airfoil.from_table(*_TABLE, cd_max=v), "cd_max", False),
    (lambda v: Airfoil.from_table(*_TABLE).evaluate(np.zeros(2), v), "reynolds", False),
    (lambda v: Rotor.nrel5mw().surface(np.ones(2), np.zeros(2), wind_speed_m_s=v), "wind_speed_m_s", False),
    (
        lambda v: CpSurface(np.ones(2), np.zeros(2), *[np.full((2, 2), 0.3)] * 3, wind_speed_m_s=v),
        "wind_speed_m_s",
        False,
    ),
    (lambda v: _two_node_rotor(hub_radius=v), "hub_radius", False),
    (lambda v: _two_node_rotor(tip_radius=v), "tip_radius", False),
    (
        lambda v: Rotor.from_aerodyn(
            pathlib.Path(__file__).parent / "data" / "NRELOffshrBsline5MW_AeroDyn_blade.dat",
            [_AIRFOIL] * 8,
            hub_radius=v,
        ),
        "hub_radius",
        False,
    ),
    (lambda v: WindSeries.from_turbsim("/nonexistent.bts", disc_radius_m=v), "disc_radius_m", True),
]


@pytest.mark.parametrize(
    ("call", "name", "bad"),
    [
        (call, name, bad)
        for call, name, none_ok in _FLOAT_ARGUMENTS
        for bad in ["x", None, 1j]
        if not (bad is None and none_ok)
    ],
)
def test_every_float_argument_names_itself(call: object, name: str, bad: object) -> None:
    with pytest.raises(errors.ArgumentError) as caught:
        call(bad)  # type: ignore[operator]
    assert str(caught.value).startswith(f"{name}: expected a number, got {type(bad).__name__}"), str(
        caught.value
    )
    assert isinstance(caught.value, TypeError)


def _step_into_with(layout: object) -> None:
    env = BatchEnv(_SPEC, 1)
    env.reset(seed=0)
    n_info = len(_SPEC.info_channels())
    env.native.step_into(
        np.zeros((1, 2)),
        np.zeros((1, 4)),
        np.zeros(1),
        np.zeros(1, bool),
        np.zeros(1, bool),
        np.zeros((1, n_info)),
        info_layout=layout,  # type: ignore[arg-type]
    )


_DATA = pathlib.Path(__file__).parent / "data"
_SURFACE = _DATA / "rosco_Cp_Ct_Cq.NREL5MW.txt"

# Every string, bool, list, dict, path and class argument of the native module, as (the call with
# that argument replaced, its name, wrong-typed values): pyo3's own TypeError ("argument 'case':
# 'int' object cannot be cast as 'str'") was no turbo error.
_TYPED_ARGUMENTS: list[tuple[object, str, list[object]]] = [
    *[
        (_env_with(key), key, [1, None])
        for key in [
            "case",
            "aero",
            "integrator",
            "turbulence_class",
            "loads",
            "initial",
            "action",
            "wind_mean_distribution",
        ]
    ],
    *[
        (_env_with(key), key, ["x", None, 1])
        for key in ["trip", "terminate_on_overpower", "rotor_effective_wind"]
    ],
    (_env_with("channels"), "channels", ["pitch", 3, [1]]),
    (_env_with("reference_loads"), "reference_loads", [{"fx": "x"}, {1: 1.0}, 3, ["fx"]]),
    (_env_with("wind"), "wind", [3.0, "x"]),
    (_env_with("params"), "params", [1, "x"]),
    (lambda v: WindSeries.kaimal(duration_s=10.0, turbulence_class=v), "turbulence_class", [1]),
    (lambda v: WindSeries.kaimal(duration_s=10.0, match_sigma=v), "match_sigma", ["x", None]),
    (lambda v: kaimal_psd(np.ones(2), mean_m_s=10.0, turbulence_class=v), "turbulence_class", [1]),
    (WindSeries.from_csv, "path", [3, None]),
    (WindSeries.from_uniform_wind, "path", [3]),
    (WindSeries.from_turbsim, "path", [3]),
    (TurbineParams.load, "path", [3]),
    (CpSurface.load, "path", [3]),
    (lambda v: CpSurface.load(_SURFACE).save(v), "path", [3]),
    (lambda v: CpSurface.load(_SURFACE).save("/nonexistent/x", turbine_name=v), "turbine_name", [3]),
    (Airfoil.from_file, "path", [3, None]),
    (lambda v: Airfoil.from_file(_AIRFOIL, polar_fit=v), "polar_fit", [3]),
    (lambda v: Airfoil.from_table(*_TABLE, name=v), "name", [3]),
    (lambda v: Airfoil.from_table(*_TABLE, polar_fit=v), "polar_fit", [3]),
    (lambda v: Rotor.nrel5mw(polar_fit=v), "polar_fit", [3]),
    (lambda v: _two_node_rotor(airfoils=v), "airfoils", [3, "x", [3]]),
    (
        lambda v: Rotor.from_aerodyn(v, [_AIRFOIL] * 8, hub_radius=1.5),
        "blade_file",
        [3],
    ),
    (
        lambda v: Rotor.from_aerodyn(_DATA / "NRELOffshrBsline5MW_AeroDyn_blade.dat", v, hub_radius=1.5),
        "airfoil_files",
        [3, _AIRFOIL, [3]],
    ),
    (lambda v: lowpass(np.ones(4), steady=v), "steady", ["x"]),
    (lambda v: BatchEnv(v, 1), "spec", [3]),
    (lambda v: NativePolicy(v, "pi", 1), "spec", [3]),
    (lambda v: NativePolicy(_SPEC, v, 1), "controller", [3]),
    (lambda v: rollout(v, "pi", [0]), "spec", [3]),
    (lambda v: rollout(_SPEC, v, [0]), "controller", [3]),
    (lambda v: rollout(_SPEC, "pi", [0], log=v), "log", ["x"]),
    (lambda v: setpoint_actions(v, np.zeros((1, 4)), np.zeros((1, 2))), "spec", [3]),
    (lambda v: summarise_episode(v, {}), "spec", [3]),
    (lambda v: summarise_episode(_SPEC, v), "columns", [3, {"x": "y"}]),
    (_step_into_with, "info_layout", [3]),
]


@pytest.mark.parametrize(
    ("call", "name", "bad"),
    [(call, name, bad) for call, name, bads in _TYPED_ARGUMENTS for bad in bads],
)
def test_every_typed_argument_names_itself(call: object, name: str, bad: object) -> None:
    with pytest.raises(errors.ArgumentError) as caught:
        call(bad)  # type: ignore[operator]
    assert str(caught.value).startswith(f"{name}: "), str(caught.value)
    assert "argument '" not in str(caught.value), str(caught.value)
    assert isinstance(caught.value, TypeError)


def test_typed_arguments_take_what_they_took() -> None:
    # str subclasses, os.PathLike paths, numpy bools and tuples of channels still read.
    class Name(str):
        pass

    spec = EnvSpec(
        case=Name("B"),
        channels=("pitch", Name("torque")),
        trip=np.bool_(True),
        reference_loads={Name("fx"): np.float64(1.0e5)},
        episode_steps=10,
        wind_record_s=None,
    )
    assert spec.case == "B"
    assert Airfoil.from_file(pathlib.Path(_AIRFOIL)).name
    assert lowpass(np.ones(4), steady=np.bool_(True)).shape == (4,)


@pytest.mark.parametrize(
    ("bad", "error"), [(math.nan, errors.NonFiniteError), (1e200, errors.OutOfRangeError)]
)
def test_lowpass_refuses_samples_it_cannot_filter(bad: float, error: type[Exception]) -> None:
    # The full fuzz pass: one NaN sample made the rest of the output NaN.
    x = np.array([1.0, bad, 2.0])
    with pytest.raises(error, match="^x "):
        lowpass(x)
    y = lowpass(np.array([1.0, -1e150, 1e150, 2.0]), order=8, cutoff_hz=1e-5, fs_hz=20.0)
    assert np.isfinite(y).all()


def test_output_arrays_of_the_wrong_kind_name_the_argument() -> None:
    # The full fuzz pass: a 2-D mask gave numpy's "dimensionality mismatch" TypeError.
    env = BatchEnv(_SPEC, 2)
    env.reset(seed=0)
    obs = np.zeros((2, 4))
    with pytest.raises(errors.ShapeError, match="^mask: expected a 1-D array"):
        env.native.reset_lanes(np.ones((2, 2), bool), obs)
    with pytest.raises(errors.ArgumentError, match="^mask: expected a numpy array of dtype bool"):
        env.native.reset_lanes(np.ones(2), obs)
    with pytest.raises(errors.ArgumentError, match="^obs: expected a numpy array of dtype float64"):
        env.native.reset_lanes(np.ones(2, bool), [[0.0] * 4] * 2)
    n_info = len(_SPEC.info_channels())
    outputs = dict(
        obs=np.zeros((2, 4)),
        rewards=np.zeros(2),
        terminated=np.zeros(2, bool),
        truncated=np.zeros(2, bool),
        info=np.zeros((2, n_info)),
    )
    for name, bad in [
        ("rewards", np.zeros(2, np.float32)),
        ("terminated", np.zeros(2)),
        ("info", np.zeros(2)),
    ]:
        with pytest.raises(errors.InputError, match=f"^{name}: expected"):
            env.native.step_into(np.zeros((2, 2)), **{**outputs, name: bad})
    env.native.step_into(np.zeros((2, 2)), **outputs)
    assert np.isfinite(outputs["obs"]).all()


def test_a_saved_bo_state_with_a_bad_setting_names_the_file(tmp_path: pathlib.Path) -> None:
    from turbo.agents.bo import GPLCB, BOConfig

    p = tmp_path / "bo.json"
    GPLCB(BOConfig()).save(p)
    for key, value in [("n_initial", "1000000000"), ("kappa", "-1")]:
        text = re.sub(rf'"{key}": [^,]+', f'"{key}": {value}', p.read_text())
        bad = tmp_path / f"bad_{key}.json"
        bad.write_text(text)
        # n_initial = 1e9 asked numpy for a 30-GB design (MemoryError) before the limit
        with pytest.raises(errors.InputError, match=f"^{re.escape(str(bad))}: "):
            GPLCB.load(bad)


def test_cp_surfaces_with_absurd_values_or_axes() -> None:
    # The full fuzz pass: a Cp of 1e308 beside -1e308 made the bilinear lookup infinite.
    tab = np.array([[0.3, 0.3], [1e308, -1e308]])
    with pytest.raises(errors.OutOfRangeError, match="^cp = 1e308 is out of range: -1000 to 1000"):
        CpSurface(np.array([1.0, 14.0]), np.array([-2.0, 25.0]), tab, np.abs(tab) * 0 + 0.5, tab * 0)
    ok = np.full((2, 2), 0.3)
    with pytest.raises(errors.OutOfRangeError, match="^tsr = 1e308"):
        CpSurface(np.array([1.0, 1e308]), np.array([-2.0, 25.0]), ok, ok, ok)
    with pytest.raises(errors.OutOfRangeError, match="^pitch = "):
        CpSurface(np.array([1.0, 14.0]), np.array([-2.0, 250.0]), ok, ok, ok)
    s = CpSurface(np.array([1.0, 14.0]), np.array([-2.0, 25.0]), ok * -11.9, ok, ok)  # deep stall
    assert np.isfinite(s.cp_at(np.array([5.0]), np.array([3.0]))).all()


def test_train_with_a_huge_episode_budget_is_a_usage_error(tmp_path: pathlib.Path) -> None:
    # The suite's fuzz pass (tests/test_fuzz_pass.py): --episodes 2**64 started a run that never ended.
    from click.testing import CliRunner
    from turbo.cli import main

    r = CliRunner().invoke(main, ["train", "bo", "--episodes", str(2**64), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2, r.output
    assert "--episodes" in r.output and "1<=x<=100000" in r.output and "Traceback" not in r.output
    import turbo.experiments
    from turbo.experiments.config import load_config

    shipped = pathlib.Path(turbo.experiments.__file__).parent / "configs" / "case_a.toml"
    p = tmp_path / "long.toml"
    p.write_text(re.sub(r"^episodes = .*$", "episodes = 100001", shipped.read_text(), count=1, flags=re.M))
    with pytest.raises(errors.ConfigError, match=r"\[bo\] episodes"):
        load_config(p)


# --- issue 27's fuzz pass: the vector envs and copies --------------------------------------


def test_sub_env_seeds_that_would_wrap_are_refused() -> None:
    import gymnasium as gym
    import turbo.envs  # noqa: F401

    v = gym.make_vec("turbo/NREL5MW-v0", num_envs=2, episode_steps=10)
    with pytest.raises(errors.OutOfRangeError, match="2\\^64 - num_envs"):
        v.reset(seed=2**64 - 1)  # sub-env 1 would replay seed 0's wind
    assert v.reset(seed=2**64 - 2)[0].shape == (2, 2)


def test_a_closed_vector_env_refuses_to_step_and_num_envs_must_be_an_integer() -> None:
    import gymnasium as gym
    import turbo.envs  # noqa: F401
    from turbo.errors import ArgumentError, TurboError

    v = gym.make_vec("turbo/NREL5MW-v0", num_envs=2, episode_steps=10)
    v.reset(seed=0)
    v.close()
    with pytest.raises(TurboError, match="closed"):
        v.step(np.zeros((2, 2), dtype=np.float32))
    with pytest.raises(TurboError, match="closed"):
        v.reset(seed=0)
    with pytest.raises(ArgumentError, match="num_envs must be an integer"):
        gym.make_vec("turbo/NREL5MW-v0", num_envs=True)


def test_sb3_seeds_are_checked_and_a_huge_batch_fails_at_once() -> None:
    from turbo.envs.sb3 import TurbineSB3VecEnv
    from turbo.errors import ArgumentError

    venv = TurbineSB3VecEnv(2, episode_steps=10)
    with pytest.raises(ArgumentError, match="seed must be an integer"):
        venv.seed(1.5)  # type: ignore[arg-type]
    with pytest.raises(errors.OutOfRangeError, match="seed must lie in"):
        venv.seed(2**64 - 1)
    assert venv.seed(3) == [3, 4]
    with pytest.raises(errors.OutOfRangeError, match="num_envs"):
        TurbineSB3VecEnv(2**40, episode_steps=10)  # before 2**40 lanes are listed


def test_specs_and_batches_copy_and_refuse_pickling_with_a_message() -> None:
    import copy
    import pickle

    import gymnasium as gym
    import turbo.envs  # noqa: F401
    from turbo.plant import BatchEnv, EnvSpec

    spec = EnvSpec(episode_steps=20)
    assert copy.copy(spec) is spec and copy.deepcopy(spec) is spec
    with pytest.raises(TypeError, match="EnvSpec cannot be pickled: send its keywords"):
        pickle.dumps(spec)
    batch = BatchEnv(spec, 2)
    batch.reset(seed=4)
    twin = copy.deepcopy(batch)
    a = np.full((2, 2), 0.3)
    np.testing.assert_array_equal(batch.step(a)[0], twin.step(a)[0])
    with pytest.raises(TypeError, match="BatchEnv cannot be pickled"):
        pickle.dumps(batch.native)
    env = gym.make("turbo/NREL5MW-v0", episode_steps=20)
    env.reset(seed=1)
    other = copy.deepcopy(env)
    zero = np.zeros(2, dtype=np.float32)
    np.testing.assert_array_equal(env.step(zero)[0], other.step(zero)[0])


def test_a_deeply_nested_config_is_a_config_error(tmp_path: pathlib.Path) -> None:
    from click.testing import CliRunner
    from turbo.cli import main
    from turbo.experiments.config import load_config

    path = tmp_path / "nested.toml"
    path.write_text("version = 1\n[env]\ncase = " + "[" * 5000 + "]" * 5000 + "\n")
    with pytest.raises(errors.ConfigError, match="nest too deeply"):
        load_config(path)
    r = CliRunner().invoke(main, ["train", "bo", "--config", str(path), "--out", str(tmp_path / "o")])
    assert r.exit_code == 2 and "Traceback" not in r.output and "nest too deeply" in r.output


def test_render_mode_follows_gymnasiums_convention() -> None:
    import gymnasium as gym
    import turbo.envs  # noqa: F401

    assert gym.make("turbo/NREL5MW-v0", render_mode=None, episode_steps=10).render_mode is None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # gymnasium's own warning about the mode
        with pytest.raises(errors.InputError, match="no render modes"):
            gym.make("turbo/NREL5MW-v0", render_mode="human")
    with pytest.raises(errors.InputError, match="no render modes"):
        gym.make_vec("turbo/NREL5MW-v0", num_envs=2, render_mode="rgb_array")


def test_a_full_disk_is_an_error_naming_the_file_not_a_traceback(
    tmp_path: pathlib.Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    import errno
    import os

    from click.testing import CliRunner
    from turbo.cli import main

    sync = os.fsync

    def full_for(name: str) -> Any:
        def fsync(fd: int) -> None:
            if name in os.readlink(f"/proc/self/fd/{fd}"):
                raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
            sync(fd)

        return fsync

    monkeypatch.chdir(tmp_path)
    plot = tmp_path / "cp.png"
    args = [
        "surface",
        "--out",
        str(tmp_path / "o"),
        "--plot",
        str(plot),
        "--tsr-step",
        "2",
        "--pitch-step",
        "5",
    ]
    monkeypatch.setattr(os, "fsync", full_for("cp.png"))
    r = CliRunner().invoke(main, args)
    assert r.exit_code != 0 and "Traceback" not in r.output, r.output
    assert "cp.png: cannot write it (No space left on device)" in r.output
    assert not any(p.name.endswith(".tmp") for p in tmp_path.iterdir())  # no partial file left
    monkeypatch.setattr(os, "fsync", full_for(".turbo.lock"))
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2 and "cannot write the output folder's lock (No space left on device)" in r.output
