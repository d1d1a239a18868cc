"""The NPST3 style-transfer loss and reward, exactly as the original code computes them.

Pure numpy: no simulator, no RL library, no torch. Encoder features come in as arrays (or
through a ``features`` callable that maps (M, 50, 3) mm to (M, 25, 256)).

At step ``n`` of an episode (``n`` = number of generated samples so far, 2..50) the five
unweighted terms are, with G, C, S the encoder features of the generated motion, of
``content[0:n]`` and of ``style[0:n]``, each padded to 50 samples, divided by RT:

- content      = mean((G - C)^2)                                  over 25 x 256 entries
- style        = mean((G G^T - S S^T)^2)                          time x time (25 x 25) Gram
- velocity     = mean_axes((|g[n-1] - g[n-2]| - |s[n-1] - s[n-2]|)^2) / RT^2
- position     = mean_axes((g[n-1] - c[n-1])^2) / RT^2
- end_position = mean_axes((g[49] - c[49])^2) / RT^2              only at n = 50, else 0

and the reward is ``-(w . terms)`` with weights (content 100, style 1, velocity 20,
position 0.1, end position 1). Terms are ordered as :data:`TERMS` everywhere.

Variants the paper's text implies are options (:class:`LossOptions`), off by default:
``padding="last"`` (pad prefixes with their last sample instead of zeros),
``gram="channel"`` (the 256 x 256 channel Gram of Gatys et al., unnormalised like the time Gram),
``velocity="signed"`` (compare signed per-axis steps, the paper's Eq. 6; the code compares
absolute steps, which leaves the direction free and rewards back-and-forth jitter).

One variant is this project's: ``velocity="distribution"`` compares, at step ``n``, the sorted per-axis step sizes
of ``g[0:n]`` with those of ``s[0:n]``, and the sorted sizes of their second differences (a 1-D Wasserstein-2
distance per axis, :func:`distribution_velocity_loss`). The index-aligned terms copy the style action's timing
onto the content (the ground-truth benchmark's rhythm judge shows it); this one transfers how fast and how sharply
the style moves while the content keeps its own timing, and jitter, which inflates the second differences, cannot
satisfy it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import asdict, dataclass, fields
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.motion import PADDINGS, RT_MM, WINDOW_SAMPLES, Padding

#: Names of the five loss terms, in the order used by every array of terms.
TERMS: tuple[str, ...] = ("content", "style", "velocity", "position", "end_position")

GramKind = Literal["time", "channel"]
VelocityKind = Literal["absolute", "signed", "distribution"]
GRAM_KINDS: tuple[str, ...] = ("time", "channel")
VELOCITY_KINDS: tuple[str, ...] = ("absolute", "signed", "distribution")

FeaturesFn = Callable[[NDArray[np.float64]], ArrayLike]

#: The velocity weight of the ``fidelity`` profile (the faithful one is 20), with ``velocity="distribution"``: the
#: candidate of the profile search that the ground-truth benchmark's selection rule chose on its tune split
#: (docs/results.md, "Ground truth: the profile search").
FIDELITY_VELOCITY_WEIGHT = 100.0


if hasattr(np, "vecdot"):  # numpy >= 2: a gufunc, a few times cheaper per call than einsum (it runs every step)

    def _sums_of_squares(values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Sum of squares over the last axis: (..., K) → (...)."""
        return np.vecdot(values, values)  # type: ignore[no-any-return, unused-ignore]

else:

    def _sums_of_squares(values: NDArray[np.float64]) -> NDArray[np.float64]:
        """Sum of squares over the last axis: (..., K) → (...)."""
        return np.einsum("...k,...k->...", values, values)


@dataclass(frozen=True)
class LossWeights:
    """Weights of the five terms; the defaults are the paper's (100, 1, 0.1, 1, 20)."""

    content: float = 100.0
    style: float = 1.0
    velocity: float = 20.0
    position: float = 0.1
    end_position: float = 1.0

    def __post_init__(self) -> None:
        for field in fields(self):
            value = getattr(self, field.name)
            if not isinstance(value, (int, float)) or not np.isfinite(value) or value < 0:
                raise ValueError(f"loss weight {field.name} must be a finite number >= 0; got {value!r}")

    @classmethod
    def from_any(cls, weights: LossWeights | Mapping[str, float] | None) -> LossWeights:
        """Build weights from None (defaults), a LossWeights, or a dict of some of the term names."""
        if weights is None:
            return cls()
        if isinstance(weights, cls):
            return weights
        if isinstance(weights, Mapping):
            unknown = sorted(set(weights) - set(TERMS))
            if unknown:
                raise ValueError(f"unknown loss weight(s) {unknown}; valid names are {list(TERMS)}")
            return cls(**{k: float(v) for k, v in weights.items()})
        raise ValueError(f"weights must be None, a LossWeights or a dict with keys from {list(TERMS)}; got {weights!r}")

    def as_array(self) -> NDArray[np.float64]:
        """The weights as a (5,) array in :data:`TERMS` order."""
        values = asdict(self)
        return np.array([values[name] for name in TERMS], dtype=np.float64)


@dataclass(frozen=True)
class LossOptions:
    """Choices between the original code (defaults) and the paper's text."""

    padding: Padding = "zeros"
    gram: GramKind = "time"
    velocity: VelocityKind = "absolute"

    def __post_init__(self) -> None:
        for name, valid in (("padding", PADDINGS), ("gram", GRAM_KINDS), ("velocity", VELOCITY_KINDS)):
            if getattr(self, name) not in valid:
                raise ValueError(f"loss option {name} must be one of {valid}; got {getattr(self, name)!r}")


@dataclass(frozen=True)
class LossProfile:
    """A named bundle of loss weights and loss options (see :data:`PROFILES`)."""

    name: str
    weights: LossWeights
    options: LossOptions
    description: str = ""

    def as_dict(self) -> dict[str, object]:
        """The profile as plain values (for policy cards and logs)."""
        return {"name": self.name, "weights": asdict(self.weights), "options": asdict(self.options)}


ProfileName = Literal["faithful", "paper", "fidelity"]

#: The loss profiles. ``faithful``: the original code's loss (the envs' default; matches its reference
#: numbers). ``paper``: the paper's text (last-sample padding, the channel Gram of Gatys et al., signed steps).
#: ``fidelity``: the profile that best transfers acted emotions on the ground-truth benchmark
#: (:mod:`npst3_gym.evaluation.transfer`; docs/results.md, "Ground truth").
PROFILES: dict[str, LossProfile] = {
    "faithful": LossProfile("faithful", LossWeights(), LossOptions(), "the original code's loss"),
    "paper": LossProfile(
        "paper",
        LossWeights(),
        LossOptions(padding="last", gram="channel", velocity="signed"),
        "the paper's text: last-sample padding, channel Gram, signed velocity",
    ),
    "fidelity": LossProfile(
        "fidelity",
        LossWeights(velocity=FIDELITY_VELOCITY_WEIGHT),
        LossOptions(velocity="distribution"),
        "the faithful loss with the time-free velocity term (velocity='distribution') at 5 x the velocity weight: "
        "chosen on the ground-truth benchmark's tune split",
    ),
}
PROFILE_NAMES: tuple[str, ...] = tuple(PROFILES)
#: The profile ``stylize`` and ``train-style`` use by default (the envs default to ``faithful``).
STYLIZE_PROFILE: ProfileName = "faithful"


def loss_profile(profile: ProfileName | str | LossProfile | None = None) -> LossProfile:
    """The :class:`LossProfile` named ``profile`` (None: ``faithful``), or ``profile`` itself."""
    if profile is None:
        return PROFILES["faithful"]
    if isinstance(profile, LossProfile):
        return profile
    if not isinstance(profile, str) or profile not in PROFILES:
        raise ValueError(f"unknown loss profile {profile!r}; choose one of {list(PROFILE_NAMES)}")
    return PROFILES[profile]


def resolve_loss(
    profile: ProfileName | str | LossProfile | None = None,
    weights: LossWeights | Mapping[str, float] | None = None,
    options: LossOptions | Mapping[str, str] | None = None,
) -> tuple[LossWeights, LossOptions]:
    """The weights and options of ``profile``, with ``weights`` / ``options`` given explicitly taking precedence.

    A mapping of ``weights`` (term -> weight) or ``options`` (option -> value) overrides only the names it holds.
    """
    base = loss_profile(profile)
    if weights is None:
        resolved_weights = base.weights
    elif isinstance(weights, LossWeights):
        resolved_weights = weights
    else:
        resolved_weights = LossWeights.from_any({**asdict(base.weights), **dict(weights)})
    if options is None:
        resolved_options = base.options
    elif isinstance(options, LossOptions):
        resolved_options = options
    elif isinstance(options, Mapping):
        unknown = sorted(set(options) - {f.name for f in fields(LossOptions)})
        if unknown:
            raise ValueError(
                f"unknown loss option(s) {unknown}; valid names are {[f.name for f in fields(LossOptions)]}"
            )
        resolved_options = LossOptions(**{**asdict(base.options), **dict(options)})
    else:
        raise ValueError(f"options must be None, a LossOptions or a dict; got {options!r}")
    return resolved_weights, resolved_options


def prefix_windows(
    motion_mm: ArrayLike, lengths: ArrayLike, padding: Padding = "zeros", window: int = WINDOW_SAMPLES
) -> NDArray[np.float64]:
    """The prefixes ``motion[0:n]`` for each ``n`` in ``lengths``, padded at the end to ``window`` samples.

    Args:
        motion_mm: (..., T, 3) motions in mm with T >= max(lengths).
        lengths: (L,) prefix lengths, each 1..T.
        padding: ``"zeros"`` (the original code) or ``"last"`` (repeat the last sample).
        window: padded length.

    Returns:
        (..., L, window, 3) padded prefixes.
    """
    motion = np.asarray(motion_mm, dtype=np.float64)
    n = np.asarray(lengths, dtype=np.int64).reshape(-1)
    if padding not in PADDINGS:
        raise ValueError(f"padding must be one of {PADDINGS}; got {padding!r}")
    if n.size and (n.min() < 1 or n.max() > min(motion.shape[-2], window)):
        raise ValueError(f"prefix lengths must be within 1..{min(motion.shape[-2], window)}; got {n.min()}..{n.max()}")
    time = np.arange(window)
    body = motion[..., :window, :] if motion.shape[-2] >= window else _pad_time(motion, window)
    keep = time[None, :] < n[:, None]  # (L, window)
    if padding == "zeros":
        return np.where(keep[..., None], body[..., None, :, :], 0.0)
    source = np.minimum(time[None, :], n[:, None] - 1)  # (L, window): index of the sample shown
    return body[..., source, :]


def _pad_time(motion: NDArray[np.float64], window: int) -> NDArray[np.float64]:
    out = np.zeros((*motion.shape[:-2], window, 3))
    out[..., : motion.shape[-2], :] = motion
    return out


def _features(features: ArrayLike, rt_mm: float) -> NDArray[np.float64]:
    return np.asarray(features, dtype=np.float64) / rt_mm


def gram_matrix(features: ArrayLike, kind: GramKind = "time", rt_mm: float = RT_MM) -> NDArray[np.float64]:
    """Gram matrix of features (..., 25, 256) divided by RT: time x time (default) or channel x channel."""
    f = _features(features, rt_mm)
    if kind == "time":
        return f @ np.swapaxes(f, -1, -2)
    if kind == "channel":
        return np.swapaxes(f, -1, -2) @ f
    raise ValueError(f"gram must be one of {GRAM_KINDS}; got {kind!r}")


def content_loss(
    generated_features: ArrayLike, content_features: ArrayLike, rt_mm: float = RT_MM
) -> NDArray[np.float64]:
    """mean(((G - C) / RT)^2) over the last two axes (the feature map)."""
    diff = _features(generated_features, rt_mm) - _features(content_features, rt_mm)
    return np.mean(diff**2, axis=(-2, -1))


def style_loss(
    generated_features: ArrayLike,
    style_features: ArrayLike,
    gram: GramKind = "time",
    rt_mm: float = RT_MM,
    style_gram: ArrayLike | None = None,
) -> NDArray[np.float64]:
    """mean((Gram(G) - Gram(S))^2) of features divided by RT.

    ``style_gram`` may carry a precomputed Gram of the style features (then ``style_features``
    is ignored), so that it is computed once per episode.
    """
    target = gram_matrix(style_features, gram, rt_mm) if style_gram is None else np.asarray(style_gram)
    return np.mean((gram_matrix(generated_features, gram, rt_mm) - target) ** 2, axis=(-2, -1))


def _sample(motion: NDArray[np.float64], index: NDArray[np.int64]) -> NDArray[np.float64]:
    """motion[..., index, :] with one index per leading element (broadcast)."""
    if index.ndim == 0:  # one step of one episode: the environments' hot path
        return motion[..., int(index), :]
    shape = np.broadcast_shapes(motion.shape[:-2], index.shape)
    motion = np.broadcast_to(motion, shape + motion.shape[-2:])
    index = np.broadcast_to(index, shape)
    return np.take_along_axis(motion, index[..., None, None], axis=-2)[..., 0, :]


def _lengths(n: ArrayLike) -> NDArray[np.int64]:
    lengths = np.asarray(n, dtype=np.int64)
    if np.any(lengths < 2):
        raise ValueError("the velocity and position terms need n >= 2 generated samples")
    return lengths


def distribution_velocity_loss(
    generated_mm: ArrayLike, style_mm: ArrayLike, n: ArrayLike, rt_mm: float = RT_MM
) -> NDArray[np.float64]:
    """The ``velocity="distribution"`` term at ``n`` samples: how far the distribution of the generated prefix's step
    sizes is from the style prefix's, whatever their order in time.

    The per-axis sizes |g[k] - g[k-1]| of the n - 1 steps of ``g[0:n]`` and those of ``s[0:n]`` are sorted and
    compared (the mean squared difference, in RT, over the steps and axes: a 1-D Wasserstein-2 distance per axis);
    the same for the n - 2 second differences |g[k+1] - 2 g[k] + g[k-1]| (n >= 3), added. Motions are (..., T, 3) mm
    with T >= n; ``n`` an int or an array broadcast with the batch.
    """
    lengths = _lengths(n)
    generated = np.asarray(generated_mm, dtype=np.float64) / rt_mm
    style = np.asarray(style_mm, dtype=np.float64) / rt_mm
    out = np.zeros(np.broadcast_shapes(generated.shape[:-2], style.shape[:-2], lengths.shape))
    for length in np.unique(lengths):
        value = np.zeros(np.broadcast_shapes(generated.shape[:-2], style.shape[:-2]))
        for order in (1, 2):
            if length - order < 1:
                continue
            g = np.sort(np.abs(np.diff(generated[..., :length, :], n=order, axis=-2)), axis=-2)
            s = np.sort(np.abs(np.diff(style[..., :length, :], n=order, axis=-2)), axis=-2)
            value = value + np.mean((g - s) ** 2, axis=(-2, -1))
        out = np.where(lengths == length, value, out)
    return out


def velocity_loss(
    generated_mm: ArrayLike, style_mm: ArrayLike, n: ArrayLike, kind: VelocityKind = "absolute", rt_mm: float = RT_MM
) -> NDArray[np.float64]:
    """Velocity term at ``n`` samples: the last step of the generated motion against the style's.

    ``kind="absolute"`` (the code) compares |step| per axis; ``"signed"`` (the paper's Eq. 6)
    compares the signed steps; ``"distribution"``: :func:`distribution_velocity_loss`. Motions are (..., T, 3) in mm
    with T >= n.
    """
    lengths = _lengths(n)
    if kind == "distribution":
        return distribution_velocity_loss(generated_mm, style_mm, lengths, rt_mm)
    generated = np.asarray(generated_mm, dtype=np.float64)
    style = np.asarray(style_mm, dtype=np.float64)
    gen_step = (_sample(generated, lengths - 1) - _sample(generated, lengths - 2)) / rt_mm
    style_step = (_sample(style, lengths - 1) - _sample(style, lengths - 2)) / rt_mm
    if kind == "absolute":
        gen_step, style_step = np.abs(gen_step), np.abs(style_step)
    elif kind != "signed":
        raise ValueError(f"velocity must be one of {VELOCITY_KINDS}; got {kind!r}")
    return np.mean((gen_step - style_step) ** 2, axis=-1)


def position_loss(
    generated_mm: ArrayLike, content_mm: ArrayLike, n: ArrayLike, rt_mm: float = RT_MM
) -> NDArray[np.float64]:
    """mean over axes of ((g[n-1] - c[n-1]) / RT)^2: how far the newest sample is from the content's."""
    lengths = np.asarray(n, dtype=np.int64)
    diff = _sample(np.asarray(generated_mm, dtype=np.float64), lengths - 1) - _sample(
        np.asarray(content_mm, dtype=np.float64), lengths - 1
    )
    return np.mean((diff / rt_mm) ** 2, axis=-1)


def end_position_loss(
    generated_mm: ArrayLike, content_mm: ArrayLike, n: ArrayLike, window: int = WINDOW_SAMPLES, rt_mm: float = RT_MM
) -> NDArray[np.float64]:
    """The end-position constraint: the position term at the window's last sample, 0 before it."""
    lengths = np.asarray(n, dtype=np.int64)
    last = np.minimum(lengths, window)
    value = position_loss(generated_mm, content_mm, last, rt_mm)
    return np.where(lengths == window, value, 0.0)


def step_terms(
    generated_features: ArrayLike,
    content_features: ArrayLike,
    style_features: ArrayLike,
    generated_mm: ArrayLike,
    content_mm: ArrayLike,
    style_mm: ArrayLike,
    n: ArrayLike,
    options: LossOptions | None = None,
    *,
    style_gram: ArrayLike | None = None,
    rt_mm: float = RT_MM,
) -> NDArray[np.float64]:
    """The five unweighted terms at ``n`` generated samples, batched over leading axes.

    Args:
        generated_features, content_features, style_features: (..., 25, 256) encoder
            features (raw, as the encoder returns them) of the padded prefixes of length ``n``.
        generated_mm, content_mm, style_mm: (..., T, 3) motions in mm with T >= n (the
            generated one may be only ``n`` long).
        n: generated samples so far (2..50), an int or an array broadcast with the batch.
        options: the variants; the original code's by default.
        style_gram: optional precomputed Gram of ``style_features``.

    Returns:
        (..., 5) terms in :data:`TERMS` order.
    """
    opts = options or LossOptions()
    lengths = _lengths(n)
    terms = [
        content_loss(generated_features, content_features, rt_mm),
        style_loss(generated_features, style_features, opts.gram, rt_mm, style_gram),
        velocity_loss(generated_mm, style_mm, lengths, opts.velocity, rt_mm),
        position_loss(generated_mm, content_mm, lengths, rt_mm),
        end_position_loss(generated_mm, content_mm, lengths, rt_mm=rt_mm),
    ]
    return np.stack(np.broadcast_arrays(*terms), axis=-1)


class EpisodeLoss:
    """The five terms step by step, with everything that is constant computed once.

    The environments call it at every step, so it trades generality for speed: a scalar ``n``,
    style prefix features and Grams prepared once per style, content prefix features once per
    episode (:meth:`start`). It computes exactly what :func:`step_terms` computes (a test checks
    every option).

    Args:
        style_features: (49, 25, 256) raw encoder features of the padded prefixes ``style[0:n]``,
            n = 2..50.
        style_mm: (50, 3) style window in mm.
        options: the variants; the original code's by default.
    """

    def __init__(
        self, style_features: ArrayLike, style_mm: ArrayLike, options: LossOptions | None = None, rt_mm: float = RT_MM
    ) -> None:
        self.options = options or LossOptions()
        self.rt_mm = rt_mm
        self._style_grams = gram_matrix(style_features, self.options.gram, rt_mm)
        self._style_mm = np.asarray(style_mm, dtype=np.float64)
        style_steps = np.diff(self._style_mm, axis=0) / rt_mm
        self._style_steps = np.abs(style_steps) if self.options.velocity == "absolute" else style_steps
        self._content_features = np.zeros((WINDOW_SAMPLES - 1, 25, 256))
        self._content_mm = np.zeros((WINDOW_SAMPLES, 3))

    def start(self, content_features: ArrayLike, content_mm: ArrayLike) -> None:
        """A new episode: (49, 25, 256) raw features of the padded prefixes ``content[0:n]`` and the content (50, 3)."""
        self._content_features = np.asarray(content_features, dtype=np.float64)
        self._content_mm = np.asarray(content_mm, dtype=np.float64)

    def __call__(
        self, generated_features: NDArray[np.float64], generated_mm: NDArray[np.float64], n: int
    ) -> NDArray[np.float64]:
        """Terms (5,) at ``n`` generated samples, from the raw features of the padded generated window."""
        k = n - 2
        rt = self.rt_mm
        diff = ((generated_features - self._content_features[k]) / rt).ravel()
        content = float(diff @ diff) / diff.size
        g = generated_features / rt
        gram = g @ g.T if self.options.gram == "time" else g.T @ g
        error = (gram - self._style_grams[k]).ravel()
        style = float(error @ error) / error.size
        if self.options.velocity == "distribution":
            velocity = float(distribution_velocity_loss(generated_mm[:n], self._style_mm, n, rt))
        else:
            step = (generated_mm[n - 1] - generated_mm[n - 2]) / rt
            if self.options.velocity == "absolute":
                step = np.abs(step)
            miss = step - self._style_steps[n - 2]
            velocity = float(miss @ miss) / 3.0
        offset = (generated_mm[n - 1] - self._content_mm[n - 1]) / rt
        position = float(offset @ offset) / 3.0
        end_position = position if n == WINDOW_SAMPLES else 0.0
        return np.array([content, style, velocity, position, end_position])


def time_style_losses_by_blocks(
    whole: ArrayLike,
    changed: ArrayLike,
    firsts: ArrayLike,
    style_whole: ArrayLike,
    style_changed: ArrayLike,
    empty_row: ArrayLike,
    rt_mm: float = RT_MM,
) -> NDArray[np.float64]:
    """The style term (time Gram) of L zero-padded prefixes given by blocks of their features, (L,).

    Prefix l's raw feature rows are the whole motion's ``whole[:first]`` (25, C), then its changed
    rows ``changed[l]`` (L, k, C) from ``firsts[l]`` on, then ``empty_row`` (C,) (relu(bias)); the
    style's prefixes likewise (``style_whole``, ``style_changed``, the same ``firsts``). The squared
    Gram errors are summed block by block (whole x whole, whole x empty, changed x whole, changed
    x changed, changed x empty; empty x empty is 0) instead of assembling the L Grams: the same value
    as :func:`style_loss` of the assembled features to float64 rounding.
    """
    w, c, sw, sc = (np.asarray(a, dtype=np.float64) for a in (whole, changed, style_whole, style_changed))
    empty = np.asarray(empty_row, dtype=np.float64)
    first = np.asarray(firsts, dtype=np.int64)
    rows, k = w.shape[0], c.shape[1]
    before = (np.arange(rows)[None, :] < first[:, None]).astype(np.float64)  # (L, 25): whole rows
    after = rows - (first + k)  # (L,): empty rows
    ww = (w @ w.T - sw @ sw.T) ** 2
    we = (w @ empty - sw @ empty) ** 2
    cw = (c @ w.T - sc @ sw.T) ** 2
    cc = (c @ c.transpose(0, 2, 1) - sc @ sc.transpose(0, 2, 1)) ** 2
    ce = (c @ empty - sc @ empty) ** 2
    total = (
        np.sum((before @ ww) * before, axis=1)
        + 2 * after * (before @ we)
        + 2 * np.sum(cw * before[:, None, :], axis=(1, 2))
        + cc.sum(axis=(1, 2))
        + 2 * after * ce.sum(axis=1)
    )
    return total / (rt_mm**4 * rows * rows)


class StreamingEpisodeLoss:
    """The five terms of B episodes that advance together, from features updated row by row.

    The fast path of the environments for the original code's options (time Gram, zero padding):
    one appended sample changes at most ``changed`` consecutive feature rows (3 for the encoder),
    so the content difference is summed once for the rows that no longer change plus the changed
    rows, and the difference of the 25 x 25 time Grams is updated in the changed rows and columns only. The terms
    equal :class:`EpisodeLoss`'s to float64 rounding (a test checks 1e-9). Rows beyond the samples
    must be those of the all-zero window in both feature maps, and features of motions that saw
    the same samples bit-identical, for a content term of exactly 0 when following.

    Features come time-major, (25, B, C) raw encoder features, as
    :attr:`npst3_gym.encoder.numpy_encoder.StreamingFeatures.rows` holds them.

    Args:
        style_features: (49, 25, C) raw features of the zero-padded prefixes ``style[0:n]``, n = 2..50.
        style_mm: (50, 3) style window in mm.
        batch: episodes B.
        velocity: the velocity term's variant (:class:`LossOptions`).
        changed: feature rows one sample can change.
    """

    def __init__(
        self,
        style_features: ArrayLike,
        style_mm: ArrayLike,
        batch: int,
        velocity: VelocityKind = "absolute",
        changed: int = 3,
        rt_mm: float = RT_MM,
    ) -> None:
        if velocity not in VELOCITY_KINDS:
            raise ValueError(f"velocity must be one of {VELOCITY_KINDS}; got {velocity!r}")
        features = np.asarray(style_features, dtype=np.float64)
        self.rt_mm = rt_mm
        self.size = batch
        self._changed = changed
        rows, channels = features.shape[1:]
        # The Grams of raw features, divided by RT^4 at the end: saves dividing the features every step.
        self._style_grams = gram_matrix(features, "time", rt_mm=1.0)  # (49, 25, 25)
        self._style_scale = 1.0 / (rt_mm**4 * rows * rows)
        self._style_mm = np.asarray(style_mm, dtype=np.float64)
        style_steps = np.diff(self._style_mm, axis=0)
        self._style_steps_mm = np.abs(style_steps) if velocity == "absolute" else style_steps
        self._absolute = velocity == "absolute"
        self._distribution = velocity == "distribution"
        self._content_scale = 1.0 / (rt_mm * rt_mm * rows * channels)
        self._point_scale = 1.0 / (3.0 * rt_mm * rt_mm)  # mean over the 3 axes of (mm / RT)^2
        self._error = np.zeros((batch, rows, rows))  # generated Gram - style Gram, updated in the changed rows
        self._diff = np.zeros((batch, changed, channels))
        self._diff_time_major = self._diff.transpose(1, 0, 2)  # a view: the rows' difference lands in _diff
        self._points = np.zeros((batch, 2, 3))  # velocity miss and position offset (mm)
        self._velocity_miss, self._offset = self._points[:, 0], self._points[:, 1]
        self._row_slices = tuple(slice(first, first + changed) for first in range(rows - changed + 1))
        # The terms are scaled once, together: the same products as scaling each term on its own.
        self._scales = np.array(
            [self._content_scale, self._style_scale, self._point_scale, self._point_scale, self._point_scale]
        )
        self._settled_sum = np.zeros(batch)
        self._settled = 0
        #: Distance (mm) of each episode's newest generated sample from the content's, (B,), after :meth:`step`.
        self.position_error_mm = np.zeros(batch)

    def start(self, generated_rows: NDArray[np.float64]) -> None:
        """A new set of episodes, from the (25, B, C) features of their first generated sample."""
        features = generated_rows.transpose(1, 0, 2)
        # Beyond the first step's changed rows, both Grams keep these entries until their rows change.
        self._error = features @ features.transpose(0, 2, 1) - self._style_grams[0]
        self._settled_sum = np.zeros(self.size)
        self._settled = 0

    def step(
        self,
        generated_rows: NDArray[np.float64],
        content_rows: NDArray[np.float64],
        generated_mm: NDArray[np.float64],
        content_mm: NDArray[np.float64],
        n: int,
        first: int,
    ) -> NDArray[np.float64]:
        """Terms (B, 5) at ``n`` generated samples of each episode (2..50).

        Args:
            generated_rows, content_rows: (25, B, C) raw features of the zero-padded generated motions
                and content prefixes ``content[0:n]``.
            generated_mm, content_mm: (B, >= n, 3) motions in mm.
            n: generated samples so far.
            first: the first of the feature rows that the n-th sample changed (rows before it are final).
        """
        while self._settled < first:  # a row that no longer changes: its content error is counted once
            self._settled_sum += _sums_of_squares(generated_rows[self._settled] - content_rows[self._settled])
            self._settled += 1
        rows = self._row_slices[first]
        size = self.size
        np.subtract(generated_rows[rows], content_rows[rows], out=self._diff_time_major)
        terms = np.empty((size, len(TERMS)))
        terms[:, 0] = self._settled_sum + _sums_of_squares(self._diff.reshape(size, -1))
        # Outside the changed rows and columns neither Gram changed since the last step: nor did their difference.
        error = self._error
        changed = generated_rows[rows].transpose(1, 0, 2)  # (B, changed, C)
        np.subtract(changed @ generated_rows.transpose(1, 2, 0), self._style_grams[n - 2, rows], out=error[:, rows])
        error[:, :, rows] = error[:, rows].transpose(0, 2, 1)
        terms[:, 1] = _sums_of_squares(error.reshape(size, -1))
        newest = generated_mm[:, n - 1]
        velocity_miss = self._velocity_miss
        np.subtract(newest, generated_mm[:, n - 2], out=velocity_miss)
        if self._absolute:
            np.abs(velocity_miss, out=velocity_miss)
        np.subtract(velocity_miss, self._style_steps_mm[n - 2], out=velocity_miss)
        np.subtract(newest, content_mm[:, n - 1], out=self._offset)
        squares = _sums_of_squares(self._points)  # (B, 2)
        terms[:, 2:4] = squares
        if self._distribution:  # already a mean of squares in RT: unscaled by the point scale below
            terms[:, 2] = (
                distribution_velocity_loss(generated_mm[:, :n], self._style_mm, n, self.rt_mm) / self._scales[2]
            )
        terms[:, 4] = squares[:, 1] if n == WINDOW_SAMPLES else 0.0
        terms *= self._scales
        self.position_error_mm = np.sqrt(squares[:, 1])
        return terms


def reward(terms: ArrayLike, weights: LossWeights | Mapping[str, float] | None = None) -> NDArray[np.float64]:
    """The reward: minus the weighted sum of terms (..., 5) → (...)."""
    return -(np.asarray(terms, dtype=np.float64) @ LossWeights.from_any(weights).as_array())


def check_windows(
    generated_mm: ArrayLike, content_mm: ArrayLike, style_mm: ArrayLike
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """The generated motions, contents and styles of whole-window losses as float64, each (50, 3) or (B, 50, 3)
    in mm (a ValueError names the one that is not)."""
    arrays = tuple(np.asarray(a, dtype=np.float64) for a in (generated_mm, content_mm, style_mm))
    for name, array in zip(("generated_mm", "content_mm", "style_mm"), arrays, strict=True):
        if array.shape[-2:] != (WINDOW_SAMPLES, 3) or array.ndim not in (2, 3):
            raise ValueError(f"{name} must have shape (50, 3) or (B, 50, 3); got {array.shape}")
    return arrays  # type: ignore[return-value]


def episode_terms(
    generated_mm: ArrayLike,
    content_mm: ArrayLike,
    style_mm: ArrayLike,
    features: FeaturesFn,
    options: LossOptions | None = None,
    *,
    rt_mm: float = RT_MM,
) -> NDArray[np.float64]:
    """The terms of every step of whole episodes, in a few batched encoder calls.

    Args:
        generated_mm: (50, 3) or (B, 50, 3) generated motions in mm.
        content_mm: (50, 3) or (B, 50, 3) content motions (broadcast against the batch).
        style_mm: (50, 3) or (B, 50, 3) style windows.
        features: maps (M, 50, 3) mm to (M, 25, 256) encoder features, e.g. ``encoder.features``.
        options: the variants; the original code's by default.

    Returns:
        (49, 5) or (B, 49, 5) terms: row k is step k + 1, when n = k + 2 samples are generated.
    """
    opts = options or LossOptions()
    generated, content, style = check_windows(generated_mm, content_mm, style_mm)
    lengths = np.arange(2, WINDOW_SAMPLES + 1)

    def prefix_features(motion: NDArray[np.float64]) -> NDArray[np.float64]:
        prefixes = prefix_windows(motion, lengths, opts.padding)  # (..., 49, 50, 3)
        flat = prefixes.reshape(-1, WINDOW_SAMPLES, 3)
        out = np.asarray(features(flat), dtype=np.float64)
        return out.reshape(prefixes.shape[:-2] + out.shape[-2:])

    style_features = prefix_features(style)
    terms = step_terms(
        prefix_features(generated),
        prefix_features(content),
        style_features,
        generated[..., None, :, :],
        content[..., None, :, :],
        style[..., None, :, :],
        lengths,
        opts,
        style_gram=gram_matrix(style_features, opts.gram, rt_mm),
        rt_mm=rt_mm,
    )
    return terms


def episode_returns(
    generated_mm: ArrayLike,
    content_mm: ArrayLike,
    style_mm: ArrayLike,
    features: FeaturesFn,
    options: LossOptions | None = None,
    weights: LossWeights | Mapping[str, float] | None = None,
) -> NDArray[np.float64]:
    """The NPST3 return (sum of the 49 step rewards) of whole episodes: () or (B,) from (50, 3) or (B, 50, 3).

    Arguments as :func:`episode_terms`; ``weights`` as :func:`reward`. Minus it is the episode loss.
    """
    terms = episode_terms(generated_mm, content_mm, style_mm, features, options)
    return np.asarray(reward(terms, weights).sum(axis=-1))
