"""Where the reference data (shared/) is found, and that a CI that names it (NPST3_SHARED) fails without it."""

import subprocess

import pytest

import conftest


def _shared(root):
    (root / "shared" / "reference" / "npst3").mkdir(parents=True)
    return root / "shared"


def test_shared_is_found_beside_the_project_or_any_folder_above_it(tmp_path, monkeypatch):
    monkeypatch.delenv("NPST3_SHARED", raising=False)
    project = tmp_path / "a" / "b" / "project"
    project.mkdir(parents=True)
    assert conftest.find_shared(project) is None
    assert _shared(tmp_path / "a") == conftest.find_shared(project)
    assert _shared(tmp_path / "a" / "b") == conftest.find_shared(project)  # the nearest first
    assert _shared(project) == conftest.find_shared(project)  # the project's own shared/ before all


@pytest.mark.slow  # git in a subprocess
def test_shared_is_found_beside_the_repository_a_local_clone_came_from(tmp_path, monkeypatch):
    monkeypatch.delenv("NPST3_SHARED", raising=False)
    origin = tmp_path / "work" / "main"
    origin.mkdir(parents=True)
    _shared(tmp_path / "work")
    clone = tmp_path / "elsewhere" / "x"
    clone.mkdir(parents=True)
    subprocess.run(["git", "init", "-q", str(clone)], check=True, timeout=30)
    subprocess.run(["git", "-C", str(clone), "remote", "add", "origin", str(origin)], check=True, timeout=30)
    assert conftest.find_shared(clone) == tmp_path / "work" / "shared"


def test_npst3_shared_comes_first(tmp_path, monkeypatch):
    monkeypatch.setenv("NPST3_SHARED", str(tmp_path / "mine"))
    assert conftest.shared_candidates(tmp_path) == [tmp_path / "mine"]


def test_absent_data_skips_but_fails_under_a_ci_that_names_it(tmp_path, monkeypatch):
    monkeypatch.setenv("NPST3_SHARED", str(tmp_path / "nowhere"))
    monkeypatch.delenv("CI", raising=False)
    with pytest.raises(pytest.skip.Exception, match="NPST3_SHARED"):
        conftest._need(tmp_path / "nowhere" / "reference" / "npst3")
    monkeypatch.setenv("CI", "true")
    with pytest.raises(pytest.fail.Exception, match=r"CI=true and NPST3_SHARED set: .*looked in .*nowhere"):
        conftest._need(tmp_path / "nowhere" / "reference" / "npst3")
    monkeypatch.delenv("NPST3_SHARED")
    monkeypatch.setattr(conftest, "shared_candidates", lambda project=None: [tmp_path / "none" / "shared"])
    with pytest.raises(pytest.skip.Exception, match="Point NPST3_SHARED"):  # found nowhere, not promised: a skip
        conftest._need(tmp_path / "none" / "shared" / "reference" / "npst3")
