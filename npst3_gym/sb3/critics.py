"""TD3 critics that use what is known about a step: the afterstate critic, and the reward critic
Q(s, a) = r(s, a) + U(afterstate(s, a), a).

:func:`afterstate` writes an action's next point into the observation (the known stepping rule);
:class:`AfterstateCritic` judges that afterstate.

The NPST3 reward of a step is a known, differentiable function of the observation before it and the
afterstate (:func:`~npst3_gym.sb3.policies.afterstate`): the content known so far, the generated motion with
the action's point written in, and the style (fixed for a policy). :class:`RewardCritic` computes that reward
exactly (:class:`KnownReward`, the env's loss in torch) and learns only the rest, U ≈ γ·V(next state). On the
robots the point written in is the commanded one, which the arm misses by its tracking error: r is then the
reward of the commanded point, and U absorbs the difference (:class:`RewardCritic`). The
actor's gradient dQ/da then holds the exact gradient of the immediate reward, instead of one learned from
returns whose spread between actions is smaller than a critic's fitting error (research/results/td3.md).

SB3's TD3 is unchanged: its target r + γ·Q'(s', a') and its losses are the stock ones; only the critic's
function is structured. The known reward is the env's own, with any velocity term (the time-free
``velocity="distribution"`` of the ``fidelity`` profile too): the critic refuses ``RelativeToFollow`` (its
reward is another function) and loss options other than the original code's zero padding and time Gram.
The style, encoder and weights come from the training env (:func:`configure_reward_critic`, or the
:class:`~npst3_gym.sb3.callbacks.RewardCriticSetup` callback of a zoo config), are saved with the model
and restored by ``TD3.load``.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
import torch
from stable_baselines3.common.policies import ContinuousCritic
from torch import nn

from npst3_gym.core.losses import TERMS, prefix_windows
from npst3_gym.core.motion import ACTION_BOUND_MM, EPISODE_STEPS, RT_MM, WINDOW_SAMPLES
from npst3_gym.encoder.numpy_encoder import KERNEL_SIZE
from npst3_gym.envs.core import NPST3Env
from npst3_gym.envs.spaces import FLAT_MOTION_SIZE
from npst3_gym.envs.vector import NPST3PointVectorEnv

_BUFFERS = ("encoder_weight", "encoder_bias", "style_grams", "style_steps", "weights", "absolute_velocity")
#: The buffers of ``velocity="distribution"`` (added after the first saved reward critics: a model saved without
#: them loads with the index-aligned velocity term it was trained with).
_DISTRIBUTION_BUFFERS = ("style_sorted_steps", "style_sorted_accelerations", "distribution_velocity")


def sorted_prefix_sizes(motion_rt: np.ndarray, order: int) -> np.ndarray:
    """For every prefix length n = 2..50 of a motion (50, 3) in RT: the per-axis sizes |Δ^order| of its first n
    samples, sorted, zero-padded: (49, 50 - order, 3) (row n - 2 holds n - order sizes)."""
    sizes = np.abs(np.diff(motion_rt, n=order, axis=0))
    out = np.zeros((WINDOW_SAMPLES - 1, sizes.shape[0], 3))
    for length in range(2, WINDOW_SAMPLES + 1):
        count = max(length - order, 0)
        out[length - 2, :count] = np.sort(sizes[:count], axis=0)
    return out


def distribution_term(
    generated: torch.Tensor, samples: torch.Tensor, reference: torch.Tensor, order: int
) -> torch.Tensor:
    """One order of ``velocity="distribution"`` (:func:`npst3_gym.core.losses.distribution_velocity_loss`) in
    torch, (B,): the mean squared difference of the sorted per-axis sizes |Δ^order| of ``generated[b, :samples[b]]``
    (B, 50, 3, in RT) and of the style prefix's (``reference``, :func:`sorted_prefix_sizes`); 0 with no such size."""
    sizes = torch.diff(generated, n=order, dim=1).abs()
    count = samples - order
    valid = torch.arange(sizes.shape[1], device=sizes.device)[None, :] < count[:, None]
    # sizes past the prefix are pushed to the end of the sort and masked out of the mean
    ordered = torch.sort(sizes.masked_fill(~valid[..., None], 1e6), dim=1).values
    squared = ((ordered - reference[samples - 2]) ** 2) * valid[..., None]
    return torch.where(
        count > 0, squared.sum(dim=(1, 2)) / (3 * count.clamp(min=1)), torch.zeros_like(count, dtype=squared.dtype)
    )


def encoder_features(motion_rt: torch.Tensor, weight: torch.Tensor, bias: torch.Tensor) -> torch.Tensor:
    """Encoder features / RT (B, 25, C) of motions (B, 50, 3) in units of RT (the loss's scale), from the conv's
    ``weight`` (C, 3, 5) and ``bias`` (C,) (torch layout)."""
    hidden = torch.relu(nn.functional.conv1d(motion_rt.transpose(1, 2) * RT_MM, weight, bias, padding=KERNEL_SIZE // 2))
    return nn.functional.max_pool1d(hidden, 2).transpose(1, 2) / RT_MM


def split_observation(observations: dict[str, torch.Tensor] | torch.Tensor) -> tuple[torch.Tensor, ...]:
    """content (B, 50, 3), generated (B, 50, 3), step (B, 1) of a Dict observation batch with the time feature,
    or of its flat layout (:class:`~npst3_gym.envs.wrappers.FlatObservation`; step (B, 0) without the feature)."""
    if isinstance(observations, torch.Tensor):
        half = FLAT_MOTION_SIZE // 2
        return (
            observations[:, :half].reshape(-1, WINDOW_SAMPLES, 3),
            observations[:, half:FLAT_MOTION_SIZE].reshape(-1, WINDOW_SAMPLES, 3),
            observations[:, FLAT_MOTION_SIZE:],
        )
    return observations["content"], observations["generated"], observations["step"]


def afterstate(
    observations: dict[str, torch.Tensor] | torch.Tensor, actions: torch.Tensor
) -> dict[str, torch.Tensor] | torch.Tensor:
    """The observation after a residual action on the kinematic body: the next generated point written in.

    Differentiable with respect to ``actions`` (B, 3). Needs the time feature (the step tells which sample is
    next) and residual actions (the step is ``clip(content[n] - generated[n-1] + a * AR, +-AR)``, as
    :mod:`npst3_gym.core.stepping`; on a robot the executed point differs by its tracking error). The content
    is left as it is (its next sample is not known yet); ``step`` advances by 1/49. Dict or flat layout in, same out.
    """
    content, generated, step = split_observation(observations)
    samples = torch.round(step.reshape(-1) * EPISODE_STEPS).long() + 1  # generated so far, 1..49 before a step
    rows = torch.arange(generated.shape[0], device=generated.device)
    index = samples.clamp(max=WINDOW_SAMPLES - 1)
    previous, target = generated[rows, index - 1], content[rows, index]
    bound = ACTION_BOUND_MM / RT_MM
    point = torch.clamp(previous + torch.clamp(target - previous + actions * bound, -bound, bound), -1.0, 1.0)
    slot = (torch.arange(WINDOW_SAMPLES, device=generated.device)[None, :] == index[:, None]) & (
        samples < WINDOW_SAMPLES
    )[:, None]
    generated = torch.where(slot[..., None], point[:, None, :], generated)
    step = step + 1.0 / EPISODE_STEPS
    if isinstance(observations, torch.Tensor):
        return torch.cat([content.reshape(len(rows), -1), generated.reshape(len(rows), -1), step], dim=1)
    return {**observations, "generated": generated, "step": step}


class AfterstateCritic(ContinuousCritic):
    """SB3's TD3 critic judging the afterstate: Q(s, a) = q(features(afterstate(s, a)), a).

    The action's consequence (the point it moves to, and with ``loss_features`` the encoder features of the
    motion with that point) is in the critic's input, so dQ/da flows through the known stepping rule instead
    of being learned from the action alone. For residual actions with the time feature (:func:`afterstate`).
    """

    def forward(self, obs: Any, actions: torch.Tensor) -> tuple[torch.Tensor, ...]:
        with torch.set_grad_enabled(not self.share_features_extractor):
            features = self.extract_features(afterstate(obs, actions), self.features_extractor)
        return tuple(q_net(torch.cat([features, actions], dim=1)) for q_net in self.q_networks)

    def q1_forward(self, obs: Any, actions: torch.Tensor) -> torch.Tensor:
        # unlike SB3's critic, the features keep their graph: the actor's gradient flows through the afterstate
        features = self.extract_features(afterstate(obs, actions), self.features_extractor)
        return self.q_networks[0](torch.cat([features, actions], dim=1))


class KnownReward(nn.Module):
    """The env's step reward in torch, from an observation batch and its afterstate batch, (B,).

    Empty until :meth:`configure` (from the training env); a forward pass before that is an error. Its
    buffers are saved with the critic and sized back from a saved state dict on load.
    """

    encoder_weight: torch.Tensor
    encoder_bias: torch.Tensor
    style_grams: torch.Tensor
    style_steps: torch.Tensor
    weights: torch.Tensor
    absolute_velocity: torch.Tensor

    style_sorted_steps: torch.Tensor
    style_sorted_accelerations: torch.Tensor
    distribution_velocity: torch.Tensor

    def __init__(self) -> None:
        super().__init__()
        for name in _BUFFERS + _DISTRIBUTION_BUFFERS:
            self.register_buffer(name, torch.zeros(0))

    @property
    def configured(self) -> bool:
        """Whether the style, encoder and weights are set."""
        return self.style_grams.numel() > 0

    def configure(self, env: Any) -> None:
        """Take the style, encoder, loss weights and options from an NPST3 env (or a wrapper of one, or the batched
        vector env)."""
        core = env.unwrapped
        if not isinstance(core, (NPST3Env, NPST3PointVectorEnv)):
            raise ValueError(f"the reward critic needs an NPST3 env; got {type(core).__name__}")
        if (core.loss_options.padding, core.loss_options.gram) != ("zeros", "time"):
            raise ValueError(
                "the reward critic computes the original code's loss (padding='zeros', gram='time'); "
                f"this env has {core.loss_options}"
            )
        encoder = core.encoder
        weight = encoder.kernel.reshape(KERNEL_SIZE, 3, encoder.channels).transpose(2, 1, 0)  # (C, 3, k)
        lengths = np.arange(2, WINDOW_SAMPLES + 1)
        style = encoder.numpy_features(prefix_windows(core.style_mm, lengths, "zeros")) / RT_MM  # (49, 25, C)
        steps = np.diff(core.style_mm, axis=0) / RT_MM
        absolute = core.loss_options.velocity == "absolute"
        values = {
            "encoder_weight": weight,
            "encoder_bias": encoder.bias,
            "style_grams": style @ style.transpose(0, 2, 1),
            "style_steps": np.abs(steps) if absolute else steps,
            "weights": core.weights.as_array(),
            "absolute_velocity": np.array([float(absolute)]),
            "style_sorted_steps": sorted_prefix_sizes(core.style_mm / RT_MM, 1),
            "style_sorted_accelerations": sorted_prefix_sizes(core.style_mm / RT_MM, 2),
            "distribution_velocity": np.array([float(core.loss_options.velocity == "distribution")]),
        }
        device = self.style_grams.device
        for name, value in values.items():
            setattr(self, name, torch.tensor(np.ascontiguousarray(value), dtype=torch.float32, device=device))

    def _load_from_state_dict(self, state_dict: Mapping[str, Any], prefix: str, *args: Any, **kwargs: Any) -> None:
        for name in (
            _BUFFERS + _DISTRIBUTION_BUFFERS
        ):  # the buffers' sizes come from the env: take them from what is loaded
            if prefix + name in state_dict:
                setattr(self, name, torch.empty_like(state_dict[prefix + name], device=self.style_grams.device))
        saved_before_distribution = (
            prefix + _BUFFERS[0] in state_dict and prefix + _DISTRIBUTION_BUFFERS[0] not in state_dict
        )
        if saved_before_distribution:
            state_dict = {**state_dict, **{prefix + name: getattr(self, name) for name in _DISTRIBUTION_BUFFERS}}
        super()._load_from_state_dict(state_dict, prefix, *args, **kwargs)

    def terms(self, observations: Any, after: Any) -> torch.Tensor:
        """The five unweighted terms (B, 5) of the step from ``observations`` to ``after`` (its afterstate)."""
        if not self.configured:
            raise RuntimeError(
                "the reward critic has no style yet: call npst3_gym.sb3.critics.configure_reward_critic(model, "
                "env) after making the model, or add the callback npst3_gym.sb3.callbacks.RewardCriticSetup"
            )
        content, _, step = split_observation(observations)
        _, generated, _ = split_observation(after)
        rows = torch.arange(content.shape[0], device=content.device)
        samples = torch.round(step.reshape(-1) * EPISODE_STEPS).long() + 2  # generated after the step, 2..50
        samples = samples.clamp(2, WINDOW_SAMPLES)
        weight, bias = self.encoder_weight, self.encoder_bias
        g, c = (
            encoder_features(generated, weight, bias),
            encoder_features(content, weight, bias),
        )  # the content holds content[0:samples]
        content_term = ((g - c) ** 2).mean(dim=(1, 2))
        gram = g @ g.transpose(1, 2)
        style_term = ((gram - self.style_grams[samples - 2]) ** 2).mean(dim=(1, 2))
        last, previous = generated[rows, samples - 1], generated[rows, samples - 2]
        move = last - previous
        move = torch.where(self.absolute_velocity > 0, move.abs(), move)
        velocity_term = ((move - self.style_steps[samples - 2]) ** 2).mean(dim=1)
        if self.distribution_velocity.numel() and bool(self.distribution_velocity > 0):
            velocity_term = distribution_term(generated, samples, self.style_sorted_steps, 1) + distribution_term(
                generated, samples, self.style_sorted_accelerations, 2
            )
        position_term = ((last - content[rows, samples - 1]) ** 2).mean(dim=1)
        terms = {
            "content": content_term,
            "style": style_term,
            "velocity": velocity_term,
            "position": position_term,
            "end_position": torch.where(samples == WINDOW_SAMPLES, position_term, torch.zeros_like(position_term)),
        }
        return torch.stack([terms[name] for name in TERMS], dim=1)

    def forward(self, observations: Any, after: Any) -> torch.Tensor:
        return -(self.terms(observations, after) @ self.weights)


class RewardCritic(ContinuousCritic):
    """SB3's TD3 critic with the known step reward: Q(s, a) = r(s, a) + q(features(afterstate(s, a)), a).

    For residual actions with the time feature (as the afterstate critic). The learned part q fits what TD3's
    target leaves after the reward, γ·Q'(s', a'); the exact reward's gradient reaches the actor through the
    afterstate.

    On a robot (``NPST3-Panda-v0``, ``NPST3-TEO-v0``) the afterstate holds the *commanded* point, which
    :func:`afterstate` computes exactly from the observation (the previous executed point and the content's next
    one), while the env rewards the point the arm reached, a tracking error away (about 2 mm RMS, at most ~5 mm
    on Panda and TEO). r is then the reward of the commanded point: it differs from the env's step reward by
    about a tenth of the rewards' spread between steps, and q, fitted to the env's own rewards through TD3's
    target, absorbs the difference: q ≈ r_env − r + γ·Q'(s', a').

    ``pessimistic_actor``: the actor's objective (:meth:`q1_forward`, what SB3's TD3 maximises) is
    r + min_i q_i over all ``n_critics`` learned heads instead of the first head's r + q_1, so the actor climbs
    only where the heads agree (TD3's target already takes their minimum).
    """

    def __init__(self, *args: Any, pessimistic_actor: bool = False, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.known_reward = KnownReward()
        self.pessimistic_actor = pessimistic_actor

    def forward(self, obs: Any, actions: torch.Tensor) -> tuple[torch.Tensor, ...]:
        after = afterstate(obs, actions)
        reward = self.known_reward(obs, after).unsqueeze(1)
        with torch.set_grad_enabled(not self.share_features_extractor):
            features = self.extract_features(after, self.features_extractor)
        return tuple(reward + q_net(torch.cat([features, actions], dim=1)) for q_net in self.q_networks)

    def q1_forward(self, obs: Any, actions: torch.Tensor) -> torch.Tensor:
        after = afterstate(obs, actions)
        features = torch.cat([self.extract_features(after, self.features_extractor), actions], dim=1)
        heads = self.q_networks if self.pessimistic_actor else self.q_networks[:1]
        learned = torch.stack([q_net(features) for q_net in heads]).min(dim=0).values
        return self.known_reward(obs, after).unsqueeze(1) + learned


def configure_reward_critic(model: Any, env: Any) -> bool:
    """Give a TD3 model's reward critic (and its target) the style, encoder and weights of ``env`` (an NPST3 env,
    a wrapper of one, or an SB3 VecEnv of them: its first env, all checked to share the style); False where
    the model has no reward critic. Refuses ``RelativeToFollow``, whose reward the critic does not compute."""
    from npst3_gym.envs.wrappers import RelativeToFollow

    critics = [getattr(model.policy, name, None) for name in ("critic", "critic_target")]
    reward_critics = [critic for critic in critics if isinstance(critic, RewardCritic)]
    if len(reward_critics) < len(critics):
        return False
    if hasattr(env, "env_is_wrapped"):  # an SB3 VecEnv
        if any(env.env_is_wrapped(RelativeToFollow)):
            raise ValueError("the reward critic computes the env's own reward: drop the RelativeToFollow wrapper")
        cores = env.get_attr("unwrapped")
        if any(not np.array_equal(core.style_mm, cores[0].style_mm) for core in cores):
            raise ValueError("the reward critic needs one style: the envs of this VecEnv have different styles")
        env = cores[0]
    else:
        wrapper = env
        while hasattr(wrapper, "env"):
            if isinstance(wrapper, RelativeToFollow):
                raise ValueError("the reward critic computes the env's own reward: drop the RelativeToFollow wrapper")
            wrapper = wrapper.env
    for critic in reward_critics:
        critic.known_reward.configure(env)
    return True
