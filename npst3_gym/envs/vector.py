"""``NPST3-Point-v0`` as a batched Gymnasium vector env: N episodes in one numpy computation per step.

    envs = gymnasium.make_vec("NPST3-Point-v0", num_envs=64, vectorization_mode="vector_entry_point")

Sub-env ``i`` is the single env ``gymnasium.make("NPST3-Point-v0", ...)`` reset with seed
``seed + i`` (as :class:`gymnasium.vector.SyncVectorEnv` seeds them): the same contents, the same
observations and the same rewards (to float64 rounding) for the same actions. Every episode has
49 steps and all start together, so all sub-envs end on the same step; the next ``step`` resets
them all (Gymnasium's next-step autoreset: its actions are ignored, its rewards are 0). For
Stable-Baselines3 wrap it in :class:`npst3_gym.sb3.vector.SB3VectorEnv`.

Only the point body (no robot, no rendering); the env options ``action_mode`` and
``time_feature`` are keyword arguments (or :meth:`NPST3PointVectorEnv.set_options`), as for the
single env. Every loss option works (the original code's fastest).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from gymnasium.utils import seeding
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from npst3_gym.core.losses import TERMS, LossOptions, LossWeights
from npst3_gym.core.motion import EPISODE_STEPS, WINDOW_SAMPLES
from npst3_gym.core.options import check_flag
from npst3_gym.core.stepping import ACTION_MODES
from npst3_gym.envs.bodies.point import PointBody
from npst3_gym.envs.core import _check_start, _check_window, env_config, next_content
from npst3_gym.envs.episodes import EpisodeBatch
from npst3_gym.envs.spaces import action_space, observation_space


def _every_env(infos: dict[str, Any], num_envs: int) -> dict[str, Any]:
    """Gymnasium's vector info layout: each key beside a ``_key`` mask (here: every sub-env has every key)."""
    mask = np.ones(num_envs, dtype=np.bool_)
    out: dict[str, Any] = {}
    for key, value in infos.items():
        out[key] = _every_env(value, num_envs) if isinstance(value, dict) else value
        out[f"_{key}"] = mask
    return out


class NPST3PointVectorEnv(VectorEnv[dict[str, NDArray[np.float32]], NDArray[np.float32], NDArray[Any]]):
    """N ``NPST3-Point-v0`` episodes stepped as one numpy computation.

    Args:
        num_envs: sub-envs N.
        style, encoder, content, weights, loss_options, action_mode, time_feature, profile: as
            :class:`~npst3_gym.envs.core.NPST3Env` (one style and encoder for all sub-envs; generated
            contents are drawn per sub-env from its own generator).
        body: None or ``"point"`` (robots need :class:`gymnasium.vector.SyncVectorEnv` or ``AsyncVectorEnv``).
        render_mode: None (this env renders nothing).
        max_episode_steps: steps after which ``truncated`` is set, as ``gymnasium.make``'s TimeLimit does
            (``make_vec`` passes the registered 49).

    Observations, rewards, terminations and truncations are batched as ``SyncVectorEnv`` batches
    them; ``infos`` carries ``loss_terms`` (one (N,) array per term), ``position_error_mm``,
    ``mean_position_error_mm``, ``generated_mm`` (N, n, 3) and, on the last step, ``end_error_mm``.
    """

    metadata: dict[str, Any] = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}  # noqa: RUF012

    def __init__(
        self,
        num_envs: int = 1,
        style: Any = "happy",
        encoder: Any = None,
        content: Any = "linear",
        weights: LossWeights | Mapping[str, float] | None = None,
        loss_options: LossOptions | Mapping[str, str] | None = None,
        body: str | None = None,
        action_mode: str = "absolute",
        time_feature: bool = False,
        render_mode: str | None = None,
        max_episode_steps: int | None = EPISODE_STEPS,
        profile: str | None = None,
    ) -> None:
        if isinstance(num_envs, bool) or not isinstance(num_envs, (int, np.integer)) or num_envs < 1:
            raise ValueError(f"num_envs must be a whole number >= 1; got {num_envs!r}")
        if body not in (None, "point"):
            raise ValueError(
                f"the batched vector env has only the point body; got body={body!r} (for robots use "
                'gymnasium.make_vec(..., vectorization_mode="sync") or "async")'
            )
        if render_mode is not None:
            raise ValueError(
                f"the batched vector env renders nothing; got render_mode={render_mode!r} "
                '(use gymnasium.make_vec(..., vectorization_mode="sync") to render)'
            )
        if max_episode_steps is not None and (isinstance(max_episode_steps, bool) or max_episode_steps < 1):
            raise ValueError(f"max_episode_steps must be None or >= 1; got {max_episode_steps!r}")
        self.num_envs = int(num_envs)
        self.max_episode_steps = max_episode_steps
        config = env_config(style, encoder, content, weights, loss_options, profile)  # the single env's reading
        self.profile, self.weights, self.loss_options = config.profile, config.weights, config.loss_options
        self._weights = self.weights.as_array()
        self.style_mm, self.encoder, self._content_source = config.style_mm, config.encoder, config.content_source
        self._episode = EpisodeBatch(self.encoder, self.style_mm, self.loss_options, self.num_envs)
        self._body = PointBody()
        self.single_action_space = action_space()
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.action_mode = "absolute"
        self.time_feature = False
        self.set_options(action_mode=action_mode, time_feature=time_feature)
        self._np_randoms = [seeding.np_random()[0] for _ in range(self.num_envs)]
        self._episode_count = 0
        self._steps = 0
        self._needs_reset = True
        self._autoreset = False

    def set_options(self, action_mode: str | None = None, time_feature: bool | None = None) -> None:
        """Change ``action_mode`` and/or ``time_feature`` (None keeps the current one); call reset() next."""
        if action_mode is not None:
            if action_mode not in ACTION_MODES:
                raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}; got {action_mode!r}")
            self.action_mode = action_mode
        if time_feature is not None:
            self.time_feature = check_flag(time_feature, "time_feature")
            self.single_observation_space = observation_space(self.time_feature)
            self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self._needs_reset = True

    @property
    def content_mm(self) -> NDArray[np.float64]:
        """The sub-envs' contents (N, 50, 3) in mm (a copy)."""
        return self._episode.content_mm.copy()

    def reset(
        self, *, seed: int | list[int | None] | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, Any]]:
        """Reset every sub-env; ``seed`` an int (sub-env i gets ``seed + i``) or one seed per sub-env.

        Options: ``content`` (50, 3) for all sub-envs or (N, 50, 3), ``start`` (3,) or (N, 3) in mm;
        a ``reset_mask`` must select every sub-env (their episodes run in step).
        """
        if seed is not None:
            seeds = [seed + i for i in range(self.num_envs)] if isinstance(seed, (int, np.integer)) else list(seed)
            if len(seeds) != self.num_envs:
                raise ValueError(f"give one seed per sub-env ({self.num_envs}); got {len(seeds)}")
            self._np_randoms = [
                seeding.np_random(s)[0] if s is not None else rng
                for s, rng in zip(seeds, self._np_randoms, strict=True)
            ]
        options = dict(options or {})
        mask = options.pop("reset_mask", None)
        if mask is not None and not np.all(mask):
            raise ValueError(
                "the batched vector env resets all its sub-envs together (their 49-step episodes run in step); "
                "a reset_mask must select every sub-env"
            )
        unknown = sorted(set(options) - {"content", "start"})
        if unknown:
            raise ValueError(f"unknown reset option(s) {unknown}; the options are 'content' and 'start'")
        return self._reset_all(options)

    def _reset_all(self, options: Mapping[str, Any]) -> tuple[dict[str, NDArray[np.float32]], dict[str, Any]]:
        n = self.num_envs
        if options.get("content") is not None:
            given = np.asarray(options["content"], dtype=np.float64)
            windows = given[None] if given.ndim == 2 else given
            if windows.ndim != 3 or len(windows) not in (1, n):
                raise ValueError(f'options["content"] must be (50, 3) or ({n}, 50, 3) in mm; got {given.shape}')
            contents = np.stack([_check_window(w, 'options["content"]') for w in windows])
            contents = np.broadcast_to(contents, (n, WINDOW_SAMPLES, 3))
        else:
            contents = np.stack(
                [next_content(self._content_source, rng, self._episode_count) for rng in self._np_randoms]
            )
        starts = contents[:, 0]
        if options.get("start") is not None:
            given = np.asarray(options["start"], dtype=np.float64)
            points = given[None] if given.ndim == 1 else given
            if points.ndim != 2 or len(points) not in (1, n):
                raise ValueError(f'options["start"] must be (3,) or ({n}, 3) in mm; got {given.shape}')
            starts = np.broadcast_to(np.stack([_check_start(p) for p in points]), (n, 3))
        self._episode_count += 1
        self._episode.reset(contents, self._body.reset(starts))
        self._steps = 0
        self._needs_reset = False
        self._autoreset = False
        infos = _every_env({"generated_mm": self._episode.generated_mm[:, :1].copy()}, n)
        return self._episode.observation(self.time_feature), infos

    def step(
        self, actions: Any
    ) -> tuple[
        dict[str, NDArray[np.float32]], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_], dict[str, Any]
    ]:
        """One step of every sub-env; after the last step of their episodes, the reset (actions ignored)."""
        n_envs = self.num_envs
        if self._needs_reset:
            raise RuntimeError("call reset() before step() (and after set_options())")
        if self._autoreset:
            obs, infos = self._reset_all({})
            no = np.zeros(n_envs, dtype=np.bool_)
            return obs, np.zeros(n_envs), no, no.copy(), infos
        a = np.asarray(actions, dtype=np.float64)
        if a.shape != (n_envs, 3):
            raise ValueError(f"actions must have shape ({n_envs}, 3); got {a.shape}")
        if not np.isfinite(a).all():
            raise ValueError("actions contain NaN or infinite values")
        episode = self._episode
        executed = self._body.execute(episode.commanded(a, self.action_mode))  # clips the actions
        terms = episode.advance(executed)
        self._steps += 1
        rewards = -(terms @ self._weights)
        terminated = np.full(n_envs, episode.n == WINDOW_SAMPLES)
        truncated = np.full(n_envs, self.max_episode_steps is not None and self._steps >= self.max_episode_steps)
        self._autoreset = bool(terminated[0] or truncated[0])
        info: dict[str, Any] = {
            "loss_terms": {name: terms[:, i] for i, name in enumerate(TERMS)},
            "generated_mm": episode.generated_mm[:, : episode.n].copy(),
            "position_error_mm": episode.position_error_mm.copy(),
            "mean_position_error_mm": episode.mean_position_error_mm,
        }
        if terminated[0]:
            info["end_error_mm"] = episode.position_error_mm.copy()
        return episode.observation(self.time_feature), rewards, terminated, truncated, _every_env(info, n_envs)

    def follow_rewards(self) -> NDArray[np.float64]:
        """The 49 step rewards of following each sub-env's content exactly (kinematically), (N, 49)."""
        if self._needs_reset:
            raise RuntimeError("call reset() before follow_rewards()")
        return np.stack([-(self._episode.follow_terms(i) @ self._weights) for i in range(self.num_envs)])

    def close_extras(self, **kwargs: Any) -> None:
        """Nothing to release (no simulator)."""
