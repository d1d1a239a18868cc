"""The environments run without torch: the bundled encoder in safetensors format, NumpyEncoder, load_numpy_encoder."""

import json
import sys

import gymnasium as gym
import numpy as np
import pytest
import torch
from processes import run

import npst3_gym  # noqa: F401 - registers the env ids
from npst3_gym.core.files import sha256
from npst3_gym.core.motion import pad
from npst3_gym.encoder.loading import load_numpy_encoder
from npst3_gym.encoder.model import (
    Encoder,
    MotionAutoencoder,
    bundled_weights_path,
    export_safetensors,
    load_encoder,
    save_weights,
)
from npst3_gym.encoder.numpy_encoder import (
    WEIGHTS_FORMAT,
    NumpyEncoder,
    bundled_safetensors_path,
    read_safetensors,
    save_safetensors,
)

#: A fresh interpreter: the encoder modules, then one seeded episode of the default point env; prints the rewards.
EPISODE = """
import json, sys
import numpy as np
import npst3_gym, npst3_gym.encoder, npst3_gym.encoder.numpy_encoder, npst3_gym.encoder.loading
assert "torch" not in sys.modules, "importing the encoder modules imported torch"
import gymnasium as gym
env = gym.make("NPST3-Point-v0")
env.reset(seed=3)
rewards = []
for action in np.random.default_rng(3).uniform(-1, 1, (49, 3)):
    _, reward, terminated, truncated, _ = env.step(action)
    rewards.append(reward)
assert terminated and len(rewards) == 49
heavy = sorted({"torch", "h5py", "pandas"} & set(sys.modules))
print(json.dumps({"rewards": rewards, "heavy": heavy, "source": env.unwrapped.encoder.source}))
"""


def _episode_rewards(env: gym.Env, seed: int = 3) -> list[float]:
    env.reset(seed=seed)
    rewards = []
    for action in np.random.default_rng(seed).uniform(-1, 1, (49, 3)):
        rewards.append(float(env.step(action)[1]))
    env.close()
    return rewards


@pytest.mark.slow
def test_default_env_runs_an_episode_without_torch_and_matches_the_torch_encoder():
    result = run([sys.executable, "-c", EPISODE])
    assert result.returncode == 0, result.stderr
    out = json.loads(result.stdout)
    assert out["heavy"] == [], f"the default env imported {out['heavy']}"
    assert out["source"].endswith("encoder.safetensors")
    torch_rewards = _episode_rewards(gym.make("NPST3-Point-v0", encoder=load_encoder(None)))
    np.testing.assert_allclose(out["rewards"], torch_rewards, rtol=1e-12, atol=1e-12)


def test_the_two_bundled_files_hold_the_same_weights():
    tensors, metadata = read_safetensors(bundled_safetensors_path())
    payload = torch.load(bundled_weights_path(), map_location="cpu", weights_only=True)
    assert sorted(tensors) == sorted(payload["state_dict"])
    for name, tensor in payload["state_dict"].items():
        np.testing.assert_array_equal(tensors[name], tensor.numpy(), err_msg=name)
    card = json.loads((bundled_weights_path().parent / "encoder_model_card.json").read_text())
    assert metadata["format"] == payload["format"] == WEIGHTS_FORMAT
    assert metadata["metadata"] == payload["metadata"]
    assert metadata["exported_from"] == "encoder.pt"
    assert metadata["exported_from_sha256"] == card["weights_sha256"] == sha256(bundled_weights_path())
    motions = np.random.default_rng(7).normal(size=(4, 50, 3)) * 100
    torch_encoder = load_encoder(None)
    for motion in [*motions, pad(motions[0][:20])]:
        np.testing.assert_allclose(
            load_numpy_encoder().numpy_features(motion), torch_encoder.numpy_features(motion), rtol=1e-12, atol=1e-12
        )


def test_the_bundled_safetensors_file_is_what_the_export_writes(tmp_path):
    written = export_safetensors(bundled_weights_path(), tmp_path / "again.safetensors")
    assert written.read_bytes() == bundled_safetensors_path().read_bytes(), (
        "npst3_gym/data/encoder.safetensors is stale: run python -m tools.export_encoder_safetensors"
    )


def test_a_users_pt_file_still_works(tmp_path):
    torch.manual_seed(0)
    path = save_weights(MotionAutoencoder(), tmp_path / "mine.pt")
    env = gym.make("NPST3-Point-v0", encoder=str(path))
    assert env.unwrapped.encoder.source == str(path)
    from_file = _episode_rewards(env)
    from_object = _episode_rewards(gym.make("NPST3-Point-v0", encoder=load_encoder(path)))
    assert from_file == from_object
    assert from_file != _episode_rewards(gym.make("NPST3-Point-v0"))  # the user's weights, not the bundled ones


def test_safetensors_of_ours_load_without_and_with_torch(tmp_path):
    torch.manual_seed(1)
    encoder = Encoder(MotionAutoencoder(), source="random")
    path = export_safetensors(encoder.save(tmp_path / "mine.pt"))
    assert path == tmp_path / "mine.safetensors"
    window = np.random.default_rng(8).normal(size=(50, 3)) * 100
    np.testing.assert_array_equal(load_numpy_encoder(path).numpy_features(window), encoder.numpy_features(window))
    again = load_encoder(path)  # the torch Encoder, decoder included
    assert again.has_decoder
    np.testing.assert_array_equal(again.reconstruct(window), encoder.reconstruct(window))
    encoder_only = save_safetensors(
        {k: v for k, v in read_safetensors(path)[0].items() if "encode" in k}, tmp_path / "e.safetensors"
    )
    assert not load_encoder(encoder_only).has_decoder


@pytest.mark.parametrize(
    ("content", "message"),
    [
        (b"not a safetensors file at all", "not a readable npst3-gym encoder safetensors file"),
        ("truncated", "not a readable npst3-gym encoder safetensors file"),
        ("foreign", "not an npst3-gym encoder"),
    ],
)
def test_corrupt_or_foreign_safetensors_are_a_one_line_error_naming_the_file(tmp_path, content, message):
    from safetensors.numpy import save_file

    path = tmp_path / "weights.safetensors"
    if content == "truncated":
        path.write_bytes(bundled_safetensors_path().read_bytes()[:300])
    elif content == "foreign":
        save_file({"weight": np.zeros((2, 3), np.float32)}, str(path), metadata={"format": "someone-else/2"})
    else:
        path.write_bytes(content)
    for load in (load_numpy_encoder, load_encoder, lambda p: gym.make("NPST3-Point-v0", encoder=str(p))):
        with pytest.raises(ValueError, match=message) as error:
            load(path)
        assert str(path) in str(error.value) and "\n" not in str(error.value)


def test_bad_tensors_in_a_safetensors_file(tmp_path):
    from safetensors.numpy import save_file

    path = tmp_path / "small.safetensors"
    marker = {"format": WEIGHTS_FORMAT}
    save_file(
        {"encode_conv.weight": np.zeros((128, 3, 5), np.float32), "encode_conv.bias": np.zeros(128, np.float32)},
        str(path),
        metadata=marker,
    )
    with pytest.raises(ValueError, match=r"has shape \(128"):
        load_numpy_encoder(path)
    save_file({"encode_conv.weight": np.zeros((256, 3, 5), np.float32)}, str(path), metadata=marker)
    with pytest.raises(ValueError, match=r"missing \['encode_conv.bias'\]"):
        load_numpy_encoder(path)
    nan = np.full((256,), np.nan, np.float32)
    with pytest.raises(ValueError, match="NaN"):
        save_safetensors({"encode_conv.weight": np.zeros((256, 3, 5)), "encode_conv.bias": nan}, path)
    with pytest.raises(FileNotFoundError, match="not found"):
        load_numpy_encoder(tmp_path / "nope.safetensors")


def test_numpy_encoder_checks_and_sources():
    bundled = load_numpy_encoder()
    assert load_numpy_encoder(bundled) is bundled
    with pytest.raises(ValueError, match=r"motion_mm must have shape \(50, 3\)"):
        bundled.numpy_features(np.zeros((10, 3)))
    assert bundled.numpy_features(np.zeros((2, 50, 3))).shape == (2, 25, 256) and bundled.channels == 256
    with pytest.raises(ValueError, match="read-only"):
        bundled.kernel[0, 0] = 1.0
    torch_encoder = load_encoder()
    assert torch_encoder.numpy_encoder() is torch_encoder.numpy_encoder()  # made once
    assert load_numpy_encoder(torch_encoder).source == torch_encoder.source
    with pytest.raises(TypeError, match="NumpyEncoder"):
        load_numpy_encoder(3)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="weight"):
        NumpyEncoder(np.zeros((256, 3, 4)), np.zeros(256))


def test_bundled_styles_read_without_pandas_equal_read_motion():
    from npst3_gym.motions.readers import read_motion
    from npst3_gym.motions.styles import _bundled_folder, _read_bundled_csv, list_styles

    for name in list_styles():
        path = _bundled_folder() / f"{name}.csv"
        fast, slow = _read_bundled_csv(path), read_motion(path)
        np.testing.assert_array_equal(fast.positions_mm, slow.positions_mm, err_msg=name)
        assert slow.timestamps_s is not None and fast.timestamps_s is not None
        np.testing.assert_array_equal(fast.timestamps_s, slow.timestamps_s, err_msg=name)
        np.testing.assert_array_equal(fast.resampled(), slow.resampled(), err_msg=name)
