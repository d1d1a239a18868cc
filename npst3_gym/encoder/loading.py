"""The environments' encoder loader: a :class:`~npst3_gym.encoder.numpy_encoder.NumpyEncoder` from any weight source.

The bundled weights and safetensors files load without torch. A torch weight file of ours
(``.pt``), a Keras ``.h5`` or a torch :class:`~npst3_gym.encoder.model.Encoder` still work: then,
and only then, torch (and h5py for ``.h5``) are imported, through
:func:`npst3_gym.encoder.model.load_encoder`. Importing this module imports neither.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, TypeAlias

from npst3_gym.core.files import PathLike
from npst3_gym.encoder.numpy_encoder import BUNDLED_SAFETENSORS, NumpyEncoder, bundled_safetensors_path

if TYPE_CHECKING:
    from npst3_gym.encoder.model import Encoder

#: What names an encoder: None (the bundled weights), a weight file (``.safetensors``, ``.pt``, Keras ``.h5``),
#: a :class:`NumpyEncoder` or a torch :class:`~npst3_gym.encoder.model.Encoder` (a string: no torch at import).
EncoderSource: TypeAlias = "PathLike | NumpyEncoder | Encoder | None"


def load_numpy_encoder(source: EncoderSource = None) -> NumpyEncoder:
    """Load the encoder features the environments use.

    Args:
        source: None for the bundled weights (``npst3_gym/data/encoder.safetensors``, no torch);
            a ``.safetensors`` file of ours (no torch); a torch weight file of ours (``.pt``) or a
            Keras ``.h5`` of the original layout (read by :func:`~npst3_gym.encoder.model.load_encoder`,
            which imports torch); a :class:`NumpyEncoder`, returned as it is; or a torch
            :class:`~npst3_gym.encoder.model.Encoder` (its :meth:`~npst3_gym.encoder.model.Encoder.numpy_encoder`).

    Raises:
        FileNotFoundError: the file does not exist.
        ValueError: the file is corrupt, of another format, or holds tensors of the wrong shapes.
        TypeError: ``source`` is none of the above.
    """
    if source is None:
        path = bundled_safetensors_path()
        if not path.is_file():
            raise FileNotFoundError(
                f"the bundled encoder weights are missing from the installation ({path}); reinstall npst3-gym "
                f"or pass the path of a weight file (a {BUNDLED_SAFETENSORS} or .pt of ours, or a Keras .h5)"
            )
        return NumpyEncoder.from_safetensors(path)
    if isinstance(source, NumpyEncoder):
        return source
    if isinstance(source, (str, os.PathLike)):
        path = Path(source)
        if not path.is_file():
            raise FileNotFoundError(f"encoder weight file not found: {path}")
        if path.suffix.lower() == ".safetensors":
            return NumpyEncoder.from_safetensors(path)
        from npst3_gym.encoder.model import load_encoder  # a .pt or .h5 file: only torch (and h5py) read it

        return load_encoder(path).numpy_encoder()
    from npst3_gym.encoder.model import Encoder  # an object: torch is loaded already if it is an Encoder

    if isinstance(source, Encoder):
        return source.numpy_encoder()
    raise TypeError(
        "encoder must be None (the bundled weights), a weight-file path, a NumpyEncoder or an Encoder; "
        f"got {type(source).__name__}"
    )
