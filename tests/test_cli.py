import sys

import pandas as pd
import pytest
from processes import run

from npst3_gym.cli import main
from npst3_gym.core.motion import ACTION_BOUND_MM
from npst3_gym.stylize.overlay import style_overlay


@pytest.mark.slow
def test_demo_writes_terms_for_every_bundled_style(tmp_path):
    result = run(
        [sys.executable, "-m", "npst3_gym", "demo", "--out", str(tmp_path), "--robot", "teo"],
        check=True,
    )
    assert "terms.csv" in result.stdout
    table = pd.read_csv(tmp_path / "terms.csv")
    assert sorted(table["style"].unique()) == ["angry", "calm", "happy", "sad"]
    follow = table[table["motion"] == "follow"]
    assert (follow["content_weighted"] == 0).all() and (follow["return"] < 0).all()
    motions = pd.read_csv(tmp_path / "motions.csv")
    assert len(motions) == 50 and "overlay_happy_x" in motions
    summary = pd.read_csv(tmp_path / "stylized" / "summary.csv")  # the bundled policies on the robot
    assert sorted(summary["style"]) == ["angry", "calm", "happy", "sad"] and (summary["method"] == "policy").all()
    assert (summary["episode_loss"] < summary["follow_loss"]).all()
    assert (tmp_path / "stylized" / "stylized.png").is_file()
    assert all((tmp_path / "stylized" / video).is_file() for video in summary["video"])


def test_overlay_respects_the_action_bound():
    import numpy as np

    content = np.zeros((50, 3))
    style = np.cumsum(np.full((50, 3), 50.0), axis=0)
    assert np.abs(np.diff(style_overlay(content, style), axis=0)).max() <= ACTION_BOUND_MM


def test_bad_input_exits_2_with_one_line(tmp_path, capsys):
    assert main(["demo", "--encoder", str(tmp_path / "missing.pt"), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not found" in err[0]


@pytest.mark.slow
def test_stylize_on_panda_writes_csv_png_and_video(tmp_path):
    out = tmp_path / "out"
    command = [sys.executable, "-m", "npst3_gym", "stylize", "--content", "line", "--style", "happy"]
    command += ["--method", "optimize", "--robot", "panda", "--iterations", "3", "--out", str(out)]
    done = run(command, timeout=300)
    assert done.returncode == 0, done.stderr
    motions = pd.read_csv(out / "stylized.csv")
    assert len(motions) == 50 and {"content_x_mm", "happy_z_mm"} <= set(motions.columns)
    summary = pd.read_csv(out / "summary.csv")
    assert summary.loc[0, "episode_loss"] < summary.loc[0, "follow_loss"]
    assert (out / "stylized.png").stat().st_size > 10_000
    video = out / summary.loc[0, "video"]
    assert video.suffix in (".mp4", ".gif") and video.stat().st_size > 1000
    assert len(pd.read_csv(out / "happy_panda_playback.csv")) == 500


def test_stylize_several_styles_with_strength(tmp_path):
    assert (
        main(["stylize", "--style", "calm", "sad", "--strength", "0", "--iterations", "1", "--out", str(tmp_path)]) == 0
    )
    motions = pd.read_csv(tmp_path / "stylized.csv")
    for axis in "xyz":
        assert (motions[f"calm_{axis}_mm"] - motions[f"content_{axis}_mm"]).abs().max() < 1e-9


def test_styles_lists_the_bundled_styles(capsys):
    assert main(["styles"]) == 0
    out = capsys.readouterr().out
    assert all(name in out for name in ("angry", "happy", "calm", "sad"))
    from npst3_gym.sb3.style_policy import list_policies

    angry = next(line for line in out.splitlines() if line.startswith("angry "))
    assert ("--kind td3 --profile fidelity" in angry) == ("angry_point" in list_policies("td3", "fidelity"))


def test_a_reader_that_goes_away_ends_the_command_quietly(monkeypatch, capsys):
    import io

    class ClosedPipe(io.StringIO):
        def write(self, text):
            raise BrokenPipeError(32, "Broken pipe")

    monkeypatch.setattr(sys, "stdout", ClosedPipe())  # restored after the test, whatever main put there
    assert main(["styles"]) == 0
    assert capsys.readouterr().err == ""


def _csv(path, text):
    path.write_text(text)
    return str(path)


def test_stylize_bad_input_exits_2(tmp_path, capsys):
    cases = {
        _csv(tmp_path / "empty.csv", "t,x,y,z\n"): "0 samples",
        _csv(tmp_path / "one.csv", "t,x,y,z\n0,1,2,3\n"): "1 samples",
        _csv(tmp_path / "nan.csv", "t,x,y,z\n0,1,2,3\n0.1,nan,2,3\n0.2,1,2,3\n"): "NaN",
        _csv(tmp_path / "cols.csv", "t,a,b,c\n0,1,2,3\n0.1,1,2,3\n"): "expected columns named x, y, z",
        "nowhere.csv": "neither a bundled example",
    }
    for content, message in cases.items():
        assert main(["stylize", "--content", content, "--out", str(tmp_path / "o")]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], (content, err)
    assert main(["stylize", "--style", "happy", "joyful", "--out", str(tmp_path / "o")]) == 2
    assert "unknown style 'joyful'" in capsys.readouterr().err


def test_stylize_content_scale_fits_a_room_sized_motion_into_the_frame(tmp_path, capsys):
    walk = _csv(tmp_path / "walk.csv", "t,x,y,z\n" + "".join(f"{k / 10:.1f},{12.0 * k},0,0\n" for k in range(50)))
    assert main(["stylize", "--content", walk, "--iterations", "1", "--out", str(tmp_path / "o")]) == 2
    assert "--content-scale 0.51" in capsys.readouterr().err  # 588 mm in 5 s; RT = 300 mm
    # a scale that is still too large: the advice is the flag's whole value, not a factor on the scaled content
    assert main(["stylize", "--content", walk, "--content-scale", "0.8", "--out", str(tmp_path / "o")]) == 2
    assert "470 mm within window 0 at --content-scale 0.8" in (err := capsys.readouterr().err)
    assert "pass --content-scale 0.51 or less" in err
    out = tmp_path / "scaled"
    assert main(["stylize", "--content", walk, "--iterations", "1", "--content-scale", "0.5", "--out", str(out)]) == 0
    assert pd.read_csv(out / "stylized.csv")["content_x_mm"].max() == pytest.approx(294.0)
    assert pd.read_csv(out / "summary.csv").loc[0, "content_scale"] == 0.5
