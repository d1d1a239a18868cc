"""Refinement by gradient descent through the kinematic body: the rollout is the env's, steps lower the loss,
and a resumed run equals an uninterrupted one."""

import copy

import gymnasium as gym
import numpy as np
import pytest
import torch

import npst3_gym  # noqa: F401
from npst3_gym.core.content import VALIDATION_SEED, training_contents
from npst3_gym.learn.cloning import Validation
from npst3_gym.learn.refine import RefineSettings, deviation_jerk, refine_actor, training_batch
from npst3_gym.learn.rollout import rollout
from npst3_gym.motions.styles import load_style
from npst3_gym.sb3.style_policy import load_policy

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _actor(path):
    return load_policy(path).actor


def test_rollout_is_the_point_envs_motion(untrained_policy):
    policy = load_policy(untrained_policy)
    contents = training_contents(2, seed=11)
    with torch.no_grad():
        batched = rollout(policy.actor, torch.as_tensor(contents)).numpy()
    env = gym.make("NPST3-Point-v0", style="happy", **policy.env_options)
    for b in range(2):
        obs, _ = env.reset(seed=0, options={"content": contents[b]})
        for _ in range(49):
            obs, _, terminated, _, _ = env.step(policy.predict(obs)[0])
        assert terminated
        np.testing.assert_allclose(env.unwrapped.generated_mm, batched[b], atol=1e-6)
    env.close()


def test_rollout_passes_gradients_to_the_actor(untrained_policy):
    actor = _actor(untrained_policy)
    contents = torch.as_tensor(training_contents(2, seed=3), dtype=torch.float32)
    rollout(actor, contents).sum().backward()
    grads = [p.grad for p in actor.parameters()]
    assert all(g is not None for g in grads) and sum(float(g.abs().sum()) for g in grads) > 0


def test_refining_raises_the_validation_return(untrained_policy):
    actor = _actor(untrained_policy)
    validation = Validation(training_contents(4, seed=VALIDATION_SEED), load_style("happy"), 0.0, 1.0)
    before, _ = validation.score(actor)
    refine_actor(actor, load_style("happy"), RefineSettings(steps=12, batch=8, learning_rate=1e-2))
    after, _ = validation.score(actor)
    assert after > before + 0.01  # measured: about +0.04 on these contents
    assert not actor.training


def test_a_resumed_run_equals_an_uninterrupted_one(untrained_policy):
    settings = RefineSettings(steps=4, batch=2, learning_rate=1e-3)
    straight = _actor(untrained_policy)
    refine_actor(straight, load_style("calm"), settings)

    resumed = _actor(untrained_policy)
    saved = {}

    def checkpoint(step, loss, optimizer):
        if step + 1 == 2:
            saved["actor"] = {k: v.clone() for k, v in resumed.state_dict().items()}
            saved["optimizer"] = copy.deepcopy(optimizer.state_dict())  # its tensors change in place

    refine_actor(resumed, load_style("calm"), RefineSettings(steps=4, batch=2, learning_rate=1e-3), on_step=checkpoint)
    restarted = _actor(untrained_policy)
    restarted.load_state_dict(saved["actor"])
    refine_actor(restarted, load_style("calm"), settings, optimizer_state=saved["optimizer"], first_step=2)
    for key, value in straight.state_dict().items():
        torch.testing.assert_close(restarted.state_dict()[key], value)


def test_deviation_jerk_is_zero_for_a_quadratic_deviation_and_counts_jitter():
    content = torch.as_tensor(training_contents(1, seed=5))
    time = torch.linspace(0.0, 1.0, 50)[None, :, None]
    smooth = content + 20.0 * time + 15.0 * time**2  # mm: third difference 0
    torch.testing.assert_close(deviation_jerk(smooth, content), torch.zeros(1, dtype=content.dtype))
    jitter = content.clone()
    jitter[:, 1::2, 0] += 3.0  # +-1.5 mm (0.05 action bound) about an offset; its third difference is 8x that
    assert float(deviation_jerk(jitter, content)) == pytest.approx((8 * 0.05) ** 2)


def test_the_jerk_weight_makes_a_refined_actor_smoother(untrained_policy):
    contents = torch.as_tensor(training_contents(8, seed=VALIDATION_SEED), dtype=torch.float32)
    jerks = {}
    for weight in (0.0, 30.0):
        actor = _actor(untrained_policy)
        torch.manual_seed(0)
        refine_actor(
            actor, load_style("calm"), RefineSettings(steps=12, batch=8, learning_rate=1e-2, jerk_weight=weight)
        )
        with torch.no_grad():
            jerks[weight] = float(deviation_jerk(rollout(actor, contents), contents).mean())
    assert jerks[30.0] < 0.5 * jerks[0.0]


def test_training_batches_are_fixed_per_step_and_apart_from_each_other():
    settings = RefineSettings(batch=3)
    np.testing.assert_array_equal(training_batch(settings, 5), training_batch(settings, 5))
    assert not np.allclose(training_batch(settings, 5), training_batch(settings, 6))


def test_learning_rate_decays_on_a_cosine():
    settings = RefineSettings(steps=101, learning_rate=1e-3, final_fraction=0.1)
    assert settings.rate(0) == pytest.approx(1e-3)
    assert settings.rate(50) == pytest.approx(0.55e-3)
    assert settings.rate(100) == pytest.approx(1e-4)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"batch": 0}, "batch"),
        ({"learning_rate": 0.0}, "learning_rate"),
        ({"signed_share": 1.5}, "signed_share"),
        ({"jerk_weight": -1.0}, "jerk_weight"),
        ({"jerk_weight": float("nan")}, "jerk_weight"),
        ({"action_mode": "delta"}, "action_mode"),
    ],
)
def test_bad_settings_say_what_is_wrong(kwargs, message):
    with pytest.raises(ValueError, match=message):
        RefineSettings(**kwargs)


def test_rollout_rejects_wrong_shapes(untrained_policy):
    with pytest.raises(ValueError, match=r"\(B, 50, 3\)"):
        rollout(_actor(untrained_policy), torch.zeros(2, 40, 3))


@pytest.mark.slow
def test_refine_script_checkpoints_resumes_and_writes_an_actor_file(untrained_policy, tmp_path):
    import json
    import sys
    from pathlib import Path

    from processes import run

    script = Path(__file__).resolve().parents[1] / "zoo_scripts" / "refine_styles.py"
    command = [sys.executable, str(script), "--styles", "calm", "--init", str(untrained_policy), "--out", str(tmp_path)]
    command += ["--batch", "2", "--checkpoint-every", "1"]
    first = run([*command, "--steps", "1"], timeout=600)
    assert first.returncode == 0, first.stderr[-2000:]
    second = run([*command, "--steps", "2", "--resume"], timeout=600)
    assert second.returncode == 0, second.stderr[-2000:]
    assert "resuming at step 1" in second.stdout
    progress = json.loads((tmp_path / "calm" / "progress.json").read_text())
    assert [row["step"] for row in progress["curve"]] == [0, 1, 2]
    policy = load_policy(tmp_path / "calm" / "actor.pt")
    assert "refined on the episode loss" in policy.card["recipe"] and policy.card["refine"]["steps"] == 2
    assert policy.env_options == {"action_mode": "residual", "time_feature": True, "profile": "faithful"}
