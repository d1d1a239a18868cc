"""The motion autoencoder whose features define the loss (:mod:`.model`), its torch-free features
(:mod:`.numpy_encoder`, :mod:`.loading`) and its training (:mod:`.training`).

The public names of those modules are re-exported here (``from npst3_gym.encoder import load_encoder``),
lazily (PEP 562): importing this package imports neither torch nor safetensors; the first use of a
name of :mod:`.model` (``load_encoder``, ``Encoder``, ...) imports torch. The environments use
:func:`~npst3_gym.encoder.loading.load_numpy_encoder`, which needs no torch for the bundled weights.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from npst3_gym.encoder.loading import load_numpy_encoder
    from npst3_gym.encoder.model import (
        BUNDLED_WEIGHTS,
        Encoder,
        MotionAutoencoder,
        bundled_weights_path,
        export_safetensors,
        load_encoder,
        save_weights,
    )
    from npst3_gym.encoder.numpy_encoder import (
        BUNDLED_SAFETENSORS,
        FEATURE_CHANNELS,
        FEATURE_STEPS,
        KERNEL_SIZE,
        WEIGHTS_FORMAT,
        NumpyEncoder,
        StreamingFeatures,
        bundled_safetensors_path,
    )

#: Public name -> the submodule that defines it.
_HOMES: dict[str, str] = {
    "BUNDLED_SAFETENSORS": "numpy_encoder",
    "BUNDLED_WEIGHTS": "model",
    "FEATURE_CHANNELS": "numpy_encoder",
    "FEATURE_STEPS": "numpy_encoder",
    "KERNEL_SIZE": "numpy_encoder",
    "WEIGHTS_FORMAT": "numpy_encoder",
    "Encoder": "model",
    "MotionAutoencoder": "model",
    "NumpyEncoder": "numpy_encoder",
    "StreamingFeatures": "numpy_encoder",
    "bundled_safetensors_path": "numpy_encoder",
    "bundled_weights_path": "model",
    "export_safetensors": "model",
    "load_encoder": "model",
    "load_numpy_encoder": "loading",
    "save_weights": "model",
}

__all__ = [
    "BUNDLED_SAFETENSORS",
    "BUNDLED_WEIGHTS",
    "FEATURE_CHANNELS",
    "FEATURE_STEPS",
    "KERNEL_SIZE",
    "WEIGHTS_FORMAT",
    "Encoder",
    "MotionAutoencoder",
    "NumpyEncoder",
    "StreamingFeatures",
    "bundled_safetensors_path",
    "bundled_weights_path",
    "export_safetensors",
    "load_encoder",
    "load_numpy_encoder",
    "save_weights",
]


def __getattr__(name: str) -> Any:
    home = _HOMES.get(name)
    if home is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    value = getattr(importlib.import_module(f"{__name__}.{home}"), name)
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_HOMES))
