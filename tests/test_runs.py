"""Run folders (npst3_gym.learn.runs): progress and resume, atomic writes that keep the old file on a
failure, wall-clock summed over resumes, arrays, torch objects and SB3 models that round-trip."""

from __future__ import annotations

import json
import types

import numpy as np
import pytest

from npst3_gym.core import files
from npst3_gym.learn import runs
from npst3_gym.learn.runs import RunFolder


class Clock:
    """A stand-in for time.perf_counter that moves only when told."""

    def __init__(self) -> None:
        self.now = 1000.0

    def __call__(self) -> float:
        return self.now


@pytest.fixture
def clock(monkeypatch) -> Clock:
    fake = Clock()
    monkeypatch.setattr(runs, "time", types.SimpleNamespace(perf_counter=fake))
    return fake


def _leftovers(folder) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".tmp"))


def test_a_fresh_folder_is_created_with_empty_progress(tmp_path):
    run = RunFolder(tmp_path / "a" / "b", resume=True)
    assert (tmp_path / "a" / "b").is_dir()
    assert not run.resuming and run.progress == {}
    assert run.file("x.pt") == tmp_path / "a" / "b" / "x.pt" and not run.exists("progress.json")


def test_progress_round_trips_and_sets_the_resume_flag(tmp_path):
    run = RunFolder(tmp_path, resume=False)
    run.progress.update({"style": "calm", "curve": [{"step": 1, "gain": 0.5}]})
    path = run.save_progress()
    assert path == tmp_path / "progress.json"
    saved = json.loads(path.read_text())
    assert saved["style"] == "calm" and saved["curve"] == [{"step": 1, "gain": 0.5}]
    assert path.read_text().endswith("}\n") and "\n  " in path.read_text()  # indented, as the scripts wrote it

    again = RunFolder(tmp_path, resume=True)
    assert again.resuming and again.progress == saved
    fresh = RunFolder(tmp_path, resume=False)  # not asked to resume: starts afresh even with a progress file
    assert not fresh.resuming and fresh.progress == {}


def test_a_resume_needs_every_required_file(tmp_path):
    RunFolder(tmp_path, resume=False).save_progress()
    assert not RunFolder(tmp_path, resume=True, requires=("checkpoint.pt",)).resuming
    (tmp_path / "checkpoint.pt").write_bytes(b"x")
    run = RunFolder(tmp_path, resume=True, requires=("checkpoint.pt",))
    assert run.resuming and "wall_clock_s" in run.progress


def test_a_failed_replace_keeps_the_old_progress_file(tmp_path, monkeypatch):
    run = RunFolder(tmp_path, resume=False)
    run.progress["rounds_done"] = 1
    run.save_progress()
    before = (tmp_path / "progress.json").read_text()

    def crash(*_args, **_kwargs):
        raise OSError("disk gone")

    monkeypatch.setattr(files.os, "replace", crash)  # the one atomic write (core.files.atomic_write)
    run.progress["rounds_done"] = 2
    with pytest.raises(OSError, match="disk gone"):
        run.save_progress()
    assert (tmp_path / "progress.json").read_text() == before
    assert json.loads(before)["rounds_done"] == 1
    assert _leftovers(tmp_path) == []


class HalfWrittenModel:
    """An SB3-like model whose save writes half a file, then fails."""

    def save(self, path) -> None:
        with open(path, "wb") as stream:
            stream.write(b"half")
        raise RuntimeError("killed mid-write")


class GoodModel:
    def save(self, path) -> None:
        with open(path, "wb") as stream:
            stream.write(b"complete model")


def test_a_save_that_fails_mid_write_keeps_the_old_model(tmp_path):
    run = RunFolder(tmp_path, resume=False)
    assert run.save_model("model.zip", GoodModel()) == tmp_path / "model.zip"
    with pytest.raises(RuntimeError, match="killed mid-write"):
        run.save_model("model.zip", HalfWrittenModel())
    assert (tmp_path / "model.zip").read_bytes() == b"complete model"
    assert _leftovers(tmp_path) == []
    assert run.save_model("other", GoodModel()) == tmp_path / "other.zip"  # SB3's suffix, as SB3 adds it


def test_wall_clock_adds_up_over_a_resume(tmp_path, clock):
    run = RunFolder(tmp_path, resume=False)
    clock.now += 10.0
    assert run.elapsed_s() == pytest.approx(10.0)
    run.save_progress()
    assert run.progress["wall_clock_s"] == pytest.approx(10.0)
    clock.now += 100.0  # time between the crash and the resume does not count

    again = RunFolder(tmp_path, resume=True)
    clock.now += 5.0
    assert again.elapsed_s() == pytest.approx(15.0)
    again.save_progress()
    assert json.loads((tmp_path / "progress.json").read_text())["wall_clock_s"] == pytest.approx(15.0)
    clock.now += 1.0
    assert RunFolder(tmp_path, resume=False).elapsed_s() == 0.0  # a fresh start counts from zero


def test_wall_clock_can_stay_out_of_the_progress_file(tmp_path, clock):
    run = RunFolder(tmp_path, resume=False, wall_clock=False)
    run.progress["records"] = []
    clock.now += 3.0
    run.save_progress()
    assert json.loads((tmp_path / "progress.json").read_text()) == {"records": []}
    assert run.elapsed_s() == pytest.approx(3.0)


def test_arrays_round_trip(tmp_path):
    run = RunFolder(tmp_path, resume=False)
    rng = np.random.default_rng(0)
    arrays = {"actions": rng.normal(size=(7, 3)).astype(np.float32), "step": np.arange(7)}
    assert run.save_arrays("data.npz", **arrays) == tmp_path / "data.npz"
    loaded = run.load_arrays("data.npz")
    assert set(loaded) == set(arrays)
    for key, value in arrays.items():
        assert loaded[key].dtype == value.dtype and np.array_equal(loaded[key], value)
    assert run.save_arrays("more", x=np.ones(2)) == tmp_path / "more.npz"  # numpy's suffix
    assert np.array_equal(run.load_arrays("more.npz")["x"], np.ones(2))
    assert _leftovers(tmp_path) == []


def test_torch_objects_round_trip(tmp_path, one_torch_thread):
    import torch

    run = RunFolder(tmp_path, resume=False)
    layer = torch.nn.Linear(3, 2)
    state = {"actor": layer.state_dict(), "step": 4}
    assert run.save_torch("checkpoint.pt", state) == tmp_path / "checkpoint.pt"
    loaded = run.load_torch("checkpoint.pt")
    assert loaded["step"] == 4
    for key, value in layer.state_dict().items():
        assert torch.equal(loaded["actor"][key], value) and loaded["actor"][key].device.type == "cpu"

    with pytest.raises(Exception):  # noqa: B017 - a lambda cannot be pickled: the save fails mid-write
        run.save_torch("checkpoint.pt", {"step": 5, "bad": lambda: None})
    assert run.load_torch("checkpoint.pt")["step"] == 4
    assert _leftovers(tmp_path) == []


def test_an_sb3_model_is_saved_under_its_own_name(tmp_path, one_torch_thread):
    from stable_baselines3 import TD3

    model = TD3("MlpPolicy", "Pendulum-v1", device="cpu", buffer_size=10, policy_kwargs={"net_arch": [8]}, seed=0)
    run = RunFolder(tmp_path, resume=False)
    run.save_model("model.zip", model)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["checksums.json", "model.zip"]  # no model.zip.zip, no temp
    loaded = TD3.load(tmp_path / "model.zip", device="cpu")
    for key, value in model.policy.state_dict().items():
        assert (loaded.policy.state_dict()[key] == value).all()


def test_a_resume_accepts_only_files_the_run_wrote(tmp_path):
    run = RunFolder(tmp_path, resume=False)
    run.save_arrays("data.npz", a=np.arange(3.0))
    run.save_progress()
    again = RunFolder(tmp_path, resume=True)
    again.verify(["data.npz", "model.zip"])  # written by the run; absent
    (tmp_path / "model.zip").write_bytes(b"PK not ours")  # copied in from elsewhere
    with pytest.raises(ValueError, match=r"model.zip is not a file this run wrote") as error:
        again.verify(["data.npz", "model.zip"])
    assert "\n" not in str(error.value)
    np.savez_compressed(tmp_path / "data.npz", a=np.arange(4.0))  # replaced by hand
    with pytest.raises(ValueError, match=r"data.npz is not a file this run wrote"):
        RunFolder(tmp_path, resume=True).verify(["data.npz"])


def test_a_kill_between_the_checksum_and_the_replace_leaves_a_folder_that_resumes(tmp_path, monkeypatch):
    run = RunFolder(tmp_path, resume=False)
    run.save_arrays("data.npz", a=np.arange(3.0))
    run.save_progress()
    monkeypatch.setattr(files.os, "replace", _fail_for("data.npz"))
    with pytest.raises(OSError):
        run.save_arrays("data.npz", a=np.arange(5.0))  # the new digest is recorded, the old file stays
    monkeypatch.undo()
    RunFolder(tmp_path, resume=True).verify(["data.npz"])


def _fail_for(name):
    replace = files.os.replace

    def fail(source, target):
        if str(target).endswith(name):
            raise OSError("killed")
        replace(source, target)

    return fail


def test_a_damaged_torch_file_is_a_one_line_error(tmp_path, one_torch_thread):
    run = RunFolder(tmp_path, resume=False)
    run.save_torch("checkpoint.pt", {"step": 3})
    (tmp_path / "checkpoint.pt").write_bytes((tmp_path / "checkpoint.pt").read_bytes()[:40])
    with pytest.raises(ValueError, match=r"checkpoint\.pt: damaged") as error:
        run.load_torch("checkpoint.pt")
    assert "weights_only" not in str(error.value) and "\n" not in str(error.value)
    (tmp_path / "checkpoint.pt").write_bytes(b"\x80\x04garbage")
    with pytest.raises(ValueError, match=r"checkpoint\.pt: damaged"):
        run.load_torch("checkpoint.pt")
