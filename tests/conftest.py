"""Shared fixtures: the reference data in ``shared/`` (see :func:`find_shared`).

Tests that use it are marked ``reference``. They skip with the reason when the data is absent, except under CI
(``CI=true``) with ``NPST3_SHARED`` set, where an absent folder fails them: a CI that provides the data always
compares against the original.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, settings

#: Hypothesis profiles (``HYPOTHESIS_PROFILE``). ``fast``, the default and CI's: the same examples on every run
#: (derandomised, no example database), so no test passes or fails by the sampler's luck. ``long``: many random
#: examples, to look for new failures by hand (``HYPOTHESIS_PROFILE=long pytest tests/test_fuzz.py``); a failure it
#: finds becomes an ``@example`` of its test.
_FUZZ = {"deadline": None, "suppress_health_check": [HealthCheck.function_scoped_fixture]}
settings.register_profile("fast", max_examples=40, derandomize=True, database=None, **_FUZZ)
settings.register_profile("long", max_examples=2000, **_FUZZ)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "fast"))

PROJECT = Path(__file__).resolve().parents[1]
STYLE_FILES = {"happy": "0_happy", "calm": "1_calm", "sad": "2_sad", "angry": "3_angry"}
#: The fixtures that read ``shared/``: a test that uses one of them is marked ``reference``.
REFERENCE_FIXTURES = frozenset({"reference", "human_motion", "authors_encoder", "test_line"})


def _origin_folder(project: Path) -> Path | None:
    """The repository this checkout was cloned from, when ``remote.origin.url`` is a local path (``git clone
    /work/main X``)."""
    try:
        url = subprocess.run(
            ["git", "-C", str(project), "config", "--get", "remote.origin.url"],
            capture_output=True,
            text=True,
            timeout=10,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return None
    url = url.removeprefix("file://")
    if not url or "://" in url or (":" in url and not url.startswith("/")):  # a remote (https, ssh, host:path)
        return None
    folder = Path(url) if Path(url).is_absolute() else project / url
    return folder.resolve() if folder.is_dir() else None


def shared_candidates(project: Path = PROJECT) -> list[Path]:
    """Where the reference data is looked for, in order: ``$NPST3_SHARED``; a ``shared/`` folder in the project or
    beside it or beside any folder above it; the same beside the repository a local clone was made from."""
    if os.environ.get("NPST3_SHARED"):
        return [Path(os.environ["NPST3_SHARED"])]
    roots = [project]
    origin = _origin_folder(project)
    if origin is not None and origin != project:
        roots.append(origin)
    candidates: list[Path] = []
    for root in roots:
        for folder in [root, *root.parents]:  # root/shared is the project's own; the others are beside a folder
            candidate = folder / "shared"
            if candidate not in candidates:
                candidates.append(candidate)
    return candidates


def find_shared(project: Path = PROJECT) -> Path | None:
    """The first of :func:`shared_candidates` that holds the reference data (``reference/npst3``), or None."""
    return next((path for path in shared_candidates(project) if (path / "reference" / "npst3").is_dir()), None)


SHARED = find_shared() or shared_candidates()[0]
REFERENCE = SHARED / "reference" / "npst3"
HUMAN_MOTION = SHARED / "data" / "human_motion"


def _need(path: Path) -> Path:
    if path.exists():
        return path
    looked = ", ".join(str(candidate) for candidate in shared_candidates())
    message = (
        f"needs {path}: the reference data (shared/) was not found; looked in {looked}. "
        "Point NPST3_SHARED at the folder that holds reference/ and data/"
    )
    if os.environ.get("CI", "").lower() == "true" and os.environ.get("NPST3_SHARED"):
        # A CI that says where the data is expects it: a missing folder is a failure there, never a quiet skip.
        # Without NPST3_SHARED the data is looked for beside the checkout and its origin, and skips with the
        # reason (the project's rule), so a CI machine without the data still runs everything else.
        pytest.fail(f"CI=true and NPST3_SHARED set: {message}", pytrace=False)
    pytest.skip(message)


def pytest_collection_modifyitems(items: list[pytest.Item]) -> None:
    """Mark every test that reads ``shared/`` (through a fixture of :data:`REFERENCE_FIXTURES`) ``reference``."""
    for item in items:
        if REFERENCE_FIXTURES & set(getattr(item, "fixturenames", ())):
            item.add_marker(pytest.mark.reference)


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
