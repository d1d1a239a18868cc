import numpy as np
import pytest
import torch

from npst3_gym.core.motion import pad
from npst3_gym.encoder import Encoder, MotionAutoencoder, load_encoder, save_weights


def test_architecture_is_the_originals():
    module = MotionAutoencoder()
    assert module.encode_conv.weight.shape == (256, 3, 5)
    assert module.decode_conv.weight.shape == (3, 256, 5)
    assert module.dropout.p == 0.2
    batch = torch.zeros(4, 50, 3)
    assert module.features(batch).shape == (4, 25, 256)
    assert module(batch).shape == (4, 50, 3)


def test_features_match_the_original_code(reference, authors_encoder, test_line):
    expected = reference / "expected"
    np.testing.assert_allclose(authors_encoder.features(test_line), np.load(expected / "feat_line.npy"), atol=1e-4)
    np.testing.assert_allclose(
        authors_encoder.features(pad(test_line[:26])), np.load(expected / "feat_line_prefix26_zeropad.npy"), atol=1e-4
    )
    happy = np.load(expected / "style_0_happy_mm.npy")
    np.testing.assert_allclose(authors_encoder.features(happy), np.load(expected / "feat_style_0_happy.npy"), atol=1e-4)


def test_split_keras_encoder_file_gives_the_same_features(reference, authors_encoder, test_line):
    half = load_encoder(reference / "weights" / "encoder.h5")
    np.testing.assert_array_equal(half.features(test_line), authors_encoder.features(test_line))
    with pytest.raises(ValueError, match="only the encoder half"):
        half.reconstruct(test_line)


def test_authors_autoencoder_reconstructs_a_line_closely(authors_encoder, test_line):
    error = np.sqrt(np.mean((authors_encoder.reconstruct(test_line) - test_line) ** 2))
    assert error < 0.05 * np.ptp(test_line)


@pytest.fixture
def encoder() -> Encoder:
    torch.manual_seed(0)
    return Encoder(MotionAutoencoder(), source="random")


def test_shapes_single_and_batched(encoder):
    batch = np.random.default_rng(1).normal(size=(3, 50, 3)) * 100
    features = encoder.features(batch)
    assert features.shape == (3, 25, 256) and features.dtype == np.float32
    np.testing.assert_allclose(encoder.features(batch[1]), features[1], rtol=1e-5, atol=1e-5)
    assert encoder.reconstruct(batch).shape == (3, 50, 3)
    assert encoder.reconstruct(batch[0]).shape == (50, 3)


def test_reconstruct_is_deterministic_dropout_off(encoder):
    window = np.random.default_rng(2).normal(size=(50, 3)) * 100
    np.testing.assert_array_equal(encoder.reconstruct(window), encoder.reconstruct(window))


@pytest.mark.parametrize("bad", [np.zeros((49, 3)), np.zeros((2, 50, 2)), np.full((50, 3), np.nan)])
def test_bad_motion_is_a_clear_error(encoder, bad):
    with pytest.raises(ValueError, match="motion_mm"):
        encoder.features(bad)


def test_own_weights_round_trip(tmp_path, encoder):
    path = encoder.save(tmp_path / "enc.pt", {"note": "test"})
    loaded = load_encoder(path)
    window = np.random.default_rng(3).normal(size=(50, 3)) * 100
    np.testing.assert_array_equal(loaded.features(window), encoder.features(window))
    np.testing.assert_array_equal(loaded.reconstruct(window), encoder.reconstruct(window))
    assert load_encoder(loaded) is loaded


def test_missing_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="not found"):
        load_encoder(tmp_path / "nope.pt")


def test_corrupt_file(tmp_path, encoder):
    path = encoder.save(tmp_path / "enc.pt")
    path.write_bytes(path.read_bytes()[:200])
    with pytest.raises(ValueError, match="truncated"):
        load_encoder(path)


def test_foreign_torch_file(tmp_path):
    path = tmp_path / "other.pt"
    torch.save({"weights": torch.zeros(3)}, path)
    with pytest.raises(ValueError, match="not an npst3-gym encoder"):
        load_encoder(path)


def test_wrong_shaped_weights(tmp_path):
    path = save_weights(MotionAutoencoder(channels=128), tmp_path / "small.pt")
    with pytest.raises(ValueError, match="shape"):
        load_encoder(path)


def test_pickled_code_is_refused(tmp_path):
    class Evil:
        def __reduce__(self):
            return (print, ("owned",))

    path = tmp_path / "evil.pt"
    torch.save({"format": "npst3-gym-encoder/1", "state_dict": Evil()}, path)
    with pytest.raises(ValueError, match="not a readable"):
        load_encoder(path)


def test_not_a_keras_file(tmp_path):
    path = tmp_path / "x.h5"
    path.write_bytes(b"not hdf5")
    with pytest.raises(ValueError, match="Keras"):
        load_encoder(path)


def test_bundled_encoder_loads_and_its_card_matches_the_weights():
    import json

    from npst3_gym.core.files import sha256
    from npst3_gym.encoder import bundled_weights_path

    encoder = load_encoder()
    assert encoder.features(np.zeros((50, 3))).shape == (25, 256)
    card = json.loads((bundled_weights_path().parent / "encoder_model_card.json").read_text())
    assert card["weights_sha256"] == sha256(bundled_weights_path())
    assert card["epochs_trained"] == 1000 and card["validation_mse_mm2"] < card["windows"]["validation"]
    assert {f["split"] for f in card["files"]} == {"train", "validation"}
    assert all("shared" not in lic for lic in card["licences"]) and len(card["licences"]) == 2


def test_rescaling_features_keeps_the_reconstruction(encoder):
    window = np.random.default_rng(4).normal(size=(50, 3)) * 100
    before_features, before_output = encoder.features(window), encoder.reconstruct(window)
    encoder.module.rescale_features(0.25)
    np.testing.assert_allclose(encoder.features(window), 0.25 * before_features, rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(encoder.reconstruct(window), before_output, rtol=1e-4, atol=1e-3)
    with pytest.raises(ValueError, match="> 0"):
        encoder.module.rescale_features(0.0)


def test_numpy_features_agree_with_torch(encoder):
    batch = np.random.default_rng(5).normal(size=(4, 50, 3)) * 100
    np.testing.assert_allclose(encoder.numpy_features(batch), encoder.features(batch), rtol=1e-4, atol=1e-4)
    np.testing.assert_allclose(encoder.numpy_features(batch[0]), encoder.features(batch[0]), rtol=1e-4, atol=1e-4)
    with pytest.raises(ValueError, match="shape"):
        encoder.numpy_features(np.zeros((10, 3)))


def test_numpy_features_match_the_original_code(reference, authors_encoder, test_line):
    np.testing.assert_allclose(
        authors_encoder.numpy_features(test_line), np.load(reference / "expected" / "feat_line.npy"), atol=1e-4
    )


def test_streaming_features_equal_padded_prefix_features(encoder):
    motion = np.random.default_rng(6).normal(size=(50, 3)) * 100
    stream = encoder.streaming()
    for n in range(1, 51):
        features = stream.append(motion[n - 1])
        np.testing.assert_allclose(features, encoder.numpy_features(pad(motion[:n])), rtol=1e-12, atol=1e-9)
    with pytest.raises(ValueError, match="reset"):
        stream.append(motion[0])
    prefixes = stream.prefix_features(motion, range(2, 51))
    expected = encoder.numpy_features(np.stack([pad(motion[:n]) for n in range(2, 51)]))
    np.testing.assert_allclose(prefixes, expected, rtol=1e-12, atol=1e-9)


def test_a_batch_of_streams_equals_one_stream_per_window(encoder):
    motions = np.random.default_rng(8).normal(size=(3, 50, 3)) * 100
    batch, single = encoder.streaming(3), encoder.streaming()
    for n in range(1, 51):
        batch.append(motions[:, n - 1])
    assert batch.features.shape == (3, 25, 256) and batch.rows.shape == (25, 3, 256)
    for motion, features in zip(motions, batch.features, strict=True):
        single.reset()
        for point in motion:
            single.append(point)
        np.testing.assert_allclose(features, single.features, rtol=1e-12, atol=1e-9)


def test_changed_rows_hold_every_row_an_append_changes(encoder):
    from npst3_gym.encoder.numpy_encoder import CHANGED_ROWS, changed_rows

    motion = np.random.default_rng(9).normal(size=(50, 3)) * 100
    stream = encoder.streaming()
    before = stream.features.copy()
    for index, point in enumerate(motion):
        after = stream.append(point).copy()
        moved = np.flatnonzero(np.any(after != before, axis=1))
        first = changed_rows(index)
        assert moved.size and first <= moved.min() and moved.max() < first + CHANGED_ROWS
        before = after
