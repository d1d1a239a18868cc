"""The NPST3 environment: one episode = one 5-s window generated step by step under the style-transfer reward.

The env owns the episode, the observation and the reward; a :class:`~npst3_gym.envs.bodies.base.Body`
executes each commanded point and reports where the end effector went. That executed motion is
the *generated* trajectory the loss judges, as in the paper (the robot is in the loop).

Episode (49 steps). The generated motion starts at ``content[0]`` (or at ``reset(options={"start": point_mm})``,
which continues a previous window's motion). At each step the action
``a`` in [-1, 1]^3 (clipped to the box) is scaled by AR = 30 mm to a step; the commanded point is
the last generated point plus that step (per-axis bounded by +-AR), and the body executes it.

- ``action_mode="absolute"`` (default, the paper): the step is ``a * AR``.
- ``action_mode="residual"``: the step is ``clip(content[n] - generated[n-1] + a * AR, +-AR)``, so a
  zero action follows the content and the policy learns only the style (residual policy learning).

Observation (float32, in units of RT, zero-padded beyond what is known): ``content`` (50, 3), known
one sample ahead of the generated motion (as in the original training loop), and ``generated``
(50, 3); with ``time_feature=True`` also ``step`` (1,) = steps taken / 49.

Reward: the faithful NPST3 reward of :mod:`npst3_gym.core.losses` for the step; ``info["loss_terms"]``
holds the five unweighted terms, ``info["generated_mm"]`` the motion so far,
``info["position_error_mm"]`` / ``info["mean_position_error_mm"]`` the distance of the newest /
of every generated sample from the content's, ``info["end_error_mm"]`` (last step only) the
end-point error, and, for robots, ``info["tracking_error_mm"]`` the distance between the
commanded and the executed point.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.utils import EzPickle
from numpy.typing import NDArray

from npst3_gym.core.content import linear_content, smooth_content
from npst3_gym.core.losses import TERMS, LossOptions, LossWeights, loss_profile, resolve_loss
from npst3_gym.core.motion import ACTION_BOUND_MM, RATE_HZ, RT_MM, WINDOW_SAMPLES, validate_motion
from npst3_gym.core.names import ROBOTS
from npst3_gym.core.options import check_flag
from npst3_gym.core.stepping import ACTION_MODES
from npst3_gym.encoder.loading import load_numpy_encoder
from npst3_gym.encoder.numpy_encoder import NumpyEncoder
from npst3_gym.envs.bodies.base import Body
from npst3_gym.envs.episodes import EpisodeBatch
from npst3_gym.envs.spaces import action_space, observation_space
from npst3_gym.motions.styles import load_style

CONTENT_GENERATORS: tuple[str, ...] = ("linear", "smooth")
#: A window coordinate may exceed RT by this much (mm) before it is rejected (rounding in files).
_RT_TOLERANCE_MM = 1e-6
CLOSED = "this env is closed (close() gave its simulator back); make a new one (gymnasium.make)"


def _check_window(array: Any, name: str) -> NDArray[np.float64]:
    window = validate_motion(array, name=name, length=WINDOW_SAMPLES, check_units=False)
    largest = float(np.max(np.abs(window)))
    if largest > RT_MM + _RT_TOLERANCE_MM:
        raise ValueError(
            f"{name} leaves the +-{RT_MM:g} mm motion frame (largest |value| {largest:.1f} mm); "
            "scale it down (npst3_gym.core.motion.fit_in_threshold) or move it to start nearer the origin"
        )
    return window


def _check_start(array: Any) -> NDArray[np.float64]:
    start = np.asarray(array, dtype=np.float64) if not isinstance(array, str) else np.array([np.nan])
    if start.shape != (3,) or not np.all(np.isfinite(start)) or float(np.max(np.abs(start))) > RT_MM:
        raise ValueError(f'options["start"] must be a finite (3,) point in mm inside +-{RT_MM:g}; got {array!r}')
    return start


def parse_content(content: Any) -> str | list[NDArray[np.float64]]:
    """The ``content`` argument of the envs checked: a generator name, or the list of (50, 3) windows (mm) to cycle."""
    if isinstance(content, str):
        if content not in CONTENT_GENERATORS:
            raise ValueError(
                f"content must be one of {list(CONTENT_GENERATORS)}, a (50, 3) array in mm or a sequence of them; "
                f"got {content!r}"
            )
        return content
    array = np.asarray(content, dtype=object if isinstance(content, (list, tuple)) else None)
    if array.dtype != object and array.ndim == 2:
        return [_check_window(content, "content")]
    if isinstance(content, Sequence) or (array.dtype != object and array.ndim == 3):
        windows = [_check_window(item, f"content[{i}]") for i, item in enumerate(content)]
        if not windows:
            raise ValueError("content is an empty sequence; give at least one (50, 3) window")
        return windows
    raise ValueError(f"content must be 'linear', 'smooth', a (50, 3) array or a sequence of them; got {content!r}")


def next_content(
    source: str | list[NDArray[np.float64]], rng: np.random.Generator, episode: int
) -> NDArray[np.float64]:
    """The content (50, 3) in mm of episode number ``episode`` (0, 1, ...) from a :func:`parse_content` source."""
    if source == "linear":
        return linear_content(rng)
    if source == "smooth":
        return smooth_content(rng)
    assert isinstance(source, list)
    return source[episode % len(source)]


@dataclass(frozen=True)
class EnvConfig:
    """What an NPST3 env (single or the batched vector env) builds from its loss and motion options, once."""

    profile: str
    weights: LossWeights
    loss_options: LossOptions
    style_mm: NDArray[np.float64]
    encoder: NumpyEncoder
    content_source: str | list[NDArray[np.float64]]


def env_config(
    style: Any,
    encoder: Any,
    content: Any,
    weights: LossWeights | Mapping[str, float] | None,
    loss_options: LossOptions | Mapping[str, str] | None,
    profile: str | None,
) -> EnvConfig:
    """The one reading of the env options :class:`NPST3Env` and the batched vector env share (arguments as
    :class:`NPST3Env`'s): the loss profile and its weights and options, the style window (mm), the encoder
    (torch-free unless given a .pt / .h5 file or a torch Encoder) and the content source."""
    name = loss_profile(profile).name
    chosen_weights, chosen_options = resolve_loss(profile, weights, loss_options)
    return EnvConfig(
        profile=name,
        weights=chosen_weights,
        loss_options=chosen_options,
        style_mm=_check_window(load_style(style), "style"),
        encoder=load_numpy_encoder(encoder),
        content_source=parse_content(content),
    )


def make_body(body: str | Body | Mapping[str, Any], render_mode: str | None, **body_kwargs: Any) -> Body:
    """A body from a name (``point``, ``panda``, ``teo``), a Body, or RobotBody keyword arguments."""
    gui = render_mode == "human"
    if isinstance(body, Body):
        return body
    # frames only for rgb_array: only then is the EGL renderer worth loading (RobotBody's renderer)
    renderer = {"renderer": "auto" if render_mode == "rgb_array" else "tiny"}
    if isinstance(body, Mapping):
        from npst3_gym.envs.bodies.robot import RobotBody

        return RobotBody(**{**renderer, **dict(body), **body_kwargs, "gui": gui})
    if body == "point":
        if body_kwargs:
            raise ValueError(f"the point body takes no options; got {sorted(body_kwargs)}")
        from npst3_gym.envs.bodies.point import PointBody

        return PointBody()
    if body == "panda":
        from npst3_gym.envs.bodies.robot import panda_body

        return panda_body(gui=gui, **{**renderer, **body_kwargs})
    if body == "teo":
        from npst3_gym.envs.bodies.robot import teo_body

        return teo_body(gui=gui, **{**renderer, **body_kwargs})
    raise ValueError(f"unknown body {body!r}; choose one of {list(ROBOTS)}, a dict of RobotBody arguments, or a Body")


class NPST3Env(gym.Env[dict[str, NDArray[np.float32]], NDArray[np.float32]], EzPickle):
    """Neural Policy Style Transfer: follow a content motion in the style of a demonstration.

    Args:
        style: a bundled style name (``npst3_gym.motions.styles.list_styles()``), a path to a demo file, or
            a (50, 3) array in mm used as given.
        encoder: None (the bundled weights, loaded without torch), a weight-file path (``.safetensors``
            without torch; a ``.pt`` of ours or a Keras ``.h5`` import torch to read it), a
            :class:`~npst3_gym.encoder.numpy_encoder.NumpyEncoder` or an :class:`npst3_gym.encoder.Encoder`.
            The env keeps a ``NumpyEncoder`` in ``self.encoder``.
        content: ``"linear"`` (the original's random piecewise-constant velocity), ``"smooth"``
            (a random spline), a fixed (50, 3) array in mm, or a sequence of such arrays cycled
            per episode. ``reset(options={"content": array})`` overrides it for one episode.
        weights: loss weights (a dict of term names, or :class:`~npst3_gym.core.losses.LossWeights`).
        loss_options: :class:`~npst3_gym.core.losses.LossOptions` or a dict (the paper-text variants).
        body: ``"point"``, ``"panda"``, ``"teo"``, a dict of RobotBody arguments, or a Body;
            default: the class's ``default_body``.
        body_kwargs: options of the robot body (``scale``, ``home``, ``ik_iterations``, ...).
        action_mode: ``"absolute"`` (default, the paper) or ``"residual"``.
        time_feature: add the ``step`` key (steps taken / 49) to the observation.
        render_mode: ``"rgb_array"``, ``"human"`` (robots: the PyBullet GUI) or None.
        render_width, render_height: size of rgb_array frames (px).
        profile: the loss profile (``"faithful"``, the default and the original code's; ``"paper"``;
            ``"fidelity"``: :data:`npst3_gym.core.losses.PROFILES`); ``weights`` and ``loss_options`` override it.
    """

    metadata = {"render_modes": ["rgb_array", "human"], "render_fps": int(RATE_HZ)}  # noqa: RUF012 - Gymnasium convention
    #: The body used when ``body`` is not given.
    default_body: str = "point"
    #: Whether ``body`` may name a robot (the robot-free env says no).
    allows_robots: bool = True

    def __init__(
        self,
        style: Any = "happy",
        encoder: Any = None,
        content: Any = "linear",
        weights: LossWeights | Mapping[str, float] | None = None,
        loss_options: LossOptions | Mapping[str, str] | None = None,
        body: str | Body | Mapping[str, Any] | None = None,
        body_kwargs: Mapping[str, Any] | None = None,
        action_mode: str = "absolute",
        time_feature: bool = False,
        render_mode: str | None = None,
        render_width: int = 320,
        render_height: int = 240,
        profile: str | None = None,
    ) -> None:
        EzPickle.__init__(
            self,
            style,
            encoder,
            content,
            weights,
            loss_options,
            body,
            body_kwargs,
            action_mode,
            time_feature,
            render_mode,
            render_width,
            render_height,
            profile,
        )
        if render_mode is not None and render_mode not in self.metadata["render_modes"]:
            raise ValueError(f"render_mode must be one of {self.metadata['render_modes']} or None; got {render_mode!r}")
        if action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}; got {action_mode!r}")
        self.render_mode = render_mode
        self.action_mode = action_mode
        self.time_feature = check_flag(time_feature, "time_feature")
        for side, value in (("render_width", render_width), ("render_height", render_height)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 16 <= value <= 4096:
                raise ValueError(f"{side} must be a whole number of pixels in [16, 4096]; got {value!r}")
        self.render_size = (int(render_width), int(render_height))
        config = env_config(style, encoder, content, weights, loss_options, profile)
        self.profile, self.weights, self.loss_options = config.profile, config.weights, config.loss_options
        self._weights = self.weights.as_array()
        self._weight_list = self._weights.tolist()  # the step's reward in Python floats: cheaper for 5 terms

        self.style_mm, self.encoder, self._content_source = config.style_mm, config.encoder, config.content_source
        self._episode_count = 0

        # The generated window and the content prefix grow by one sample a step: their features are
        # updated, not recomputed; the style's prefix features and Grams are prepared once.
        self._episode = EpisodeBatch(self.encoder, self.style_mm, self.loss_options, batch=1)

        self.observation_space = observation_space(self.time_feature)  # type: ignore[assignment]
        self.action_space = action_space()  # type: ignore[assignment]

        if not self.allows_robots and body not in (None, "point"):
            raise ValueError("NPST3-Point-v0 has no robot; use NPST3-Panda-v0, NPST3-TEO-v0 or NPST3Env(body=...)")
        self.body = make_body(self.default_body if body is None else body, render_mode, **dict(body_kwargs or {}))
        self.content_mm = np.zeros((WINDOW_SAMPLES, 3))
        self._generated = self._episode.generated_mm[0]  # a view: the episode writes it
        self._n = 0
        self._closed = False

    def set_options(self, action_mode: str | None = None, time_feature: bool | None = None) -> None:
        """Change ``action_mode`` and/or ``time_feature`` (None keeps the current one); call reset() next."""
        if action_mode is not None:
            if action_mode not in ACTION_MODES:
                raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}; got {action_mode!r}")
            self.action_mode = action_mode
        if time_feature is not None:
            self.time_feature = check_flag(time_feature, "time_feature")
            self.observation_space = observation_space(self.time_feature)  # type: ignore[assignment]
        self._n = 0  # the running episode's observations no longer fit: a reset is needed

    def _next_content(self, options: Mapping[str, Any] | None) -> NDArray[np.float64]:
        if options and "content" in options:
            return _check_window(options["content"], 'options["content"]')
        return next_content(self._content_source, self.np_random, self._episode_count)

    # ----------------------------------------------------------------------------- gym API
    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, Any]]:
        if self._closed:
            raise RuntimeError(CLOSED)
        super().reset(seed=seed)
        unknown = sorted(set(options or {}) - {"content", "start"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; the options are 'content' and 'start'")
        self.content_mm = self._next_content(options)
        start = self.content_mm[0]
        if options and options.get("start") is not None:
            start = _check_start(options["start"])
        self._episode_count += 1
        self._episode.reset(self.content_mm[None], self.body.reset(start)[None])
        self._generated = self._episode.generated_mm[0]
        self._n = 1
        info: dict[str, Any] = {"generated_mm": self._generated[:1].copy()}
        if self.body.tracks:
            info["tracking_error_mm"] = float(np.linalg.norm(self._generated[0] - self.content_mm[0]))
        if self.render_mode == "human":
            self.render()
        return self._observation(), info

    def step(self, action: Any) -> tuple[dict[str, NDArray[np.float32]], float, bool, bool, dict[str, Any]]:
        if self._closed:  # the point body would go on stepping, a robot's simulator is gone
            raise RuntimeError(CLOSED)
        if self._n == 0:
            raise RuntimeError("call reset() before step()")
        if self._n >= WINDOW_SAMPLES:
            raise RuntimeError("the episode is over (49 steps); call reset()")
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (3,):
            raise ValueError(f"action must have shape (3,); got {a.shape}")
        x, y, z = a.tolist()
        if not (math.isfinite(x) and math.isfinite(y) and math.isfinite(z)):  # cheaper than np.isfinite
            raise ValueError(f"action contains NaN or infinite values: {a}")
        commanded = self._episode.commanded(a[None], self.action_mode)[0]  # clips a
        executed = self.body.execute(commanded)
        terms = self._episode.advance(executed[None])[0].tolist()
        self._n = n = self._episode.n
        reward = -sum(map(operator.mul, terms, self._weight_list))
        terminated = n == WINDOW_SAMPLES
        position_error = float(self._episode.position_error_mm[0])
        info: dict[str, Any] = {
            "loss_terms": dict(zip(TERMS, terms, strict=True)),
            "generated_mm": self._generated[:n].copy(),
            "position_error_mm": position_error,
            "mean_position_error_mm": float(self._episode.error_sum_mm[0]) / n,
        }
        if terminated:
            info["end_error_mm"] = position_error
        if self.body.tracks:
            info["tracking_error_mm"] = float(np.linalg.norm(executed - commanded))
        if self.render_mode == "human":
            self.render()
        return self._observation(), reward, terminated, False, info

    def _observation(self) -> dict[str, NDArray[np.float32]]:
        return self._episode.observation(self.time_feature, episode=0)

    def follow_action(self) -> NDArray[np.float32]:
        """The action that moves the generated motion to the content's next point (zero in residual mode).

        Following the content exactly is the baseline every style policy is measured against.
        """
        if self.action_mode == "residual" or self._n in (0, WINDOW_SAMPLES):
            return np.zeros(3, dtype=np.float32)
        step = self.content_mm[self._n] - self._generated[self._n - 1]
        return np.clip(step / ACTION_BOUND_MM, -1.0, 1.0).astype(np.float32)

    def follow_rewards(self) -> NDArray[np.float64]:
        """The 49 step rewards of following this episode's content exactly (kinematically), (49,).

        A function of the content alone (which the observation holds), so subtracting it from the reward
        (:class:`~npst3_gym.envs.wrappers.RelativeToFollow`) changes every Q value of a state by the same
        amount and leaves the best policy as it is.
        """
        if self._n == 0:
            raise RuntimeError("call reset() before follow_rewards()")
        return -(self._episode.follow_terms() @ self._weights)

    @property
    def generated_mm(self) -> NDArray[np.float64]:
        """The generated motion so far, (n, 3) in mm."""
        return self._generated[: self._n].copy()

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' to gymnasium.make")
            return None
        if self._closed:
            raise RuntimeError(CLOSED)
        width, height = self.render_size
        frame = self.body.render(width, height, self.content_mm, self._generated[: max(self._n, 1)])
        return frame if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        if not self._closed and hasattr(self, "body"):
            self.body.close()
        self._closed = True


class NPST3PointEnv(NPST3Env):
    """``NPST3-Point-v0``: no robot; the generated point is ``clip(previous + step, +-RT)`` (the original's env)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": int(RATE_HZ)}  # noqa: RUF012 - Gymnasium convention
    default_body = "point"
    allows_robots = False


class NPST3PandaEnv(NPST3Env):
    """``NPST3-Panda-v0``: the Franka Panda of pybullet_data in the loop (scale 1.0 around home H_A)."""

    default_body = "panda"


class NPST3TeoEnv(NPST3Env):
    """``NPST3-TEO-v0``: the left arm of the TEO humanoid in the loop (scale 0.5 around home H1)."""

    default_body = "teo"
