"""The direct optimiser's torch loss as it was before issue 17's rework, for benchmarks/optimize_speed.py.

It masked every tap of the prefixes' boundary rows (an einsum over a gathered (B, 5, 49, 4, C)
tensor) and assembled the 49 prefix Grams (B, 49, 25, 25) with nested ``torch.where`` before the
style term; today's :class:`npst3_gym.learn.optimize.EpisodeLossTorch` computes the same loss from
partial tap sums and Gram blocks. Passed to ``optimize_windows(objective=...)``.
"""

from __future__ import annotations

import torch

from npst3_gym.core.losses import LossOptions, LossWeights
from npst3_gym.core.motion import RT_MM, WINDOW_SAMPLES
from npst3_gym.encoder import KERNEL_SIZE, Encoder


class ReferenceEpisodeLossTorch(torch.nn.Module):
    """The optimiser's loss before issue 17's rework (the benchmark's baseline).

    The NPST3 episode loss (sum of the weighted terms of the 49 steps) of motions (B, 50, 3), in torch.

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
            else:
                self.content_features = self.prefix_features(self.content) / RT_MM
            style_features = self.prefix_features(self.style) / RT_MM
            self.style_gram = self._gram(style_features)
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
        half = KERNEL_SIZE // 2
        boundary = n[:, None] - 2 + torch.arange(4)[None, :]  # (49, 4) rows n-2..n+1
        taps = torch.arange(KERNEL_SIZE)
        sample = boundary[:, :, None] + taps[None, None, :] - half
        self.boundary_mask = (sample < n[:, None, None]).to(dtype)  # (49, 4, k); samples < 0 are zero already
        self.boundary_rows = boundary.clamp(max=WINDOW_SAMPLES - 1)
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

    def _structure(self, motion: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The whole motion's features (B, 25, C) and each prefix's 3 slot rows (B, 49, 3, C)."""
        batch, half = motion.shape[0], KERNEL_SIZE // 2
        padded = torch.nn.functional.pad(motion, (0, 0, half, half))
        contributions = torch.stack(
            [padded[:, k : k + WINDOW_SAMPLES] @ self.weight[:, :, k].T for k in range(KERNEL_SIZE)], dim=1
        )  # (B, k, 50, C): tap k's share of every conv row
        hidden = contributions.sum(dim=1) + self.bias  # the whole motion's conv rows
        channels = hidden.shape[-1]
        whole = torch.relu(hidden).reshape(batch, WINDOW_SAMPLES // 2, 2, channels).amax(dim=2)
        gathered = contributions[:, :, self.boundary_rows]  # (B, k, 49, 4, C)
        boundary = torch.einsum("bkniC,nik->bniC", gathered, self.boundary_mask) + self.bias  # (B, 49, 4, C)
        steps = torch.arange(WINDOW_SAMPLES - 1)[:, None, None]
        rows = torch.where(
            (self.slot_kind == 0)[..., None],
            hidden[:, self.slot_rows],
            torch.where((self.slot_kind == 1)[..., None], boundary[:, steps, self.slot_boundary], self.bias),
        )  # (B, 49, 3, 2, C)
        return whole, torch.relu(rows).amax(dim=3)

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

    def _gram(self, features: torch.Tensor) -> torch.Tensor:
        if self.options.gram == "time":
            return features @ features.transpose(-1, -2)
        return features.transpose(-1, -2) @ features

    def _structured_content_style(self, generated: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """Content and style terms (B, 49) from the block structure of the prefixes' features.

        Pooled row j of prefix n is the whole motion's row (j < j_lo), one of 3 slots, or relu(bias):
        the content term sums whole-row differences cumulatively plus the slots' (bias rows cancel),
        and each Gram is assembled from the products of those three kinds of rows.
        """
        whole, slots = self._structure(generated)
        whole, slots = whole / RT_MM, slots / RT_MM
        bias = torch.relu(self.bias) / RT_MM
        rows, channels = whole.shape[1], whole.shape[2]
        batch, steps = generated.shape[0], WINDOW_SAMPLES - 1
        row_differences = ((whole - self.content_whole) ** 2).sum(dim=-1)  # (B, 25)
        cumulative = torch.nn.functional.pad(torch.cumsum(row_differences, dim=1), (1, 0))  # (B, 26)
        slot_differences = (((slots - self.content_slots) ** 2).sum(dim=-1) * self.slot_valid).sum(dim=-1)
        content = (cumulative[:, self.j_lo] + slot_differences) / (rows * channels)
        # Gram entries by the kinds of the two rows: whole (0), slot (1), bias (2)
        ww = (whole @ whole.transpose(1, 2))[:, None]  # (B, 1, 25, 25)
        ws = torch.einsum("bic,bnsc->bnis", whole, slots)  # (B, 49, 25, 3)
        ss = slots @ slots.transpose(-1, -2)  # (B, 49, 3, 3)
        wb = (whole @ bias)[:, None, :]  # (B, 1, 25)
        sb = slots @ bias  # (B, 49, 3)
        bb = bias @ bias
        slot_of = self.row_slot.expand(batch, steps, rows)  # (B, 49, 25)
        ws_j = torch.gather(ws, 3, slot_of[:, :, None, :].expand(batch, steps, rows, rows))  # W_i . S_slot(j)
        ss_i = torch.gather(ss, 2, slot_of[..., None].expand(batch, steps, rows, 3))  # S_slot(i) . S_s
        ss_ij = torch.gather(ss_i, 3, slot_of[:, :, None, :].expand(batch, steps, rows, rows))
        sb_i = torch.gather(sb, 2, slot_of)  # (B, 49, 25)
        kind_i = self.row_kind[None, :, :, None]
        kind_j = self.row_kind[None, :, None, :]
        gram = torch.where(
            kind_i == 0,
            torch.where(kind_j == 0, ww, torch.where(kind_j == 1, ws_j, wb[..., None])),
            torch.where(
                kind_i == 1,
                torch.where(kind_j == 0, ws_j.transpose(-1, -2), torch.where(kind_j == 1, ss_ij, sb_i[..., None])),
                torch.where(kind_j == 0, wb[:, :, None, :], torch.where(kind_j == 1, sb_i[:, :, None, :], bb)),
            ),
        )
        style = ((gram - self.style_gram) ** 2).mean(dim=(-2, -1))
        return content, style

    def terms(self, generated: torch.Tensor) -> torch.Tensor:
        """Unweighted terms (B, 49, 5) of motions (B, 50, 3)."""
        if self._structured:
            content, style = self._structured_content_style(generated)
        else:
            features = self.prefix_features(generated) / RT_MM
            content = ((features - self.content_features) ** 2).mean(dim=(-2, -1))
            style = ((self._gram(features) - self.style_gram) ** 2).mean(dim=(-2, -1))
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
