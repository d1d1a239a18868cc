"""The package list in pyproject.toml names every subpackage (a missing one would be left out of the wheel)."""

import pkgutil
from pathlib import Path

import tomllib

import npst3_gym

PROJECT = Path(__file__).resolve().parents[1]


def test_pyproject_lists_every_subpackage():
    listed = set(tomllib.loads((PROJECT / "pyproject.toml").read_text())["tool"]["setuptools"]["packages"])
    found = {"npst3_gym"} | {m.name for m in pkgutil.walk_packages(npst3_gym.__path__, "npst3_gym.") if m.ispkg}
    found.discard("npst3_gym.style_demos")  # data only, mapped from the top-level style_demos/
    assert found == listed - {"npst3_gym.style_demos"}
