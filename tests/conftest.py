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


@pytest.fixture(scope="session")
def untrained_policy(tmp_path_factory) -> Path:
    """An untrained CPU-preset TD3 actor (residual + time feature), saved as an actor file.

    Its actions are arbitrary but deterministic: enough to test that every path runs the same policy.
    """
    import gymnasium as gym
    from stable_baselines3 import TD3

    from npst3_gym.sb3.policies import NPST3Policy
    from npst3_gym.sb3.style_policy import save_policy

    env = gym.make("NPST3-Point-v0", action_mode="residual", time_feature=True)
    model = TD3(NPST3Policy, env, seed=0, device="cpu", learning_starts=0)
    path = save_policy(model, tmp_path_factory.mktemp("policy") / "happy_point", action_mode="residual", style="happy")
    env.close()
    return path


@pytest.fixture
def one_torch_thread():
    """Single-sample policy inference with one torch thread, as the online command runs it: with more
    threads than free cores (a busy machine) each tiny forward pass can take 100x longer."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)
