"""The encoder's features in numpy, without torch: what the environments compute their reward with.

The loss reads only the encoder's first layer (Conv1d 3→256, kernel 5, 'same' padding, ReLU,
MaxPool 2 → features 25 × 256), so the environments evaluate that layer in float64 numpy:
:class:`NumpyEncoder` for whole windows, :class:`StreamingFeatures` for a window that grows one
sample per step. Their weights come from a safetensors file of ours, such as the bundled
``npst3_gym/data/encoder.safetensors`` (:meth:`NumpyEncoder.from_safetensors`; read by safetensors
into numpy arrays, as ``safetensors.numpy.load_file`` does: tensors and strings only, no code
runs), or from a torch :class:`~npst3_gym.encoder.model.Encoder` (``Encoder.numpy_encoder()``,
the same code on the same weights).

Importing this module imports neither torch nor h5py; :func:`npst3_gym.encoder.loading.load_numpy_encoder`
is the loader that accepts every kind of weight file.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.files import PathLike, atomic_write
from npst3_gym.core.motion import WINDOW_SAMPLES

#: Channels of the feature map.
FEATURE_CHANNELS: int = 256
#: Time steps of the feature map (50 samples max-pooled by 2).
FEATURE_STEPS: int = WINDOW_SAMPLES // 2
#: Taps of the encoder convolution (samples).
KERNEL_SIZE: int = 5
#: Marks our weight files (torch and safetensors), so that a foreign file is refused with a clear message.
WEIGHTS_FORMAT: str = "npst3-gym-encoder/1"
#: File name of the bundled weights in safetensors format inside the package (made from ``encoder.pt``).
BUNDLED_SAFETENSORS: str = "encoder.safetensors"
#: The autoencoder's tensors (torch ``state_dict`` names, Conv1d layout [out, in, tap]) and their shapes.
AUTOENCODER_SHAPES: dict[str, tuple[int, ...]] = {
    "encode_conv.weight": (FEATURE_CHANNELS, 3, KERNEL_SIZE),
    "encode_conv.bias": (FEATURE_CHANNELS,),
    "decode_conv.weight": (3, FEATURE_CHANNELS, KERNEL_SIZE),
    "decode_conv.bias": (3,),
}
#: The tensors the features need (the first conv layer); the decoder's are optional in a file.
ENCODER_TENSORS: tuple[str, str] = ("encode_conv.weight", "encode_conv.bias")


class NumpyEncoder:
    """The encoder's first layer in float64 numpy: features of motions in mm, without torch.

    Args:
        weight: the conv kernel (C, 3, 5) in torch Conv1d layout [output channel, input axis, tap].
        bias: the conv bias (C,).
        source: where the weights came from (a file path, for messages).

    ``numpy_features`` takes one window (50, 3) or a batch (B, 50, 3) in mm and returns float64
    (25, C) / (B, 25, C); ``streaming()`` gives a :class:`StreamingFeatures` on the same weights.
    The arrays are copied and read-only.
    """

    def __init__(self, weight: ArrayLike, bias: ArrayLike, source: str = "") -> None:
        weight64 = np.asarray(weight, dtype=np.float64)
        bias64 = np.array(bias, dtype=np.float64)
        if weight64.ndim != 3 or weight64.shape[1:] != (3, KERNEL_SIZE) or bias64.shape != weight64.shape[:1]:
            raise ValueError(
                f"the encoder conv needs a weight (C, 3, {KERNEL_SIZE}) and a bias (C,); "
                f"got {weight64.shape} and {bias64.shape}"
            )
        if not (np.all(np.isfinite(weight64)) and np.all(np.isfinite(bias64))):
            raise ValueError("the encoder conv weights contain NaN or infinite values")
        # im2col layout: row tap * 3 + axis, one column per output channel
        kernel = np.ascontiguousarray(weight64.transpose(2, 1, 0).reshape(KERNEL_SIZE * 3, weight64.shape[0]))
        kernel.setflags(write=False)
        bias64.setflags(write=False)
        self.kernel: NDArray[np.float64] = kernel
        self.bias: NDArray[np.float64] = bias64
        self.source = source

    def __repr__(self) -> str:
        return f"NumpyEncoder(source={self.source!r})"

    @property
    def channels(self) -> int:
        """Channels C of the feature map."""
        return int(self.bias.shape[0])

    @classmethod
    def from_safetensors(cls, path: PathLike) -> NumpyEncoder:
        """The encoder of a safetensors weight file of ours (see :func:`read_safetensors` for the errors)."""
        tensors, _ = read_safetensors(path)
        return cls(tensors["encode_conv.weight"], tensors["encode_conv.bias"], source=str(path))

    def numpy_features(self, motion_mm: ArrayLike) -> NDArray[np.float64]:
        """Encoder features (25, C) or (B, 25, C), float64, of motions (50, 3) or (B, 50, 3) in mm.

        The environments use it whenever a whole window changes: a torch call on one small window
        costs far more in dispatch than the arithmetic. Agrees with the torch
        :meth:`~npst3_gym.encoder.model.Encoder.features` to float32 precision.
        """
        array = np.asarray(motion_mm, dtype=np.float64)
        single = array.ndim == 2
        batch = array[None] if single else array
        if batch.ndim != 3 or batch.shape[1:] != (WINDOW_SAMPLES, 3):
            raise ValueError(f"motion_mm must have shape (50, 3) or (B, 50, 3) in mm; got {np.shape(motion_mm)}")
        half = KERNEL_SIZE // 2
        padded = np.zeros((batch.shape[0], WINDOW_SAMPLES + 2 * half, 3))
        padded[:, half : half + WINDOW_SAMPLES] = batch
        # im2col: row t holds samples t-2..t+2 ('same' padding), ordered [tap, channel] like the kernel
        columns = np.concatenate([padded[:, k : k + WINDOW_SAMPLES] for k in range(KERNEL_SIZE)], axis=2)
        hidden = np.maximum(columns @ self.kernel + self.bias, 0.0)
        out = hidden.reshape(batch.shape[0], FEATURE_STEPS, 2, -1).max(axis=2)
        return out[0] if single else out

    def streaming(self, batch: int | None = None) -> StreamingFeatures:
        """A :class:`StreamingFeatures` on these weights: one motion (or ``batch`` motions) growing sample by sample."""
        return StreamingFeatures(self.kernel, self.bias, batch)


#: Feature rows that one appended sample can change (conv kernel 5 → conv rows i-2..i+2 → ≤ 3 pooled rows).
CHANGED_ROWS: int = 3


def changed_rows(index: int) -> int:
    """First of the :data:`CHANGED_ROWS` feature rows that hold every row changed by appending sample ``index``.

    Rows before it no longer change (their conv rows saw their last sample); rows after it are
    still those of the all-zero window.
    """
    return min(max(0, (index - KERNEL_SIZE // 2) // 2), FEATURE_STEPS - CHANGED_ROWS)


class StreamingFeatures:
    """Encoder features of zero-padded 50-sample windows that grow one sample at a time.

    Appending sample ``i`` changes only the conv rows ``i-2..i+2`` (kernel 5), i.e. at most
    :data:`CHANGED_ROWS` feature rows from :func:`changed_rows` on, so each update costs a few
    hundred multiply-adds per channel instead of a whole window; the result equals
    :meth:`NumpyEncoder.numpy_features` of the zero-padded prefix (to float64 rounding). This is what
    makes the environments' reward cheap: one small update per step. Two streams given the same
    samples hold bit-identical features (the environments rely on it: following the content gives
    a content loss of exactly 0).

    Args:
        kernel: the conv kernel in im2col layout (15, C) (:attr:`NumpyEncoder.kernel`).
        bias: the conv bias (C,).
        batch: None for one window (``append`` takes (3,), ``features`` is (25, C)), or B windows
            growing together (``append`` takes (B, 3), ``features`` is (B, 25, C)).
    """

    def __init__(self, kernel: NDArray[np.float64], bias: NDArray[np.float64], batch: int | None = None) -> None:
        if batch is not None and (isinstance(batch, bool) or not isinstance(batch, (int, np.integer)) or batch < 1):
            raise ValueError(f"batch must be None or a whole number >= 1; got {batch!r}")
        channels = kernel.shape[1]
        self._taps = np.ascontiguousarray(kernel.reshape(KERNEL_SIZE, 3, channels))  # [tap, input axis, channel]
        half = KERNEL_SIZE // 2
        # Sample i reaches conv rows first..last through taps i - t + 2: one (rows, 3, C) stack per sample,
        # so that an append is a single (stacked) matrix product for the whole batch.
        self._reach: list[tuple[int, int, NDArray[np.float64]]] = []
        for index in range(WINDOW_SAMPLES):
            first, last = max(0, index - half), min(WINDOW_SAMPLES - 1, index + half)
            block = self._taps[[index - t + half for t in range(first, last + 1)]]
            self._reach.append((first, last, np.ascontiguousarray(block)))
        self._bias = bias
        self._single = batch is None
        self.size = 1 if batch is None else int(batch)
        # Time-major (row, window, channel): the rows an append touches are then one contiguous block.
        self._hidden = np.empty((WINDOW_SAMPLES, self.size, channels))
        self._rows = np.empty((FEATURE_STEPS, self.size, channels))
        self.length = 0
        self.reset()

    def reset(self) -> None:
        """Back to the all-zero window (no samples)."""
        self._hidden[:] = self._bias
        self._rows[:] = np.maximum(self._bias, 0.0)
        self.length = 0

    @property
    def features(self) -> NDArray[np.float64]:
        """The current features (25, C), or (B, 25, C) with a batch, of the padded window (a view; copy to keep)."""
        return self._rows[:, 0] if self._single else self._rows.transpose(1, 0, 2)

    @property
    def rows(self) -> NDArray[np.float64]:
        """The current features time-major, (25, B, C) (B = 1 without a batch; a view; copy to keep)."""
        return self._rows

    def append(self, point_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """Add the next sample, (3,) or (B, 3) in mm; returns :attr:`features` (a view)."""
        index = self.length
        if index >= WINDOW_SAMPLES:
            raise ValueError(f"the window already holds {WINDOW_SAMPLES} samples; call reset()")
        points = np.asarray(point_mm, dtype=np.float64).reshape(1, self.size, 3)
        first_row, last_row, reach = self._reach[index]
        self._hidden[first_row : last_row + 1] += points @ reach
        first, last = first_row // 2, last_row // 2
        rows = self._rows[first : last + 1]
        np.maximum(self._hidden[2 * first : 2 * last + 2 : 2], self._hidden[2 * first + 1 : 2 * last + 2 : 2], out=rows)
        np.maximum(rows, 0.0, out=rows)
        self.length = index + 1
        return self.features

    def prefix_blocks(
        self, motion_mm: NDArray[np.float64], lengths: range
    ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.int64]]:
        """The zero-padded prefixes ``motion[0:n]``'s features by blocks, computed at once, not by appending.

        Conv row ``t`` of the prefix ``motion[0:n]`` has seen the samples ``t-2 .. n-1``, so the
        prefixes' conv rows are partial sums over the five taps, and only the :data:`CHANGED_ROWS`
        rows from ``first = changed_rows(n - 1)`` on differ from the whole window's (before them) or
        the empty window's, ``relu(bias)`` (after them).

        Returns:
            The whole window's features (25, C), each prefix's changed rows (L, 3, C) and their
            first rows (L,). Leaves the stream as it was.
        """
        motion = np.asarray(motion_mm, dtype=np.float64)
        counts = np.asarray(list(lengths), dtype=np.int64)
        if motion.shape != (WINDOW_SAMPLES, 3) or counts.size == 0 or counts.min() < 1 or counts.max() > WINDOW_SAMPLES:
            raise ValueError(f"prefix_features needs a (50, 3) motion and lengths in 1..50; got {motion.shape}")
        half = KERNEL_SIZE // 2
        padded = np.zeros((WINDOW_SAMPLES + 2 * half, 3))
        padded[half : half + WINDOW_SAMPLES] = motion
        partial = np.empty((KERNEL_SIZE + 1, WINDOW_SAMPLES, self._bias.shape[0]))
        partial[0] = self._bias
        for tap in range(KERNEL_SIZE):  # partial[k]: the conv rows after the samples of their first k taps
            partial[tap + 1] = partial[tap] + padded[tap : tap + WINDOW_SAMPLES] @ self._taps[tap]
        whole = np.maximum(np.maximum(partial[-1, 0::2], partial[-1, 1::2]), 0.0)
        firsts = np.array([changed_rows(int(n) - 1) for n in counts])
        conv_rows = 2 * firsts[:, None] + np.arange(2 * CHANGED_ROWS)[None, :]  # (L, 6)
        seen = np.clip(counts[:, None] + half - conv_rows, 0, KERNEL_SIZE)  # taps whose sample is in the prefix
        hidden = partial[seen, conv_rows]  # (L, 6, C)
        return whole, np.maximum(np.maximum(hidden[:, 0::2], hidden[:, 1::2]), 0.0), firsts

    def prefix_features(self, motion_mm: NDArray[np.float64], lengths: range) -> NDArray[np.float64]:
        """Features of the zero-padded prefixes ``motion[0:n]`` for ``n`` in ``lengths``, (L, 25, C).

        Assembled from :meth:`prefix_blocks` (the stream is left as it was).
        """
        whole, changed, firsts = self.prefix_blocks(motion_mm, lengths)
        out = np.where((np.arange(FEATURE_STEPS)[None, :] < firsts[:, None])[..., None], whole, self.empty_row)
        out[np.arange(firsts.size)[:, None], firsts[:, None] + np.arange(CHANGED_ROWS)[None, :]] = changed
        return out

    @property
    def empty_row(self) -> NDArray[np.float64]:
        """A feature row that no sample reaches, relu(bias) (C,)."""
        return np.maximum(self._bias, 0.0)


def bundled_safetensors_path() -> Path:
    """Path of the encoder weights shipped inside the package in safetensors format."""
    return Path(str(resources.files("npst3_gym") / "data" / BUNDLED_SAFETENSORS))


def read_safetensors(path: PathLike) -> tuple[dict[str, NDArray[np.float32]], dict[str, str]]:
    """The tensors (float32, torch ``state_dict`` names and layouts) and the metadata of a safetensors file of ours.

    The file must carry our format marker (``metadata["format"] == WEIGHTS_FORMAT``) and the encoder
    conv's tensors; the decoder's are optional (``decode_conv.*``). ``metadata["metadata"]`` is the
    JSON of the torch file's metadata it was exported from.

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: (one line, naming the file) the file is corrupt, of another format, or holds
            unknown tensors, tensors of the wrong shapes or non-finite values.
    """
    from safetensors import SafetensorError, safe_open

    file = Path(path)
    if not file.is_file():
        raise FileNotFoundError(f"encoder weight file not found: {file}")
    try:
        with safe_open(str(file), framework="np") as handle:
            metadata = dict(handle.metadata() or {})
            ours = metadata.get("format") == WEIGHTS_FORMAT
            tensors = {name: handle.get_tensor(name) for name in handle.keys()} if ours else {}
    except (SafetensorError, OSError, TypeError) as error:  # TypeError: a dtype numpy lacks (bfloat16)
        reason = str(error).splitlines()[0] if str(error) else "no message"
        raise ValueError(
            f"{file} is not a readable npst3-gym encoder safetensors file ({type(error).__name__}: {reason}); "
            "it may be truncated or of another format"
        ) from error
    if not ours:
        raise ValueError(
            f"{file} is a safetensors file but not an npst3-gym encoder (expected format {WEIGHTS_FORMAT!r} "
            f"in its metadata; found {metadata.get('format')!r})"
        )
    _check_tensors(tensors, str(file))
    return tensors, metadata


def save_safetensors(
    tensors: Mapping[str, ArrayLike], path: PathLike, metadata: Mapping[str, str] | None = None
) -> Path:
    """Write autoencoder tensors (torch ``state_dict`` names and layouts, stored as float32) to a safetensors file.

    ``metadata`` (strings) is stored in the file's header together with our format marker, which
    it may not override. The same tensors and metadata always give the same bytes. The file is
    written to a temporary name first, then moved into place.
    """
    from safetensors.numpy import save

    arrays = {name: np.ascontiguousarray(np.asarray(value, dtype=np.float32)) for name, value in tensors.items()}
    file = Path(path)
    _check_tensors(arrays, f"the tensors for {file}")
    raw = save(arrays, metadata={**dict(metadata or {}), "format": WEIGHTS_FORMAT})
    # safetensors writes the header's metadata in hash order: rewrite the header (JSON) with sorted keys,
    # so that the same weights and metadata always give the same bytes (the data part is unchanged)
    length = int.from_bytes(raw[:8], "little")
    header = json.dumps(json.loads(raw[8 : 8 + length]), sort_keys=True, separators=(",", ":")).encode()
    header += b" " * (-len(header) % 8)  # the data stays 8-byte aligned, as safetensors writes it
    data = len(header).to_bytes(8, "little") + header + raw[8 + length :]
    return atomic_write(file, lambda temporary: temporary.write_bytes(data))


def _check_tensors(tensors: Mapping[str, NDArray[np.generic]], where: str) -> None:
    """Raise a one-line ValueError (starting with ``where``) unless ``tensors`` are a valid autoencoder (part)."""
    unexpected = sorted(set(tensors) - set(AUTOENCODER_SHAPES))
    missing = sorted(set(ENCODER_TENSORS) - set(tensors))
    if missing or unexpected:
        raise ValueError(
            f"{where}: tensor names do not match the autoencoder (missing {missing}, unexpected {unexpected})"
        )
    if ("decode_conv.weight" in tensors) != ("decode_conv.bias" in tensors):
        raise ValueError(f"{where}: the decoder needs both decode_conv.weight and decode_conv.bias")
    for name, array in tensors.items():
        if array.shape != AUTOENCODER_SHAPES[name]:
            raise ValueError(
                f"{where}: tensor {name} has shape {array.shape}, the autoencoder needs {AUTOENCODER_SHAPES[name]}"
            )
        if array.dtype != np.float32:
            raise ValueError(f"{where}: tensor {name} is {array.dtype}; ours are float32")
        if not np.all(np.isfinite(array)):
            raise ValueError(f"{where}: tensor {name} contains NaN or infinite values")
