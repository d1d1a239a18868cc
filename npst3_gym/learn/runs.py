"""Run folders: checkpoints, progress and wall-clock of a long job that survive a crash.

A :class:`RunFolder` is one job's output folder. Every file it writes goes first to a temporary file
in the same folder, which then replaces the old one (:func:`os.replace`, atomic on one file system):
a crash or an error mid-write leaves the previous version intact, so ``--resume`` always finds a
complete checkpoint. ``progress.json`` holds the job's own record (rounds, curves, settings) plus, by
default, ``wall_clock_s``: the job's seconds summed over every resume. A job writes ``progress.json`` last in
each checkpoint, so its presence marks a complete one.

``checksums.json`` records the sha256 of every file the folder wrote (updated *before* the file takes its
place, so a kill between the two leaves both the old and the new file's digest there). :meth:`RunFolder.verify`
refuses a file the run did not write, e.g. a ``model.zip`` (a pickle, which could run code) copied in from
elsewhere; it guards against mix-ups, not against someone who can also rewrite ``checksums.json``.

    run = RunFolder("runs/refine/calm", resume=args.resume, requires=("checkpoint.pt",))
    if run.resuming:
        state = run.load_torch("checkpoint.pt")
    ...
    run.save_torch("checkpoint.pt", state)
    run.save_progress()

Only the standard library and numpy are imported here; torch is imported by the torch methods.
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.files import PathLike, atomic_write, sha256

#: The progress file's name inside a run folder.
PROGRESS_FILE = "progress.json"
#: The file of the sha256 digests of what the run folder wrote.
CHECKSUMS_FILE = "checksums.json"


class RunFolder:
    """One long job's output folder: atomic checkpoints, ``progress.json`` and resumable wall-clock.

    Args:
        path: the folder (created with its parents if missing).
        resume: whether the job was asked to go on from its last checkpoint.
        requires: files that must exist next to ``progress.json`` for a resume (e.g. ``"checkpoint.pt"``);
            if one is missing the job starts afresh.
        wall_clock: whether :meth:`save_progress` stores :meth:`elapsed_s` as ``progress["wall_clock_s"]``
            (off for jobs whose progress file has no such key; :meth:`elapsed_s` works either way).

    Attributes:
        path: the folder.
        resuming: True when ``resume`` was asked and ``progress.json`` (and every ``requires`` file) exists.
        progress: the job's record, read from ``progress.json`` when resuming, else empty; the job
            fills it in and calls :meth:`save_progress`.
    """

    def __init__(self, path: PathLike, *, resume: bool, requires: Iterable[str] = (), wall_clock: bool = True) -> None:
        self.path = Path(path)
        self.path.mkdir(parents=True, exist_ok=True)
        self.wall_clock = wall_clock
        needed = [PROGRESS_FILE, *requires]
        self.resuming: bool = resume and all((self.path / name).is_file() for name in needed)
        self.progress: dict[str, Any] = json.loads(self.file(PROGRESS_FILE).read_text()) if self.resuming else {}
        #: name -> the sha256 digests of the last two versions this run wrote of it (see :meth:`verify`)
        self.checksums: dict[str, list[str]] = {}
        if self.resuming and self.exists(CHECKSUMS_FILE):
            self.checksums = json.loads(self.file(CHECKSUMS_FILE).read_text())
        self._base_s = float(self.progress.get("wall_clock_s", 0.0))
        self._opened = time.perf_counter()

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r}, resuming={self.resuming})"

    def file(self, name: str) -> Path:
        """The path of ``name`` inside the folder."""
        return self.path / name

    def exists(self, name: str) -> bool:
        """Whether the folder holds the file ``name``."""
        return self.file(name).is_file()

    def elapsed_s(self) -> float:
        """The job's wall-clock in seconds: ``progress["wall_clock_s"]`` as read at open (0 for a fresh
        job) plus the seconds since this folder was opened."""
        return self._base_s + time.perf_counter() - self._opened

    def save_progress(self) -> Path:
        """Write :attr:`progress` to ``progress.json`` atomically (first setting ``progress["wall_clock_s"]``
        to :meth:`elapsed_s`, in seconds, unless ``wall_clock=False``); returns the file's path."""
        if self.wall_clock:
            self.progress["wall_clock_s"] = self.elapsed_s()
        text = json.dumps(self.progress, indent=2) + "\n"
        return self._write(PROGRESS_FILE, lambda temp: temp.write_text(text))

    def save_torch(self, name: str, obj: Any) -> Path:
        """``torch.save`` ``obj`` (e.g. a dict of state dicts) to ``name`` atomically; returns the path."""
        import torch

        return self._write(name, lambda temp: torch.save(obj, temp))

    def load_torch(self, name: str) -> Any:
        """``torch.load`` the file ``name`` onto the CPU (``weights_only=True``: tensors, dicts, numbers).

        Raises ValueError (one line) for a damaged file or one of another program."""
        import pickle
        import zipfile

        import torch

        try:
            return torch.load(self.file(name), map_location="cpu", weights_only=True)
        except (pickle.UnpicklingError, RuntimeError, EOFError, ValueError, zipfile.BadZipFile, KeyError):
            raise ValueError(
                f"{self.file(name)}: damaged, or not a checkpoint this run wrote; start the run afresh (without "
                "resuming) or in a new folder"
            ) from None

    def save_replay_buffer(self, name: str, model: Any) -> Path:
        """``model.save_replay_buffer`` (an SB3 off-policy model's buffer, a pickle) to ``name`` atomically."""
        return self._write(name, lambda temp: model.save_replay_buffer(temp))

    def verify(self, names: Iterable[str]) -> None:
        """Check that each of the files ``names`` present in the folder is one this run wrote (its sha256 is in
        ``checksums.json``); raises ValueError naming the first that is not. Call it before loading them."""
        for name in names:
            if self.exists(name) and sha256(self.file(name)) not in self.checksums.get(name, []):
                why = "it has no checksums.json" if not self.checksums else "its sha256 is not in checksums.json"
                raise ValueError(
                    f"{self.path}: {name} is not a file this run wrote ({why}); it is not loaded (a pickle can run "
                    "code). Start the run afresh (without resuming) or in a new folder"
                )

    def save_model(self, name: str, model: Any) -> Path:
        """``model.save`` an SB3 model to ``name`` atomically (``.zip`` appended if ``name`` has no
        suffix, as SB3 does); returns the path."""
        return self._write(_with_suffix(name, ".zip"), lambda temp: model.save(temp))

    def save_arrays(self, name: str, **arrays: Any) -> Path:
        """``np.savez_compressed`` the arrays to ``name`` atomically (``.npz`` appended if ``name`` has
        no suffix, as numpy does); returns the path."""

        def write(temp: Path) -> None:
            with temp.open("wb") as stream:  # a file object: numpy appends no suffix to it
                np.savez_compressed(stream, **arrays)

        return self._write(_with_suffix(name, ".npz"), write)

    def load_arrays(self, name: str) -> dict[str, NDArray[Any]]:
        """The arrays of the ``.npz`` file ``name``, by keyword (read into memory; no pickles)."""
        with np.load(self.file(name), allow_pickle=False) as saved:
            return {key: saved[key] for key in saved.files}

    def _write(self, name: str, write: Callable[[Path], Any]) -> Path:
        """Let ``write`` fill a temporary file next to ``name``, flush it to disk, then put it in
        ``name``'s place; on any error the temporary file is removed and ``name`` is left as it was."""

        def digest_first(temporary: Path) -> None:
            # the digest first: a kill before the replace leaves the old file's there too
            if name != PROGRESS_FILE:
                self.checksums[name] = [*self.checksums.get(name, [])[-1:], sha256(temporary)]
                self._write_checksums()

        return atomic_write(self.file(name), write, before_replace=digest_first)

    def _write_checksums(self) -> None:
        text = json.dumps(self.checksums, indent=1) + "\n"
        atomic_write(self.file(CHECKSUMS_FILE), lambda temporary: temporary.write_text(text))


def _with_suffix(name: str, suffix: str) -> str:
    return name if Path(name).suffix else name + suffix
