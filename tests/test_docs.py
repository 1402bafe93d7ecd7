"""Every documented example runs: module doctests and the README's Python blocks."""

from __future__ import annotations

import doctest
import importlib
import os
import pathlib
import re

import pytest

import turbo

ROOT = pathlib.Path(__file__).parents[1]
MODULES = ["turbo", "turbo.bem", "turbo.errors", "turbo.cli", "turbo.plant", "turbo.envs", "turbo.agents.bo", "turbo.controllers", "turbo.plots", "turbo.analysis.rainflow", "turbo.analysis.stats", "turbo.analysis.tables", "turbo.experiments.config", "turbo.experiments.evaluate", "turbo.experiments.sweep"]


@pytest.mark.parametrize("name", MODULES)
def test_module_doctests(name: str) -> None:
    result = doctest.testmod(importlib.import_module(name), optionflags=doctest.ELLIPSIS)
    assert result.failed == 0


def test_native_docstrings_exist() -> None:
    for cls in (turbo.bem.Rotor, turbo.bem.CpSurface, turbo.bem.Airfoil, turbo.bem.OperatingPoint):
        assert cls.__doc__ and len(cls.__doc__) > 20
        assert cls.__module__ == "turbo.bem"


def readme_blocks() -> list[str]:
    text = (ROOT / "README.md").read_text()
    return re.findall(r"```python\n(.*?)```", text, flags=re.S)


def test_readme_has_examples() -> None:
    assert len(readme_blocks()) >= 2


@pytest.mark.parametrize("index", range(len(readme_blocks())))
def test_readme_python_blocks(index: int, tmp_path: pathlib.Path) -> None:
    cwd = os.getcwd()
    os.chdir(tmp_path)
    try:
        exec(compile(readme_blocks()[index], f"README.md[{index}]", "exec"), {})
    finally:
        os.chdir(cwd)
