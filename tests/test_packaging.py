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


def test_version_is_written_once():
    """pyproject.toml reads the version from npst3_gym/_version.py instead of repeating it."""
    project = tomllib.loads((PROJECT / "pyproject.toml").read_text())
    assert "version" not in project["project"] and "version" in project["project"]["dynamic"]
    assert project["tool"]["setuptools"]["dynamic"]["version"] == {"attr": "npst3_gym._version.__version__"}
    assert npst3_gym.__version__ == npst3_gym._version.__version__


def test_license_file_is_the_gpl3():
    text = (PROJECT / "LICENSE").read_text()
    assert "GNU GENERAL PUBLIC LICENSE" in text and "Version 3, 29 June 2007" in text
