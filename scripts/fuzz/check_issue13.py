"""Checks each numbered case of issue 13 in its own interpreter (an abort cannot kill the driver;
a timeout catches hangs) and prints one line per case: HOLDS (a typed turbo error, or a finite
result where one is right) or FAILS with what happened.

    python scripts/fuzz/check_issue13.py            # every case
    python scripts/fuzz/check_issue13.py 5 7        # items 5 and 7
"""

from __future__ import annotations

import pathlib
import re
import subprocess
import sys
import tempfile
import textwrap

ROOT = pathlib.Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data"
AD15 = (DATA / "DU25_A17.ad15.dat").read_text()
BLADE = (DATA / "NRELOffshrBsline5MW_AeroDyn_blade.dat").read_text()
ROSCO = (DATA / "rosco_Cp_Ct_Cq.NREL5MW.txt").read_text()
TMP = pathlib.Path(tempfile.mkdtemp(prefix="issue13_"))

PRELUDE = """
import math, sys, numpy as np
from turbo import errors
from turbo.bem import Airfoil, CpSurface, Rotor
from turbo.plant import BatchEnv, EnvSpec, TurbineParams, WindSeries, rollout, lowpass
from turbo._core import NativePolicy
def finite(x):
    a = np.asarray(x, dtype=float)
    if not np.isfinite(a).all():
        print("NONFINITE", a.ravel()[:4]); sys.exit(4)
"""

RUNNER = """
try:
{body}
except errors.TurboError as e:
    print("TYPED", type(e).__name__, str(e).splitlines()[0][:160]); sys.exit(0)
except SystemExit:
    raise
except BaseException as e:
    print("UNTYPED", type(e).__module__, type(e).__name__, str(e).splitlines()[0][:160] if str(e) else ""); sys.exit(5)
print("RESULT"); sys.exit(1)
"""


def write(name: str, text: str) -> str:
    p = TMP / name
    p.write_text(text)
    return str(p)


def with_value(text: str, key: str, value: object) -> str:
    out, n = re.subn(rf"^(\s*)\S+(\s+{key}\b)", rf"\g<1>{value}\g<2>", text, count=1, flags=re.M)
    assert n == 1, key
    return out


def ad15_with_cl(cl: str) -> str:
    lines = AD15.splitlines(keepends=True)
    i = next(k for k, ln in enumerate(lines) if re.search(r"\bNumAlf\b", ln))
    row = next(
        k for k in range(i + 1, len(lines)) if lines[k].strip() and not lines[k].lstrip().startswith("!")
    )
    f = lines[row].split()
    lines[row] = " ".join([f[0], cl, *f[2:]]) + "\n"
    return "".join(lines)


def rosco_with(section: str, value: str) -> str:
    lines = ROSCO.splitlines(keepends=True)
    i = next(k for k, ln in enumerate(lines) if ln.startswith("#") and section in ln)
    k = next(j for j in range(i + 1, len(lines)) if lines[j].strip())
    lines[k] = " ".join([value, *lines[k].split()[1:]]) + "\n"
    return "".join(lines)


def cases() -> list[tuple[str, str, str]]:
    """(item, label, body); body ends with an expression whose value must be finite, or raises."""
    c: list[tuple[str, str, str]] = []
    for key in ("NumTabs", "NumAlf"):
        for n in ("1000000000", "9223372036854775807"):
            p = write(f"{key}{n}.dat", with_value(AD15, key, n))
            c.append(("1/2", f"AD15 {key}={n}", f"Airfoil.from_file({p!r})"))
    for n in ("1000000000", "9223372036854775807"):
        p = write(f"blade{n}.dat", with_value(BLADE, "NumBlNds", n))
        c.append(
            (
                "1/2",
                f"blade NumBlNds={n}",
                f"Rotor.from_aerodyn({p!r}, [{str(DATA / 'DU25_A17.ad15.dat')!r}]*8, hub_radius=1.5)",
            )
        )
    for n in ("10**11", "2**64 - 1"):
        c.append(
            (
                "1/2",
                f"NativePolicy num_envs={n}",
                f"NativePolicy(EnvSpec(channels=['pitch','torque']), 'pi', {n})",
            )
        )
    p = write("a13.dat", "title\ntitle\n9223372036854775808 tables\n" + "1\n" * 11 + "0\n1\n2\n")
    c.append(("2", "AD13 huge count, one column", f"Airfoil.from_file({p!r})"))
    for cl in ("1e200", "1e308"):
        c.append(
            (
                "4",
                f"from_table cl={cl}",
                f"lift=np.linspace(-0.5,1.2,8); lift[3]={cl}\n"
                "Airfoil.from_table(np.linspace(-10.0,15.0,8), lift, np.full(8,0.01))",
            )
        )
        rows = "".join(
            f"{a!r},{(float(cl) if i == 3 else lift)!r},0.01\n"
            for i, (a, lift) in enumerate(
                zip([-10 + 25 * k / 7 for k in range(8)], [-0.5 + 1.7 * k / 7 for k in range(8)])
            )
        )
        p = write(f"cl{cl}.csv", "alpha_deg,cl,cd\n" + rows)
        c.append(("4", f"CSV cl={cl}", f"Airfoil.from_file({p!r})"))
        p = write(f"cl{cl}.ad15.dat", ad15_with_cl(cl))
        c.append(("4", f"AD15 cl={cl}", f"Airfoil.from_file({p!r})"))
        p = write(f"cl{cl}.ad13.dat", "title\ntitle\n1 tables\n" + "1\n" * 11 + rows.replace(",", " "))
        c.append(("4", f"AD13 cl={cl}", f"Airfoil.from_file({p!r})"))
    c.append(("4", "n_sectors=10**12", "Rotor.nrel5mw(n_sectors=10**12).evaluate(10, 1)"))
    env = "e=BatchEnv(EnvSpec(episode_steps=10, {kw}), 1); o=e.reset(seed=0); finite(o)\nfor _ in range(3):\n    r=e.step(np.ones((1,2))); finite(r[0]); finite(r[1]); finite(r[4])\nfinite(0)"
    for kw in ("wind_mean_m_s=1e200", "dt_s=1e-300", "weight_power=1e308", "noise_sigma_m_s=1e308"):
        c.append(("5", f"EnvSpec({kw})", env.format(kw=kw)))
    c.append(("5", "steady(1e300)", env.format(kw="wind=WindSeries.steady(1e300)")))
    c.append(
        (
            "5",
            "steady(-8) rollout",
            "s,_=rollout(EnvSpec(episode_steps=40, wind=WindSeries.steady(-8.0)), 'baseline', [0]); finite(s['capture_fraction'].to_numpy())",
        )
    )
    c.append(
        (
            "6",
            "CpSurface NaN cp",
            "a=np.array([1.0,2.0]); s=CpSurface(a,a,np.full((2,2),np.nan),np.zeros((2,2)),np.zeros((2,2))); finite(s.cp_max)",
        )
    )
    for sec, v in (
        ("Power", "nan"),
        ("Power", "inf"),
        ("Thrust", "1e999"),
        ("Wind speed", "0"),
        ("Wind speed", "-5"),
    ):
        p = write(f"rosco_{sec[:4]}_{v}.txt", rosco_with(sec, v))
        c.append(("6", f"ROSCO {sec}={v}", f"s=CpSurface.load({p!r}); finite(s.cp_max)"))
    text = "from turbo.plant import TurbineParams\nt=TurbineParams.nrel5mw().to_toml()"
    p = TMP / "params_inf.toml"
    c.append(
        (
            "6",
            "TOML generator_inertia=inf",
            f"{text}\nimport re\nopen({str(p)!r},'w').write(re.sub(r'^generator_inertia_kg_m2 = .*$','generator_inertia_kg_m2 = inf',t,flags=re.M))\nTurbineParams.load({str(p)!r})",
        )
    )
    c.append(("6", "kaimal(mean=1e308)", "finite(WindSeries.kaimal(mean_m_s=1e308).speed)"))
    r = "r=Rotor.nrel5mw()\n"
    c.append(("7", "evaluate(1e154, 1)", r + "op=r.evaluate(1e154, 1.0); finite([op.cp, op.thrust_n])"))
    c.append(
        ("7", "evaluate(5e-324, 0, 40)", r + "op=r.evaluate(5e-324, 0.0, 40.0); finite([op.cp, op.thrust_n])")
    )
    c.append(
        (
            "7",
            "surface(u=1e308)",
            r + "s=r.surface(np.array([2.0,3.0]), np.array([0.0,1.0]), wind_speed_m_s=1e308); finite(s.cp)",
        )
    )
    c.append(("7", "lowpass(1e9, 1e308)", "finite(lowpass(np.ones(10), cutoff_hz=1e9, fs_hz=1e308))"))
    p = write("cut.csv", "time_s,wind_speed_m_s\n0,10.24\n1,1")
    c.append(("8", "CSV cut mid-number", f"WindSeries.from_csv({p!r})"))
    p = write("cut.wnd", "! t u\n0 10.24\n10 1")
    c.append(("8", ".wnd cut mid-number", f"WindSeries.from_uniform_wind({p!r})"))
    c.append(
        (
            "11",
            "BatchEnv.step(zeros(2))",
            "e=BatchEnv(EnvSpec(episode_steps=10),1); e.reset(); e.step(np.zeros(2))",
        )
    )
    c.append(
        (
            "11",
            "BatchEnv.step((3,2))",
            "e=BatchEnv(EnvSpec(episode_steps=10),1); e.reset(); e.step(np.zeros((3,2)))",
        )
    )
    c.append(
        (
            "11",
            "BatchEnv.step(float32)",
            "e=BatchEnv(EnvSpec(episode_steps=10),1); e.reset(); r=e.step(np.zeros((1,2),np.float32)); finite(r[0])",
        )
    )
    c.append(
        (
            "11",
            "NativePolicy actions clipped",
            "s=EnvSpec(channels=['pitch','torque'],episode_steps=40); p=NativePolicy(s,'linear',1,w=[-50.,40.,30.,-20.]); e=BatchEnv(s,1); o=e.reset(seed=0); p.reset(o)\nfor _ in range(40):\n    a=p.act(o); assert (abs(a)<=1).all(), a; o=e.step(a)[0]\nfinite(0)",
        )
    )
    c.append(
        (
            "11",
            "NativePolicy pi w=inf",
            "NativePolicy(EnvSpec(channels=['pitch','torque']),'pi',1,w=[math.inf,0,0,0])",
        )
    )
    c.append(("11", "NativePolicy num_envs=-1", "NativePolicy(EnvSpec(),'pi',-1)"))
    c.append(("11", "WindSeries.kaimal(seed=-1)", "WindSeries.kaimal(seed=-1)"))
    c.append(("11", "Rotor.evaluate('x',1)", "Rotor.nrel5mw().evaluate('x', 1.0)"))
    c.append(
        (
            "11",
            "Airfoil.from_table float32/2-D",
            "Airfoil.from_table(np.zeros((2,3)), np.zeros(3), np.zeros(3))",
        )
    )
    c.append(
        (
            "11",
            "TOML reynolds=0 names file",
            f"Airfoil.from_file({write('re0.dat', with_value(AD15, 'Re', '0'))!r})",
        )
    )
    p = TMP / "params_neg.toml"
    c.append(
        (
            "11",
            "TOML rotor_inertia=-1 names file",
            f"{text}\nimport re\nopen({str(p)!r},'w').write(re.sub(r'^rotor_inertia_kg_m2 = .*$','rotor_inertia_kg_m2 = -1.0',t,flags=re.M))\nTurbineParams.load({str(p)!r})",
        )
    )
    p = write("nan.csv", "time_s,wind_speed_m_s\n0,9\n1,nan\n")
    c.append(("11", "wind CSV nan names file", f"WindSeries.from_csv({p!r})"))
    return c


CLI = [
    ("9", ["train", "bo", "--seed", "-1", "--out", "{tmp}/o1"]),
    ("9", ["train", "bo", "--seed", str(2**64), "--out", "{tmp}/o2"]),
    ("9", ["evaluate", "pi", "--seed", "-1"]),
    ("9", ["wind", "--seed", str(2**64)]),
    ("9", ["train", "bo", "--episodes", "-5", "--out", "{tmp}/o3"]),
    ("9", ["train", "bo", "--episodes", "0", "--out", "{tmp}/o4"]),
    ("9", ["train", "bo", "--out", "/proc/x"]),
    ("9", ["surface", "--tsr-step", "nan"]),
    ("9", ["wind", "--csv", "/proc/x/y.csv"]),
    ("9", ["reproduce", "--workers", "-1", "--out", "{tmp}/o5"]),
    ("9", ["reproduce", "--workers", "0", "--out", "{tmp}/o6"]),
    ("9", ["wind", "--mean", "1e308"]),
]

CONFIGS = [
    ("10", "bo", "episodes", "nan"),
    ("10", "bo", "kappa", '"x"'),
    ("10", "seeds", "train", "[-1]"),
    ("10", "seeds", "train", "[0, 0]"),
    ("10", "env", "dt_s", "1e-300"),
    ("10", "env", "wind_mean_m_s", "1e200"),
]


def run(body: str, timeout: float) -> tuple[str, str]:
    code = PRELUDE + RUNNER.format(body=textwrap.indent(body, "    "))
    try:
        p = subprocess.run(
            [sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout, check=False
        )
    except subprocess.TimeoutExpired:
        return "FAILS", f"hang (> {timeout:.0f} s)"
    out = (p.stdout.strip().splitlines() or [""])[-1]
    if p.returncode == 0 and out.startswith("TYPED"):
        return "HOLDS", out
    if p.returncode == 1 and out == "RESULT":
        # a result is right only where the case checks that it is finite
        return ("HOLDS", "finite result") if "finite(" in body else ("FAILS", "accepted silently")
    if p.returncode < 0:
        return "FAILS", f"signal {-p.returncode}: {p.stderr.strip()[-160:]}"
    return "FAILS", out or p.stderr.strip()[-200:]


def main(items: list[str]) -> int:
    failed = 0
    rows = []
    for item, label, body in cases():
        rows.append((item, label, *run(body, 60.0)))
    cfg_base = (
        (ROOT / "tests" / "test_config_schema.py")
        .read_text()
        .split('BASE = """\\\n', 1)[1]
        .split('"""', 1)[0]
    )
    for item, table, key, value in CONFIGS:
        text, n = re.subn(
            rf"(?ms)(^\[{table}\]\n(?:[^\[][^\n]*\n)*?){key} = [^\n]*",
            rf"\g<1>{key} = {value}",
            cfg_base,
            count=1,
        )
        if n == 0:  # a key the base leaves out: added at the top of its table
            text = text.replace(f"[{table}]\n", f"[{table}]\n{key} = {value}\n", 1)
        p = write(f"cfg_{table}_{key}.toml", text)
        body = f"from turbo.experiments.config import load_config\ncfg = load_config({p!r})"
        status, what = run(body, 60.0)
        if status == "HOLDS" and "TYPED" in what and p not in what:
            status, what = "FAILS", "error lacks the file name: " + what
        rows.append((item, f"config [{table}] {key} = {value}", status, what))
    for item, args in CLI:
        args = [a.format(tmp=TMP) for a in args]
        code = (
            "import sys\nfrom click.testing import CliRunner\nfrom turbo.cli import main\n"
            f"r = CliRunner().invoke(main, {args!r})\n"
            "print('EXIT', r.exit_code, repr(r.output.strip().splitlines()[-1:]), type(r.exception).__name__ if r.exception and not isinstance(r.exception, SystemExit) else '')"
        )
        try:
            p = subprocess.run(
                [sys.executable, "-c", code], capture_output=True, text=True, timeout=40, check=False
            )
            out = (p.stdout.strip().splitlines() or [p.stderr.strip()[-200:]])[-1]
        except subprocess.TimeoutExpired:
            out = "EXIT timeout (the command ran: the input was accepted)"
        ok = out.startswith("EXIT 2 ") and "Traceback" not in out
        rows.append(
            (item, "turbo " + " ".join(args).replace(str(TMP), "$TMP"), "HOLDS" if ok else "FAILS", out)
        )
    for item, label, status, what in rows:
        if items and item.split("/")[0] not in items and item not in items:
            continue
        failed += status == "FAILS"
        print(f"{item:>4}  {status}  {label:<40} {what}")
    print(f"{sum(1 for r in rows if r[2] == 'HOLDS')} hold, {failed} fail")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
