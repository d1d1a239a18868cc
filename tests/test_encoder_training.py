import json

import numpy as np
import pytest

from npst3_gym.core.files import sha256
from npst3_gym.encoder import load_encoder
from npst3_gym.encoder.training import TrainingConfig, expand_inputs, main, train_encoder


def _write_recordings(folder, count=3, seconds=8.0, rate=100.0):
    rng = np.random.default_rng(0)
    paths = []
    for i in range(count):
        t = np.arange(0, seconds, 1 / rate)
        frequency = rng.uniform(0.2, 1.0, 3)
        xyz = 200 * np.sin(2 * np.pi * frequency[None, :] * t[:, None] + i) + 1000
        path = folder / f"take_{i}.csv"
        lines = ["t,x,y,z"] + [f"{ti:.4f},{x:.3f},{y:.3f},{z:.3f}" for ti, (x, y, z) in zip(t, xyz, strict=True)]
        path.write_text("\n".join(lines) + "\n")
        paths.append(path)
    return paths


@pytest.fixture
def recordings(tmp_path):
    folder = tmp_path / "data"
    folder.mkdir()
    return _write_recordings(folder)


def test_training_writes_weights_card_and_checkpoint(tmp_path, recordings):
    config = TrainingConfig(epochs=2, stride=10, validation_files=["take_2.csv"], checkpoint_every=1, batch_size=64)
    card = train_encoder([str(tmp_path / "data" / "*.csv")], tmp_path / "out", config, progress=False)
    out = tmp_path / "out"
    assert (out / "encoder.pt").is_file() and (out / "checkpoint.pt").is_file() and any((out / "tb").iterdir())
    saved = json.loads((out / "model_card.json").read_text())
    assert saved["weights_sha256"] == sha256(out / "encoder.pt") == card["weights_sha256"]
    splits = {entry["path"].split("/")[-1]: entry["split"] for entry in saved["files"]}
    assert splits == {"take_0.csv": "train", "take_1.csv": "train", "take_2.csv": "validation"}
    assert all(len(entry["sha256"]) == 64 for entry in saved["files"])
    # 8 s at 100 Hz: 10 decimation phases, each 80 samples at 10 Hz -> windows at 0, 10, 20, 30 (stride 10)
    assert saved["windows"] == {"train": 2 * 10 * 4, "validation": 10 * 4}
    assert saved["epochs_trained"] == 2 and len(saved["history"]) == 2
    assert np.isfinite(saved["validation_mse_mm2"]) and "torch" in saved["libraries"]
    assert load_encoder(out / "encoder.pt").features(np.zeros((50, 3))).shape == (25, 256)


def test_training_resumes_from_its_checkpoint(tmp_path, recordings):
    data = [str(p) for p in recordings]
    short = TrainingConfig(epochs=2, checkpoint_every=1, batch_size=64, rotate=False, mirror=False)
    train_encoder(data, tmp_path / "a", short, progress=False)
    longer = TrainingConfig(epochs=3, checkpoint_every=1, batch_size=64, rotate=False, mirror=False)
    resumed = train_encoder(data, tmp_path / "a", longer, progress=False)
    straight = train_encoder(data, tmp_path / "b", longer, progress=False)
    assert [h["epoch"] for h in resumed["history"]] == [1, 2, 3]
    assert resumed["weights_sha256"] == straight["weights_sha256"]  # a resumed run is the same run


def test_split_is_by_file_never_by_window(tmp_path, recordings):
    card = train_encoder(
        [str(p) for p in recordings],
        tmp_path / "out",
        TrainingConfig(epochs=1, validation_fraction=0.34, batch_size=64),
        progress=False,
    )
    validation = [f for f in card["files"] if f["split"] == "validation"]
    assert len(validation) == 1
    assert card["windows"]["validation"] == validation[0]["windows"]


def test_bad_inputs(tmp_path, capsys):
    with pytest.raises(FileNotFoundError, match="no motion file matches"):
        expand_inputs([str(tmp_path / "*.c3d")])
    with pytest.raises(ValueError, match="epochs"):
        TrainingConfig(epochs=0)
    assert main([str(tmp_path / "missing.c3d"), "--out", str(tmp_path / "o")]) == 2
    assert "not found" in capsys.readouterr().err


def test_feature_scale_matches_a_reference_encoder(tmp_path, recordings):
    import torch

    from npst3_gym.encoder import Encoder, MotionAutoencoder
    from npst3_gym.encoder.training import feature_rms, load_windows

    torch.manual_seed(5)
    reference = Encoder(MotionAutoencoder()).save(tmp_path / "ref.pt")
    config = TrainingConfig(
        epochs=1, batch_size=64, validation_files=["take_2.csv"], feature_scale_reference=str(reference)
    )
    card = train_encoder([str(p) for p in recordings], tmp_path / "out", config, progress=False)
    windows = np.concatenate([i.windows for i in load_windows(recordings, config)])
    train = windows[: card["windows"]["train"]]  # take_0 and take_1 come first
    ours = load_encoder(tmp_path / "out" / "encoder.pt").module
    assert feature_rms(ours, train) == pytest.approx(card["feature_scale"]["feature_rms_target"], rel=1e-4)
    assert card["feature_scale"]["reference_sha256"] == sha256(reference)
