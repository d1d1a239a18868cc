"""The motion autoencoder whose features define the loss (:mod:`.model`) and its training (:mod:`.training`).

The public names of :mod:`npst3_gym.encoder.model` are re-exported here (``from npst3_gym.encoder
import load_encoder``). Importing this package imports torch.
"""

from npst3_gym.encoder.model import (
    BUNDLED_WEIGHTS,
    FEATURE_CHANNELS,
    FEATURE_STEPS,
    KERNEL_SIZE,
    WEIGHTS_FORMAT,
    Encoder,
    MotionAutoencoder,
    StreamingFeatures,
    bundled_weights_path,
    load_encoder,
    save_weights,
)

__all__ = [
    "BUNDLED_WEIGHTS",
    "FEATURE_CHANNELS",
    "FEATURE_STEPS",
    "KERNEL_SIZE",
    "WEIGHTS_FORMAT",
    "Encoder",
    "MotionAutoencoder",
    "StreamingFeatures",
    "bundled_weights_path",
    "load_encoder",
    "save_weights",
]
