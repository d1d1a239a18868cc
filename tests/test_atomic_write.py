"""One atomic file write for every layer (issue 26): flushed to disk, all or nothing."""

import os

import pytest

from npst3_gym.core import files


def test_atomic_write_fsyncs_and_replaces(tmp_path, monkeypatch):
    synced = []
    real = os.fsync
    monkeypatch.setattr(files.os, "fsync", lambda fd: synced.append(fd) or real(fd))
    target = tmp_path / "sub" / "card.json"
    assert files.atomic_write(target, lambda temporary: temporary.write_text("new")) == target
    assert target.read_text() == "new" and synced and sorted(p.name for p in target.parent.iterdir()) == ["card.json"]


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path):
    target = tmp_path / "weights.pt"
    target.write_text("old")

    def half(temporary):
        temporary.write_text("ha")
        raise OSError("disk full")

    with pytest.raises(OSError, match="disk full"):
        files.atomic_write(target, half)
    assert target.read_text() == "old" and [p.name for p in tmp_path.iterdir()] == ["weights.pt"]


def test_the_package_writes_files_through_atomic_write_only():
    from pathlib import Path

    package = Path(files.__file__).resolve().parents[1]
    users = [p for p in package.rglob("*.py") if "os.replace(" in p.read_text() and p.name != "files.py"]
    assert users == []
