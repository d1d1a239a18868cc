"""Stable-Baselines3 pieces for NPST3: a twin-conv features extractor and a TD3 policy with presets.

``TwinConvExtractor`` reads the env's Dict observation: one 1-D conv branch for ``content`` and one
for ``generated`` (each (50, 3), channels first inside), flattened, concatenated (with the
optional ``step`` time feature) and passed through one fully connected layer.

``NPST3Policy`` is SB3's TD3 ``MultiInputPolicy`` with that extractor and two presets
(``policy_kwargs={"preset": ...}``; every other policy keyword still overrides):

- ``"paper"``: the paper's execution network. Per branch Conv1d 256, 128, 128 (kernel 5, 'same',
  ReLU, BatchNorm with Keras' defaults); FC 512; actor head 512-400-300 with tanh; critic with the
  action joined after the FC 512, then 512-512-400-300; last layers initialised uniform in
  +-3e-3; the actor's learning rate 0.1 x the critic's (1e-6 and 1e-5 with
  ``learning_rate=1e-5``). What SB3's stock critic cannot match is listed in docs/training.md.
- ``"cpu"`` (default): a network chosen for a 2-core CPU. Per branch Conv1d(3→32, k5, stride 5)
  and Conv1d(32→32, k3); FC 256; heads [256, 256]; no normalisation. A stride-1 first conv is what
  makes small networks slow on a CPU; this one runs over 10x more TD3 updates/s than ``paper``
  (docs/performance.md).

Normalisation is an option (``normalization="batch" | "layer" | "none"``). The CPU default is
``none``: BatchNorm in off-policy SB3 is fragile — the actor collects with single observations in
eval mode (running statistics) but is trained on replay batches in train mode (batch statistics),
the target networks need their statistics copied separately, and a replay buffer's batches are
not the state distribution of the current policy. The paper preset keeps BatchNorm for fidelity.
"""

from __future__ import annotations

import copy
from collections.abc import Sequence
from typing import Any

import torch
from gymnasium import spaces
from stable_baselines3.common.policies import ContinuousCritic
from stable_baselines3.common.torch_layers import BaseFeaturesExtractor
from stable_baselines3.td3.policies import Actor, MultiInputPolicy
from torch import nn

from npst3_gym.core.motion import WINDOW_SAMPLES
from npst3_gym.core.options import check_flag
from npst3_gym.encoder.numpy_encoder import KERNEL_SIZE
from npst3_gym.envs.spaces import FLAT_MOTION_SIZE
from npst3_gym.sb3.critics import AfterstateCritic, RewardCritic, encoder_features, split_observation

NORMALIZATIONS: tuple[str, ...] = ("batch", "layer", "none")
MOTION_KEYS: tuple[str, ...] = ("content", "generated")

#: Keyword arguments of each preset (extractor settings, heads, initialisation, learning rates).
PRESETS: dict[str, dict[str, Any]] = {
    "paper": {
        "features_extractor_kwargs": {
            "channels": (256, 128, 128),
            "kernel_sizes": (5, 5, 5),
            "strides": (1, 1, 1),
            "features_dim": 512,
            "normalization": "batch",
        },
        "net_arch": {"pi": [512, 400, 300], "qf": [512, 512, 400, 300]},
        "final_layer_init": 3e-3,
        "actor_lr_scale": 0.1,
    },
    "cpu": {
        "features_extractor_kwargs": {
            "channels": (32, 32),
            "kernel_sizes": (5, 3),
            "strides": (5, 1),
            "features_dim": 256,
            "normalization": "none",
        },
        "net_arch": [256, 256],
        "final_layer_init": None,
        "actor_lr_scale": 1.0,
    },
}


def _norm(kind: str, channels: int) -> nn.Module:
    if kind == "batch":
        return nn.BatchNorm1d(channels, eps=1e-3, momentum=0.01)  # Keras' defaults (momentum 0.99 there)
    if kind == "layer":
        return nn.GroupNorm(1, channels)  # normalises each sample over channels and time
    if kind == "none":
        return nn.Identity()
    raise ValueError(f"normalization must be one of {list(NORMALIZATIONS)}; got {kind!r}")


class TwinConvExtractor(BaseFeaturesExtractor):
    """Twin 1-D conv branches for the ``content`` and ``generated`` motions, then one FC layer.

    Args:
        observation_space: the env's Dict space with ``content`` and ``generated`` (50, 3) boxes
            and optionally ``step`` (1,).
        channels, kernel_sizes, strides: per conv layer of each branch. A stride-1 layer pads
            'same' (kernel // 2); a strided one pads nothing (it cuts the motion into patches).
        features_dim: size of the FC layer (the extractor's output).
        normalization: after each conv's ReLU: ``"batch"``, ``"layer"`` or ``"none"``.
        loss_features: also feed the FC layer what the reward is computed from: the bundled encoder's
            (frozen) features of both motions, as the per-time-step squared content difference (25) and the
            generated motion's time Gram matrix (its 325 upper-triangle entries), layer-normalised. The
            critic then need not learn the encoder; the actor sees the same inputs.
    """

    encoder_weight: torch.Tensor
    encoder_bias: torch.Tensor
    upper: torch.Tensor

    def __init__(
        self,
        observation_space: spaces.Dict,
        channels: Sequence[int] = (32, 32),
        kernel_sizes: Sequence[int] = (5, 3),
        strides: Sequence[int] = (5, 1),
        features_dim: int = 256,
        normalization: str = "none",
        loss_features: bool = False,
    ) -> None:
        super().__init__(observation_space, features_dim)
        self.flat = isinstance(observation_space, spaces.Box) and observation_space.shape in (
            (FLAT_MOTION_SIZE,),
            (FLAT_MOTION_SIZE + 1,),
        )
        if not self.flat and (
            not isinstance(observation_space, spaces.Dict)
            or any(key not in observation_space.spaces for key in MOTION_KEYS)
        ):
            raise ValueError(
                f"TwinConvExtractor needs a Dict observation with keys {list(MOTION_KEYS)} or its flat layout "
                f"(npst3_gym.envs.wrappers.FlatObservation); got {observation_space}"
            )
        if not len(channels) == len(kernel_sizes) == len(strides) >= 1:
            raise ValueError("channels, kernel_sizes and strides must have the same, non-zero length")
        if normalization not in NORMALIZATIONS:
            raise ValueError(f"normalization must be one of {list(NORMALIZATIONS)}; got {normalization!r}")
        if self.flat:
            samples, axes = WINDOW_SAMPLES, 3
            self.has_step = observation_space.shape == (FLAT_MOTION_SIZE + 1,)
        else:
            samples, axes = observation_space.spaces["content"].shape  # type: ignore[misc]
            self.has_step = "step" in observation_space.spaces
        self.branches = nn.ModuleDict(
            {key: self._branch(axes, channels, kernel_sizes, strides, normalization) for key in MOTION_KEYS}
        )
        with torch.no_grad():
            flat = self.branches["content"](torch.zeros(1, axes, samples)).shape[1]
        self.loss_features = check_flag(loss_features, "loss_features")
        extra = 0
        if self.loss_features:
            from npst3_gym.encoder.loading import load_numpy_encoder

            encoder = load_numpy_encoder(None)
            # buffers, not parameters: frozen, and saved with the actor's weights
            weight = encoder.kernel.reshape(KERNEL_SIZE, 3, encoder.channels).transpose(2, 1, 0)  # (C, 3, k)
            self.register_buffer("encoder_weight", torch.tensor(weight.copy(), dtype=torch.float32))
            self.register_buffer("encoder_bias", torch.tensor(encoder.bias, dtype=torch.float32))
            steps = samples // 2
            upper = torch.triu_indices(steps, steps)
            self.register_buffer("upper", upper, persistent=False)
            extra = steps + int(upper.shape[1])
            self.loss_norm = nn.LayerNorm(extra)
        self.linear = nn.Sequential(nn.Linear(2 * flat + int(self.has_step) + extra, features_dim), nn.ReLU())

    def _encoder_features(self, motion_rt: torch.Tensor) -> torch.Tensor:
        """The bundled encoder's features (B, 25, C) of motions (B, 50, 3) in units of RT (RT = 1: the loss's scale)."""
        return encoder_features(motion_rt, self.encoder_weight, self.encoder_bias)

    def _loss_inputs(self, content: torch.Tensor, generated: torch.Tensor) -> torch.Tensor:
        content_features, generated_features = self._encoder_features(content), self._encoder_features(generated)
        difference = ((generated_features - content_features) ** 2).mean(dim=2)  # (B, 25)
        gram = generated_features @ generated_features.transpose(1, 2)  # (B, 25, 25)
        upper = gram[:, self.upper[0], self.upper[1]]
        return self.loss_norm(torch.cat([difference, upper], dim=1))

    @staticmethod
    def _branch(
        axes: int, channels: Sequence[int], kernel_sizes: Sequence[int], strides: Sequence[int], normalization: str
    ) -> nn.Sequential:
        layers: list[nn.Module] = []
        previous = axes
        for width, kernel, stride in zip(channels, kernel_sizes, strides, strict=True):
            padding = kernel // 2 if stride == 1 else 0
            layers += [
                nn.Conv1d(previous, width, kernel, stride=stride, padding=padding),
                nn.ReLU(),
                _norm(normalization, width),
            ]
            previous = width
        layers.append(nn.Flatten())
        return nn.Sequential(*layers)

    def forward(self, observations: dict[str, torch.Tensor] | torch.Tensor) -> torch.Tensor:
        if isinstance(observations, torch.Tensor):  # the flat layout: back into the twin branches' inputs
            content, generated, step = split_observation(observations)
            observations = {"content": content, "generated": generated, "step": step}
        parts = [self.branches[key](observations[key].transpose(1, 2)) for key in MOTION_KEYS]
        if self.has_step:
            parts.append(observations["step"].reshape(-1, 1))
        if self.loss_features:
            parts.append(self._loss_inputs(observations["content"], observations["generated"]))
        return self.linear(torch.cat(parts, dim=1))


class ScaledAdam(torch.optim.Adam):
    """Adam whose step uses ``lr_scale`` x the learning rate that SB3 sets.

    SB3's TD3 writes one learning rate into both the actor's and the critic's optimizer before
    every update; this is how the actor keeps its own (smaller) rate without changing the algorithm.
    """

    def __init__(self, params: Any, lr_scale: float = 1.0, **kwargs: Any) -> None:
        if not lr_scale >= 0:
            raise ValueError(f"lr_scale must be >= 0 (0 freezes the parameters); got {lr_scale}")
        super().__init__(params, **kwargs)
        self.lr_scale = float(lr_scale)

    def step(self, closure: Any = None) -> Any:
        rates = [group["lr"] for group in self.param_groups]
        for group in self.param_groups:
            group["lr"] *= self.lr_scale
        try:
            return super().step(closure)
        finally:
            for group, rate in zip(self.param_groups, rates, strict=True):
                group["lr"] = rate


class AnchoredActor(Actor):
    """TD3's actor as a bounded correction of a frozen anchor actor: a = clip(anchor(s) + bound * mu(s), -1, 1).

    The anchor is a copy of the actor's own network, frozen (no gradient, so TD3's update moves only the
    correction) and saved with it. It starts as *follow* (residual action 0); :func:`set_anchor` makes it a
    trained actor (``init_policy``). The correction's last layer starts at zero, so the actor starts exactly as
    its anchor, and however TD3 moves it, no action leaves the anchor's by more than ``bound`` per axis (in the
    action space's units, which span [-1, 1]): a trust region around a warm start that TD3's critic cannot
    yet judge.
    """

    def __init__(self, *args: Any, anchor_bound: float, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        if not 0 < anchor_bound <= 2:
            raise ValueError(
                f"anchor_bound must be in (0, 2] (action units: the action box is [-1, 1]); got {anchor_bound}"
            )
        self.anchor_bound = float(anchor_bound)
        self.anchor_extractor = copy.deepcopy(self.features_extractor)
        self.anchor_mu = copy.deepcopy(self.mu)
        for parameter in self.anchor_parameters():
            parameter.requires_grad_(False)
        for network in (self.anchor_mu, self.mu):
            _zero_last_layer(network)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(anchor_bound=self.anchor_bound)
        return data

    def anchor_action(self, obs: torch.Tensor) -> torch.Tensor:
        """The anchor's action alone (differentiable in the anchor's weights where they require grad)."""
        return self.anchor_mu(self.extract_features(obs, self.anchor_extractor))

    def anchor_parameters(self) -> list[nn.Parameter]:
        """The anchor's weights (frozen: TD3 never moves them; a warm start such as cloning fits them)."""
        return [*self.anchor_extractor.parameters(), *self.anchor_mu.parameters()]

    def restart_correction(self) -> None:
        """Start the correction again from the anchor's weights with a zero last layer: the actor acts as its
        anchor (after the anchor was fitted, e.g. cloned)."""
        state = self.state_dict()
        self.load_state_dict({**state, **_renamed(state, {v: k for k, v in _ANCHOR_PREFIXES.items()})})
        _zero_last_layer(self.mu)

    def forward(self, obs: torch.Tensor) -> torch.Tensor:
        with torch.no_grad():
            anchor = self.anchor_action(obs)
        correction = self.mu(self.extract_features(obs, self.features_extractor))
        return torch.clamp(anchor + self.anchor_bound * correction, -1.0, 1.0)


def set_anchor(actor: AnchoredActor, state: dict[str, torch.Tensor]) -> None:
    """Make ``state`` (a plain actor's state dict: ``features_extractor.*``, ``mu.*``) the anchor of ``actor``,
    and start its correction from the same weights with a zero last layer (so the actor acts as the anchor)."""
    with torch.no_grad():
        actor.load_state_dict({**actor.state_dict(), **_renamed(state, _ANCHOR_PREFIXES)})
    actor.restart_correction()


#: A plain actor's state-dict prefixes and the anchor's.
_ANCHOR_PREFIXES = {"features_extractor.": "anchor_extractor.", "mu.": "anchor_mu."}


def _renamed(state: dict[str, torch.Tensor], prefixes: dict[str, str]) -> dict[str, torch.Tensor]:
    """The entries of ``state`` under the keys of ``prefixes``, renamed to its values (copies)."""
    renamed = {}
    for key, value in state.items():
        prefix = next((p for p in prefixes if key.startswith(p)), None)
        if prefix is not None:
            renamed[prefixes[prefix] + key[len(prefix) :]] = value.clone()
    return renamed


def _zero_last_layer(network: nn.Module) -> None:
    with torch.no_grad():
        last = _last_linear(network)
        last.weight.zero_()
        last.bias.zero_()


class NPST3Policy(MultiInputPolicy):
    """SB3 TD3 policy for the NPST3 envs: :class:`TwinConvExtractor` and a preset (``"cpu"`` or ``"paper"``).

    Name it in a zoo config as ``policy: npst3_gym.sb3.policies.NPST3Policy`` with
    ``policy_kwargs: {preset: paper}``. Extra keywords: ``normalization`` (overrides the
    preset's), ``final_layer_init`` (uniform +-value for the last actor and critic layers, or
    None), ``actor_lr_scale`` (the actor's learning rate / the critic's), ``afterstate_critic``
    (:class:`AfterstateCritic`), ``reward_critic`` (:class:`~npst3_gym.sb3.critics.RewardCritic`: the
    known step reward plus a learned afterstate value; configure it from the env before training),
    ``pessimistic_actor`` (with ``reward_critic``: the actor climbs the minimum of the critic's ``n_critics``
    learned heads, not the first one),
    ``anchor_bound`` (:class:`AnchoredActor`: the actor a bounded correction of a frozen anchor, the
    ``init_policy`` or following).
    """

    def __init__(
        self,
        observation_space: spaces.Dict,
        action_space: spaces.Box,
        lr_schedule: Any,
        preset: str = "cpu",
        normalization: str | None = None,
        final_layer_init: float | str | None = "preset",
        actor_lr_scale: float | None = None,
        afterstate_critic: bool = False,
        reward_critic: bool = False,
        anchor_bound: float | None = None,
        pessimistic_actor: bool = False,
        **kwargs: Any,
    ) -> None:
        if preset not in PRESETS:
            raise ValueError(f"unknown preset {preset!r}; choose one of {list(PRESETS)}")
        settings = PRESETS[preset]
        extractor_kwargs = dict(settings["features_extractor_kwargs"])
        extractor_kwargs.update(kwargs.pop("features_extractor_kwargs", None) or {})
        if normalization is not None:
            extractor_kwargs["normalization"] = normalization
        kwargs.setdefault("net_arch", settings["net_arch"])
        kwargs.setdefault("features_extractor_class", TwinConvExtractor)
        self.preset = preset
        self.afterstate_critic = check_flag(afterstate_critic, "afterstate_critic")
        has_step = "step" in getattr(observation_space, "spaces", {}) or observation_space.shape == (
            FLAT_MOTION_SIZE + 1,
        )
        self.reward_critic = check_flag(reward_critic, "reward_critic")
        for name, wanted in (("afterstate_critic", self.afterstate_critic), ("reward_critic", self.reward_critic)):
            if wanted and not has_step:
                raise ValueError(f"{name} needs the time feature (time_feature=True) and residual actions")
        self.pessimistic_actor = check_flag(pessimistic_actor, "pessimistic_actor")
        if self.pessimistic_actor and not self.reward_critic:
            raise ValueError("pessimistic_actor is an option of the reward critic: add reward_critic: true")
        self.anchor_bound = None if anchor_bound is None else float(anchor_bound)
        self.final_layer_init = settings["final_layer_init"] if final_layer_init == "preset" else final_layer_init
        self.actor_lr_scale = float(settings["actor_lr_scale"] if actor_lr_scale is None else actor_lr_scale)
        super().__init__(
            observation_space, action_space, lr_schedule, features_extractor_kwargs=extractor_kwargs, **kwargs
        )

    def _build(self, lr_schedule: Any) -> None:
        super()._build(lr_schedule)
        if self.final_layer_init is not None:
            bound = float(self.final_layer_init)
            # an anchored actor's correction keeps its zero start (the actor acts as its anchor)
            actors = [] if isinstance(self.actor, AnchoredActor) else [_last_linear(self.actor.mu)]
            last_layers = actors + [_last_linear(q) for q in self.critic.q_networks]
            for layer in last_layers:
                nn.init.uniform_(layer.weight, -bound, bound)
                nn.init.uniform_(layer.bias, -bound, bound)
            self.actor_target.load_state_dict(self.actor.state_dict())
            self.critic_target.load_state_dict(self.critic.state_dict())
        if self.actor_lr_scale != 1.0:
            self.actor.optimizer = ScaledAdam(
                self.actor.parameters(), lr_scale=self.actor_lr_scale, lr=lr_schedule(1), **self.optimizer_kwargs
            )

    def make_actor(self, features_extractor: BaseFeaturesExtractor | None = None) -> Actor:
        if self.anchor_bound is None:
            return super().make_actor(features_extractor)
        actor_kwargs = self._update_features_extractor(self.actor_kwargs, features_extractor)
        return AnchoredActor(**actor_kwargs, anchor_bound=self.anchor_bound).to(self.device)

    def make_critic(self, features_extractor: BaseFeaturesExtractor | None = None) -> ContinuousCritic:
        if not (self.afterstate_critic or self.reward_critic):
            return super().make_critic(features_extractor)
        critic_kwargs = self._update_features_extractor(self.critic_kwargs, features_extractor)
        if self.reward_critic:
            return RewardCritic(**critic_kwargs, pessimistic_actor=self.pessimistic_actor).to(self.device)
        return AfterstateCritic(**critic_kwargs).to(self.device)

    def _get_constructor_parameters(self) -> dict[str, Any]:
        data = super()._get_constructor_parameters()
        data.update(
            preset=self.preset,
            final_layer_init=self.final_layer_init,
            actor_lr_scale=self.actor_lr_scale,
            afterstate_critic=self.afterstate_critic,
            reward_critic=self.reward_critic,
            anchor_bound=self.anchor_bound,
            pessimistic_actor=self.pessimistic_actor,
        )
        return data


def _last_linear(module: nn.Module) -> nn.Linear:
    layers = [m for m in module.modules() if isinstance(m, nn.Linear)]
    return layers[-1]


def scalable_actor_optimizer(model: Any) -> Any:
    """The actor's optimizer as a :class:`~npst3_gym.sb3.policies.ScaledAdam` (its rate can be scaled, 0 freezes)."""
    actor = model.policy.actor
    if not isinstance(actor.optimizer, ScaledAdam):
        state, rate = actor.optimizer.state_dict(), actor.optimizer.param_groups[0]["lr"]
        actor.optimizer = ScaledAdam(actor.parameters(), lr_scale=1.0, lr=rate, **model.policy.optimizer_kwargs)
        actor.optimizer.load_state_dict(state)
    return actor.optimizer


def follow_start(model: Any) -> Any:
    """Make a TD3 model's actor follow the content (residual action 0: its last layer zero), targets too; an
    :class:`AnchoredActor`'s anchor too."""
    _zero_last_layer(model.policy.actor.mu)
    if isinstance(model.policy.actor, AnchoredActor):
        _zero_last_layer(model.policy.actor.anchor_mu)
    model.policy.actor_target.load_state_dict(model.policy.actor.state_dict())
    return model
