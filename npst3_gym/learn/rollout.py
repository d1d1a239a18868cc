"""The torch twin of one episode on the kinematic body: the stepping rule of
:mod:`npst3_gym.core.stepping` for B episodes at once, differentiable with respect to the actor."""

from __future__ import annotations

from collections.abc import Callable

import torch

from npst3_gym.core.motion import ACTION_BOUND_MM, EPISODE_STEPS, RT_MM, WINDOW_SAMPLES
from npst3_gym.core.stepping import ACTION_MODES


def rollout(
    actor: Callable[[dict[str, torch.Tensor]], torch.Tensor],
    content_mm: torch.Tensor,
    *,
    action_mode: str = "residual",
    time_feature: bool = True,
    start_mm: torch.Tensor | None = None,
) -> torch.Tensor:
    """Run an actor on B contents (B, 50, 3) mm on the point body; the generated motions (B, 50, 3) mm.

    Differentiable with respect to the actor's weights (wrap in ``torch.no_grad()`` to only run it).
    The motion is computed in ``content_mm``'s dtype, the observations in float32 as the envs give them.
    ``start_mm`` (B, 3): where each motion starts (default: the content's first point, as the envs).
    """
    if action_mode not in ACTION_MODES:
        raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}; got {action_mode!r}")
    if content_mm.ndim != 3 or content_mm.shape[1:] != (WINDOW_SAMPLES, 3):
        raise ValueError(f"content_mm must have shape (B, 50, 3); got {tuple(content_mm.shape)}")
    batch = content_mm.shape[0]
    time = torch.arange(WINDOW_SAMPLES)[None, :, None]
    content_obs = (content_mm / RT_MM).float()
    points = [content_mm[:, 0] if start_mm is None else start_mm.to(content_mm.dtype)]
    for n in range(1, WINDOW_SAMPLES):
        known = torch.clamp(torch.stack(points, dim=1) / RT_MM, -1.0, 1.0).float()
        observation = {
            "content": torch.where(time <= n, content_obs, 0.0),
            "generated": torch.cat([known, known.new_zeros(batch, WINDOW_SAMPLES - n, 3)], dim=1),
        }
        if time_feature:
            observation["step"] = torch.full((batch, 1), (n - 1) / EPISODE_STEPS)
        step = torch.clamp(actor(observation), -1.0, 1.0).to(content_mm.dtype) * ACTION_BOUND_MM
        previous = points[-1]
        if action_mode == "residual":
            step = torch.clamp(content_mm[:, n] - previous + step, -ACTION_BOUND_MM, ACTION_BOUND_MM)
        points.append(torch.clamp(previous + step, -RT_MM, RT_MM))
    return torch.stack(points, dim=1)
