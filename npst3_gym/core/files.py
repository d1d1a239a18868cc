"""File helpers shared by every layer: the path type the public API accepts, and content hashing."""

from __future__ import annotations

import hashlib
import os
from pathlib import Path

#: What the public API accepts as a file path.
PathLike = str | os.PathLike[str]


def sha256(path: PathLike) -> str:
    """The sha256 hex digest of a file (read in 1-MiB blocks, so large recordings stay out of memory)."""
    digest = hashlib.sha256()
    with Path(path).open("rb") as stream:
        for block in iter(lambda: stream.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()
