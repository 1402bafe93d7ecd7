"""The fuzz pass in the suite: each target of scripts/fuzz/fuzz_pass.py (every public entry point,
every loader's malformed files, broken configs, the CLI) at 200 examples, in its own interpreter,
so that an abort or a hang fails the test with the input that caused it. The pass at issue 13's
size is the script's default (docs/hardening.md); the kill-and-resume trials are
tests/test_resume.py's."""

from __future__ import annotations

import importlib.util
import json
import pathlib
import subprocess
import sys

import pytest

SCRIPT = pathlib.Path(__file__).parents[1] / "scripts" / "fuzz" / "fuzz_pass.py"
_spec = importlib.util.spec_from_file_location("fuzz_pass", SCRIPT)
assert _spec is not None and _spec.loader is not None
fuzz_pass = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(fuzz_pass)
TARGETS = [t for t in fuzz_pass.SIZES if t != "kill_resume"]
EXAMPLES = 200


def test_a_child_dies_with_its_parent(tmp_path: pathlib.Path) -> None:
    """A SIGTERM to the pass (here a stand-in parent) takes its children with it."""
    import os
    import signal
    import time

    pid_file = tmp_path / "child.pid"
    parent = subprocess.Popen(
        [
            sys.executable,
            "-c",
            "import subprocess, sys, importlib.util, pathlib\n"
            f"spec = importlib.util.spec_from_file_location('f', {str(SCRIPT)!r})\n"
            "f = importlib.util.module_from_spec(spec); spec.loader.exec_module(f)\n"
            "c = subprocess.Popen([sys.executable, '-c', 'import time; time.sleep(600)'], preexec_fn=f.die_with_parent)\n"
            f"pathlib.Path({str(pid_file)!r}).write_text(str(c.pid))\n"
            "c.wait()\n",
        ]
    )
    for _ in range(600):
        if pid_file.exists() and pid_file.read_text():
            break
        time.sleep(0.05)
    child = int(pid_file.read_text())
    parent.send_signal(signal.SIGTERM)
    parent.wait(timeout=30)
    for _ in range(200):
        try:
            os.kill(child, 0)
        except ProcessLookupError:
            return
        time.sleep(0.05)
    os.kill(child, signal.SIGKILL)
    raise AssertionError(f"child {child} outlived its parent")


def test_the_pass_covers_every_loader_and_category() -> None:
    categories = {fuzz_pass.CATEGORY[t] for t in fuzz_pass.SIZES}
    assert categories == {
        "property cases",
        "malformed files",
        "broken configs",
        "CLI cases",
        "kill-and-resume trials",
    }
    loaders = [t for t in fuzz_pass.SIZES if fuzz_pass.CATEGORY[t] == "malformed files"]
    assert len(loaders) == 11
    sizes = {c: sum(n for t, n in fuzz_pass.SIZES.items() if fuzz_pass.CATEGORY[t] == c) for c in categories}
    # issue 13's pass: 34,000 property cases, 1,400 files, 110 configs, 97 CLI cases, 30 trials
    assert sizes == {
        "property cases": 34_000,
        "malformed files": 1_400,
        "broken configs": 110,
        "CLI cases": 97,
        "kill-and-resume trials": 30,
    }


@pytest.mark.slow
@pytest.mark.parametrize("target", TARGETS)
def test_fuzz_target_finds_nothing(tmp_path: pathlib.Path, target: str) -> None:
    report = tmp_path / "report.json"
    args = ["--examples", str(EXAMPLES), "--timeout", "600", "--json", str(report), target]
    p = subprocess.run(
        [sys.executable, str(SCRIPT), *args],
        capture_output=True,
        text=True,
        timeout=900,
        check=False,
        preexec_fn=fuzz_pass.die_with_parent,
    )
    assert report.exists(), p.stdout[-2000:] + p.stderr[-2000:]
    r = json.loads(report.read_text())
    assert r["findings"] == [], p.stdout[-3000:]
    assert p.returncode == 0, p.stdout[-2000:] + p.stderr[-2000:]
    assert r["targets"][target]["cases"] >= EXAMPLES
