import numpy as np
import pytest
import torch

from npst3_gym.core.content import linear_content
from npst3_gym.core.losses import LossOptions, LossWeights, episode_terms, reward
from npst3_gym.encoder import load_encoder
from npst3_gym.learn.optimize import EpisodeLossTorch, optimize_windows, rollout
from npst3_gym.motions.styles import list_styles, load_style


@pytest.mark.parametrize(
    "options",
    [
        LossOptions(),
        LossOptions(padding="last"),
        LossOptions(gram="channel", velocity="signed"),
        LossOptions(velocity="distribution"),
    ],
)
def test_torch_episode_loss_equals_the_numpy_reward(options):
    encoder = load_encoder()
    rng = np.random.default_rng(0)
    content = linear_content(rng)
    style = load_style("happy")
    generated = content + rng.normal(0, 8, (50, 3))
    generated[0] = content[0]
    loss = EpisodeLossTorch(
        encoder, torch.tensor(content)[None], torch.tensor(style)[None], LossWeights(), options, dtype=torch.float64
    )
    expected = -reward(episode_terms(generated, content, style, encoder.numpy_features, options)).sum()
    assert float(loss(torch.tensor(generated)[None])[0]) == pytest.approx(expected, rel=1e-9)


def test_rollout_is_the_point_env():
    steps = torch.full((1, 49, 3), 30.0)
    motion = rollout(torch.zeros(1, 3), steps)
    assert motion[0, -1, 0] == 300.0 and motion[0, 10, 0] == 300.0  # clipped to +RT


@pytest.mark.parametrize("style", list_styles())
def test_optimize_beats_following_the_content(style):
    content = linear_content(np.random.default_rng(1))
    # the default 60 iterations: 25 leave paper-sad at following this content
    result = optimize_windows(content, load_style(style), iterations=60)
    assert result.episode_loss[0] < result.follow_loss[0]
    assert np.abs(result.actions).max() <= 1.0
    steps = np.abs(np.diff(result.generated_mm[0], axis=0))
    assert steps.max() <= 30.0 + 1e-9
    recomputed = -reward(
        episode_terms(result.generated_mm[0], content, load_style(style), load_encoder().numpy_features)
    ).sum()
    assert recomputed == pytest.approx(result.episode_loss[0], rel=1e-6)


def test_optimize_is_batched_and_checks_its_input():
    contents = np.stack([linear_content(np.random.default_rng(k)) for k in range(3)])
    result = optimize_windows(contents, load_style("calm"), iterations=3)
    assert result.generated_mm.shape == (3, 50, 3) and result.history.shape == (4, 3)
    with pytest.raises(ValueError, match="content_mm"):
        optimize_windows(np.zeros((40, 3)), load_style("calm"))


def test_a_fixed_prefix_is_kept_and_only_the_rest_optimised():
    from npst3_gym.core.content import linear_content
    from npst3_gym.motions.styles import load_style

    contents = np.stack([linear_content(np.random.default_rng(k)) for k in range(2)])
    prefix = contents + np.linspace(0, 20, 50)[None, :, None]
    prefix[:, 0] = contents[:, 0]
    result = optimize_windows(contents, load_style("happy"), iterations=5, prefix_mm=prefix, prefix_samples=[1, 20])
    np.testing.assert_allclose(result.generated_mm[1, :20], prefix[1, :20], atol=1e-4)
    assert np.abs(result.generated_mm[1, 20:] - prefix[1, 20:]).max() > 1.0
    with pytest.raises(ValueError, match="together"):
        optimize_windows(contents, load_style("happy"), iterations=1, prefix_mm=prefix)


def test_an_objective_replaces_the_episode_loss_and_the_faithful_loss_is_still_reported():
    content = linear_content(np.random.default_rng(2))
    target = torch.as_tensor(content + 10.0 * np.sin(np.linspace(0, 6, 50))[:, None], dtype=torch.float32)

    def distance(generated):
        return ((generated - target) ** 2).mean(dim=(1, 2))

    result = optimize_windows(content, load_style("sad"), iterations=40, learning_rate=0.02, objective=distance)
    follow_distance = float(((torch.as_tensor(content, dtype=torch.float32) - target) ** 2).mean())
    assert float(distance(torch.as_tensor(result.generated_mm, dtype=torch.float32))[0]) < 0.2 * follow_distance
    recomputed = -reward(
        episode_terms(result.generated_mm[0], content, load_style("sad"), load_encoder().numpy_features)
    ).sum()
    assert recomputed == pytest.approx(result.episode_loss[0], rel=1e-6)


def test_a_single_window_shows_its_iterations_and_the_bar_changes_nothing(capsys):
    from npst3_gym.stylize.offline import stylize

    content = linear_content(np.random.default_rng(3))
    quiet = stylize(content, "calm", iterations=5)
    shown = stylize(content, "calm", iterations=5, progress=True)
    np.testing.assert_array_equal(quiet, shown)
    assert "optimising" in capsys.readouterr().err


def test_optimize_runs_on_one_thread_and_gives_torchs_setting_back():
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        seen = []

        def objective(generated):
            seen.append(torch.get_num_threads())
            return (generated**2).sum(dim=(1, 2))

        optimize_windows(
            linear_content(np.random.default_rng(3)), load_style("calm"), iterations=1, objective=objective
        )
        assert seen and set(seen) == {1}
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)
