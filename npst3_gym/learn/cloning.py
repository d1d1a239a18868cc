"""Style policies cloned from the direct optimiser: behaviour cloning with DAgger-style relabelling.

The optimiser (:mod:`npst3_gym.learn.optimize`) gives the best 49 steps for a content; cloning teaches
an SB3 TD3 actor (:class:`npst3_gym.sb3.policies.NPST3Policy`, residual actions + time feature) to
produce them from the env's observation, by regression (mean squared error on the actions).

A cloned policy drifts into states the optimiser never visited, so each DAgger round rolls the
current actor out on new contents, takes the state it reached after k samples, asks the optimiser
for the best continuation from there (``optimize_windows(prefix_mm=..., prefix_samples=k)``),
and adds those states and labels to the data set before training again.

Everything is batched: observations of B episodes x 49 steps are built at once
(:func:`episode_observations`), rollouts step B episodes together. The actor stays a stock SB3
TD3 actor, so the result saves as an SB3 zip and as a small actor file, and TD3 can fine-tune it.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from npst3_gym.core.content import VALIDATION_SEED, cloning_seed, training_contents
from npst3_gym.core.losses import LossOptions, LossWeights, ProfileName, resolve_loss
from npst3_gym.core.motion import ACTION_BOUND_MM, EPISODE_STEPS, RT_MM, WINDOW_SAMPLES
from npst3_gym.core.names import OPTIMIZE_ITERATIONS
from npst3_gym.encoder import load_encoder
from npst3_gym.envs.episodes import window_returns
from npst3_gym.learn.optimize import optimize_windows
from npst3_gym.learn.rollout import rollout


def episode_observations(
    content_mm: NDArray[np.float64], generated_mm: NDArray[np.float64]
) -> dict[str, NDArray[np.float32]]:
    """The residual-mode observations (with time feature) of every step of B episodes: (B * 49, ...) arrays.

    Step n = 1..49 sees content[0 : n + 1] and generated[0 : n], as :func:`npst3_gym.core.stepping.observation`.
    """
    n = np.arange(1, WINDOW_SAMPLES)[:, None, None]  # (49, 1, 1)
    t = np.arange(WINDOW_SAMPLES)[None, :, None]
    content = np.where(t <= n, content_mm[:, None] / RT_MM, 0.0)  # (B, 49, 50, 3)
    generated = np.where(t < n, np.clip(generated_mm[:, None] / RT_MM, -1.0, 1.0), 0.0)
    step = np.broadcast_to(((n[:, 0] - 1) / EPISODE_STEPS)[None], (content_mm.shape[0], EPISODE_STEPS, 1))
    return {
        "content": content.reshape(-1, WINDOW_SAMPLES, 3).astype(np.float32),
        "generated": generated.reshape(-1, WINDOW_SAMPLES, 3).astype(np.float32),
        "step": step.reshape(-1, 1).astype(np.float32),
    }


def residual_actions(content_mm: NDArray[np.float64], generated_mm: NDArray[np.float64]) -> NDArray[np.float32]:
    """The residual actions (B * 49, 3) in [-1, 1] that make the env reproduce each generated step."""
    steps = np.diff(generated_mm, axis=1)
    follow = content_mm[:, 1:] - generated_mm[:, :-1]
    return np.clip((steps - follow) / ACTION_BOUND_MM, -1.0, 1.0).reshape(-1, 3).astype(np.float32)


@dataclass
class Dataset:
    """Observations and action labels for cloning."""

    observations: dict[str, NDArray[np.float32]] = field(default_factory=dict)
    actions: NDArray[np.float32] = field(default_factory=lambda: np.zeros((0, 3), np.float32))

    def add(self, observations: dict[str, NDArray[np.float32]], actions: NDArray[np.float32]) -> None:
        """Append samples."""
        for key, value in observations.items():
            self.observations[key] = (
                np.concatenate([self.observations[key], value]) if key in self.observations else value
            )
        self.actions = np.concatenate([self.actions, actions])

    def __len__(self) -> int:
        return int(self.actions.shape[0])


def fit_actor(
    actor: Any, data: Dataset, *, epochs: int = 20, batch_size: int = 256, learning_rate: float = 1e-3, seed: int = 0
) -> list[float]:
    """Regress the actor's actions on the labels (MSE, Adam); returns the mean loss of each epoch."""
    generator = torch.Generator().manual_seed(seed)
    tensors = {key: torch.as_tensor(value) for key, value in data.observations.items()}
    labels = torch.as_tensor(data.actions)
    optimizer = torch.optim.Adam(actor.parameters(), lr=learning_rate)
    actor.train()
    losses = []
    for _ in range(epochs):
        order = torch.randperm(len(data), generator=generator)
        total = 0.0
        for start in range(0, len(data), batch_size):
            index = order[start : start + batch_size]
            predicted = actor({key: value[index] for key, value in tensors.items()})
            loss = torch.nn.functional.mse_loss(predicted, labels[index])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item() * len(index)
        losses.append(total / len(data))
    actor.eval()
    return losses


def rollout_actor(actor: Any, content_mm: NDArray[np.float64]) -> NDArray[np.float64]:
    """Run the actor (residual mode, time feature) on B contents at once on the point body; (B, 50, 3) mm.

    An actor trained on the flat observation layout (``FlatObservation``) gets its observations flattened."""
    run = actor
    if not hasattr(getattr(actor, "observation_space", None), "spaces"):

        def run(observation: dict[str, torch.Tensor]) -> torch.Tensor:
            batch = observation["content"].shape[0]
            parts = [
                observation[key].reshape(batch, -1) for key in ("content", "generated", "step") if key in observation
            ]
            return actor(torch.cat(parts, dim=1))

    with torch.no_grad():
        return rollout(run, torch.as_tensor(np.asarray(content_mm, dtype=np.float64))).numpy()


def teacher_labels(
    content_mm: NDArray[np.float64],
    style_mm: NDArray[np.float64],
    *,
    prefix_mm: NDArray[np.float64] | None = None,
    prefix_samples: NDArray[np.int64] | None = None,
    iterations: int = OPTIMIZE_ITERATIONS,
    encoder: Any = None,
    chunk: int = 64,
    profile: ProfileName | str | None = None,
) -> tuple[dict[str, NDArray[np.float32]], NDArray[np.float32], NDArray[np.float64]]:
    """Optimiser motions for B contents (optionally continuing fixed prefixes) and the cloning samples of
    their free steps: (observations, actions, episode losses); ``profile``: the loss profile the optimiser
    minimises (default ``faithful``)."""
    motions, losses = [], []
    for start in range(0, content_mm.shape[0], chunk):
        part = slice(start, start + chunk)
        kwargs: dict[str, Any] = {}
        if prefix_mm is not None and prefix_samples is not None:
            kwargs = {"prefix_mm": prefix_mm[part], "prefix_samples": prefix_samples[part]}
        result = optimize_windows(
            content_mm[part], style_mm, encoder=encoder, iterations=iterations, profile=profile, **kwargs
        )
        motions.append(result.generated_mm)
        losses.append(result.episode_loss)
    generated = np.concatenate(motions)
    observations = episode_observations(content_mm, generated)
    actions = residual_actions(content_mm, generated)
    keep = np.ones((content_mm.shape[0], EPISODE_STEPS), dtype=bool)
    if prefix_samples is not None:
        keep = np.arange(1, WINDOW_SAMPLES)[None, :] >= np.asarray(prefix_samples)[:, None]  # free steps only
    mask = keep.reshape(-1)
    return {key: value[mask] for key, value in observations.items()}, actions[mask], np.concatenate(losses)


def clone_style(
    model: Any,
    style_mm: NDArray[np.float64],
    *,
    episodes: int = 256,
    dagger_rounds: int = 2,
    dagger_episodes: int = 96,
    prefixes: tuple[int, ...] = (8, 20, 32),
    epochs: int = 20,
    iterations: int = OPTIMIZE_ITERATIONS,
    seed: int = 0,
    encoder: Any = None,
    data: Dataset | None = None,
    first_round: int = 0,
    on_round: Callable[[int, Dataset, list[float]], None] | None = None,
    profile: ProfileName | str | None = None,
) -> Dataset:
    """Clone the optimiser into ``model``'s actor (an SB3 TD3 model with NPST3Policy), with DAgger rounds.

    Round 0 labels ``episodes`` training contents; each later round rolls the actor out on
    ``dagger_episodes`` new contents and relabels the states after each of ``prefixes`` samples.
    ``on_round(round, data, epoch_losses)`` is called after each round's training (checkpoints).
    An interrupted run resumes with its saved model, ``data`` and the next ``first_round``.
    """
    actor = model.policy.actor
    data = data or Dataset()
    for round_index in range(first_round, dagger_rounds + 1):
        if round_index == 0:
            contents = training_contents(episodes, cloning_seed(seed, 0))
            observations, actions, _ = teacher_labels(
                contents, style_mm, iterations=iterations, encoder=encoder, profile=profile
            )
        else:
            contents = training_contents(dagger_episodes, cloning_seed(seed, round_index))
            visited = rollout_actor(actor, contents)
            repeated = np.repeat(contents, len(prefixes), axis=0)
            starts = np.tile(np.asarray(prefixes, dtype=np.int64), dagger_episodes)
            observations, actions, _ = teacher_labels(
                repeated,
                style_mm,
                prefix_mm=np.repeat(visited, len(prefixes), axis=0),
                prefix_samples=starts,
                iterations=iterations,
                encoder=encoder,
                profile=profile,
            )
        data.add(observations, actions)
        losses = fit_actor(actor, data, epochs=epochs, seed=seed + round_index)
        model.policy.actor_target.load_state_dict(actor.state_dict())
        if on_round is not None:
            on_round(round_index, data, losses)
    return data


@dataclass
class Validation:
    """Mean returns of follow and optimize on fixed validation contents, to score an actor as it trains."""

    contents: NDArray[np.float64]
    style_mm: NDArray[np.float64]
    follow: float
    optimize: float
    options: LossOptions = field(default_factory=LossOptions)
    weights: LossWeights = field(default_factory=LossWeights)

    @staticmethod
    def returns(
        generated_mm: NDArray[np.float64],
        contents: NDArray[np.float64],
        style_mm: NDArray[np.float64],
        options: LossOptions | None = None,
        weights: LossWeights | None = None,
    ) -> float:
        """Mean return of motions for their contents (bundled encoder; the faithful loss unless ``options`` /
        ``weights``)."""
        return float(window_returns(generated_mm, contents, style_mm, load_encoder(None), options, weights).mean())

    @classmethod
    def prepare(
        cls,
        style_mm: NDArray[np.float64],
        count: int = 16,
        seed: int = VALIDATION_SEED,
        iterations: int = OPTIMIZE_ITERATIONS,
        options: LossOptions | None = None,
        profile: ProfileName | str | None = None,
    ) -> Validation:
        """Optimise the validation contents once under ``profile`` (``options`` overriding its options)."""
        weights, opts = resolve_loss(profile, None, options)
        contents = training_contents(count, seed)
        best = optimize_windows(contents, style_mm, iterations=iterations, weights=weights, options=opts).generated_mm
        follow = cls.returns(contents, contents, style_mm, opts, weights)
        return cls(contents, style_mm, follow, cls.returns(best, contents, style_mm, opts, weights), opts, weights)

    def rate(self, motions_mm: NDArray[np.float64]) -> tuple[float, float]:
        """(mean return, gain) of motions (16, 50, 3) mm generated for the validation contents."""
        value = self.returns(motions_mm, self.contents, self.style_mm, self.options, self.weights)
        return value, (value - self.follow) / (self.optimize - self.follow)

    def score(self, actor: Any) -> tuple[float, float]:
        """(mean return, gain) of an actor (residual mode, time feature) on the validation contents."""
        return self.rate(rollout_actor(actor, self.contents))
