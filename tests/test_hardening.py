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

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from turbo import errors
from turbo._core import NativePolicy, lowpass
from turbo.bem import Airfoil, CpSurface, Rotor
from turbo.plant import BatchEnv, EnvSpec, TurbineParams, WindSeries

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
        (dict(wind_mean_m_s=1e200), "mean_m_s = 1e200|mean_m_s = 1000.* 1 to 50 m/s"),
        (dict(dt_s=1e-300), "dt_s = .* 1e-4 to 1 s"),
        (dict(weight_power=1e308), "weight_power = .* 0 to 1e6"),
        (dict(noise_sigma_m_s=1e308), "noise_sigma_m_s = .* 0 to 10 m/s"),
    ],
)
def test_env_spec_refuses_extreme_values(kwargs: dict[str, float], match: str) -> None:
    with pytest.raises(errors.OutOfRangeError, match=match):
        EnvSpec(episode_steps=10, **kwargs)  # type: ignore[arg-type]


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
    env = BatchEnv(spec, 1)
    obs = env.reset(seed=0)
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
