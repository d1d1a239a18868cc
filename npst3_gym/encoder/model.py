"""The motion autoencoder whose features define the style-transfer loss.

Architecture (the original's): Conv1d 3→256, kernel 5, 'same' padding, ReLU, MaxPool 2 →
features 25×256 (time × channels); Dropout 0.2; decoder Upsample 2 (nearest) + Conv1d 256→3,
kernel 5, linear. The encoder is fed raw millimetres.

Weights load from four kinds of source (:func:`load_encoder`): the bundled file, a weight file
of ours (``torch.save`` of tensors and strings only, read with ``weights_only=True``), a
safetensors file of ours (see :func:`export_safetensors`), or a Keras 2 ``.h5`` of the original
layout (read with h5py; TensorFlow is not needed).

The features the environments use are computed in numpy by
:class:`~npst3_gym.encoder.numpy_encoder.NumpyEncoder` (``Encoder.numpy_encoder()``), which is
also what :meth:`Encoder.numpy_features` and :meth:`Encoder.streaming` run.
"""

from __future__ import annotations

import json
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import torch
from numpy.typing import ArrayLike, NDArray
from torch import nn

from npst3_gym.core.files import PathLike, atomic_write, sha256
from npst3_gym.core.motion import WINDOW_SAMPLES
from npst3_gym.encoder.numpy_encoder import (
    BUNDLED_SAFETENSORS,
    FEATURE_CHANNELS,
    FEATURE_STEPS,
    KERNEL_SIZE,
    WEIGHTS_FORMAT,
    NumpyEncoder,
    StreamingFeatures,
    bundled_safetensors_path,
    read_safetensors,
    save_safetensors,
)

#: File name of the bundled weights inside the package (torch format; the source of ``encoder.safetensors``).
BUNDLED_WEIGHTS: str = "encoder.pt"

__all__ = [
    "BUNDLED_SAFETENSORS",
    "BUNDLED_WEIGHTS",
    "FEATURE_CHANNELS",
    "FEATURE_STEPS",
    "KERNEL_SIZE",
    "WEIGHTS_FORMAT",
    "Encoder",
    "MotionAutoencoder",
    "StreamingFeatures",
    "bundled_weights_path",
    "export_safetensors",
    "load_encoder",
    "save_weights",
]


class MotionAutoencoder(nn.Module):
    """The original NPST3 1-D conv autoencoder (torch). Input (B, 50, 3) in mm."""

    def __init__(self, channels: int = FEATURE_CHANNELS, kernel_size: int = KERNEL_SIZE, dropout: float = 0.2) -> None:
        super().__init__()
        padding = kernel_size // 2
        self.encode_conv = nn.Conv1d(3, channels, kernel_size, padding=padding)
        self.pool = nn.MaxPool1d(2)
        self.dropout = nn.Dropout(dropout)
        self.upsample = nn.Upsample(scale_factor=2, mode="nearest")
        self.decode_conv = nn.Conv1d(channels, 3, kernel_size, padding=padding)

    def features(self, motion_mm: torch.Tensor) -> torch.Tensor:
        """Feature map (B, 25, 256) of motions (B, 50, 3) in mm: the pooled conv output, before dropout."""
        hidden = torch.relu(self.encode_conv(motion_mm.transpose(1, 2)))
        return self.pool(hidden).transpose(1, 2)

    @torch.no_grad()
    def rescale_features(self, factor: float) -> None:
        """Multiply the features by ``factor`` > 0 while leaving the reconstruction unchanged.

        ReLU and max-pooling commute with a positive scale, so scaling the encoder conv by
        ``factor`` and the decoder kernel by 1 / ``factor`` changes only the feature scale, which
        the autoencoder's training leaves arbitrary but the style-transfer loss weights depend on.
        """
        if not factor > 0:
            raise ValueError(f"factor must be > 0; got {factor}")
        self.encode_conv.weight.mul_(factor)
        assert self.encode_conv.bias is not None  # built with a bias, like Keras' Conv1D
        self.encode_conv.bias.mul_(factor)
        self.decode_conv.weight.div_(factor)

    def forward(self, motion_mm: torch.Tensor) -> torch.Tensor:
        """Reconstruction (B, 50, 3) in mm."""
        code = self.dropout(self.features(motion_mm)).transpose(1, 2)
        return self.decode_conv(self.upsample(code)).transpose(1, 2)


class Encoder:
    """A loaded autoencoder with a numpy interface in mm.

    ``features`` and ``reconstruct`` take one window (50, 3) or a batch (B, 50, 3) in mm and
    return float32 arrays of shape (25, 256) / (B, 25, 256) and (50, 3) / (B, 50, 3).
    The torch module is in ``.module`` (evaluation mode) for differentiable use.
    """

    def __init__(self, module: MotionAutoencoder, source: str = "", has_decoder: bool = True) -> None:
        self.module = module.eval()
        self.source = source
        self.has_decoder = has_decoder
        self._numpy: NumpyEncoder | None = None

    def __repr__(self) -> str:
        return f"Encoder(source={self.source!r})"

    def _as_batch(self, motion_mm: ArrayLike) -> tuple[torch.Tensor, bool]:
        array = np.asarray(motion_mm, dtype=np.float32)
        single = array.ndim == 2
        if single:
            array = array[None]
        if array.ndim != 3 or array.shape[1:] != (WINDOW_SAMPLES, 3):
            raise ValueError(
                f"motion_mm must have shape ({WINDOW_SAMPLES}, 3) or (B, {WINDOW_SAMPLES}, 3) in mm; "
                f"got {np.shape(motion_mm)}. "
                "Pad shorter motions with npst3_gym.core.motion.pad"
            )
        if not np.all(np.isfinite(array)):
            raise ValueError("motion_mm contains NaN or infinite values")
        return torch.from_numpy(np.ascontiguousarray(array)), single

    def features(self, motion_mm: ArrayLike) -> NDArray[np.float32]:
        """Encoder features (25, 256) or (B, 25, 256), float32, of motions in mm."""
        batch, single = self._as_batch(motion_mm)
        with torch.inference_mode():
            out = self.module.features(batch).numpy()
        return out[0] if single else out

    def numpy_encoder(self) -> NumpyEncoder:
        """The encoder's first layer as a torch-free :class:`~npst3_gym.encoder.numpy_encoder.NumpyEncoder`.

        Made once, from the weights at the first call (change the module's weights afterwards and
        make a new :class:`Encoder`).
        """
        if self._numpy is None:
            bias = self.module.encode_conv.bias
            assert bias is not None  # built with a bias, like Keras' Conv1D
            self._numpy = NumpyEncoder(
                self.module.encode_conv.weight.detach().cpu().double().numpy(),  # (out, in, k)
                bias.detach().cpu().double().numpy(),
                source=self.source,
            )
        return self._numpy

    def numpy_features(self, motion_mm: ArrayLike) -> NDArray[np.float64]:
        """The same features computed in float64 numpy, without a torch call (fast for one window).

        The environments use it at every step: a torch call on one small window costs far more
        in dispatch than the arithmetic. Agrees with :meth:`features` to float32 precision.
        See :meth:`NumpyEncoder.numpy_features`.
        """
        return self.numpy_encoder().numpy_features(motion_mm)

    def streaming(self, batch: int | None = None) -> StreamingFeatures:
        """A :class:`StreamingFeatures` on these weights: one motion (or ``batch`` motions) growing sample by sample."""
        return self.numpy_encoder().streaming(batch)

    def reconstruct(self, motion_mm: ArrayLike) -> NDArray[np.float32]:
        """Autoencoder reconstruction, in mm, with the input's shape (dropout off)."""
        if not self.has_decoder:
            raise ValueError(f"{self.source} holds only the encoder half; load an autoencoder file to reconstruct")
        batch, single = self._as_batch(motion_mm)
        with torch.inference_mode():
            out = self.module(batch).numpy()
        return out[0] if single else out

    def save(self, path: PathLike, metadata: dict[str, Any] | None = None) -> Path:
        """Save the weights to ``path`` in our format (loadable without pickle), with JSON metadata."""
        return save_weights(self.module, path, metadata)


def save_weights(module: MotionAutoencoder, path: PathLike, metadata: dict[str, Any] | None = None) -> Path:
    """Write ``module``'s weights to ``path`` as a torch file of tensors and strings only."""
    file = Path(path)
    file.parent.mkdir(parents=True, exist_ok=True)
    payload = {
        "format": WEIGHTS_FORMAT,
        "metadata": json.dumps(metadata or {}, sort_keys=True),
        "state_dict": {name: tensor.detach().cpu().contiguous() for name, tensor in module.state_dict().items()},
    }
    return atomic_write(file, lambda temporary: torch.save(payload, temporary))


def bundled_weights_path() -> Path:
    """Path of the encoder weights shipped inside the package."""
    return Path(str(resources.files("npst3_gym") / "data" / BUNDLED_WEIGHTS))


def load_encoder(source: PathLike | Encoder | None = None) -> Encoder:
    """Load an encoder (torch).

    Args:
        source: None for the bundled pretrained weights; a path to a weight file of ours
            (``.pt``, as written by :meth:`Encoder.save`, or ``.safetensors``, as written by
            :func:`export_safetensors`); a path to a Keras ``.h5`` of the original layout (the
            authors' ``autoencoder.h5`` or ``encoder.h5``); or an :class:`Encoder`, returned as it is.

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: the file is corrupt, of another format, or holds tensors of the wrong shapes.
    """
    if isinstance(source, Encoder):
        return source
    if source is None:
        path = bundled_weights_path()
        if not path.is_file():
            raise FileNotFoundError(
                f"the bundled encoder weights are missing from the installation ({path}); reinstall npst3-gym "
                "or pass the path of a weight file: load_encoder('path/to/encoder.pt')"
            )
        return _load_ours(path)
    path = Path(source)
    if not path.is_file():
        raise FileNotFoundError(f"encoder weight file not found: {path}")
    if path.suffix.lower() in (".h5", ".hdf5", ".keras"):
        return _load_keras_h5(path)
    if path.suffix.lower() == ".safetensors":
        return _load_safetensors(path)
    return _load_ours(path)


def _load_safetensors(path: Path) -> Encoder:
    tensors, _ = read_safetensors(path)
    module = MotionAutoencoder()
    state = module.state_dict()  # the decoder keeps its initial weights when the file has none
    state.update({name: torch.from_numpy(array.copy()) for name, array in tensors.items()})
    _load_state(module, state, path)
    return Encoder(module, source=str(path), has_decoder="decode_conv.weight" in tensors)


def export_safetensors(source: PathLike | None = None, target: PathLike | None = None) -> Path:
    """Write a torch weight file of ours (``.pt``) again as a safetensors file, with the same tensors.

    The safetensors metadata holds our format marker, the torch file's metadata (JSON, under
    ``"metadata"``), and its name and sha256 (``"exported_from"``, ``"exported_from_sha256"``; for the
    bundled file that sha256 is the model card's ``weights_sha256``).

    Args:
        source: the ``.pt`` file; None for the bundled ``npst3_gym/data/encoder.pt``.
        target: the file to write; None for ``source`` with the suffix ``.safetensors`` (for the
            bundled file: ``npst3_gym/data/encoder.safetensors``, what the environments load).

    Returns:
        The path written.
    """
    path = bundled_weights_path() if source is None else Path(source)
    if target is None:
        target = bundled_safetensors_path() if source is None else path.with_suffix(".safetensors")
    encoder = _load_ours(path)  # validated: our format, the autoencoder's names and shapes, finite
    payload = torch.load(path, map_location="cpu", weights_only=True)
    metadata = {
        "metadata": str(payload.get("metadata", "{}")),
        "exported_from": path.name,
        "exported_from_sha256": sha256(path),
    }
    tensors = {name: tensor.detach().cpu().numpy() for name, tensor in encoder.module.state_dict().items()}
    return save_safetensors(tensors, target, metadata)


def _load_ours(path: Path) -> Encoder:
    try:
        payload = torch.load(path, map_location="cpu", weights_only=True)
    except Exception as error:  # torch raises several types for truncated or foreign files
        raise ValueError(  # torch's own message is many lines (and suggests weights_only=False: unsafe)
            f"{path} is not a readable npst3-gym encoder weight file ({type(error).__name__}); it may be "
            "truncated or of another format (ours are written by save_weights; Keras files need the .h5 suffix)"
        ) from error
    if not isinstance(payload, dict) or payload.get("format") != WEIGHTS_FORMAT:
        raise ValueError(f"{path} is a torch file but not an npst3-gym encoder (expected format {WEIGHTS_FORMAT!r})")
    module = MotionAutoencoder()
    _load_state(module, payload.get("state_dict", {}), path)
    return Encoder(module, source=str(path))


def _load_state(module: MotionAutoencoder, state: dict[str, torch.Tensor], path: Path) -> None:
    expected = module.state_dict()
    missing = sorted(set(expected) - set(state))
    unexpected = sorted(set(state) - set(expected))
    if missing or unexpected:
        raise ValueError(
            f"{path}: weight names do not match the autoencoder (missing {missing}, unexpected {unexpected})"
        )
    for name, tensor in state.items():
        if tuple(tensor.shape) != tuple(expected[name].shape):
            raise ValueError(
                f"{path}: tensor {name} has shape {tuple(tensor.shape)}, "
                f"the autoencoder needs {tuple(expected[name].shape)}"
            )
        if not torch.isfinite(tensor).all():
            raise ValueError(f"{path}: tensor {name} contains NaN or infinite values")
    module.load_state_dict(state)


def _load_keras_h5(path: Path) -> Encoder:
    import h5py

    try:
        with h5py.File(path, "r") as h5:
            group = h5["model_weights"] if "model_weights" in h5 else h5
            config = h5.attrs.get("model_config")
            order = _keras_conv_layers(config, group)
            kernels = []
            for name in order:
                layer = group[name]
                weight_names = [n.decode() if isinstance(n, bytes) else str(n) for n in layer.attrs["weight_names"]]
                arrays = {n.split("/")[-1].split(":")[0]: np.asarray(layer[n]) for n in weight_names}
                kernels.append((arrays["kernel"], arrays["bias"]))
    except (OSError, KeyError) as error:
        raise ValueError(f"{path}: not a Keras HDF5 model of the NPST3 autoencoder layout ({error})") from error

    module = MotionAutoencoder()
    encoder_kernels = [k for k in kernels if k[0].shape == (KERNEL_SIZE, 3, FEATURE_CHANNELS)]
    decoder_kernels = [k for k in kernels if k[0].shape == (KERNEL_SIZE, FEATURE_CHANNELS, 3)]
    if (
        len(encoder_kernels) != 1
        or len(decoder_kernels) > 1
        or len(kernels) != len(encoder_kernels) + len(decoder_kernels)
    ):
        shapes = [k[0].shape for k in kernels]
        raise ValueError(
            f"{path}: expected Conv1D kernels of shape (5, 3, 256) and optionally (5, 256, 3); found {shapes}"
        )
    state = module.state_dict()
    # Keras stores kernels as [k, in, out]; torch Conv1d wants [out, in, k].
    state["encode_conv.weight"] = torch.from_numpy(np.ascontiguousarray(encoder_kernels[0][0].transpose(2, 1, 0)))
    state["encode_conv.bias"] = torch.from_numpy(encoder_kernels[0][1].copy())
    has_decoder = bool(decoder_kernels)
    if has_decoder:
        state["decode_conv.weight"] = torch.from_numpy(np.ascontiguousarray(decoder_kernels[0][0].transpose(2, 1, 0)))
        state["decode_conv.bias"] = torch.from_numpy(decoder_kernels[0][1].copy())
    _load_state(module, {k: v.float() for k, v in state.items()}, path)
    return Encoder(module, source=str(path), has_decoder=has_decoder)


def _keras_conv_layers(config: Any, group: Any) -> list[str]:
    """Names of the Conv1D layers in model order (from the model config when present)."""
    if config is not None:
        text = config.decode() if isinstance(config, bytes) else str(config)
        layers = json.loads(text)["config"]["layers"]
        return [layer["config"]["name"] for layer in layers if layer["class_name"] == "Conv1D"]
    return [name for name in group if len(group[name].attrs.get("weight_names", [])) == 2]
