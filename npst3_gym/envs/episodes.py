"""B NPST3 episodes advanced together: the arithmetic of :class:`~npst3_gym.envs.core.NPST3Env` (B = 1) and of
the batched :class:`~npst3_gym.envs.vector.NPST3PointVectorEnv`.

Every episode has 49 steps, so episodes that start together stay at the same step: one step of B
episodes is one numpy computation. The generated motions and the content prefixes are both
streamed through the encoder (one small update each per step, no prefix features at reset); with
the original code's options (time Gram, zero padding) the loss is updated row by row
(:class:`~npst3_gym.core.losses.StreamingEpisodeLoss`), otherwise each step's terms are computed
in full (:func:`~npst3_gym.core.losses.step_terms`).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.losses import (
    TERMS,
    EpisodeLoss,
    LossOptions,
    LossWeights,
    StreamingEpisodeLoss,
    check_windows,
    gram_matrix,
    prefix_windows,
    reward,
    step_terms,
    time_style_losses_by_blocks,
    velocity_loss,
)
from npst3_gym.core.motion import EPISODE_STEPS, RT_MM, WINDOW_SAMPLES
from npst3_gym.core.stepping import commanded_point
from npst3_gym.encoder.loading import load_numpy_encoder
from npst3_gym.encoder.numpy_encoder import CHANGED_ROWS, NumpyEncoder, changed_rows

#: Prefix lengths n of the 49 steps (samples generated after each step).
_LENGTHS = range(2, WINDOW_SAMPLES + 1)
#: :func:`changed_rows` of each sample index, looked up every step.
_FIRST_CHANGED = tuple(changed_rows(index) for index in range(WINDOW_SAMPLES))


def _clip_unit(values: NDArray[np.float64], out: NDArray[Any] | None = None) -> NDArray[Any]:
    """``np.clip(values, -1, 1)`` without its Python-level dispatch (it runs every step), into ``out`` if given
    (clipped in float64, then stored in ``out``'s dtype)."""
    return np.minimum(np.maximum(values, -1.0), 1.0, out=out)


class EpisodeBatch:
    """B episodes of one style under the NPST3 loss, stepped together.

    Args:
        encoder: the encoder's first layer in numpy.
        style_mm: (50, 3) style window in mm.
        options: the loss variants.
        batch: episodes B.

    After :meth:`reset`, each :meth:`advance` takes the B executed points (mm) of one step and
    returns the B steps' unweighted terms; ``n`` is the number of samples generated so far.
    """

    def __init__(self, encoder: NumpyEncoder, style_mm: NDArray[np.float64], options: LossOptions, batch: int) -> None:
        self.size = batch
        self.options = options
        self.encoder = encoder
        self.style_mm = style_mm
        style_features = self.prefix_features(style_mm)
        #: The general per-step loss, for :meth:`follow_terms`.
        self.loss = EpisodeLoss(style_features, style_mm, options)
        self._style_features = style_features
        if options.padding == "zeros":  # the style's prefixes by blocks, for follow_terms
            style_whole, style_changed, _ = encoder.streaming().prefix_blocks(style_mm, _LENGTHS)
            self._style_blocks = (style_whole, style_changed)
        self._empty_row = encoder.streaming().empty_row
        style_steps = np.diff(style_mm, axis=0) / RT_MM
        self._style_steps = np.abs(style_steps) if options.velocity == "absolute" else style_steps
        self._style_grams = gram_matrix(style_features, options.gram)
        self._streamed = options.padding == "zeros"  # last-value padding changes every padded sample each step
        self._fast = self._streamed and options.gram == "time"
        self._streaming_loss = (
            StreamingEpisodeLoss(style_features, style_mm, batch, options.velocity, CHANGED_ROWS)
            if self._fast
            else None
        )
        # One stream of 2B windows, the generated motions then the content prefixes: one update per step,
        # and a generated motion equal to its content has bit-identical features (content term exactly 0).
        self._stream = encoder.streaming(2 * batch)
        self._generated_rows = self._stream.rows[:, :batch]  # views of the stream's (25, 2B, C) features
        self._content_rows = self._stream.rows[:, batch:]
        self._motions_mm = np.zeros((2 * batch, WINDOW_SAMPLES, 3))  # the stream's samples
        #: The generated motions (B, 50, 3) in mm, zero beyond ``n`` (a view, rewritten by reset()).
        self.generated_mm = self._motions_mm[:batch]
        #: The contents (B, 50, 3) in mm.
        self.content_mm = self._motions_mm[batch:]
        self.n = 0
        self._content_obs = np.zeros((batch, WINDOW_SAMPLES, 3), dtype=np.float32)
        self._content_scaled = np.zeros((batch, WINDOW_SAMPLES, 3), dtype=np.float32)
        self._generated_obs = np.zeros((batch, WINDOW_SAMPLES, 3), dtype=np.float32)
        #: Distance (mm) of the newest generated sample from the content's, (B,).
        self.position_error_mm = np.zeros(batch)
        #: Sum (mm) of the distances of every generated sample so far from the content's, (B,).
        self.error_sum_mm = np.zeros(batch)

    def prefix_features(self, motion_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """Raw features of the padded prefixes motion[0:n], n = 2..50, (49, 25, C)."""
        if self.options.padding == "zeros":
            return self.encoder.streaming().prefix_features(motion_mm, _LENGTHS)
        return self.encoder.numpy_features(prefix_windows(motion_mm, np.arange(2, WINDOW_SAMPLES + 1), "last"))

    def reset(self, contents_mm: NDArray[np.float64], starts_mm: NDArray[np.float64]) -> None:
        """New episodes on contents (B, 50, 3) whose generated motions start at ``starts_mm`` (B, 3), mm."""
        self.content_mm[:] = contents_mm
        self.generated_mm[:] = 0.0
        self.generated_mm[:, 0] = starts_mm
        self._stream.reset()
        if self._streamed:
            self._stream.append(self._motions_mm[:, 0])
        if self._streaming_loss is not None:
            self._streaming_loss.start(self._generated_rows)
        self.n = 1
        self._content_scaled = (self.content_mm / RT_MM).astype(np.float32)  # revealed one row per step
        self._content_obs[:] = 0.0
        self._content_obs[:, :2] = self._content_scaled[:, :2]
        self._generated_obs[:] = 0.0
        self._generated_obs[:, 0] = _clip_unit(self.generated_mm[:, 0] / RT_MM)
        self.position_error_mm = np.sqrt(np.sum((self.generated_mm[:, 0] - self.content_mm[:, 0]) ** 2, axis=1))
        self.error_sum_mm = self.position_error_mm.copy()

    def commanded(self, actions: NDArray[np.float64], action_mode: str) -> NDArray[np.float64]:
        """The points (B, 3) in mm commanded by actions (B, 3) in [-1, 1] (clipped to it) for the next step."""
        n = self.n
        return commanded_point(actions, self.generated_mm[:, n - 1], self.content_mm[:, n], action_mode)

    def advance(self, executed_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """Add the executed points (B, 3) in mm; returns the step's unweighted terms (B, 5) in TERMS order."""
        index = self.n
        if not 1 <= index < WINDOW_SAMPLES:
            raise RuntimeError("advance() needs reset() first and at most 49 steps per episode")
        executed = self.generated_mm[:, index]
        executed[:] = executed_mm
        n = index + 1
        self.n = n
        if self._streamed:
            self._stream.append(self._motions_mm[:, index])
        if self._streaming_loss is not None:
            terms = self._streaming_loss.step(
                self._generated_rows, self._content_rows, self.generated_mm, self.content_mm, n, _FIRST_CHANGED[index]
            )
            self.position_error_mm = self._streaming_loss.position_error_mm
        else:
            terms = self._full_terms(n)
            offset = executed - self.content_mm[:, index]
            self.position_error_mm = np.sqrt(np.add.reduce(offset * offset, axis=1))
        if n < WINDOW_SAMPLES:
            self._content_obs[:, n] = self._content_scaled[:, n]
        _clip_unit(executed / RT_MM, out=self._generated_obs[:, index])
        self.error_sum_mm += self.position_error_mm
        return terms

    def _full_terms(self, n: int) -> NDArray[np.float64]:
        """The terms (B, 5) computed in full (channel Gram or last-value padding)."""
        if self._streamed:
            features = self._stream.rows.transpose(1, 0, 2)
            generated, content = features[: self.size], features[self.size :]
        else:
            both = np.concatenate([self.generated_mm, self.content_mm])
            features = self.encoder.numpy_features(prefix_windows(both, [n], "last")[:, 0])
            generated, content = features[: self.size], features[self.size :]
        terms = step_terms(
            generated.reshape(self.size, *generated.shape[-2:]),
            content.reshape(self.size, *content.shape[-2:]),
            self._style_features[n - 2],
            self.generated_mm[:, :n],
            self.content_mm,
            self.style_mm,
            n,
            self.options,
            style_gram=self._style_grams[n - 2],
        )
        return np.asarray(terms).reshape(self.size, len(TERMS))

    @property
    def mean_position_error_mm(self) -> NDArray[np.float64]:
        """Mean distance (mm) of every generated sample so far from the content's, (B,)."""
        return self.error_sum_mm / max(self.n, 1)

    def observation(self, time_feature: bool, episode: int | None = None) -> dict[str, NDArray[np.float32]]:
        """The observations (copies), as :func:`npst3_gym.core.stepping.observation` makes them: of every episode
        (a batch axis first), or of episode ``episode`` alone."""
        chosen = slice(None) if episode is None else episode
        obs = {"content": self._content_obs[chosen].copy(), "generated": self._generated_obs[chosen].copy()}
        if time_feature:
            step = (self.n - 1) / EPISODE_STEPS
            obs["step"] = np.full((self.size, 1), step, np.float32) if episode is None else np.array([step], np.float32)
        return obs

    def follow_terms(self, episode: int = 0) -> NDArray[np.float64]:
        """The terms (49, 5) of following episode ``episode``'s content exactly (kinematically)."""
        content = self.content_mm[episode]
        if not self._fast:
            features = self.prefix_features(content)
            self.loss.start(features, content)
            return np.stack([self.loss(features[n - 2], content, n) for n in _LENGTHS])
        # Following: the generated prefixes are the content's, so the content and position terms are 0.
        whole, changed, firsts = self.encoder.streaming().prefix_blocks(content, _LENGTHS)
        terms = np.zeros((EPISODE_STEPS, len(TERMS)))
        terms[:, 1] = time_style_losses_by_blocks(whole, changed, firsts, *self._style_blocks, self._empty_row)
        terms[:, 2] = velocity_loss(content, self.style_mm, _LENGTHS, self.options.velocity)
        return terms


#: Windows streamed together by :func:`window_terms` (the stream holds 2 x 50 x 256 floats per window).
WINDOWS_PER_BATCH: int = 128


def window_terms(
    generated_mm: ArrayLike,
    content_mm: ArrayLike,
    style_mm: ArrayLike,
    encoder: Any = None,
    options: LossOptions | None = None,
) -> NDArray[np.float64]:
    """The terms of every step of whole windows, streamed step by step and batched over windows.

    The same values as :func:`npst3_gym.core.losses.episode_terms` on the encoder's float64
    numpy features (to float64 rounding; a test checks 1e-9) and as the env's ``loss_terms``,
    at the env's cost per step shared by up to :data:`WINDOWS_PER_BATCH` windows instead of
    49 full prefix feature maps per window.

    Args:
        generated_mm: (50, 3) or (B, 50, 3) generated motions in mm.
        content_mm: (50, 3) or (B, 50, 3) contents (broadcast against the batch).
        style_mm: (50, 3) or (B, 50, 3) styles; windows of the same style are streamed together.
        encoder: anything :func:`~npst3_gym.encoder.loading.load_numpy_encoder` takes (None: the
            bundled weights; a torch ``Encoder`` is read through its ``numpy_encoder()``).
        options: the loss variants; the original code's by default.

    Returns:
        (49, 5) or (B, 49, 5) terms: row k is step k + 1, when n = k + 2 samples are generated.
    """
    generated, content, style = check_windows(generated_mm, content_mm, style_mm)
    single = generated.ndim == content.ndim == style.ndim == 2
    shape = np.broadcast_shapes(generated.shape, content.shape, style.shape)
    count = 1 if len(shape) == 2 else shape[0]
    generated, content, style = (np.broadcast_to(a, (count, WINDOW_SAMPLES, 3)) for a in (generated, content, style))
    numpy_encoder = load_numpy_encoder(encoder)
    opts = options or LossOptions()
    terms = np.empty((count, EPISODE_STEPS, len(TERMS)))
    styles, which = np.unique(style.reshape(count, -1), axis=0, return_inverse=True)
    for index, flat_style in enumerate(styles):
        windows = np.flatnonzero(which.reshape(-1) == index)
        for first in range(0, windows.size, WINDOWS_PER_BATCH):
            chosen = windows[first : first + WINDOWS_PER_BATCH]
            batch = EpisodeBatch(numpy_encoder, flat_style.reshape(WINDOW_SAMPLES, 3), opts, chosen.size)
            batch.reset(content[chosen], generated[chosen, 0])
            for step in range(EPISODE_STEPS):
                terms[chosen, step] = batch.advance(generated[chosen, step + 1])
    return terms[0] if single else terms


def window_returns(
    generated_mm: ArrayLike,
    content_mm: ArrayLike,
    style_mm: ArrayLike,
    encoder: Any = None,
    options: LossOptions | None = None,
    weights: LossWeights | Mapping[str, float] | None = None,
) -> NDArray[np.float64]:
    """The NPST3 return (sum of the 49 step rewards) of whole windows: () or (B,) from (50, 3) or (B, 50, 3).

    Arguments as :func:`window_terms`; ``weights`` as :func:`npst3_gym.core.losses.reward`. Minus it is the
    episode loss.
    """
    return np.asarray(reward(window_terms(generated_mm, content_mm, style_mm, encoder, options), weights).sum(axis=-1))
