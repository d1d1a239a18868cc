import subprocess
import sys

import pandas as pd

from npst3_gym.cli import main
from npst3_gym.demo import style_overlay
from npst3_gym.motion import ACTION_BOUND_MM


def test_demo_writes_terms_for_every_bundled_style(tmp_path):
    result = subprocess.run(
        [sys.executable, "-m", "npst3_gym", "demo", "--out", str(tmp_path)], capture_output=True, text=True, check=True
    )
    assert "terms.csv" in result.stdout
    table = pd.read_csv(tmp_path / "terms.csv")
    assert sorted(table["style"].unique()) == ["angry", "calm", "happy", "sad"]
    follow = table[table["motion"] == "follow"]
    assert (follow["content_weighted"] == 0).all() and (follow["return"] < 0).all()
    motions = pd.read_csv(tmp_path / "motions.csv")
    assert len(motions) == 50 and "overlay_happy_x" in motions


def test_overlay_respects_the_action_bound():
    import numpy as np

    content = np.zeros((50, 3))
    style = np.cumsum(np.full((50, 3), 50.0), axis=0)
    assert np.abs(np.diff(style_overlay(content, style), axis=0)).max() <= ACTION_BOUND_MM


def test_bad_input_exits_2_with_one_line(tmp_path, capsys):
    assert main(["demo", "--encoder", str(tmp_path / "missing.pt"), "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "not found" in err[0]
