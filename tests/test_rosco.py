"""ROSCO in the loop (`turbo.controllers.Rosco`): isolation, lifetime, errors, and agreement with
ROSCO's own simulator (reference series from scripts/rosco_references.py, whose set-up this file
imports and whose ROSCO-sim half it does not run: it needs libdiscon only)."""

from __future__ import annotations

import importlib.util
import json
import pathlib
import re
import shutil
import sys
from typing import Any

import numpy as np
import pytest

pytest.importorskip("openfast_io", reason="the rosco extra (openfast_io) is not installed")
pytest.importorskip("rosco.toolbox.utilities", reason="ROSCO in the loop needs the rosco extra (rosco)")

from turbo.controllers import Rosco  # noqa: E402
from turbo.envs.evaluation import play  # noqa: E402
from turbo.errors import ConfigError, DeckError, NonFiniteError, OutOfRangeError, ShapeError  # noqa: E402
from turbo.plant import BatchEnv, EnvSpec, WindSeries  # noqa: E402

DATA = pathlib.Path(__file__).parent / "data"
DISCON = DATA / "decks" / "NREL-5MW" / "DISCON.IN"
REFERENCES = json.loads((DATA / "rosco_sim_references.json").read_text())
DT_S = REFERENCES["dt_s"]


def _setup() -> Any:
    """scripts/rosco_references.py, the comparison's one set-up (decks, winds, specs, the
    comparison deck, turbo's loop); its ROSCO-sim half is not used here."""
    path = pathlib.Path(__file__).parents[1] / "scripts" / "rosco_references.py"
    spec = importlib.util.spec_from_file_location("rosco_references", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # its dataclass looks its module up
    spec.loader.exec_module(module)
    return module


SETUP = _setup()
CASES = [(deck, case) for deck, entry in REFERENCES["decks"].items() for case in entry["cases"]]


def _spec(wind: WindSeries) -> EnvSpec:
    """The NREL 5-MW comparison's plant on ``wind``."""
    return SETUP.spec("NREL-5MW", wind)


@pytest.fixture(scope="module")
def short(tmp_path_factory: pytest.TempPathFactory) -> tuple[EnvSpec, pathlib.Path]:
    """A 20-s step from 9 to 13 m/s and its comparison deck."""
    t = np.arange(801) * DT_S
    spec = _spec(WindSeries(t, np.where(t < 10.0, 9.0, 13.0)))
    return spec, SETUP.comparison_deck(tmp_path_factory.mktemp("deck"), "NREL-5MW", spec)


def test_references_cover_every_deck_of_the_setup() -> None:
    assert list(REFERENCES["decks"]) == list(SETUP.DECKS)
    assert REFERENCES["dt_s"] == SETUP.DT_S and REFERENCES["every"] == SETUP.EVERY


@pytest.mark.parametrize(("deck", "name"), CASES, ids=[f"{d}-{c}" for d, c in CASES])
def test_closed_loop_matches_roscos_sim(deck: str, name: str, tmp_path: pathlib.Path) -> None:
    """Rotor speed, pitch, torque and power within 1 % RMS of their ranges of ROSCO's sim (of the
    mean magnitude for a constant series)."""
    ref = REFERENCES["decks"][deck]["cases"][name]
    assert ref["wind"] == SETUP.DECKS[deck].cases[name]
    spec = SETUP.spec(deck, SETUP.wind(ref["wind"]))
    assert spec.episode_steps == ref["steps"]
    mine = SETUP.turbo_loop(spec, SETUP.comparison_deck(tmp_path, deck, spec))
    assert np.allclose(mine["initial"], ref["initial"])
    every = REFERENCES["every"]
    for key in SETUP.SIGNALS:
        ours = mine[key][::every][1:]
        theirs = np.asarray(ref["sim"][key])[1:]
        assert ours.shape == theirs.shape
        rms = np.sqrt(np.mean((ours - theirs) ** 2)) / SETUP.scale_of(theirs)
        assert rms < 0.01, f"{deck} {name}: {key} differs by {rms:.2%} RMS of its range"


def test_instances_are_isolated_and_episodes_restart(short: tuple[EnvSpec, pathlib.Path]) -> None:
    """Two sub-envs on the same wind act alike, as one does alone (a shared libdiscon would
    step its filters twice per step); a second episode repeats the first (a fresh load)."""
    spec, discon = short
    with Rosco(spec, discon=discon) as one:
        alone, _ = play(spec, one.policy, [0], label="rosco")
        again, _ = play(spec, one.policy, [0], label="rosco")
    with Rosco(spec, num_envs=2, discon=discon) as two:
        pair, _ = play(spec, two.policy, [0, 1], label="rosco")
    for column in ("rotor_speed", "pitch", "torque"):
        a = alone[column].to_numpy()
        assert np.array_equal(a, again[column].to_numpy()), column
        for seed in (0, 1):
            assert np.array_equal(a, pair.filter(pair["eval_seed"] == seed)[column].to_numpy()), column
    assert np.ptp(alone["pitch"].to_numpy()) > 0.05  # ROSCO pitched after the step


def test_private_folders_files_and_quiet_output(
    short: tuple[EnvSpec, pathlib.Path], capfd: pytest.CaptureFixture[str]
) -> None:
    spec, discon = short
    rosco = Rosco(spec, num_envs=2, discon=discon)
    folders = rosco.workdirs
    assert len(set(folders)) == 2
    env = BatchEnv(spec, num_envs=2, seed=0)
    obs = env.reset(seed=0)
    rosco.reset(obs)
    for _ in range(5):
        obs, *_ = env.step(rosco.act(obs))
    for folder in folders:
        names = {p.name for p in folder.iterdir()}
        assert any(n.startswith("libdiscon") for n in names) and "rosco.RO.dbg" in names, names
    assert "Running ROSCO" in rosco.messages()
    with pytest.raises(NonFiniteError):  # no NaN reaches ROSCO
        rosco.act(np.full_like(obs, np.nan))
    with pytest.raises(ShapeError):
        rosco.act(obs[:1])
    rosco.close()
    assert rosco.closed and not any(f.exists() for f in folders)
    rosco.close()  # twice is fine
    with pytest.raises(ConfigError, match="closed"):
        rosco.act(obs)
    out, _ = capfd.readouterr()
    assert "ROSCO" not in out


def test_default_discon_is_the_spec_turbines() -> None:
    """Without ``discon=``, ROSCO runs on the DISCON.IN of the spec's turbine: the NREL-5MW deck's
    on the built-in 5-MW, the deck's own on a turbine read from one (the 5-MW's tuning would hold
    a 15-MW rotor near a 5-MW's torque); a turbine with no known DISCON.IN is refused."""
    import dataclasses

    from turbo.turbines import resolve_turbine, shipped_deck

    channels = ["pitch", "torque", "wind_raw"]
    five = EnvSpec(channels=channels, episode_steps=40)
    assert five.turbine is None
    with Rosco(five) as rosco:
        assert rosco.discon == shipped_deck("NREL-5MW").with_name("DISCON.IN").resolve()
    iea = resolve_turbine("IEA-15-240-RWT")
    spec = EnvSpec(turbine=iea, wind_mean_m_s=11.0, channels=channels, episode_steps=40)
    assert spec.turbine is iea and iea.discon_path is not None
    with Rosco(spec) as rosco:
        assert rosco.discon == iea.discon_path.resolve()
        assert rosco.discon.name == "IEA-15-240-RWT-Monopile_DISCON.IN"
        play(spec, rosco.policy, [0], label="rosco")
        own_torque_nm = rosco.demands[0, 1]
    with Rosco(spec, discon=shipped_deck("NREL-5MW").with_name("DISCON.IN")) as rosco:
        play(spec, rosco.policy, [0], label="rosco")
        five_mw_torque_nm = rosco.demands[0, 1]
    # Near rated, the deck's tuning asks for about its rated torque (19.8 MN m); the 5-MW's sees
    # a generator far below its own cut-in speed (a direct drive at 7 rpm) and asks for none.
    assert own_torque_nm > 1.5e7 and five_mw_torque_nm < 1e6
    unknown = dataclasses.replace(iea, name="no-deck", discon_path=None)
    with pytest.raises(ConfigError, match=r"^discon: .*'no-deck'.*discon=PATH"):
        Rosco(EnvSpec(turbine=unknown, channels=channels))
    with Rosco(EnvSpec(turbine=unknown, channels=channels), discon=iea.discon_path) as rosco:
        assert rosco.discon == iea.discon_path.resolve()


def test_errors_name_the_file(short: tuple[EnvSpec, pathlib.Path], tmp_path: pathlib.Path) -> None:
    spec, discon = short
    with pytest.raises(DeckError, match="DISCON.IN") as e:
        Rosco(spec, discon=tmp_path / "none" / "DISCON.IN")
    assert e.value.path.endswith("DISCON.IN")
    # A missing performance file would stop libdiscon's process: refused before loading.
    shutil.copyfile(DISCON, tmp_path / "DISCON.IN")
    with pytest.raises(DeckError, match="Cp_Ct_Cq.NREL5MW.txt") as e:
        Rosco(spec, discon=tmp_path / "DISCON.IN")
    assert e.value.key == "PerfFileName"
    # A value ROSCO refuses: its abort flag and message, at its first call.
    bad = discon.read_text().replace(
        "2                   ! VS_ControlMode", "9                   ! VS_ControlMode"
    )
    assert bad != discon.read_text()
    (discon.parent / "BAD.IN").write_text(bad)
    env = BatchEnv(spec, num_envs=1, seed=0)
    with Rosco(spec, discon=discon.parent / "BAD.IN") as rosco:
        with pytest.raises(DeckError, match="VS_ControlMode must be between 0 and 4") as e:
            rosco.policy(env.reset(seed=0), True)
    assert e.value.path.endswith("BAD.IN") and e.value.key == "ROSCO"
    # Flap control: libdiscon reads signals the plant has none of (the BAR 10's crashed it).
    flaps = discon.read_text().replace("0                   ! Flp_Mode", "2                   ! Flp_Mode")
    assert flaps != discon.read_text()
    (discon.parent / "FLAPS.IN").write_text(flaps)
    with pytest.raises(DeckError, match="Flp_Mode") as e:
        Rosco(spec, discon=discon.parent / "FLAPS.IN")
    assert e.value.key == "Flp_Mode"
    with pytest.raises(DeckError, match="libdiscon"):
        Rosco(spec, discon=discon, library=tmp_path / "libdiscon.so")
    (tmp_path / "libdiscon.so").write_bytes(b"not a library")
    with Rosco(spec, discon=discon, library=tmp_path / "libdiscon.so") as broken:
        with pytest.raises(DeckError, match="cannot be loaded") as e:
            broken.reset(env.reset(seed=0))
    assert e.value.key == "libdiscon"
    with pytest.raises(OutOfRangeError, match="num_envs"):
        Rosco(spec, num_envs=0, discon=discon)


def test_plant_overrides_run_every_shipped_deck(tmp_path: pathlib.Path) -> None:
    """The BAR 10 (flaps) and the NREL 2.8-127 (individual pitch) run with those modes switched
    off in a private copy of their DISCON.IN; as shipped they are refused, naming the key."""
    from turbo.controllers_rosco import plant_overrides, turbine_discon
    from turbo.turbines import SHIPPED, spec_with_turbine

    expected = {
        "NREL-5MW": {},
        "IEA-15-240-RWT": {},
        "BAR_10": {"Flp_Mode": 0},
        "NREL_2p8_127": {"IPC_ControlMode": 0},
    }
    assert set(expected) == set(SHIPPED)
    for name, overrides in expected.items():
        spec = spec_with_turbine(turbine=name, channels=["pitch", "torque"], episode_steps=400)
        discon = turbine_discon(spec.turbine)
        assert plant_overrides(discon) == overrides
        before = discon.read_text()
        for key in overrides:
            with pytest.raises(DeckError, match=rf"{key}: = .*discon_overrides=\{{'{key}': 0\}}") as e:
                Rosco(spec)
            assert e.value.key == key and pathlib.Path(e.value.path) == discon.resolve()
        with Rosco(spec, discon_overrides=overrides) as rosco:
            log, _ = play(spec, rosco.policy, [0], label="rosco")
            assert rosco.discon == discon.resolve()  # errors name the caller's file, not the copy
            if overrides:
                copy = (rosco._root / "DISCON.IN").read_text()
                for key in overrides:
                    assert re.search(rf"^0\s+! {key}\b", copy, flags=re.M)
                perf = re.search(r'^"([^"]*)"\s+! PerfFileName', copy, flags=re.M)
                assert (
                    perf is not None
                    and pathlib.Path(perf[1]).is_absolute()
                    and pathlib.Path(perf[1]).is_file()
                )
        assert discon.read_text() == before
        # Turbulent wind about its region 2.5 for 10 s: a working turbine, near but not over rated.
        assert 0.3 < log["power"].mean() / spec.rated_power_w < 1.15, name
        assert np.isfinite(log["rotor_speed"].to_numpy()).all()
    spec = spec_with_turbine(turbine="BAR_10", channels=["pitch", "torque"], episode_steps=40)
    for bad, match in (
        ({"No_Such_Key": 0}, "has no line for 'No_Such_Key'"),
        ({"Flp_Mode": True}, "Flp_Mode must be a finite number"),
        ({"Flp_Mode": float("nan")}, "Flp_Mode must be a finite number"),
        ({"Flp Mode": 0}, "keys are DISCON.IN names"),
    ):
        with pytest.raises(ConfigError, match=rf"^discon_overrides: .*{re.escape(match)}"):
            Rosco(spec, discon_overrides=bad)  # type: ignore[dict-item]
    with pytest.raises(ConfigError, match="discon_overrides must be a mapping"):
        Rosco(spec, discon_overrides=[("Flp_Mode", 0)])  # type: ignore[arg-type]


def _edited(discon: pathlib.Path, folder: pathlib.Path, key: str, value: str) -> pathlib.Path:
    """A copy of ``discon`` in its own folder with ``key``'s value replaced by ``value``."""
    text = discon.read_text()
    pattern = re.compile(rf"^\S+(\s+!\s*{key}\b)", flags=re.M)
    new, n = pattern.subn(lambda m: f"{value}{m.group(1)}", text, count=1)
    assert n == 1, key
    out = discon.parent / f"{key}_{value.strip(chr(34)).replace('/', '_')}.IN"
    out.write_text(new)
    return out


@pytest.mark.parametrize(
    ("key", "value", "says"),
    [
        ("VS_RtPwr", "nan", "ROSCO needs finite numbers"),
        ("PC_RefSpd", "inf", "ROSCO needs finite numbers"),
        ("WE_BladeRadius", "0", "the wind-speed estimator needs it > 0"),
        ("Ext_Mode", "1", "set Ext_Mode to 0"),
        ("OL_Mode", "1", "OL_Filename"),
    ],
)
def test_inputs_that_crashed_or_misled_rosco_are_refused_naming_the_key(
    short: tuple[EnvSpec, pathlib.Path], key: str, value: str, says: str
) -> None:
    """Issue 27's fuzz pass: NaN accepted in 17 of 19 keys, a zero blade radius halving the
    power, Ext_Mode = 1 segfaulting, OL_Mode = 1 on an empty file never returning."""
    spec, discon = short
    with pytest.raises(DeckError, match=says) as e:
        Rosco(spec, discon=_edited(discon, discon.parent, key, value))
    assert e.value.key in (key, "OL_Filename")


def test_an_empty_cp_table_and_files_removed_later_cannot_stop_the_process(
    short: tuple[EnvSpec, pathlib.Path], tmp_path: pathlib.Path
) -> None:
    spec, discon = short
    folder = tmp_path / "deck"
    folder.mkdir()
    text = discon.read_text()
    perf = re.search(r'^"([^"]+)"\s+!\s*PerfFileName', text, flags=re.M)
    assert perf is not None
    (folder / "empty.txt").write_text("# Cp table\n")
    (folder / "DISCON.IN").write_text(
        text.replace(perf.group(0), perf.group(0).replace(perf.group(1), "empty.txt"))
    )
    with pytest.raises(DeckError, match="ROSCO cannot read") as e:
        Rosco(spec, discon=folder / "DISCON.IN")
    assert e.value.key == "PerfFileName"
    # ROSCO reads its files at every episode start: it reads private copies of them.
    shutil.copyfile(
        pathlib.Path(perf.group(1))
        if pathlib.Path(perf.group(1)).is_absolute()
        else discon.parent / perf.group(1),
        folder / "cp.txt",
    )
    (folder / "DISCON.IN").write_text(
        text.replace(perf.group(0), perf.group(0).replace(perf.group(1), "cp.txt"))
    )
    env = BatchEnv(spec, num_envs=1, seed=0)
    with Rosco(spec, discon=folder / "DISCON.IN") as rosco:
        rosco.policy(env.reset(seed=0), True)
        (folder / "DISCON.IN").unlink()
        (folder / "cp.txt").unlink()
        obs = env.reset(seed=1)
        assert np.isfinite(rosco.policy(obs, True)).all()


def test_a_refused_observation_leaves_rosco_as_it_was(short: tuple[EnvSpec, pathlib.Path]) -> None:
    from turbo.errors import OutOfRangeError as Range

    spec, discon = short
    env = BatchEnv(spec, num_envs=1, seed=0)
    obs = env.reset(seed=0)
    with Rosco(spec, discon=discon) as a, Rosco(spec, discon=discon) as b:
        a.reset(obs)
        b.reset(obs)
        bad = obs.copy()
        bad[0, 2] = 5.0  # a pitch of 5 rad, beyond the turbine's range
        with pytest.raises(Range):
            a.act(bad)
        np.testing.assert_array_equal(a.act(obs), b.act(obs))


def test_a_forked_childs_close_leaves_the_parents_folders() -> None:
    import os

    spec = _spec(WindSeries(np.arange(41) * DT_S, np.full(41, 9.0)))
    with Rosco(spec) as rosco:
        folders = rosco.workdirs
        pid = os.fork()
        if pid == 0:
            rosco.close()
            os._exit(0)
        os.waitpid(pid, 0)
        assert all(f.is_dir() for f in folders)
