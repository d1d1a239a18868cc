"""The bundled files reach users: build a wheel, install it (not editable) in a fresh venv, load them."""

import sys
import sysconfig
import venv
from pathlib import Path

import pytest
from processes import run

from conftest import PROJECT

CHECK = """
import numpy as np, npst3_gym, npst3_gym.encoder as e, npst3_gym.motions.styles as s
assert "site-packages" in npst3_gym.__file__ and "{project}" not in npst3_gym.__file__, npst3_gym.__file__
encoder = e.load_encoder()
numpy_encoder = e.load_numpy_encoder()  # the envs' torch-free copy, data/encoder.safetensors
assert "site-packages" in numpy_encoder.source and numpy_encoder.source.endswith(".safetensors"), numpy_encoder.source
window = np.linspace(-100, 100, 150).reshape(50, 3)
assert np.array_equal(numpy_encoder.numpy_features(window), encoder.numpy_features(window))
assert s.list_styles("synthetic") == ["angry", "calm", "happy", "sad"], s.list_styles()
assert s.list_styles("paper") == ["paper-angry", "paper-calm", "paper-happy", "paper-sad"], s.list_styles()
for name in s.list_styles():
    assert encoder.features(s.load_style(name)).shape == (25, 256)
    policy = npst3_gym.load_policy(name, robot="panda")  # bundled actor files (the point body's serve robots)
    obs = {{"content": np.zeros((50, 3), np.float32), "generated": np.zeros((50, 3), np.float32)}}
    if policy.time_feature:
        obs["step"] = np.zeros(1, np.float32)
    assert policy.predict(obs, deterministic=True)[0].shape == (3,)
print("ok", npst3_gym.__file__)
"""


@pytest.mark.slow
def test_wheel_ships_encoder_styles_and_policies(tmp_path):
    wheels = tmp_path / "wheels"
    run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-q",
            "-w",
            str(wheels),
            str(PROJECT),
        ],
        check=True,
    )
    wheel = next(wheels.glob("npst3_gym-*.whl"))
    target = tmp_path / "venv"
    venv.create(target, with_pip=False)
    site = Path(sysconfig.get_path("purelib", vars={"base": str(target), "platbase": str(target)}, scheme="venv"))
    # The fresh venv borrows this environment's dependencies (torch, numpy, ...) but not its editable npst3-gym.
    (site / "borrowed.pth").write_text(sysconfig.get_path("purelib") + "\n")
    python = target / "bin" / "python"
    run([sys.executable, "-m", "pip", "--python", str(python), "install", "--no-deps", "-q", str(wheel)], check=True)
    result = run([str(python), "-c", CHECK.format(project=PROJECT)], cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("ok")
