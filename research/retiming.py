"""Re-timing a content: playing its path faster or slower, so that a style's duration can be transferred.

The index-aligned terms of the NPST3 loss tie generated sample n to content sample n, so a motion that follows
the content keeps the content's timing. Acted emotions differ in timing as much as in shape: on the ground-truth
benchmark an angry version of an action is over sooner than the normal one (and then stands still), a sad one
takes longer. :func:`retime` plays a window at another speed and :func:`retiming_factor` picks the speed at which
the content's step sizes are distributed most like the style's (the ``velocity="distribution"`` term's own
measure). It needs the whole content window: offline only.

A study, not a product feature: the ground-truth benchmark measured it and dropped it (research/results/
transfer_findings.md, "Re-timing"). Even re-timed to the truth's own step sizes, a content reads as the intended
emotion little more often than the content itself. Pure numpy.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.losses import distribution_velocity_loss
from npst3_gym.core.motion import ACTION_BOUND_MM, WINDOW_SAMPLES

#: The playback speeds :func:`retiming_factor` chooses from: 1/2 to 2 times the content's own, evenly on a log
#: scale (1 among them: a content already timed like the style keeps its timing).
RETIMING_FACTORS: NDArray[np.float64] = np.geomspace(0.5, 2.0, 25)


def retime(motion_mm: ArrayLike, factor: float | ArrayLike) -> NDArray[np.float64]:
    """The motion played ``factor`` times as fast: sample t of the result is the motion at time ``factor * t``
    (linear interpolation between samples), held at the last sample once that time is past the end.

    Args:
        motion_mm: (T, 3) or (B, T, 3) positions (mm), evenly sampled.
        factor: playback speed (> 0): 2 covers the path in half the time and then stands still; 0.5 covers the
            first half of it in the same time. One number, or (B,) for a batch.

    Returns:
        The re-timed motions, the shape of ``motion_mm`` (mm); ``factor`` 1 returns a copy.
    """
    motion = np.asarray(motion_mm, dtype=np.float64)
    if motion.ndim not in (2, 3) or motion.shape[-1] != 3 or motion.shape[-2] < 1:
        raise ValueError(f"motion_mm must have shape (T, 3) or (B, T, 3); got {motion.shape}")
    batch = motion if motion.ndim == 3 else motion[None]
    factors = np.broadcast_to(np.asarray(factor, dtype=np.float64), (batch.shape[0],))
    if not np.all(np.isfinite(factors) & (factors > 0)):
        raise ValueError(f"factor must be a finite playback speed > 0; got {factor!r}")
    samples = batch.shape[-2]
    times = np.minimum(factors[:, None] * np.arange(samples), samples - 1)  # (B, T) in samples
    before = np.floor(times).astype(int)
    after = np.minimum(before + 1, samples - 1)
    weight = (times - before)[..., None]
    rows = np.arange(batch.shape[0])[:, None]
    out = (1 - weight) * batch[rows, before] + weight * batch[rows, after]
    return out if motion.ndim == 3 else out[0]


def retiming_factor(
    content_mm: ArrayLike,
    style_mm: ArrayLike,
    factors: ArrayLike = RETIMING_FACTORS,
    *,
    step_bound_mm: float = ACTION_BOUND_MM,
) -> NDArray[np.float64]:
    """The playback speed of each content at which its step sizes are distributed most like its style's.

    Args:
        content_mm, style_mm: (T, 3) or (B, T, 3) windows (mm); a single style is shared by the batch.
        factors: the speeds to choose from (> 0; default :data:`RETIMING_FACTORS`).
        step_bound_mm: speeds that would make a step longer than this on some axis (mm; default the action
            bound, 0.1 RT) are left out, unless no speed qualifies: then the slowest one is taken.

    Returns:
        () for one content, else (B,): the chosen factor of each (a value of ``factors``).
    """
    content = np.asarray(content_mm, dtype=np.float64)
    style = np.asarray(style_mm, dtype=np.float64)
    candidates = np.asarray(factors, dtype=np.float64).ravel()
    if candidates.size == 0 or not np.all(np.isfinite(candidates) & (candidates > 0)):
        raise ValueError(f"factors must be finite playback speeds > 0; got {factors!r}")
    batch = content if content.ndim == 3 else content[None]
    cost = np.empty((batch.shape[0], candidates.size))
    for k, factor in enumerate(candidates):
        played = retime(batch, factor)
        too_fast = np.abs(np.diff(played, axis=-2)).max(axis=(-2, -1)) > step_bound_mm + 1e-9
        distance = distribution_velocity_loss(played, style if style.ndim == 3 else style[None], played.shape[-2])
        cost[:, k] = np.where(too_fast, np.inf, distance)
    best = candidates[np.argmin(cost, axis=1)]
    none_fit = ~np.isfinite(cost).any(axis=1)
    best = np.where(none_fit, candidates.min(), best)
    return best if content.ndim == 3 else best[0]


def retime_to_style(content_mm: ArrayLike, style_mm: ArrayLike) -> NDArray[np.float64]:
    """The contents re-timed to their styles' step sizes (:func:`retime` at :func:`retiming_factor`); (50, 3) or
    (B, 50, 3) windows in mm."""
    content = np.asarray(content_mm, dtype=np.float64)
    if content.shape[-2:] != (WINDOW_SAMPLES, 3):
        raise ValueError(f"content_mm must be (50, 3) or (B, 50, 3) windows; got {content.shape}")
    return retime(content, retiming_factor(content, style_mm))


def warp_to_speeds(
    content_mm: ArrayLike, target_mm: ArrayLike, *, iterations: int = 300, max_rate: float = 3.0
) -> NDArray[np.float64]:
    """The contents played along their own paths with a free, monotone timing: the playback rate of each of the 49
    steps (0 to ``max_rate`` content samples per sample) is fitted by Adam so that the sorted speeds and sorted
    acceleration magnitudes of the played motion match the target's (a 1-D Wasserstein-2 distance each). Past the
    content's end the motion holds it.

    Args:
        content_mm, target_mm: (B, 50, 3) windows (mm).
        iterations: Adam steps (step size 0.1 on the rates' logits, from rate 1).
        max_rate: the fastest playback (content samples per sample).

    Returns:
        (B, 50, 3) the warped contents (mm).
    """
    import torch

    content = torch.as_tensor(np.asarray(content_mm, dtype=np.float64))
    target = torch.as_tensor(np.asarray(target_mm, dtype=np.float64))
    last = content.shape[1] - 1

    def play(times: torch.Tensor) -> torch.Tensor:
        times = times.clamp(0, last)
        before = times.floor().long().clamp(max=last - 1)
        weight = (times - before)[..., None]

        def at(index: torch.Tensor) -> torch.Tensor:
            return torch.gather(content, 1, index[..., None].expand(-1, -1, 3))

        return (1 - weight) * at(before) + weight * at(before + 1)

    def sorted_kinematics(motion: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        speed = torch.diff(motion, dim=1).norm(dim=-1)
        acceleration = torch.diff(motion, n=2, dim=1).norm(dim=-1)
        return torch.sort(speed, dim=1).values, torch.sort(acceleration, dim=1).values

    target_speed, target_acceleration = sorted_kinematics(target)
    logits = torch.full((content.shape[0], last), float(np.log(1 / (max_rate - 1))), dtype=torch.float64)
    logits.requires_grad_(True)
    optimiser = torch.optim.Adam([logits], lr=0.1)
    for _ in range(iterations):
        rates = torch.sigmoid(logits) * max_rate
        times = torch.cat([torch.zeros(content.shape[0], 1, dtype=content.dtype), rates.cumsum(1)], dim=1)
        speed, acceleration = sorted_kinematics(play(times))
        loss = ((speed - target_speed) ** 2).mean(1) + ((acceleration - target_acceleration) ** 2).mean(1)
        optimiser.zero_grad()
        loss.sum().backward()
        optimiser.step()
    with torch.no_grad():
        rates = torch.sigmoid(logits) * max_rate
        times = torch.cat([torch.zeros(content.shape[0], 1, dtype=content.dtype), rates.cumsum(1)], dim=1)
        return play(times).numpy()
