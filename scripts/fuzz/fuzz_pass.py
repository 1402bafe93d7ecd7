"""A hypothesis fuzz pass over turbo's public entry points, one target per interpreter.

    python scripts/fuzz/fuzz_pass.py --json fuzz.json   # the full pass: issue 13's size (SIZES)
    python scripts/fuzz/fuzz_pass.py --examples 50 env_spec airfoil_file kill_resume

Each target draws inputs, calls the entry point and sorts the outcome: a `turbo.errors` error
(for a file, its message must name the file), a result (every float in it must be finite), or a
finding (any other exception, a non-finite result, a file error without the file's name). The
driver runs each target in a subprocess with a timeout, so that an abort or a hang is a finding
too; the input being tried is written to a file first, so that the driver can name it.
"""

from __future__ import annotations

import argparse
import json
import math
import pathlib
import random
import re
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable
from typing import Any

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"

# ------------------------------------------------------------------------------------------
# the target side (runs in the child)

FINDINGS: list[dict[str, Any]] = []
CURRENT: pathlib.Path | None = None
TMP = pathlib.Path(tempfile.mkdtemp(prefix="fuzz_")) if "--child" in sys.argv else pathlib.Path()
COUNTS = {"cases": 0, "typed": 0, "result": 0}


def note(**what: Any) -> None:
    assert CURRENT is not None
    CURRENT.write_text(json.dumps(what, default=repr)[:4000])


def nonfinite(x: Any) -> bool:
    import numpy as np

    if isinstance(x, (bool, int, str)) or x is None:
        return False
    if isinstance(x, float):
        return not math.isfinite(x)
    if isinstance(x, np.ndarray):
        return x.dtype.kind == "f" and not np.isfinite(x).all()
    if isinstance(x, dict):
        return any(nonfinite(v) for v in x.values())
    if isinstance(x, (list, tuple)):
        return any(nonfinite(v) for v in x)
    return False


def outcome(target: str, call: Callable[[], Any], *, path: str | None = None, **inputs: Any) -> None:
    """Runs `call`; records a finding unless it raises a turbo error or returns finite values."""
    from turbo import errors

    COUNTS["cases"] += 1
    note(target=target, path=path, **inputs)
    try:
        result = call()
    except errors.TurboError as e:
        COUNTS["typed"] += 1
        if path is not None and path not in str(e) and not isinstance(e, errors.ConfigError):
            FINDINGS.append(
                dict(
                    kind="file error without the file", error=type(e).__name__, message=str(e)[:300], **inputs
                )
            )
        return
    except Exception as e:  # noqa: BLE001
        FINDINGS.append(
            dict(
                kind="untyped",
                error=f"{type(e).__module__}.{type(e).__name__}",
                message=str(e)[:300],
                **inputs,
            )
        )
        return
    COUNTS["result"] += 1
    if nonfinite(result):
        FINDINGS.append(dict(kind="non-finite result", result=repr(result)[:300], **inputs))


def mutate(text: str, rng: random.Random) -> tuple[str, str]:
    """One malformed version of ``text`` and what was done."""
    lines = text.splitlines(keepends=True)
    if not lines:
        return text + rng.choice(["x", "0", "\n", "{"]), "appended to an empty file"
    kind = rng.choice(["truncate", "token", "token", "token", "delete", "duplicate", "blank"])
    if kind == "truncate":
        cut = rng.randrange(len(text))
        return text[:cut], f"truncated at {cut}"
    if kind in ("delete", "duplicate", "blank"):
        i = rng.randrange(len(lines))
        if kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        else:
            lines[i] = "\n"
        return "".join(lines), f"{kind} line {i + 1}"
    numbers = list(re.finditer(r"(?<![\w.])[-+]?\d+(\.\d*)?([eE][-+]?\d+)?(?![\w.])", text))
    if not numbers:
        cut = rng.randrange(len(text))
        return text[:cut], f"truncated at {cut} (no number to replace)"
    m = rng.choice(numbers)
    new = rng.choice(
        [
            "1e308",
            "-1e308",
            "1e999",
            "nan",
            "inf",
            "-inf",
            "0",
            "-1",
            "-5",
            "1000000000",
            "9223372036854775807",
            "18446744073709551616",
            "5e-324",
            "1e-300",
            "x",
            "1.5",
            "2",
            "3.0e",
            "",
        ]
    )
    return text[: m.start()] + new + text[m.end() :], f"token {m.group()!r} at {m.start()} -> {new!r}"


def mutate_bytes(data: bytes, rng: random.Random, fields: list[tuple[int, str]]) -> tuple[bytes, str]:
    """One malformed version of a binary file and what was done; ``fields`` are the header's
    (offset, struct format) pairs, which a mutation may overwrite with an extreme value."""
    import struct

    kind = rng.choice(["truncate", "field", "field", "field", "byte", "insert"])
    if kind == "truncate":
        cut = rng.randrange(len(data))
        return data[:cut], f"truncated at byte {cut}"
    if kind == "field":
        at, fmt = rng.choice(fields)
        if fmt in ("<h", "<i"):
            v: Any = rng.choice(
                [0, -1, 1, 2, 8, 1000, 2**15 - 1, -(2**15)] + ([2**31 - 1, -(2**31)] if fmt == "<i" else [])
            )
        else:
            v = rng.choice([0.0, -1.0, 1e-30, 1e30, 3.4e38, -3.4e38, math.nan, math.inf, -math.inf, 5.0])
        return data[:at] + struct.pack(fmt, v) + data[
            at + struct.calcsize(fmt) :
        ], f"{fmt} at byte {at} -> {v!r}"
    i = rng.randrange(len(data))
    if kind == "byte":
        return data[:i] + bytes([rng.randrange(256)]) + data[i + 1 :], f"byte {i} replaced"
    return data[:i] + bytes(rng.randrange(256) for _ in range(rng.randint(1, 8))) + data[
        i:
    ], f"bytes inserted at {i}"


def targets() -> dict[str, Callable[[int], None]]:
    import numpy as np
    from hypothesis import HealthCheck, assume, given, settings
    from hypothesis import strategies as st

    def run(n: int, strategy: Any, body: Callable[..., None]) -> None:
        settings(
            max_examples=n,
            deadline=None,
            database=None,
            derandomize=True,
            suppress_health_check=list(HealthCheck),
        )(given(strategy)(body))()

    special = st.sampled_from(
        [
            0.0,
            -0.0,
            5e-324,
            1e-300,
            1e-9,
            1.0,
            -1.0,
            1e9,
            1e154,
            1e200,
            1e308,
            -1e308,
            math.nan,
            math.inf,
            -math.inf,
        ]
    )
    wide = st.one_of(special, st.floats(allow_nan=True, allow_infinity=True), st.floats(-200.0, 200.0))

    def near(lo: float, hi: float) -> Any:
        """Floats in [lo, hi] 19 times in 20, `wide` otherwise: inputs that pass the checks often
        enough to reach the solvers, with an extreme value among them now and then."""
        inside = st.floats(lo, hi)
        return st.integers(0, 19).flatmap(lambda k: wide if k == 0 else inside)

    ints = st.one_of(
        st.integers(-5, 50), st.sampled_from([0, -1, 2**31, 2**32, 2**63 - 1, 2**63, 2**64, 10**12])
    )
    dtypes = st.sampled_from(["float64", "float64", "float32", "int64", "bool", "object", "complex128"])

    def arrays(length: Any = None, elements: Any = wide) -> Any:
        length = st.integers(0, 12) if length is None else length

        @st.composite
        def draw(d: Any) -> Any:
            n = d(length)
            vals = d(st.lists(elements, min_size=n, max_size=n))
            dt = d(dtypes)
            shape = d(st.sampled_from(["1d", "1d", "1d", "2d", "noncontig", "list"]))
            try:
                a = np.array(vals, dtype=dt)
            except (OverflowError, ValueError):
                a = np.array(vals, dtype="float64")
            if shape == "2d":
                return a.reshape(1, -1)
            if shape == "noncontig":
                return np.repeat(a, 2)[::2]
            if shape == "list":
                return vals
            return a

        return draw()

    from turbo import _core
    from turbo.bem import Airfoil, CpSurface, Rotor
    from turbo.plant import BatchEnv, EnvSpec, TurbineParams, WindSeries, butter_lowpass, lowpass, rollout

    ROTOR = Rotor.nrel5mw()
    AD15 = (DATA / "DU25_A17.ad15.dat").read_text()
    BLADE = (DATA / "NRELOffshrBsline5MW_AeroDyn_blade.dat").read_text()
    ROSCO = (DATA / "rosco_Cp_Ct_Cq.NREL5MW.txt").read_text()
    tmp = TMP
    t = [i * 0.5 for i in range(40)]
    CSV_POLAR = "alpha_deg,cl,cd,cm\n" + "".join(
        f"{a},{0.1 * a:.3f},{0.01 + 0.0005 * a * a:.4f},0\n" for a in range(-10, 16)
    )
    AD13 = (
        "title\ntitle\n1 tables\n"
        + "1\n" * 11
        + "".join(f"{a} {0.1 * a:.3f} {0.01 + 0.0005 * a * a:.4f}\n" for a in range(-10, 16))
    )
    WIND_CSV = "time_s,wind_speed_m_s\n" + "".join(f"{x},{10 + math.sin(x):.3f}\n" for x in t)
    WND = "! time speed dir vshear hshear lvshear gust\n" + "".join(
        f"{x} {10 + math.sin(x):.3f} 0 0 0 0 0\n" for x in t
    )
    from turbo.agents.bo import GPLCB, BOConfig

    bo = GPLCB(BOConfig())
    for k in range(5):
        bo.observe([0.1 * k, -0.2, 0.3, 0.05 * k], float(k) - 2.0)
    bo.save(tmp / "bo_base.json")
    BO_STATE = (tmp / "bo_base.json").read_text()
    sys.path.insert(0, str(ROOT / "tests"))
    from test_cli import write_bts

    BTS = write_bts(tmp / "base.bts", 9.0 + 1.5 * np.sin(0.6 * np.arange(60) * 0.05)).read_bytes()
    # the header's fields: id, nz, ny, ntwr, nt; dz, dy, dt, u_hub, z_hub, z_bottom; slopes and offsets
    BTS_FIELDS = [(0, "<h")] + [(2 + 4 * k, "<i") for k in range(4)] + [(18 + 4 * k, "<f") for k in range(12)]
    PARAMS = TurbineParams.nrel5mw().to_toml()
    PARAMS_JSON = json.dumps(TurbineParams.nrel5mw().as_dict(), indent=1)

    def mutated_file_target(
        name: str,
        suffix: str,
        load: Callable[[str], Any],
        mutate_once: Callable[[Any, random.Random], tuple[Any, str]],
        write: Callable[[pathlib.Path, Any], Any],
        data: Any,
    ) -> Callable[[int], None]:
        """Loads ``data`` mutated once (twice one time in five) from a file, per example."""

        def go(n: int) -> None:
            def body(seed: int) -> None:
                rng = random.Random(seed)
                bad, how = mutate_once(data, rng)
                if rng.random() < 0.2:
                    bad, how2 = mutate_once(bad, rng)
                    how += "; " + how2
                p = tmp / f"case{suffix}"
                write(p, bad)
                outcome(name, lambda: load(str(p)), path=str(p), mutation=how, seed=seed)

            run(n, st.integers(0, 2**32), body)

        return go

    def file_target(name: str, text: str, suffix: str, load: Callable[[str], Any]) -> Callable[[int], None]:
        return mutated_file_target(name, suffix, load, mutate, pathlib.Path.write_text, text)

    def binary_target(
        name: str, data: bytes, suffix: str, load: Callable[[str], Any]
    ) -> Callable[[int], None]:
        return mutated_file_target(
            name,
            suffix,
            load,
            lambda b, rng: mutate_bytes(b, rng, BTS_FIELDS),
            pathlib.Path.write_bytes,
            data,
        )

    def bo_state(path: str) -> Any:
        opt = GPLCB.load(path)
        return [opt.ys, opt.suggest()]

    def polar(path: str) -> Any:
        af = Airfoil.from_file(path)
        return af.evaluate(np.linspace(-180, 180, 73))

    def blade(path: str) -> Any:
        r = Rotor.from_aerodyn(path, [str(DATA / "DU25_A17.ad15.dat")] * 8, hub_radius=1.5)
        op = r.evaluate(10.0, 1.2)
        return [op.cp, op.ct, op.thrust_n]

    def surface_file(path: str) -> Any:
        s = CpSurface.load(path)
        return [s.cp_max, s.cp_at(7.0, 1.0)]

    def wind_file(reader: Callable[[str], Any]) -> Callable[[str], Any]:
        def load(path: str) -> Any:
            w = reader(path)
            return [w.speed, w.time]

        return load

    def params_file(path: str) -> Any:
        return TurbineParams.load(path).as_dict()

    def airfoil_table(n: int) -> None:
        def body(args: Any) -> None:
            alpha, cl, cd, cm, kw = args

            def call() -> Any:
                af = Airfoil.from_table(alpha, cl, cd, cm, **kw)
                return af.evaluate(np.linspace(-180, 180, 37))

            outcome("airfoil_table", call, alpha=alpha, cl=cl, cd=cd, cm=cm, kw=kw)

        sorted_alpha = st.integers(0, 12).map(lambda k: np.linspace(-12, 14, k))
        kw = st.fixed_dictionaries(
            {},
            optional={
                "reynolds": wide,
                "polar_fit": st.sampled_from(["smoothing", "cubic", "linear", "akima", ""]),
                "cd_max": wide,
                "name": st.text(max_size=5),
            },
        )
        run(
            n,
            st.one_of(
                st.tuples(
                    st.one_of(sorted_alpha, arrays()),
                    arrays(st.just(8)),
                    arrays(st.just(8)),
                    st.one_of(st.none(), arrays(st.just(8))),
                    kw,
                ),
                # tables that pass the checks: sorted alpha, coefficients mostly in range
                st.tuples(
                    st.just(np.linspace(-12.0, 14.0, 8)),
                    st.lists(near(-2.0, 2.0), min_size=8, max_size=8).map(np.array),
                    st.lists(near(0.001, 1.5), min_size=8, max_size=8).map(np.array),
                    st.one_of(st.none(), st.lists(near(-0.5, 0.5), min_size=8, max_size=8).map(np.array)),
                    st.fixed_dictionaries(
                        {},
                        optional={
                            "reynolds": near(1e4, 1e8),
                            "polar_fit": st.sampled_from(["smoothing", "cubic", "linear", "akima"]),
                            "cd_max": near(0.5, 2.0),
                        },
                    ),
                ),
            ),
            body,
        )

    def rotor(n: int) -> None:
        opts = list(ROTOR.options)

        def body(args: Any) -> None:
            kind, u, w, p, extra = args
            if kind == "evaluate":

                def call() -> Any:
                    op = ROTOR.evaluate(u, w, p)
                    return [
                        op.cp,
                        op.ct,
                        op.cq,
                        op.thrust_n,
                        op.torque_nm,
                        op.flap_moment_nm,
                        op.nodes.to_numpy(),
                    ]
            elif kind == "options":

                def call() -> Any:
                    r = ROTOR.with_options(**{extra[0]: extra[1]})
                    op = r.evaluate(10.0, 1.2, 0.0)
                    return [op.cp, op.ct]
            elif kind == "blade_loads":

                def call() -> Any:
                    b = ROTOR.blade_loads(u, w, p, extra[1])
                    return [b.hub_force_n, b.torque_nm, b.nodes.to_numpy()]
            elif kind == "many":

                def call() -> Any:
                    return ROTOR.evaluate_many(extra[2], extra[3], extra[4])
            else:

                def call() -> Any:
                    s = ROTOR.surface(extra[2], extra[3], wind_speed_m_s=u)
                    return [s.cp, s.ct, s.cq, s.cp_max]

            outcome("rotor", call, op=kind, u=u, w=w, pitch=p, extra=extra)

        run(
            n,
            st.tuples(
                st.sampled_from(["evaluate", "evaluate", "options", "blade_loads", "many", "surface"]),
                wide,
                wide,
                wide,
                st.tuples(
                    st.sampled_from(opts),
                    st.one_of(wide, ints, st.booleans(), st.none()),
                    arrays(st.integers(0, 4)),
                    arrays(st.integers(0, 4)),
                    arrays(st.integers(0, 4)),
                ),
            ),
            body,
        )

    def cp_surface(n: int) -> None:
        def body(args: Any) -> None:
            nt, npitch, tsr, pitch, vals, u, axes = args
            if axes:  # axes that match the table
                nt, npitch = max(nt, 2), max(npitch, 2)
                tsr, pitch = np.linspace(1.0, 14.0, nt), np.linspace(-2.0, 25.0, npitch)

            def call() -> Any:
                tab = np.array(
                    vals[: nt * npitch] + [0.3] * (nt * npitch - len(vals[: nt * npitch]))
                ).reshape(nt, npitch)
                s = CpSurface(tsr, pitch, tab, np.abs(tab), tab, wind_speed_m_s=u)
                return [s.cp_max, s.cp_at(np.array([5.0, 7.0]), np.array([0.0, 2.0])), s.lookup(3.0, 1.0)]

            outcome("cp_surface", call, tsr=tsr, pitch=pitch, vals=vals, u=u)

        run(
            n,
            st.tuples(
                st.integers(0, 4),
                st.integers(0, 4),
                arrays(st.integers(0, 5)),
                arrays(st.integers(0, 5)),
                st.one_of(st.lists(wide, max_size=16), st.lists(near(-1.0, 1.0), max_size=16)),
                near(0.5, 50.0),
                st.booleans(),
            ),
            body,
        )

    ENV_KW: dict[str, Any] = {
        "case": st.sampled_from(["A", "B", "C", "", "a"]),
        "aero": st.sampled_from(["surface", "bem", "x"]),
        "integrator": st.sampled_from(["euler", "rk4", "x"]),
        "dt_s": wide,
        "episode_steps": ints,
        "noise_sigma_m_s": wide,
        "wind": st.sampled_from([None]) | st.builds(lambda u: ("steady", u), wide),
        "wind_mean_m_s": wide,
        "turbulence_class": st.sampled_from(["A", "B", "C", "D"]),
        "hub_height_m": wide,
        "wind_record_s": st.one_of(st.none(), wide),
        "channels": st.lists(st.sampled_from(["pitch", "torque", "u_filtered", "omega", "x"]), max_size=3),
        "weight_tsr": wide,
        "weight_power": wide,
        "weight_loads": wide,
        "loads": st.sampled_from(["thrust", "blade", "fatigue", "rotor", "x"]),
        "reference_loads": st.one_of(
            st.none(), st.dictionaries(st.sampled_from(["fx", "Fx", "my", "x"]), wide, max_size=2)
        ),
        "trip": st.booleans(),
        "trip_speed_rad_s": st.one_of(st.none(), wide),
        "weight_overspeed": wide,
        "trip_penalty": wide,
        "initial": st.sampled_from(["trim", "optimum", "x"]),
        "action": st.sampled_from(["rate", "pi_residual", "setpoint", "x"]),
        "residual_pitch_deg": wide,
        "residual_torque_nm": wide,
        "action_repeat": ints,
        "terminate_on_overpower": st.booleans(),
        "params": st.one_of(
            st.none(), st.tuples(st.sampled_from(sorted(TurbineParams.nrel5mw().as_dict())), wide)
        ),
    }

    def make_spec(kw: dict[str, Any]) -> Any:
        kw = dict(kw)
        if isinstance(kw.get("wind"), tuple):
            kw["wind"] = WindSeries.steady(kw["wind"][1])
        if isinstance(kw.get("params"), tuple):
            k, v = kw["params"]
            kw["params"] = TurbineParams.nrel5mw().replace(**{k: v})
        steps = kw.get("episode_steps")
        if not isinstance(steps, int) or steps > 50:
            kw["episode_steps"] = 8  # an env of 10**12 steps is refused or runs forever: keep it short
        if kw.get("aero") == "bem":
            kw["episode_steps"] = 3
        kw.setdefault("wind_record_s", None)
        return EnvSpec(**kw)

    def env_spec(n: int) -> None:
        def body(args: Any) -> None:
            kw, actions = args

            def call() -> Any:
                spec = make_spec(kw)
                env = BatchEnv(spec, 2, seed=0)
                out = [env.reset(seed=0)]
                for a in actions:
                    obs, r, _, _, info = env.step(np.full((2, 2), a))
                    out += [obs, r, info]
                return out

            outcome("env_spec", call, kw=kw, actions=actions)

        run(
            n,
            st.tuples(
                st.fixed_dictionaries({}, optional=ENV_KW),
                st.lists(st.sampled_from([1.0, -1.0, 0.5, 0.0, math.nan, 1e308]), min_size=1, max_size=4),
            ),
            body,
        )

    SPEC = EnvSpec(episode_steps=6, wind_record_s=None)
    SPEC4 = EnvSpec(episode_steps=6, wind_record_s=None, channels=["pitch", "torque"])
    NINFO = len(SPEC.info_channels())
    OBS = {False: BatchEnv(SPEC, 2).reset(seed=0), True: BatchEnv(SPEC4, 2).reset(seed=0)}

    def batch(n: int) -> None:
        def body(args: Any) -> None:
            num, seed, reset_seed, act, how = args

            def call() -> Any:
                env = BatchEnv(SPEC, num, seed=seed)
                out = [env.reset(reset_seed)]
                if how == "step":
                    obs, r, _, _, info = env.step(act)
                    out += [obs, r, info]
                elif how == "step_into":
                    k = max(num, 0)
                    env.native.step_into(
                        act,
                        np.zeros((k, 2)),
                        np.zeros(k),
                        np.zeros(k, bool),
                        np.zeros(k, bool),
                        np.zeros((k, NINFO)),
                    )
                else:
                    env.native.reset_lanes(np.asarray(act) > 0, np.zeros((max(num, 0), 2)))
                return out

            outcome("batch", call, num=num, seed=seed, reset_seed=reset_seed, act=act, how=how)

        run(
            n,
            st.one_of(
                st.tuples(
                    st.one_of(st.integers(-1, 3), st.sampled_from([0, 2**63, 10**9])),
                    ints,
                    st.one_of(st.none(), ints),
                    st.one_of(
                        arrays(st.integers(0, 6)),
                        st.builds(
                            lambda v, s: np.full(s, v),
                            wide,
                            st.sampled_from([(1, 2), (2, 2), (2,), (2, 2, 1), (0, 2)]),
                        ),
                    ),
                    st.sampled_from(["step", "step", "step_into", "reset_lanes"]),
                ),
                # actions of the right shape, mostly in [-1, 1]
                st.integers(1, 3).flatmap(
                    lambda k: st.tuples(
                        st.just(k),
                        st.integers(0, 2**32),
                        st.one_of(st.none(), st.integers(0, 2**32)),
                        st.lists(near(-1.0, 1.0), min_size=2 * k, max_size=2 * k).map(
                            lambda v: np.array(v).reshape(-1, 2)
                        ),
                        st.sampled_from(["step", "step", "step_into", "reset_lanes"]),
                    )
                ),
            ),
            body,
        )

    def wind(n: int) -> None:
        def body(args: Any) -> None:
            kind, a, b, c, d, arr1, arr2, kw = args
            if kind == "series":

                def call() -> Any:
                    w = WindSeries(arr1, arr2)
                    return [w.speed, w.at(a)]
            elif kind == "kaimal":

                def call() -> Any:
                    w = WindSeries.kaimal(**kw)
                    return [w.speed[:100], w.at(1.0)]
            elif kind == "steady":

                def call() -> Any:
                    return WindSeries.steady(a).at(b)
            elif kind == "step":

                def call() -> Any:
                    return WindSeries.step(a, b, c).at(d)
            else:

                def call() -> Any:
                    w = WindSeries.ramp(a, b, c, d)
                    return [w.at(0.0), w.at(5.0), w.speed]

            outcome("wind", call, op=kind, a=a, b=b, c=c, d=d, arr1=arr1, arr2=arr2, kw=kw)

        kaimal = st.fixed_dictionaries(
            {},
            optional={
                "mean_m_s": wide,
                "turbulence_class": st.sampled_from(["A", "B", "C", "x"]),
                "hub_height_m": wide,
                "duration_s": st.one_of(wide, st.sampled_from([1e7, 1e9])),
                "dt_s": st.one_of(wide, st.sampled_from([1e-6, 1e-9])),
                "seed": ints,
                "match_sigma": st.booleans(),
            },
        )
        run(
            n,
            st.tuples(
                st.sampled_from(["series", "kaimal", "kaimal", "steady", "step", "ramp"]),
                wide,
                wide,
                wide,
                wide,
                arrays(st.integers(0, 6)),
                arrays(st.integers(0, 6)),
                kaimal,
            ),
            body,
        )

    def filters(n: int) -> None:
        def body(args: Any) -> None:
            kind, order, cutoff, fs, x, steady = args
            if kind == "lowpass":
                outcome(
                    "filters",
                    lambda: lowpass(x, order=order, cutoff_hz=cutoff, fs_hz=fs, steady=steady),
                    order=order,
                    cutoff=cutoff,
                    fs=fs,
                    x=x,
                    steady=steady,
                )
            else:
                outcome(
                    "filters", lambda: butter_lowpass(order, cutoff, fs), order=order, cutoff=cutoff, fs=fs
                )

        run(
            n,
            st.tuples(
                st.sampled_from(["lowpass", "butter"]),
                st.one_of(ints, st.integers(1, 8), st.integers(1, 8)),
                near(1e-3, 20.0),
                near(0.1, 1000.0),
                st.one_of(arrays(st.integers(0, 20)), st.lists(near(-1e6, 1e6), max_size=20).map(np.array)),
                st.booleans(),
            ),
            body,
        )

    def params(n: int) -> None:
        names = sorted(TurbineParams.nrel5mw().as_dict())

        def body(args: Any) -> None:
            fields = args

            def call() -> Any:
                p = TurbineParams.nrel5mw().replace(**fields)
                return [p.as_dict(), p.total_inertia_kg_m2, p.rated_power_w, p.max_rotor_speed_rad_s]

            outcome("params", call, fields=fields)

        run(
            n,
            st.dictionaries(
                st.one_of(st.sampled_from(names), st.sampled_from(["x", "rated_power"])),
                st.one_of(wide, ints, st.text(max_size=2)),
                min_size=1,
                max_size=3,
            ),
            body,
        )

    def native_policy(n: int) -> None:
        def body(args: Any) -> None:
            spec, name, num, kw, obs = args
            if isinstance(obs, float):  # the plant's own observations, scaled
                obs = OBS[spec] * obs

            def call() -> Any:
                pol = _core.NativePolicy(SPEC4 if spec else SPEC, name, num, **kw)
                pol.reset(obs)
                a = pol.act(obs)
                if (np.abs(a) > 1.0).any():
                    raise AssertionError(f"action outside [-1, 1]: {a}")
                return a

            outcome("native_policy", call, spec=spec, name=name, num=num, kw=kw, obs=obs)

        vec = st.one_of(st.none(), st.lists(wide, min_size=0, max_size=5))
        kw = st.fixed_dictionaries(
            {},
            optional={
                "w": vec,
                "state_offset": vec,
                "state_scale": vec,
                "setpoint_offset": vec,
                "setpoint_scale": vec,
            },
        )
        obs = st.one_of(
            st.builds(
                lambda v, s: np.full(s, v), wide, st.sampled_from([(1, 2), (1, 4), (2, 4), (1,), (1, 4, 1)])
            ),
            arrays(st.integers(0, 4)),
        )
        run(
            n,
            st.one_of(
                st.tuples(
                    st.booleans(),
                    st.sampled_from(["pi", "baseline", "linear", "none", "bo", "ddpg", "x"]),
                    st.one_of(st.integers(-1, 3), st.sampled_from([2**63, 10**11])),
                    kw,
                    obs,
                ),
                st.tuples(
                    st.booleans(),
                    st.sampled_from(["pi", "baseline", "linear"]),
                    st.just(2),
                    st.fixed_dictionaries(
                        {}, optional={"w": st.lists(near(-5.0, 5.0), min_size=4, max_size=4)}
                    ),
                    st.one_of(st.floats(0.5, 1.5), st.sampled_from([0.0, -1.0, 1e6])),
                ),
            ),
            body,
        )

    def rollouts(n: int) -> None:
        def body(args: Any) -> None:
            name, seeds, episodes, kw, log = args

            def call() -> Any:
                s, logs = rollout(SPEC4, name, seeds, episodes=episodes, log=log, **kw)
                # the reference blade's and the in-plane loads are NaN by design under surface
                # aerodynamics (docs/plant.md): left out
                bem_only = ("flap", "_fy_", "_fz_", "_my_", "_mz_", "blade")
                cols = [c for c in pl_numeric(s) if not any(k in c for k in bem_only)]
                return [s.select(cols).to_numpy()]

            outcome("rollout", call, name=name, seeds=seeds, episodes=episodes, kw=kw, log=log)

        vec = st.one_of(st.none(), st.lists(wide, min_size=0, max_size=5))
        run(
            n,
            st.tuples(
                st.sampled_from(["pi", "baseline", "linear", "none", "x"]),
                st.lists(ints, max_size=3),
                st.one_of(st.none(), st.lists(ints, max_size=3)),
                st.fixed_dictionaries({}, optional={"w": vec, "state_scale": vec, "setpoint_offset": vec}),
                st.booleans(),
            ),
            body,
        )

    def pl_numeric(frame: Any) -> list[str]:
        import polars as pl

        return [c for c, t in frame.schema.items() if t in (pl.Float64, pl.Float32)]

    def gym_make(n: int) -> None:
        import gymnasium as gym
        import turbo  # noqa: F401

        def body(args: Any) -> None:
            kw, vector, act = args

            def call() -> Any:
                kw2 = {k: v for k, v in kw.items() if k not in ("wind", "params")}
                kw2["episode_steps"] = (
                    kw2["episode_steps"]
                    if isinstance(kw2.get("episode_steps"), int) and 0 <= kw2["episode_steps"] <= 50
                    else 8
                )
                if kw2.get("aero") == "bem":
                    kw2["episode_steps"] = 3
                kw2.setdefault("wind_record_s", None)
                if vector:
                    env = gym.make_vec(
                        "turbo/NREL5MW-v0", num_envs=2, vectorization_mode="vector_entry_point", **kw2
                    )
                    obs, _ = env.reset(seed=0)
                    o, r, *_ = env.step(np.full((2, 2), act, dtype=np.float32))
                else:
                    env = gym.make("turbo/NREL5MW-v0", **kw2)
                    obs, _ = env.reset(seed=0)
                    o, r, *_ = env.step(np.full(2, act, dtype=np.float32))
                env.close()
                return [obs, o, float(np.sum(r))]

            outcome("gym_make", call, kw=kw, vector=vector, act=act)

        extra = {
            **{k: v for k, v in ENV_KW.items() if k not in ("wind", "params")},
            "dt": wide,
            "wind_mean": wide,
            "bogus": wide,
        }
        run(
            n,
            st.tuples(
                st.fixed_dictionaries({}, optional=extra),
                st.booleans(),
                st.sampled_from([0.0, 1.0, math.nan, -3.0]),
            ),
            body,
        )

    def cli(n: int) -> None:
        from click.testing import CliRunner
        from turbo.cli import main

        out = tmp / "cli_out"
        commands = [
            ["surface", "--tsr-step", "{v}"],
            ["surface", "--pitch-step", "{v}"],
            ["surface", "--wind-speed", "{v}"],
            ["wind", "--mean", "{v}"],
            ["wind", "--duration", "{v}"],
            ["wind", "--dt", "{v}"],
            ["wind", "--seed", "{v}"],
            ["wind", "--read", "{p}"],
            ["wind", "--csv", "{p}"],
            ["wind", "--class", "{v}"],
            ["evaluate", "pi", "--seed", "{v}", "--wind-mean", "9"],
            ["evaluate", "bo", "--w", "{v}", "{v}", "{v}", "{v}"],
            ["evaluate", "pi", "--wind", "{p}"],
            ["evaluate", "ddpg", "--checkpoint", "{p}"],
            ["evaluate", "pi", "--wind-mean", "{v}"],
            ["train", "bo", "--episodes", "{v}", "--out", "{o}"],
            ["train", "bo", "--seed", "{v}", "--out", "{o}"],
            ["train", "bo", "--config", "{p}", "--out", "{o}"],
            ["reproduce", "--workers", "{v}", "--out", "{o}"],
            ["reproduce", "--seeds", "{v}", "--out", "{o}"],
            ["reproduce", "--config", "{p}", "--out", "{o}"],
            ["report", "--out", "{p}"],
            ["plot", "episode", "{p}"],
            ["plot", "wind", "--read", "{p}"],
            ["config", "{v}"],
            ["plot", "surface", "--tsr-step", "{v}"],
        ]
        values = ["nan", "-1", "0", "1e308", "-1e308", "inf", str(2**64), "x", "", "1e-300", "5", "--quick"]
        garbage = tmp / "garbage.csv"
        garbage.write_text("time_s,wind_speed_m_s\n0,1e308\n1,x\n")
        paths = [
            "/proc/x/y.csv",
            "/dev/null",
            str(tmp),
            str(garbage),
            "/nonexistent.toml",
            str(DATA / "rosco_Cp_Ct_Cq.NREL5MW.txt"),
            "/proc/x",
        ]

        def body(args: Any) -> None:
            cmd, v, p = args
            # valid values would start real training or a reproduction (minutes): bad ones only
            assume(not (cmd[0] in ("train", "reproduce") and v in ("0", "5", "--quick") and "{p}" not in cmd))
            assume(not (cmd[0] == "evaluate" and v in ("0", "5", "1e-300")))
            argv = [a.format(v=v, p=p, o=str(out)) for a in cmd]

            def call() -> Any:
                r = CliRunner().invoke(main, argv)
                if r.exit_code not in (0, 2) or (
                    r.exception is not None and not isinstance(r.exception, SystemExit)
                ):
                    raise AssertionError(
                        f"exit {r.exit_code}: {type(r.exception).__name__}: {str(r.exception)[:200]} | {r.output[-200:]}"
                    )
                if r.exit_code == 2 and ("Traceback" in r.output):
                    raise AssertionError("traceback on exit 2")
                if r.exit_code == 0 and "nan" in r.output.lower().split():
                    raise AssertionError(f"nan in output: {r.output[-200:]}")
                return r.exit_code

            outcome("cli", call, argv=argv)

        run(n, st.tuples(st.sampled_from(commands), st.sampled_from(values), st.sampled_from(paths)), body)

    def config(n: int) -> None:
        from turbo.experiments.config import load_config

        base = (
            (ROOT / "tests" / "test_config_schema.py")
            .read_text()
            .split('BASE = """\\\n', 1)[1]
            .split('"""', 1)[0]
        )

        def body(seed: int) -> None:
            rng = random.Random(seed)
            bad, how = mutate(base, rng)
            if rng.random() < 0.3:
                lines = bad.splitlines(keepends=True)
                i = rng.randrange(len(lines))
                if " = " in lines[i]:
                    k = lines[i].split(" = ")[0]
                    v = rng.choice(
                        ["nan", "inf", "-1", "0", "[]", '"x"', "[-1]", "[0, 0]", "true", "1e308", "{}"]
                    )
                    lines[i] = f"{k} = {v}\n"
                    how += f"; line {i + 1} -> {lines[i].strip()}"
                bad = "".join(lines)
            p = tmp / "cfg.toml"
            p.write_text(bad)

            def call() -> Any:
                cfg = load_config(p)
                return [v for v in vars(cfg.bo).values()] if hasattr(cfg, "bo") else 0

            COUNTS["cases"] += 0
            outcome("config", call, path=None, mutation=how)
            # a config error must name the file
            from turbo import errors

            try:
                load_config(p)
            except errors.TurboError as e:
                if str(p) not in str(e):
                    FINDINGS.append(
                        dict(kind="config error without the file", message=str(e)[:300], mutation=how)
                    )
            except Exception:  # noqa: BLE001
                pass

        run(n, st.integers(0, 2**32), body)

    return {
        "airfoil_table": airfoil_table,
        "airfoil_file": file_target("airfoil_file", AD15, ".dat", polar),
        "airfoil_csv": file_target("airfoil_csv", CSV_POLAR, ".csv", polar),
        "airfoil_ad13": file_target("airfoil_ad13", AD13, ".dat", polar),
        "blade_file": file_target("blade_file", BLADE, ".dat", blade),
        "rosco_file": file_target("rosco_file", ROSCO, ".txt", surface_file),
        "wind_csv": file_target("wind_csv", WIND_CSV, ".csv", wind_file(WindSeries.from_csv)),
        "wind_wnd": file_target("wind_wnd", WND, ".wnd", wind_file(WindSeries.from_uniform_wind)),
        "params_toml": file_target("params_toml", PARAMS, ".toml", params_file),
        "params_json": file_target("params_json", PARAMS_JSON, ".json", params_file),
        "wind_bts": binary_target("wind_bts", BTS, ".bts", wind_file(WindSeries.from_turbsim)),
        "bo_state": file_target("bo_state", BO_STATE, ".json", bo_state),
        "rotor": rotor,
        "cp_surface": cp_surface,
        "env_spec": env_spec,
        "batch": batch,
        "wind": wind,
        "filters": filters,
        "params": params,
        "native_policy": native_policy,
        "rollout": rollouts,
        "gym_make": gym_make,
        "cli": cli,
        "config": config,
        "kill_resume": kill_resume,
    }


def kill_resume(n: int) -> None:
    """``n`` kill-and-resume trials: `turbo train bo` (nine in ten) and `turbo reproduce --quick` on
    a tiny config, each killed with SIGKILL, SIGTERM or SIGINT at a random point and rerun; a trial
    whose rerun loses completed work, differs from the uninterrupted run or leaves temp files is a
    finding (tests/test_resume.py's checks)."""
    import signal

    sys.path.insert(0, str(ROOT / "tests"))
    import test_resume as tr

    work = TMP / "resume"
    rng = random.Random(13)
    n_reproduce = max(1, n // 10) if n > 1 else 0
    straight_bo = tr.uninterrupted_bo(work / "straight_bo")
    straight_rep = tr.uninterrupted_reproduce(work) if n_reproduce else None
    for i in range(n):
        sig = rng.choice([signal.SIGKILL, signal.SIGTERM, signal.SIGINT])
        kind = "reproduce" if i >= n - n_reproduce else "train_bo"
        COUNTS["cases"] += 1
        note(target="kill_resume", trial=i, kind=kind, signal=sig.name)
        try:
            if kind == "train_bo":
                tr.kill_and_resume_bo(work / f"trial_{i}", sig, rng, straight_bo)
            else:
                assert straight_rep is not None
                config, straight = straight_rep
                tr.kill_and_resume_reproduce(work / f"trial_{i}" / "out", config, sig, rng, straight)
        except Exception as e:  # noqa: BLE001
            import traceback

            where = traceback.extract_tb(e.__traceback__)[-1]
            FINDINGS.append(
                dict(
                    kind="work lost on resume",
                    trial=i,
                    run=kind,
                    signal=sig.name,
                    error=f"{type(e).__name__} at {pathlib.Path(where.filename).name}:{where.lineno} "
                    f"({where.line}): {str(e)[-300:]}",
                )
            )
        else:
            COUNTS["result"] += 1


def child(name: str, n: int, current: str, report: str) -> None:
    global CURRENT
    import faulthandler
    import warnings

    warnings.simplefilter("ignore")
    CURRENT = pathlib.Path(current)
    faulthandler.enable()
    start = time.monotonic()
    try:
        targets()[name](n)
    finally:
        shutil.rmtree(TMP, ignore_errors=True)
    pathlib.Path(report).write_text(
        json.dumps(
            {"counts": COUNTS, "findings": FINDINGS, "seconds": time.monotonic() - start}, default=repr
        )
    )


# ------------------------------------------------------------------------------------------
# the driver


# Examples per target: the size of the pass that issue 13 reports (34,000 property cases over the
# public entry points, 1,400 malformed files across 11 loaders, 110 broken configs, 97 CLI cases
# and 30 kill-and-resume trials). `--examples N` runs N per target instead (a quick pass).
SIZES = {
    # property cases
    "airfoil_table": 3000,
    "rotor": 5000,
    "cp_surface": 2500,
    "env_spec": 4000,
    "batch": 3000,
    "wind": 4000,
    "filters": 3000,
    "params": 2500,
    "native_policy": 3500,
    "rollout": 1500,
    "gym_make": 2000,
    # malformed files, by loader
    "airfoil_file": 150,
    "airfoil_csv": 120,
    "airfoil_ad13": 120,
    "blade_file": 120,
    "rosco_file": 130,
    "wind_csv": 130,
    "wind_wnd": 130,
    "wind_bts": 130,
    "params_toml": 130,
    "params_json": 110,
    "bo_state": 130,
    # configs, the CLI, kill and resume
    "config": 110,
    "cli": 97,
    "kill_resume": 30,
}
CATEGORY = {
    **{k: "property cases" for k in list(SIZES)[:11]},
    **{k: "malformed files" for k in list(SIZES)[11:22]},
    "config": "broken configs",
    "cli": "CLI cases",
    "kill_resume": "kill-and-resume trials",
}


def die_with_parent() -> None:
    """In a child, before it runs: the kernel kills it when its parent dies (Linux's
    PR_SET_PDEATHSIG), so that a SIGTERM or a SIGINT to the pass leaves no child running."""
    import ctypes
    import signal

    if sys.platform.startswith("linux"):
        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("targets", nargs="*")
    ap.add_argument("--examples", type=int, default=None, help="examples per target (default: SIZES)")
    ap.add_argument("--timeout", type=float, default=5400.0, help="seconds per target")
    ap.add_argument("--json", type=pathlib.Path, default=None, help="write the counts and findings here")
    ap.add_argument("--child", nargs=4, help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.child:
        child(args.child[0], int(args.child[1]), args.child[2], args.child[3])
        return 0
    names = args.targets or list(SIZES)
    total, found = 0, 0
    per: dict[str, dict[str, float]] = {}
    record: dict[str, Any] = {"targets": {}, "findings": []}
    began = time.monotonic()
    work = pathlib.Path(tempfile.mkdtemp(prefix="fuzzpass_"))
    for name in names:
        n = args.examples or SIZES[name]
        cur, rep = work / f"{name}.current", work / f"{name}.json"
        start = time.monotonic()
        try:
            p = subprocess.run(
                [sys.executable, __file__, "--child", name, str(n), str(cur), str(rep)],
                capture_output=True,
                text=True,
                timeout=args.timeout,
                check=False,
                preexec_fn=die_with_parent,
            )
            rc, tail = p.returncode, p.stderr[-1500:]
        except subprocess.TimeoutExpired:
            rc, tail = None, "timeout"
        took = time.monotonic() - start
        if rc == 0 and rep.exists():
            r = json.loads(rep.read_text())
            c = r["counts"]
            total += c["cases"]
            found += len(r["findings"])
            cat = per.setdefault(CATEGORY.get(name, name), {"cases": 0, "findings": 0, "seconds": 0.0})
            cat["cases"] += c["cases"]
            cat["findings"] += len(r["findings"])
            cat["seconds"] += took
            record["targets"][name] = {**c, "findings": len(r["findings"]), "seconds": round(took, 1)}
            record["findings"] += [{"target": name, **f} for f in r["findings"]]
            print(
                f"{name:<14} {c['cases']:>5} cases ({c['typed']} typed errors, {c['result']} results) in {took:.0f} s: {len(r['findings'])} findings",
                flush=True,
            )
            seen = set()
            for f in r["findings"]:
                key = (
                    f["kind"],
                    f.get("error"),
                    re.sub(r"[-\d.e+]+|'[^']*'", "#", f.get("message", f.get("result", "")))[:80],
                )
                if key in seen:
                    continue
                seen.add(key)
                print("    ", json.dumps(f, default=repr)[:600], flush=True)
        else:
            found += 1
            what = cur.read_text() if cur.exists() else "?"
            record["targets"][name] = {"died": rc, "seconds": round(took, 1)}
            record["findings"].append({"target": name, "kind": f"died (rc {rc})", "input": what[:600]})
            cat = per.setdefault(CATEGORY.get(name, name), {"cases": 0, "findings": 0, "seconds": 0.0})
            cat["findings"] += 1
            cat["seconds"] += took
            print(
                f"{name:<14} DIED (rc {rc}) after {took:.0f} s on {what[:600]}\n    {tail.strip()[-600:]}",
                flush=True,
            )
    shutil.rmtree(work, ignore_errors=True)
    for cat, c in per.items():
        print(
            f"  {cat:<24} {c['cases']:>6.0f} cases, {c['findings']:.0f} findings, {c['seconds'] / 60:.1f} min"
        )
    wall = time.monotonic() - began
    print(f"{total} cases, {found} findings in {wall / 60:.1f} min")
    if args.json is not None:
        record.update(categories=per, cases=total, findings_count=found, minutes=round(wall / 60, 1))
        args.json.write_text(json.dumps(record, indent=1, default=repr))
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
