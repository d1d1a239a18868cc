"""Direct optimisation of a window's 49 steps under the NPST3 loss (no training needed).

As Gatys et al. optimise an image, this optimises the motion: the 49 step actions, bounded by
+-AR through tanh, are adjusted by Adam to minimise the same episode loss that the environments'
reward sums (``-return``), through the differentiable encoder. It is the offline best the reward
allows, and the yardstick for TD3 policies (their *gain* is measured against it).

The generated motion is built like the point env builds it: ``g[0] = content[0]`` and
``g[k] = clip(g[k-1] + AR tanh(u_k), +-RT)``. The loss is computed for all 49 prefixes at once;
with zero padding (the default) every prefix's features are the whole motion's except for three
pooled rows around its end (computed from four conv rows, partial sums over the taps) and the bias
beyond, instead of 49 separate convolutions; with the time Gram the style term is summed block by
block from those three kinds of rows, without assembling the 49 Grams.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.losses import LossOptions, LossProfile, LossWeights, ProfileName, resolve_loss
from npst3_gym.core.motion import ACTION_BOUND_MM, RT_MM, WINDOW_SAMPLES
from npst3_gym.core.names import OPTIMIZE_ITERATIONS
from npst3_gym.encoder import KERNEL_SIZE, Encoder, load_encoder
from npst3_gym.envs.episodes import window_returns

STEPS = WINDOW_SAMPLES - 1


@dataclass
class OptimizeResult:
    """What :func:`optimize_windows` found, for B windows.

    Attributes:
        generated_mm: (B, 50, 3) the optimised motions.
        actions: (B, 49, 3) their actions in [-1, 1] (absolute mode: step / AR).
        episode_loss: (B,) the episode loss (-return) of the optimised motions.
        follow_loss: (B,) the episode loss of following the content exactly.
        history: (iterations + 1, B) the loss during the optimisation.
    """

    generated_mm: NDArray[np.float64]
    actions: NDArray[np.float64]
    episode_loss: NDArray[np.float64]
    follow_loss: NDArray[np.float64]
    history: NDArray[np.float64]


class EpisodeLossTorch(torch.nn.Module):
    """The NPST3 episode loss (sum of the weighted terms of the 49 steps) of motions (B, 50, 3), in torch.

    float32 by default (twice as fast as float64); the optimiser reports exact float64 losses.
    """

    def __init__(
        self,
        encoder: Encoder,
        content_mm: torch.Tensor,
        style_mm: torch.Tensor,
        weights: LossWeights,
        options: LossOptions,
        dtype: torch.dtype = torch.float32,
    ) -> None:
        super().__init__()
        conv = encoder.module.encode_conv
        self.weight = conv.weight.detach().to(dtype)  # (channels, 3, k)
        assert conv.bias is not None
        self.bias = conv.bias.detach().to(dtype)
        self.options = options
        self.w = torch.tensor(LossWeights.as_array(weights), dtype=dtype)
        self._index_prefix_structure(dtype)
        # With zero padding and the time Gram, the loss uses the prefixes' block structure directly.
        self._structured = options.padding == "zeros" and options.gram == "time"
        self.content = content_mm.to(dtype)
        self.style = style_mm.to(dtype)
        with torch.no_grad():
            if self._structured:
                whole, slots = self._structure(self.content)
                self.content_whole, self.content_slots = whole / RT_MM, slots / RT_MM
                self._style_blocks = self._gram_blocks(*(part / RT_MM for part in self._structure(self.style)))
            else:
                self.content_features = self.prefix_features(self.content) / RT_MM
                self.style_features = self.prefix_features(self.style) / RT_MM
                self.style_gram = self._gram(self.style_features)
        style_steps = torch.diff(self.style, dim=-2) / RT_MM
        self.style_steps = style_steps.abs() if options.velocity == "absolute" else style_steps

    def _index_prefix_structure(self, dtype: torch.dtype) -> None:
        """Index tensors for the zero-padded prefixes' structure.

        For prefix n (samples 0..n-1), conv row t equals the whole motion's row if t <= n-3, the
        bias alone if t >= n+2, and needs the masked taps only for the 4 rows n-2..n+1. Pooled
        row j is then the whole motion's if j < j_lo(n) = (n-2)//2, relu(bias) if j > j_lo + 2,
        and one of 3 "slots" computed from those rows otherwise.
        """
        n = torch.arange(2, WINDOW_SAMPLES + 1)
        steps = WINDOW_SAMPLES - 1
        boundary = n[:, None] - 2 + torch.arange(4)[None, :]  # (49, 4) rows n-2..n+1
        # Row n-2+i of prefix n has seen the samples of its first 4-i taps: a partial sum over the taps.
        self.boundary_rows = boundary.clamp(max=WINDOW_SAMPLES - 1)
        self.boundary_taps = (3 - torch.arange(4))[None, :].expand(steps, 4)  # index of the partial sum (4 - i taps)
        j_lo = (n - 2) // 2
        slot_rows = 2 * (j_lo[:, None, None] + torch.arange(3)[None, :, None]) + torch.arange(2)[None, None, :]
        self.slot_kind = torch.where(
            slot_rows <= n[:, None, None] - 3, 0, torch.where(slot_rows >= n[:, None, None] + 2, 2, 1)
        )  # (49, 3, 2)
        self.slot_rows = slot_rows.clamp(max=WINDOW_SAMPLES - 1)
        self.slot_boundary = (slot_rows - (n[:, None, None] - 2)).clamp(0, 3)
        j = torch.arange(WINDOW_SAMPLES // 2)[None, :]
        self.j_lo = j_lo
        self.slot_valid = ((j_lo[:, None] + torch.arange(3)[None, :]) < WINDOW_SAMPLES // 2).to(dtype)  # (49, 3)
        self.row_kind = torch.where(j < j_lo[:, None], 0, torch.where(j <= j_lo[:, None] + 2, 1, 2))  # (49, 25)
        self.row_slot = (j - j_lo[:, None]).clamp(0, 2)
        # One gather builds the slots' conv rows from [whole conv rows (50), boundary rows (49 x 4), bias (1)].
        step = torch.arange(steps)[:, None, None]
        self.slot_source = torch.where(
            self.slot_kind == 0,
            self.slot_rows,
            torch.where(
                self.slot_kind == 1, WINDOW_SAMPLES + 4 * step + self.slot_boundary, WINDOW_SAMPLES + 4 * steps
            ),
        )  # (49, 3, 2)
        # For the style loss by blocks: which pooled rows are whole-motion rows, and how many are bias rows.
        self.whole_mask = (self.row_kind == 0).to(dtype)  # (49, 25)
        self.bias_rows = (self.row_kind == 2).sum(dim=1).to(dtype)  # (49,)

    def _structure(self, motion: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The whole motion's features (B, 25, C) and each prefix's 3 slot rows (B, 49, 3, C)."""
        batch, half = motion.shape[0], KERNEL_SIZE // 2
        padded = torch.nn.functional.pad(motion, (0, 0, half, half))
        contributions = torch.stack(
            [padded[:, k : k + WINDOW_SAMPLES] @ self.weight[:, :, k].T for k in range(KERNEL_SIZE)], dim=1
        )  # (B, k, 50, C): tap k's share of every conv row
        partial = torch.cumsum(contributions, dim=1) + self.bias  # (B, k, 50, C): conv rows after their first k+1 taps
        hidden = partial[:, -1]  # the whole motion's conv rows
        channels = hidden.shape[-1]
        whole = torch.relu(hidden).reshape(batch, WINDOW_SAMPLES // 2, 2, channels).amax(dim=2)
        boundary = partial[:, self.boundary_taps, self.boundary_rows]  # (B, 49, 4, C)
        sources = torch.cat(
            [hidden, boundary.reshape(batch, -1, channels), self.bias.expand(batch, 1, channels)], dim=1
        )
        rows = sources[:, self.slot_source]  # (B, 49, 3, 2, C)
        return whole, torch.relu(rows).amax(dim=3)

    def _gram_blocks(
        self, whole: torch.Tensor, slots: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
        """The distinct entries of every prefix's time Gram, from its three kinds of rows.

        Whole-motion rows (W), the prefix's slots (S) and relu(bias) rows (b): W W^T (B, 25, 25),
        W b (B, 25), S W^T (B, 49, 3, 25), S S^T (B, 49, 3, 3), S b (B, 49, 3); b b is the same in
        every Gram (it cancels against the style's).
        """
        bias = torch.relu(self.bias) / RT_MM
        return (
            whole @ whole.transpose(1, 2),
            whole @ bias,
            torch.einsum("bnsc,bic->bnsi", slots, whole),
            slots @ slots.transpose(-1, -2),
            slots @ bias,
        )

    def _zero_padded_prefix_features(self, motion: torch.Tensor) -> torch.Tensor:
        whole, slots = self._structure(motion)
        kind = self.row_kind[..., None]
        return torch.where(
            kind == 0,
            whole[:, None],
            torch.where(
                kind == 1, slots[:, torch.arange(WINDOW_SAMPLES - 1)[:, None], self.row_slot], torch.relu(self.bias)
            ),
        )

    def prefix_features(self, motion: torch.Tensor) -> torch.Tensor:
        """Features (B, 49, 25, C) of the padded prefixes motion[0:n], n = 2..50."""
        if self.options.padding == "last":
            lengths = torch.arange(2, WINDOW_SAMPLES + 1)
            index = torch.minimum(torch.arange(WINDOW_SAMPLES)[None, :], lengths[:, None] - 1)  # (49, 50)
            windows = motion[..., index, :]  # (B, 49, 50, 3)
            flat = windows.reshape(-1, WINDOW_SAMPLES, 3).transpose(1, 2)
            hidden = torch.nn.functional.conv1d(flat, self.weight, self.bias, padding=KERNEL_SIZE // 2)
            pooled = torch.nn.functional.max_pool1d(torch.relu(hidden), 2).transpose(1, 2)
            return pooled.reshape(*windows.shape[:2], WINDOW_SAMPLES // 2, -1)
        return self._zero_padded_prefix_features(motion)

    def _channel_style(self, features: torch.Tensor) -> torch.Tensor:
        """mean((G^T G - S^T S)^2) over the C x C channel Gram, as ||G G^T||^2 - 2 ||G S^T||^2 + ||S S^T||^2 over C^2:
        three 25 x 25 products instead of two C x C ones (C = 256: about 10x less work, the same value)."""
        style = self.style_features
        squares = (
            (features @ features.transpose(-1, -2)).square().sum(dim=(-2, -1))
            - 2 * (features @ style.transpose(-1, -2)).square().sum(dim=(-2, -1))
            + (style @ style.transpose(-1, -2)).square().sum(dim=(-2, -1))
        )
        return squares / features.shape[-1] ** 2

    def _gram(self, features: torch.Tensor) -> torch.Tensor:
        if self.options.gram == "time":
            return features @ features.transpose(-1, -2)
        return features.transpose(-1, -2) @ features

    def _structured_content_style(self, generated: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Content and style terms (B, 49) from the block structure of the prefixes' features.

        Pooled row j of prefix n is the whole motion's row (j < j_lo), one of 3 slots, or relu(bias),
        in the generated motion and in the style alike: the content term sums whole-row differences
        cumulatively plus the slots' (bias rows cancel), and the style term sums the squared Gram
        errors block by block (whole x whole, whole x bias, slot x whole, slot x slot, slot x bias)
        without assembling the 49 Grams.
        """
        whole, slots = self._structure(generated)
        whole, slots = whole / RT_MM, slots / RT_MM
        rows, channels = whole.shape[1], whole.shape[2]
        row_differences = ((whole - self.content_whole) ** 2).sum(dim=-1)  # (B, 25)
        cumulative = torch.nn.functional.pad(torch.cumsum(row_differences, dim=1), (1, 0))  # (B, 26)
        slot_differences = (((slots - self.content_slots) ** 2).sum(dim=-1) * self.slot_valid).sum(dim=-1)
        content = (cumulative[:, self.j_lo] + slot_differences) / (rows * channels)
        blocks = zip(self._gram_blocks(whole, slots), self._style_blocks, strict=True)
        ww, wb, sw, ss, sb = ((mine - target) ** 2 for mine, target in blocks)
        w, v = self.whole_mask, self.slot_valid  # (49, 25), (49, 3)
        whole_whole = ((ww @ w.T).transpose(1, 2) * w).sum(dim=-1)  # (B, 49)
        whole_bias = 2 * self.bias_rows * (wb @ w.T)
        slot_whole = 2 * ((sw * w[:, None, :]).sum(dim=-1) * v).sum(dim=-1)
        slot_slot = (ss * v[:, :, None] * v[:, None, :]).sum(dim=(-2, -1))
        slot_bias = 2 * self.bias_rows * (sb * v).sum(dim=-1)
        style = (whole_whole + whole_bias + slot_whole + slot_slot + slot_bias) / (rows * rows)
        return content, style

    def terms(self, generated: torch.Tensor) -> torch.Tensor:
        """Unweighted terms (B, 49, 5) of motions (B, 50, 3)."""
        if self._structured:
            content, style = self._structured_content_style(generated)
        else:
            features = self.prefix_features(generated) / RT_MM
            content = ((features - self.content_features) ** 2).mean(dim=(-2, -1))
            if self.options.gram == "channel":
                style = self._channel_style(features)
            else:
                style = ((self._gram(features) - self.style_gram) ** 2).mean(dim=(-2, -1))
        if self.options.velocity == "distribution":
            velocity = distribution_velocity_terms(generated, self.style)
        else:
            steps = torch.diff(generated, dim=-2) / RT_MM
            if self.options.velocity == "absolute":
                steps = steps.abs()
            velocity = ((steps - self.style_steps) ** 2).mean(dim=-1)
        position = (((generated[:, 1:] - self.content[..., 1:, :]) / RT_MM) ** 2).mean(dim=-1)
        end = torch.zeros_like(position)
        end[:, -1] = position[:, -1]
        return torch.stack([content, style, velocity, position, end], dim=-1)

    def forward(self, generated: torch.Tensor) -> torch.Tensor:
        """Episode loss (B,): the sum over steps of the weighted terms (= -return)."""
        return (self.terms(generated) @ self.w).sum(dim=-1)


def _sorted_prefixes(values: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """Values (..., M) -> every prefix of them sorted, (..., M, M) (row m - 1: the first m values, then a large
    filler), and the (M, M) mask of the prefixes' entries."""
    size = values.shape[-1]
    valid = torch.arange(size)[None, :] < torch.arange(1, size + 1)[:, None]
    filled = torch.where(valid, values[..., None, :], torch.full_like(values[..., None, :], 1e6))
    return torch.sort(filled, dim=-1).values, valid


def distribution_velocity_terms(generated_mm: torch.Tensor, style_mm: torch.Tensor) -> torch.Tensor:
    """The ``velocity="distribution"`` term of every step (B, 49) of motions (B, 50, 3) mm against styles (B or 1,
    50, 3) mm: :func:`npst3_gym.core.losses.distribution_velocity_loss` at n = 2..50, differentiable."""
    total = generated_mm.new_zeros(generated_mm.shape[0], WINDOW_SAMPLES - 1)
    for order in (1, 2):
        g = torch.diff(generated_mm, n=order, dim=-2).abs().transpose(-1, -2) / RT_MM  # (B, 3, 50 - order)
        s = torch.diff(style_mm.to(generated_mm.dtype), n=order, dim=-2).abs().transpose(-1, -2) / RT_MM
        g_sorted, valid = _sorted_prefixes(g)
        s_sorted, _ = _sorted_prefixes(s)
        squares = torch.where(valid, (g_sorted - s_sorted) ** 2, 0.0).sum(dim=-1) / valid.sum(dim=-1)  # (B, 3, M)
        total[:, order - 1 :] = total[:, order - 1 :] + squares.mean(dim=1)
    return total


def rollout(start_mm: torch.Tensor, steps_mm: torch.Tensor) -> torch.Tensor:
    """The point env's motion from start points (B, 3): g[0] = start, g[k] = clip(g[k-1] + step_k, +-RT); (B, 50, 3)."""
    points = [start_mm]
    for k in range(STEPS):
        points.append(torch.clamp(points[-1] + steps_mm[:, k], -RT_MM, RT_MM))
    return torch.stack(points, dim=1)


def optimize_windows(
    content_mm: ArrayLike,
    style_mm: ArrayLike,
    *,
    encoder: Any = None,
    profile: ProfileName | str | LossProfile | None = None,
    weights: LossWeights | dict[str, float] | None = None,
    options: LossOptions | None = None,
    iterations: int = OPTIMIZE_ITERATIONS,
    learning_rate: float = 0.2,
    start_mm: ArrayLike | None = None,
    prefix_mm: ArrayLike | None = None,
    prefix_samples: ArrayLike | None = None,
    objective: Callable[[torch.Tensor], torch.Tensor] | None = None,
    progress: bool = False,
    threads: int | None = 1,
) -> OptimizeResult:
    """Optimise the 49 steps of each window to minimise the NPST3 episode loss.

    Args:
        content_mm: (50, 3) or (B, 50, 3) content windows in mm.
        style_mm: (50, 3) (shared) or (B, 50, 3) style windows in mm.
        encoder: None (bundled), a path, or an Encoder.
        profile: the loss profile (:data:`npst3_gym.core.losses.PROFILES`; default ``faithful``, the code's).
        weights, options: the loss's weights and variants, overriding the profile's (a dict: some of them).
        start_mm: (3,) or (B, 3) where each generated motion starts (mm); default the content's
            first point (as the envs). A later window of a long motion starts where the previous ended.
        prefix_mm, prefix_samples: (B, 50, 3) motions and (B,) counts k >= 1: the first k samples of
            each generated motion are fixed to ``prefix_mm[:, :k]`` and only the later steps are
            optimised (the best continuation from a state a policy visited; DAgger-style labels).
            The start is then ``prefix_mm[:, 0]``.
        iterations: Adam steps (60 with the default step size reach within 1 % of 150 steps' loss).
        learning_rate: Adam's step size on the pre-tanh actions (0.2 found lowest of 0.05-0.5 on
            linear contents; 0.5 diverges on calm).
        objective: minimise this instead: a function of the generated motions (B, 50, 3) mm (float32
            tensor) giving one loss per window (B,), e.g. :func:`npst3_gym.learn.refine.training_losses`
            (a training loss, to see what its optimum looks like). ``episode_loss`` still reports
            the episode loss of ``weights`` and ``options``.
        progress: show a progress bar over the iterations (with the mean loss so far).
        threads: torch threads during the optimisation (restored after); None keeps torch's setting.
            One by default: these small products gain nothing from a second thread and lose much
            when another process keeps a core busy.

    Returns:
        An :class:`OptimizeResult`; the optimisation starts from following the content, so the
        result is never worse than follow (the best iterate is kept).
    """
    if iterations < 0:
        raise ValueError(f"iterations must be >= 0; got {iterations}")
    content = torch.as_tensor(np.asarray(content_mm, dtype=np.float64))
    style = torch.as_tensor(np.asarray(style_mm, dtype=np.float64))
    if content.ndim == 2:
        content = content[None]
    if style.ndim == 2:
        style = style[None]
    for name, array in (("content_mm", content), ("style_mm", style)):
        if array.shape[-2:] != (WINDOW_SAMPLES, 3) or not torch.isfinite(array).all():
            raise ValueError(f"{name} must be finite windows of shape (50, 3) or (B, 50, 3); got {tuple(array.shape)}")
    start = content[:, 0] if start_mm is None else torch.as_tensor(np.asarray(start_mm, dtype=np.float64))
    start = start.expand(content.shape[0], 3) if start.ndim == 1 else start
    if start.shape != (content.shape[0], 3) or not torch.isfinite(start).all():
        raise ValueError(f"start_mm must be finite, shape (3,) or ({content.shape[0]}, 3); got {tuple(start.shape)}")
    fixed_steps, free = None, None
    if prefix_mm is not None or prefix_samples is not None:
        if prefix_mm is None or prefix_samples is None:
            raise ValueError("give prefix_mm and prefix_samples together")
        prefix = torch.as_tensor(np.asarray(prefix_mm, dtype=np.float64))
        counts = torch.as_tensor(np.asarray(prefix_samples, dtype=np.int64)).reshape(-1)
        if prefix.shape != content.shape or counts.shape != (content.shape[0],):
            raise ValueError(
                f"prefix_mm must have shape {tuple(content.shape)} and prefix_samples ({content.shape[0]},)"
            )
        if bool((counts < 1).any()) or bool((counts > WINDOW_SAMPLES).any()):
            raise ValueError("prefix_samples must be in 1..50")
        start = prefix[:, 0]
        fixed_steps = torch.diff(prefix, dim=1).float()
        free = (torch.arange(STEPS)[None, :] >= (counts[:, None] - 1))[..., None]  # (B, 49, 1)
    model = load_encoder(encoder)
    loss_weights, loss_options = resolve_loss(profile, weights, options)
    loss_fn = objective or EpisodeLossTorch(model, content, style, loss_weights, loss_options)  # float32: twice as fast
    content32 = content.float()
    follow_steps = torch.clamp(torch.diff(content32, dim=1) / ACTION_BOUND_MM, -0.999, 0.999)
    raw = torch.atanh(follow_steps).clone().requires_grad_(True)
    optimizer = torch.optim.Adam([raw], lr=learning_rate)
    best_loss = torch.full((content.shape[0],), torch.inf)
    best_raw = raw.detach().clone()
    history = []

    def steps_of(raw_actions: torch.Tensor) -> torch.Tensor:
        steps = ACTION_BOUND_MM * torch.tanh(raw_actions)
        if free is None or fixed_steps is None:
            return steps
        return torch.where(free, steps, fixed_steps.to(steps.dtype))

    from tqdm.auto import tqdm

    bar = tqdm(total=iterations, desc="optimising", unit="it", disable=not progress, leave=False)
    previous_threads = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        for iteration in range(iterations + 1):
            generated = rollout(start.float(), steps_of(raw))
            loss = loss_fn(generated)
            with torch.no_grad():
                history.append(loss.numpy().copy())
                better = loss < best_loss
                best_loss = torch.where(better, loss, best_loss)
                best_raw[better] = raw[better]
            if iteration == iterations:
                break
            bar.update(1)
            bar.set_postfix(loss=f"{float(best_loss.mean()):.4f}", refresh=False)
            optimizer.zero_grad()
            loss.sum().backward()
            optimizer.step()
    finally:
        torch.set_num_threads(previous_threads)
        bar.close()
    with torch.no_grad():
        steps_mm = steps_of(best_raw.double())
        actions = steps_mm / ACTION_BOUND_MM
        generated = rollout(start, steps_mm)
        follow = rollout(start, torch.clamp(torch.diff(content, dim=1), -ACTION_BOUND_MM, ACTION_BOUND_MM))

    def exact_loss(motions: torch.Tensor) -> NDArray[np.float64]:
        """The episode loss in float64, from the env's streamed numpy reward."""
        return -window_returns(motions.numpy(), content.numpy(), style.numpy(), model, loss_options, loss_weights)

    return OptimizeResult(
        generated_mm=generated.numpy(),
        actions=actions.numpy(),
        episode_loss=exact_loss(generated),
        follow_loss=exact_loss(follow),
        history=np.stack(history).astype(np.float64),
    )
