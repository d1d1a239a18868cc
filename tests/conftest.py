"""Shared fixtures: the reference data in ../shared (tests that need it skip when it is absent)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

PROJECT = Path(__file__).resolve().parents[1]
SHARED = Path(os.environ.get("NPST3_SHARED", PROJECT.parent / "shared"))
REFERENCE = SHARED / "reference" / "npst3"
HUMAN_MOTION = SHARED / "data" / "human_motion"
STYLE_FILES = {"happy": "0_happy", "calm": "1_calm", "sad": "2_sad", "angry": "3_angry"}


def _need(path: Path) -> Path:
    if not path.exists():
        pytest.skip(f"needs {path} (the project's ../shared reference data, absent here)")
    return path


@pytest.fixture(scope="session")
def reference() -> Path:
    """The original implementation's files and numbers."""
    return _need(REFERENCE)


@pytest.fixture(scope="session")
def human_motion() -> Path:
    """Real motion-capture files."""
    return _need(HUMAN_MOTION)


@pytest.fixture(scope="session")
def authors_encoder(reference: Path):
    from npst3_gym.encoder import load_encoder

    return load_encoder(reference / "weights" / "autoencoder.h5")


@pytest.fixture(scope="session")
def test_line(reference: Path) -> np.ndarray:
    return np.load(reference / "expected" / "test_line_mm.npy")


def reference_style(reference: Path, name: str) -> np.ndarray:
    return np.load(reference / "expected" / f"style_{STYLE_FILES[name]}_mm.npy")
