"""The one episode loop: run an NPST3 env to the end of its window and keep what every caller needs.

Evaluation, stylization, the scripts and the tests all run episodes through :func:`run_episode`,
so a policy is scored the same way everywhere.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.losses import TERMS
from npst3_gym.core.motion import ACTION_BOUND_MM

#: Chooses an action from the newest observation and info (``info["generated_mm"]`` is the motion so far).
Act = Callable[[dict[str, NDArray[np.float32]], Mapping[str, Any]], Any]


@dataclass(frozen=True)
class EpisodeRecord:
    """One finished episode.

    Attributes:
        content_mm: the content (50, 3), mm.
        generated_mm: the executed motion (50, 3), mm.
        rewards: the reward of each step (49,).
        episode_return: the sum of the rewards (summed step by step, as an SB3 Monitor does).
        weighted_terms: each weighted loss term summed over the episode (5,), in
            :data:`~npst3_gym.core.losses.TERMS` order.
        end_error_mm, mean_position_error_mm: distance of the last / of every generated sample from the content's.
        tracking_errors_mm: per step, the distance between commanded and executed point (robots; empty otherwise).
    """

    content_mm: NDArray[np.float64]
    generated_mm: NDArray[np.float64]
    rewards: NDArray[np.float64]
    episode_return: float
    weighted_terms: NDArray[np.float64]
    end_error_mm: float
    mean_position_error_mm: float
    tracking_errors_mm: NDArray[np.float64]

    @property
    def mean_tracking_error_mm(self) -> float:
        """The mean tracking error (mm); 0 on the kinematic body."""
        return float(self.tracking_errors_mm.mean()) if self.tracking_errors_mm.size else 0.0


def run_episode(
    env: Any,
    act: Act,
    *,
    content: NDArray[np.float64] | None = None,
    start: NDArray[np.float64] | None = None,
    seed: int | None = None,
) -> EpisodeRecord:
    """Reset ``env`` (with ``content`` (50, 3) mm and ``start`` (3,) mm if given) and step it with ``act``
    until the episode ends; returns its :class:`EpisodeRecord`."""
    options: dict[str, Any] = {}
    if content is not None:
        options["content"] = content
    if start is not None:
        options["start"] = start
    obs, info = env.reset(seed=seed, options=options or None)
    weights = env.unwrapped.weights.as_array()
    total, weighted, rewards, tracking = 0.0, np.zeros(len(TERMS)), [], []
    done = False
    while not done:
        obs, reward, terminated, truncated, info = env.step(act(obs, info))
        total += reward
        rewards.append(reward)
        weighted += weights * np.array([info["loss_terms"][t] for t in TERMS])
        if "tracking_error_mm" in info:
            tracking.append(info["tracking_error_mm"])
        done = terminated or truncated
    generated = info["generated_mm"]
    content_mm = env.unwrapped.content_mm
    errors = np.linalg.norm(generated - content_mm[: len(generated)], axis=1)
    return EpisodeRecord(
        content_mm=content_mm.copy(),
        generated_mm=generated,
        rewards=np.asarray(rewards, dtype=np.float64),
        episode_return=float(total),
        weighted_terms=weighted,
        end_error_mm=float(errors[-1]),
        mean_position_error_mm=float(errors.mean()),
        tracking_errors_mm=np.asarray(tracking, dtype=np.float64),
    )


def policy_act(policy: Any) -> Act:
    """The act of a style policy (anything with ``act(obs)``, or SB3's ``predict``)."""
    if hasattr(policy, "act"):
        return lambda obs, info: policy.act(obs)
    return lambda obs, info: policy.predict(obs, deterministic=True)[0]


def track(target_mm: NDArray[np.float64]) -> Act:
    """Absolute-mode actions that command each next point of ``target_mm`` (50, 3) from wherever the body is;
    ``track(content)`` follows the content (the baseline every style policy is measured against)."""

    def act(obs: Any, info: Mapping[str, Any]) -> NDArray[np.float64]:
        generated = info["generated_mm"]
        step = target_mm[len(generated)] - generated[-1]
        return np.clip(step / ACTION_BOUND_MM, -1.0, 1.0)

    return act


def follow_act(env: Any) -> Act:
    """The env's own follow-the-content action, in its action mode (zero in residual mode)."""
    return lambda obs, info: env.unwrapped.follow_action()
