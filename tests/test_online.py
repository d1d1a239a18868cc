import io
import sys

import numpy as np
import pytest
from processes import run

from npst3_gym.stylize import stylize
from npst3_gym.stylize.online import OnlineStylizer, filter_stream

pytestmark = pytest.mark.usefixtures("one_torch_thread")


def _content(samples=110):
    t = np.arange(samples)[:, None] / 10.0
    return np.hstack([20 * t, 40 * np.sin(t), 5 * t]) + np.array([50.0, -20.0, 10.0])


def test_online_point_by_point_equals_offline_policy_stylizer(untrained_policy):
    content = _content()
    offline = stylize(content, "happy", method="policy", policy=untrained_policy)
    online = OnlineStylizer(untrained_policy, ramp_ticks=0)
    streamed = np.array([online.step(point) for point in content])
    np.testing.assert_allclose(streamed, offline, atol=1e-9)
    assert online.window_index == 2  # 110 ticks: windows 0..48, 49..97, 98..


def test_the_style_fades_in_over_the_first_second(untrained_policy):
    content = _content(30)
    full = np.array([p for p in map(OnlineStylizer(untrained_policy, ramp_ticks=0).step, content)])
    ramped = np.array([p for p in map(OnlineStylizer(untrained_policy).step, content)])
    share = np.clip(np.arange(30) / 10, 0, 1)[:, None]
    np.testing.assert_allclose(ramped, content + share * (full - content), atol=1e-9)


def test_implausible_points_and_huge_lines_give_short_errors(untrained_policy):
    online = OnlineStylizer(untrained_policy)
    with pytest.raises(ValueError, match="within"):
        online.step([1e9, 0.0, 0.0])
    with pytest.raises(ValueError) as error:
        filter_stream(OnlineStylizer(untrained_policy), io.StringIO("0,0,0\n" + "9" * 5_000_000 + ",1\n"), print)
    assert len(str(error.value)) < 200


def test_reset_starts_a_new_motion(untrained_policy):
    content = _content(30)
    online = OnlineStylizer(untrained_policy)
    first = np.array([online.step(p) for p in content])
    online.reset()
    np.testing.assert_allclose(np.array([online.step(p) for p in content]), first)


def test_strength_zero_returns_the_content(untrained_policy):
    online = OnlineStylizer(untrained_policy, strength=0.0)
    content = _content(20)
    np.testing.assert_allclose(np.array([online.step(p) for p in content]), content)


def test_executed_feedback_changes_the_window_state(untrained_policy):
    content = _content(10)
    free, fed = OnlineStylizer(untrained_policy), OnlineStylizer(untrained_policy)
    a = [free.step(p) for p in content]
    b = [fed.step(content[0])] + [fed.step(p, executed_mm=content[i]) for i, p in enumerate(content[1:])]
    assert not np.allclose(a, b)


@pytest.mark.parametrize(
    ("point", "message"), [([1.0, 2.0], "3 finite"), ([np.nan, 0, 0], "3 finite"), ([0, 0, 900.0], "RT")]
)
def test_bad_points(untrained_policy, point, message):
    online = OnlineStylizer(untrained_policy)
    online.step([0.0, 0.0, 0.0])
    with pytest.raises(ValueError, match=message):
        online.step(point)


def test_filter_skips_header_and_blank_lines_and_names_bad_ones(untrained_policy):
    out: list[str] = []
    count = filter_stream(OnlineStylizer(untrained_policy), io.StringIO("x,y,z\n0,0,0\n\n1,2,3\n"), out.append)
    assert count == 2 and out[0] == "x,y,z\n" and out[1] == "0.000,0.000,0.000\n"
    with pytest.raises(ValueError, match="line 3"):
        filter_stream(OnlineStylizer(untrained_policy), io.StringIO("0,0,0\n1,1,1\n1,a,1\n"), out.append)


@pytest.mark.slow
def test_cli_filter_round_trips_a_csv_in_a_subprocess(untrained_policy, tmp_path):
    content = _content(60)
    lines = "x,y,z\n" + "".join(",".join(f"{v:.3f}" for v in p) + "\n" for p in content)
    command = [sys.executable, "-m", "npst3_gym", "online", "--policy", str(untrained_policy), "--ramp-ticks", "0"]
    done = run(command, input=lines, timeout=120)
    assert done.returncode == 0, done.stderr
    rows = done.stdout.strip().splitlines()
    assert rows[0] == "x,y,z" and len(rows) == 61
    streamed = np.array([[float(v) for v in row.split(",")] for row in rows[1:]])
    expected = stylize(np.round(content, 3), "happy", method="policy", policy=untrained_policy)
    np.testing.assert_allclose(streamed, expected, atol=2e-3)


@pytest.mark.slow
def test_cli_filter_bad_line_exits_2(untrained_policy):
    command = [sys.executable, "-m", "npst3_gym", "online", "--policy", str(untrained_policy)]
    done = run(command, input="0,0,0\n1,2\n", timeout=120)
    assert done.returncode == 2
    assert "line 2" in done.stderr and "Traceback" not in done.stderr
