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

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.losses import (
    TERMS,
    EpisodeLoss,
    LossOptions,
    StreamingEpisodeLoss,
    gram_matrix,
    prefix_windows,
    step_terms,
)
from npst3_gym.core.motion import EPISODE_STEPS, RT_MM, WINDOW_SAMPLES
from npst3_gym.core.stepping import commanded_point
from npst3_gym.encoder.numpy_encoder import CHANGED_ROWS, NumpyEncoder, changed_rows

#: Prefix lengths n of the 49 steps (samples generated after each step).
_LENGTHS = range(2, WINDOW_SAMPLES + 1)
#: :func:`changed_rows` of each sample index, looked up every step.
_FIRST_CHANGED = tuple(changed_rows(index) for index in range(WINDOW_SAMPLES))


def _clip_unit(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """``np.clip(values, -1, 1)`` without its Python-level dispatch (it runs every step)."""
    return np.minimum(np.maximum(values, -1.0), 1.0)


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
        self._motions_mm = np.zeros((2 * batch, WINDOW_SAMPLES, 3))  # the stream's samples
        #: The generated motions (B, 50, 3) in mm, zero beyond ``n`` (a view, rewritten by reset()).
        self.generated_mm = self._motions_mm[:batch]
        #: The contents (B, 50, 3) in mm.
        self.content_mm = self._motions_mm[batch:]
        self.n = 0
        self._content_obs = np.zeros((batch, WINDOW_SAMPLES, 3), dtype=np.float32)
        self._generated_obs = np.zeros((batch, WINDOW_SAMPLES, 3), dtype=np.float32)
        #: Distance (mm) of the newest generated sample from the content's, (B,).
        self.position_error_mm = np.zeros(batch)
        self._error_sum_mm = np.zeros(batch)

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
            self._streaming_loss.start(self._stream.rows[:, : self.size])
        self.n = 1
        self._content_obs[:] = 0.0
        self._content_obs[:, :2] = self.content_mm[:, :2] / RT_MM
        self._generated_obs[:] = 0.0
        self._generated_obs[:, 0] = _clip_unit(self.generated_mm[:, 0] / RT_MM)
        self.position_error_mm = np.sqrt(np.sum((self.generated_mm[:, 0] - self.content_mm[:, 0]) ** 2, axis=1))
        self._error_sum_mm = self.position_error_mm.copy()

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
            rows = self._stream.rows
            terms = self._streaming_loss.step(
                rows[:, : self.size], rows[:, self.size :], self.generated_mm, self.content_mm, n, _FIRST_CHANGED[index]
            )
            self.position_error_mm = self._streaming_loss.position_error_mm
        else:
            terms = self._full_terms(n)
            offset = executed - self.content_mm[:, index]
            self.position_error_mm = np.sqrt(np.add.reduce(offset * offset, axis=1))
        if n < WINDOW_SAMPLES:
            np.divide(self.content_mm[:, n], RT_MM, out=self._content_obs[:, n], casting="same_kind")
        self._generated_obs[:, index] = _clip_unit(executed / RT_MM)
        self._error_sum_mm += self.position_error_mm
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
        return self._error_sum_mm / max(self.n, 1)

    def observation(self, time_feature: bool) -> dict[str, NDArray[np.float32]]:
        """The B observations (copies), as :func:`npst3_gym.core.stepping.observation` makes them, with a batch axis."""
        obs = {"content": self._content_obs.copy(), "generated": self._generated_obs.copy()}
        if time_feature:
            obs["step"] = np.full((self.size, 1), (self.n - 1) / EPISODE_STEPS, dtype=np.float32)
        return obs

    def follow_terms(self, episode: int = 0) -> NDArray[np.float64]:
        """The terms (49, 5) of following episode ``episode``'s content exactly (kinematically)."""
        content = self.content_mm[episode]
        features = self.prefix_features(content)
        self.loss.start(features, content)
        return np.stack([self.loss(features[n - 2], content, n) for n in _LENGTHS])
