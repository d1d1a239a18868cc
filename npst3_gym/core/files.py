"""File helpers shared by every layer: the path type the public API accepts, content hashing, and the one-line
warning before a pickle-bearing file is loaded."""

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


#: The pickle-bearing files already announced by :func:`warn_pickle_once` in this process (resolved paths).
_PICKLES_WARNED: set[str] = set()


def warn_pickle_once(path: PathLike, what: str = "file") -> bool:
    """Say once per process, on one stderr line, that ``path`` (a ``what``: "SB3 model zip", "replay buffer", ...)
    is a pickle, whose loading runs code the file carries; returns whether the line was written (False: said before).

    Called just before such a file is loaded (SB3 zips, replay buffers, rl_zoo3's ``vecnormalize.pkl`` and
    ``report_*.pkl``), so that loading a file from elsewhere is never silent (docs/README.md, "what is safe")."""
    import sys

    key = str(Path(path).resolve())
    if key in _PICKLES_WARNED:
        return False
    _PICKLES_WARNED.add(key)
    print(
        f"npst3-gym: warning: loading {path} ({what}): a pickle, whose loading runs any code it carries; "
        "load only files you made or trust",
        file=sys.stderr,
    )
    return True
