"""File helpers shared by every layer: the path type the public API accepts, the one atomic file write, content
hashing, and the one-line warning before a pickle-bearing file is loaded."""

from __future__ import annotations

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any

#: What the public API accepts as a file path.
PathLike = str | os.PathLike[str]


def atomic_write(
    path: PathLike, write: Callable[[Path], Any], *, before_replace: Callable[[Path], Any] | None = None
) -> Path:
    """Write a file so that a kill at any moment leaves either the old file or the whole new one, never a part.

    ``write(temporary)`` fills a temporary file beside ``path`` (``.NAME.PID.tmp``: a suffix SB3, torch and numpy
    keep as it is); it is flushed to disk (fsync), ``before_replace(temporary)`` runs if given, and then it takes
    ``path``'s place (a rename, atomic on one file system). On any error the temporary file is removed and
    ``path`` is left as it was. Returns ``path``.
    """
    target = Path(path)
    target.parent.mkdir(parents=True, exist_ok=True)
    temporary = target.with_name(f".{target.name}.{os.getpid()}.tmp")
    try:
        write(temporary)
        with temporary.open("rb+") as stream:
            os.fsync(stream.fileno())
        if before_replace is not None:
            before_replace(temporary)
        os.replace(temporary, target)
    except BaseException:
        temporary.unlink(missing_ok=True)
        raise
    return target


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
