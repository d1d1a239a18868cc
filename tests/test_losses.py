import numpy as np
import pytest

from conftest import STYLE_FILES, reference_style
from npst3_gym.core import losses
from npst3_gym.core.losses import TERMS, LossOptions, LossWeights, episode_terms, prefix_windows, reward, step_terms
from npst3_gym.core.motion import pad

STYLES = list(STYLE_FILES)
EPISODE_SUMS = {"happy": -5.36156485, "calm": -0.681561357, "sad": -0.606950879, "angry": -5.54107904}


@pytest.mark.parametrize("style", STYLES)
def test_follow_episode_matches_the_original_code(reference, authors_encoder, test_line, style):
    expected = reference / "expected"
    generated = np.load(expected / f"ep_{style}__follow_generated_mm.npy")
    terms = episode_terms(generated, test_line, reference_style(reference, style), authors_encoder.features)
    np.testing.assert_allclose(terms, np.load(expected / f"ep_{style}__follow_terms.npy"), rtol=1e-5, atol=1e-9)
    rewards = reward(terms)
    np.testing.assert_allclose(rewards, np.load(expected / f"ep_{style}__follow_rewards.npy"), rtol=1e-5, atol=1e-9)
    assert rewards.sum() == pytest.approx(EPISODE_SUMS[style], rel=1e-6)


def test_step_by_step_equals_whole_episode(reference, authors_encoder, test_line):
    style = reference_style(reference, "happy")
    rng = np.random.default_rng(0)
    generated = np.clip(test_line + np.cumsum(rng.uniform(-10, 10, (50, 3)), axis=0), -300, 300)
    generated[0] = test_line[0]
    whole = episode_terms(generated, test_line, style, authors_encoder.features)
    for n in (2, 17, 50):
        feats = authors_encoder.features(np.stack([pad(generated[:n]), pad(test_line[:n]), pad(style[:n])]))
        terms = step_terms(feats[0], feats[1], feats[2], generated[:n], test_line, style, n)
        np.testing.assert_allclose(terms, whole[n - 2], rtol=1e-9)
    assert whole[:-1, 4].max() == 0.0 and whole[-1, 4] > 0  # end position only at the last step
    assert whole[:, 0].min() > 0  # content differs once the motion leaves the line


def test_batched_episodes_equal_single_ones(reference, authors_encoder, test_line):
    rng = np.random.default_rng(1)
    generated = test_line + rng.normal(0, 5, (3, 50, 3))
    styles = np.stack([reference_style(reference, s) for s in ("happy", "calm", "sad")])
    batched = episode_terms(generated, test_line, styles, authors_encoder.features)
    assert batched.shape == (3, 49, 5)
    for i in range(3):
        single = episode_terms(generated[i], test_line, styles[i], authors_encoder.features)
        np.testing.assert_allclose(batched[i], single, rtol=1e-6, atol=1e-12)


def test_weights_default_custom_and_invalid():
    np.testing.assert_array_equal(LossWeights().as_array(), [100, 1, 20, 0.1, 1])
    terms = np.array([[1.0, 2.0, 3.0, 4.0, 5.0]])
    assert reward(terms)[0] == pytest.approx(-(100 + 2 + 60 + 0.4 + 5))
    assert reward(terms, {"style": 0.0})[0] == pytest.approx(-(100 + 60 + 0.4 + 5))
    with pytest.raises(ValueError, match="valid names"):
        LossWeights.from_any({"jerk": 1.0})
    with pytest.raises(ValueError, match=">= 0"):
        LossWeights(content=-1)


def test_options_are_validated():
    with pytest.raises(ValueError, match="gram"):
        LossOptions(gram="space")  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="padding"):
        LossOptions(padding="mirror")  # type: ignore[arg-type]


def test_prefix_windows_pad_zeros_or_last():
    motion = np.arange(1, 151, dtype=float).reshape(50, 3)
    zeros = prefix_windows(motion, [3, 50])
    assert zeros.shape == (2, 50, 3)
    np.testing.assert_array_equal(zeros[0, :3], motion[:3])
    assert np.all(zeros[0, 3:] == 0)
    np.testing.assert_array_equal(zeros[1], motion)
    last = prefix_windows(motion, [3], padding="last")
    np.testing.assert_array_equal(last[0, 3:], np.repeat(motion[2:3], 47, axis=0))


def test_signed_velocity_sees_direction_absolute_does_not():
    style = np.zeros((50, 3))
    style[1] = [10, 0, 0]
    forward = style.copy()
    backward = -style
    assert losses.velocity_loss(backward, style, 2) == 0.0  # the code: only the step sizes count
    assert losses.velocity_loss(forward, style, 2, kind="signed") == 0.0
    assert losses.velocity_loss(backward, style, 2, kind="signed") == pytest.approx(((20 / 300) ** 2) / 3)


def test_channel_gram_is_256_square():
    features = np.random.default_rng(0).normal(size=(25, 256))
    assert losses.gram_matrix(features).shape == (25, 25)
    assert losses.gram_matrix(features, "channel").shape == (256, 256)
    assert losses.style_loss(features, features, "channel") == 0.0


def test_position_and_end_position_terms():
    generated = np.zeros((50, 3))
    content = np.zeros((50, 3))
    generated[49] = [30, 0, 0]
    assert losses.position_loss(generated, content, 50) == pytest.approx((0.1**2) / 3)
    assert losses.end_position_loss(generated, content, 50) == pytest.approx((0.1**2) / 3)
    assert losses.end_position_loss(generated, content, 49) == 0.0


def test_terms_order_is_documented():
    assert TERMS == ("content", "style", "velocity", "position", "end_position")


def test_episode_shapes_are_checked():
    with pytest.raises(ValueError, match="generated_mm"):
        episode_terms(np.zeros((40, 3)), np.zeros((50, 3)), np.zeros((50, 3)), lambda x: np.zeros((len(x), 25, 256)))


@pytest.mark.parametrize("padding", ["zeros", "last"])
@pytest.mark.parametrize("gram", ["time", "channel"])
@pytest.mark.parametrize("velocity", ["absolute", "signed", "distribution"])
def test_episode_loss_fast_path_equals_step_terms(padding, gram, velocity):
    import torch

    from npst3_gym.encoder import Encoder, MotionAutoencoder

    torch.manual_seed(0)
    encoder = Encoder(MotionAutoencoder())
    options = LossOptions(padding=padding, gram=gram, velocity=velocity)
    rng = np.random.default_rng(7)
    content, style = (np.cumsum(rng.uniform(-20, 20, (50, 3)), axis=0) for _ in range(2))
    generated = content + rng.normal(0, 10, (50, 3))
    lengths = np.arange(2, 51)
    features = {
        name: encoder.numpy_features(prefix_windows(m, lengths, padding))
        for name, m in (("content", content), ("style", style), ("generated", generated))
    }
    fast = losses.EpisodeLoss(features["style"], style, options)
    fast.start(features["content"], content)
    for n in (2, 30, 50):
        expected = step_terms(
            features["generated"][n - 2],
            features["content"][n - 2],
            features["style"][n - 2],
            generated[:n],
            content,
            style,
            n,
            options,
        )
        np.testing.assert_allclose(
            fast(features["generated"][n - 2], generated[:n], n), expected, rtol=1e-9, atol=1e-15
        )


def test_distribution_velocity_ignores_timing_and_sees_jitter():
    """The time-free term: the style's steps in another order cost nothing at the window's end; jitter with the
    style's step sizes does (its second differences are larger)."""
    from npst3_gym.core.losses import distribution_velocity_loss

    rng = np.random.default_rng(3)
    steps = np.abs(rng.normal(0, 8, (49, 3)))
    style = np.vstack([np.zeros(3), np.cumsum(steps, axis=0)])
    played_backwards = np.vstack([np.zeros(3), np.cumsum(steps[::-1], axis=0)])  # the same steps, reversed in time
    assert distribution_velocity_loss(played_backwards, style, 50) == pytest.approx(0.0, abs=1e-15)
    smooth_ramp = np.vstack([np.zeros(3), np.cumsum(np.sort(steps, axis=0), axis=0)])  # sorted: smallest accelerations
    jitter = np.vstack(
        [np.zeros(3), np.cumsum(np.sort(steps, axis=0) * np.where(np.arange(49) % 2, -1, 1)[:, None], 0)]
    )
    assert distribution_velocity_loss(jitter, style, 50) > distribution_velocity_loss(smooth_ramp, style, 50) > 0
    assert distribution_velocity_loss(style, style, np.arange(2, 51)) == pytest.approx(np.zeros(49))
