"""Offline stylization of a content motion of any length, by direct optimisation or by a trained policy.

A motion longer than one window is cut into consecutive 5-s windows that share their boundary
sample: window k covers samples 49k .. 49k + 49, and its generated motion starts where the
previous window's ended, so the result has no jump at the joins (every step stays within the
action bound); the end-position constraint pulls each window's end back to the content. Each
window is moved to start at the origin for the loss (the motion frame is +-RT) and moved back.
A motion shorter than a window is padded with its last value and trimmed back.

Methods:

- ``optimize``: direct optimisation of each window's 49 steps (:mod:`npst3_gym.learn.optimize`);
  no training needed, the offline best the reward allows.
- ``policy``: a trained TD3 style policy (:mod:`npst3_gym.sb3.style_policy`) run in closed loop on a
  body — the kinematic ``point``, or ``panda``/``teo`` in PyBullet, where the result is the
  executed end-effector path (each window executed from the robot's home-centred frame; the arm
  settles at the window's start first).

``strength`` in [0, 1] blends the stylized motion's deviation from the content:
``content + strength * (stylized - content)`` (1 = the paper's loss weights, 0 = the content).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Literal, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.losses import STYLIZE_PROFILE, ProfileName, loss_profile
from npst3_gym.core.motion import EPISODE_STEPS as SPAN
from npst3_gym.core.motion import RATE_HZ, RT_MM, WINDOW_SAMPLES, pad, resample, validate_motion
from npst3_gym.core.names import ENV_BY_ROBOT, OPTIMIZE_ITERATIONS, Robot, check_robot
from npst3_gym.encoder.loading import EncoderSource
from npst3_gym.envs.episode import policy_act, run_episode
from npst3_gym.envs.episodes import window_returns
from npst3_gym.motions.styles import StyleSource, load_style
from npst3_gym.sb3.style_policy import PolicySource, load_policy

#: How :func:`stylize` makes the motion: direct optimisation under the loss, or a trained policy.
Method: TypeAlias = Literal["optimize", "policy"]
METHODS: tuple[Method, ...] = ("optimize", "policy")
#: Stylizes one window: (content (50, 3) from the origin, start point (3,)) -> generated (50, 3), mm.
WindowStylizer = Callable[[NDArray[np.float64], NDArray[np.float64]], NDArray[np.float64]]


def stylize(
    content_mm: ArrayLike,
    style: StyleSource = "happy",
    *,
    method: Method = "optimize",
    policy: PolicySource | None = None,
    robot: Robot = "point",
    rate_hz: float | None = None,
    strength: float = 1.0,
    encoder: EncoderSource = None,
    iterations: int = OPTIMIZE_ITERATIONS,
    progress: bool = False,
    profile: ProfileName | str | None = None,
) -> NDArray[np.float64]:
    """Stylize a content motion (N, 3) in mm; returns the stylized motion (N', 3) in mm at 10 Hz.

    Args:
        content_mm: (N >= 2, 3) positions in mm, at 10 Hz unless ``rate_hz`` says otherwise
            (then it is resampled to 10 Hz first, and the result has the resampled length).
        style: a bundled style name, a demo file, or a (50, 3) window in mm (see ``load_style``).
        method: ``"optimize"`` or ``"policy"`` (see the module docstring).
        policy: for ``policy``: a StylePolicy, an actor ``.pt`` or SB3 ``.zip``; default: the
            bundled policy of ``style``.
        robot: the body the policy runs on (``point``, ``panda``, ``teo``); ``optimize`` ignores it.
        rate_hz: the content's sampling rate (Hz), if not 10 Hz.
        strength: 0 (the content) .. 1 (full style).
        encoder: None (bundled), a path, or an Encoder (the loss's encoder).
        iterations: optimiser iterations per window (``optimize``).
        progress: show a progress bar over the windows (over the iterations when there is one window).
        profile: the loss profile ``optimize`` minimises (:data:`npst3_gym.core.losses.PROFILES`; default
            :data:`npst3_gym.core.losses.STYLIZE_PROFILE`); ``policy`` runs the policy as it was trained.
    """
    loss = loss_profile(STYLIZE_PROFILE if profile is None else profile)
    if method not in METHODS:
        raise ValueError(f"method must be one of {list(METHODS)}; got {method!r}")
    check_robot(robot)
    if not (isinstance(strength, (int, float)) and 0.0 <= strength <= 1.0):
        raise ValueError(f"strength must be a number in [0, 1]; got {strength!r}")
    if isinstance(iterations, bool) or not isinstance(iterations, (int, np.integer)) or iterations < 1:
        raise ValueError(f"iterations must be a whole number >= 1 (optimiser steps per window); got {iterations!r}")
    content = validate_motion(content_mm, name="content_mm", min_samples=2)
    if rate_hz is not None and rate_hz != RATE_HZ:
        content = resample(content, rate_hz=rate_hz)
    style_window = load_style(style)
    if method == "optimize":
        from npst3_gym.learn.optimize import optimize_windows

        one_window = _window_layout(len(content))[0] == 1  # no bar over windows: show the iterations instead

        def window_stylizer(window: NDArray[np.float64], start: NDArray[np.float64]) -> NDArray[np.float64]:
            result = optimize_windows(
                window,
                style_window,
                encoder=encoder,
                profile=loss,
                iterations=iterations,
                start_mm=start,
                progress=progress and one_window,
            )
            return result.generated_mm[0]

        stylized = stylize_windows(content, window_stylizer, progress=progress)
    else:
        if policy is None:
            if not isinstance(style, str):
                raise ValueError("method='policy' needs policy=... when the style is not a bundled style name")
            policy = style
        with PolicyRunner(policy, style_window, robot=robot, encoder=encoder) as runner:
            stylized = stylize_windows(content, runner, progress=progress)
    return content + float(strength) * (stylized - content)


def _window_layout(samples: int) -> tuple[int, int]:
    """(windows, padded length) of a motion of ``samples`` cut into shared-boundary windows."""
    windows = max(1, int(np.ceil((samples - 1) / SPAN)))
    return windows, windows * SPAN + 1


#: Seconds per window on a quiet 2-core x86_64 machine with one torch thread (docs/performance.md: the
#: optimiser's 0.33 s for 60 iterations; a policy's 49 steps on the point body, or on a PyBullet robot).
SECONDS_PER_WINDOW: dict[str, float] = {"optimize": 0.33 / 60, "policy point": 0.1, "policy robot": 0.4}


def estimate_seconds(
    samples: int, *, method: str = "optimize", robot: str = "point", iterations: int = OPTIMIZE_ITERATIONS
) -> float:
    """The expected wall-clock (s) of stylizing a 10-Hz content of ``samples`` samples in one style: windows times
    :data:`SECONDS_PER_WINDOW` (per iteration for ``optimize``). A rough figure for a quiet 2-core machine; a busy
    or slower one takes up to several times longer."""
    windows = _window_layout(int(samples))[0]
    if method == "optimize":
        return windows * iterations * SECONDS_PER_WINDOW["optimize"]
    return windows * SECONDS_PER_WINDOW["policy point" if robot == "point" else "policy robot"]


class ContentTooFastError(ValueError):
    """A content that moves more than RT (mm) from a window's start within that window; ``fits`` is the largest
    factor on its positions (three decimals) that makes every window fit."""

    def __init__(self, reach_mm: float, window: int, fits: float) -> None:
        self.reach_mm, self.window, self.fits = reach_mm, window, fits
        super().__init__(
            f"the content moves {reach_mm:.0f} mm within window {window} (samples {window * SPAN}.."
            f"{window * SPAN + SPAN}), more than RT = {RT_MM:g} mm in 5 s; scale it by {fits:g} or less "
            f"(npst3-gym stylize --content-scale {fits:g}; in Python multiply content_mm) or slow it down"
        )


def stylize_windows(
    content_mm: NDArray[np.float64], window_stylizer: WindowStylizer, *, progress: bool = False
) -> NDArray[np.float64]:
    """Cut a 10-Hz content (N, 3) into shared-boundary windows, stylize each from where the previous
    ended, and join them; returns (N, 3) in mm."""
    from tqdm.auto import tqdm

    samples = content_mm.shape[0]
    windows, length = _window_layout(samples)
    padded = pad(content_mm, length, "last") if samples < length else content_mm
    reaches = [
        float(np.max(np.abs(padded[k * SPAN : k * SPAN + WINDOW_SAMPLES] - padded[k * SPAN]))) for k in range(windows)
    ]
    worst = int(np.argmax(reaches))
    if reaches[worst] > RT_MM:  # checked for every window before any work, so that the fix fits them all
        raise ContentTooFastError(reaches[worst], worst, math.floor(RT_MM / reaches[worst] * 1000) / 1000)
    out = np.empty_like(padded)
    out[0] = padded[0]
    for k in tqdm(range(windows), desc="windows", unit="window", disable=not progress or windows == 1):
        window = padded[k * SPAN : k * SPAN + WINDOW_SAMPLES]
        origin = window[0]
        generated = window_stylizer(window - origin, out[k * SPAN] - origin)
        out[k * SPAN + 1 : k * SPAN + WINDOW_SAMPLES] = generated[1:] + origin
    return out[:samples]


class PolicyRunner:
    """Runs a style policy in closed loop on a body, one window per call (a :data:`WindowStylizer`).

    A context manager: it owns the environment and closes it.
    """

    def __init__(self, policy: Any, style_mm: NDArray[np.float64], *, robot: str = "point", encoder: Any = None):
        import gymnasium as gym

        self.policy = load_policy(policy, robot)
        self.env = gym.make(ENV_BY_ROBOT[robot], style=style_mm, encoder=encoder, **self.policy.env_options)

    def __call__(self, window_mm: NDArray[np.float64], start_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        return run_episode(self.env, policy_act(self.policy), content=window_mm, start=start_mm).generated_mm

    def close(self) -> None:
        self.env.close()

    def __enter__(self) -> PolicyRunner:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()


def score(
    stylized_mm: NDArray[np.float64],
    content_mm: NDArray[np.float64],
    style: Any,
    encoder: Any = None,
    profile: ProfileName | str | None = None,
) -> dict[str, float]:
    """The NPST3 episode loss (-return, summed over the shared-boundary windows) of a stylized motion and of
    following the content, with the content fidelity (mm); both motions (N, 3) at 10 Hz. ``profile``: the loss
    profile (default :data:`npst3_gym.core.losses.STYLIZE_PROFILE`).

    Windows past the end are padded with the last value, as :func:`stylize` does.
    """
    from npst3_gym.encoder import load_encoder

    model = load_encoder(encoder)
    loss = loss_profile(STYLIZE_PROFILE if profile is None else profile)
    style_window = load_style(style)
    samples = content_mm.shape[0]
    windows, length = _window_layout(samples)
    content = pad(content_mm, length, "last") if samples < length else content_mm
    stylized = pad(stylized_mm, length, "last") if samples < length else stylized_mm
    index = np.arange(WINDOW_SAMPLES)[None, :] + SPAN * np.arange(windows)[:, None]
    origins = content[index[:, 0]][:, None, :]
    content_windows, stylized_windows = content[index] - origins, stylized[index] - origins
    losses = -window_returns(
        np.concatenate([stylized_windows, content_windows]),
        np.tile(content_windows, (2, 1, 1)),
        style_window,
        model,
        loss.options,
        loss.weights,
    )
    errors = np.linalg.norm(stylized_mm - content_mm, axis=1)
    return {
        "episode_loss": float(losses[:windows].sum()),
        "follow_loss": float(losses[windows:].sum()),
        "end_error_mm": float(errors[-1]),
        "mean_position_error_mm": float(errors.mean()),
    }
