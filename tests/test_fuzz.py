"""Property-based tests: every input either works or raises the project's documented error, with a message.

Profiles (``HYPOTHESIS_PROFILE``, tests/conftest.py): ``fast`` (default, the same bounded examples on every run of
the README's test command) and ``long`` (thousands of random ones: ``HYPOTHESIS_PROFILE=long .venv/bin/python -m
pytest tests/test_fuzz.py``).
"""

import tempfile
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

import npst3_gym  # noqa: F401

SUFFIXES = [".csv", ".txt", ".log", ".c3d", ".bvh", ".bvh.gz"]
FLOATS = st.floats(allow_nan=True, allow_infinity=True, width=64)


def _motion_text() -> st.SearchStrategy[bytes]:
    """Text that looks like a motion file some of the time: headers, numbers, separators, junk."""
    token = st.one_of(
        st.sampled_from(["t", "x", "y", "z", "X", "name", "ts", "HIERARCHY", "ROOT", "MOTION", "Frames:", "nan"]),
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.integers(-(10**9), 10**9).map(str),
        st.text(max_size=4),
    )
    line = st.lists(token, max_size=6).flatmap(
        lambda tokens: st.sampled_from([",", " ", "\t", ";"]).map(lambda sep: sep.join(tokens))
    )
    return st.lists(line, max_size=30).map(lambda lines: "\n".join(lines).encode("utf-8", "surrogatepass"))


@given(payload=st.one_of(st.binary(max_size=3000), _motion_text()), suffix=st.sampled_from(SUFFIXES))
def test_readers_either_read_a_motion_or_raise_valueerror(payload, suffix):
    from npst3_gym.motions.readers import read_motion

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / f"motion{suffix}"
        path.write_bytes(payload)
        try:
            recording = read_motion(path, rate_hz=10.0) if suffix in (".csv", ".txt") else read_motion(path)
        except ValueError as error:
            assert str(error)
        else:
            assert recording.positions_mm.ndim == 2 and recording.positions_mm.shape[1] == 3
            assert np.all(np.isfinite(recording.positions_mm))


ARRAYS = st.one_of(
    st.lists(st.lists(FLOATS, min_size=0, max_size=4), max_size=60).map(lambda rows: np.array(rows, dtype=object)),
    st.integers(0, 70).flatmap(
        lambda n: st.lists(st.floats(-400, 400), min_size=3 * n, max_size=3 * n).map(
            lambda values: np.array(values).reshape(-1, 3)
        )
    ),
    st.just("linear"),
    st.text(max_size=8),
)


@given(content=ARRAYS)
def test_env_contents_either_work_or_raise_valueerror(content):
    try:
        env = gym.make("NPST3-Point-v0", content=content)
    except ValueError as error:
        assert str(error)
        return
    env.reset(seed=0)
    env.close()


@pytest.fixture(scope="module")
def point_env():
    env = gym.make("NPST3-Point-v0", action_mode="residual", time_feature=True)
    yield env
    env.close()


@given(action=st.one_of(st.lists(FLOATS, max_size=5), FLOATS, st.text(max_size=3)))
def test_env_actions_either_step_or_raise_valueerror(point_env, action):
    point_env.reset(seed=0)
    try:
        obs, reward, *_ = point_env.step(action)
    except ValueError as error:
        assert str(error)
    else:
        assert np.isfinite(reward) and point_env.observation_space.contains(obs)


@given(options=st.dictionaries(st.sampled_from(["content", "start", "seed", "x"]), st.one_of(FLOATS, ARRAYS)))
def test_reset_options_either_work_or_raise_valueerror(point_env, options):
    try:
        obs, _ = point_env.reset(options=options)
    except ValueError as error:
        assert str(error)
    else:
        assert point_env.observation_space.contains(obs)


@given(lines=st.lists(st.text(max_size=40), max_size=8))
def test_the_online_filter_writes_points_or_raises_valueerror(untrained_policy, lines):
    import io

    from npst3_gym.stylize.online import OnlineStylizer, filter_stream

    written: list[str] = []
    try:
        count = filter_stream(OnlineStylizer(untrained_policy), io.StringIO("\n".join(lines)), written.append)
    except ValueError as error:
        assert str(error) and len(str(error)) < 300
    else:
        assert count <= len(written)


FLAG_VALUES = st.one_of(
    st.sampled_from(["false", "False", "true", "0", "1", "", "no"]),
    st.text(max_size=5),
    st.integers(-2, 2),
    st.none(),
    st.floats(allow_nan=True),
)


@given(value=FLAG_VALUES, where=st.sampled_from(["make", "set_options", "vector", "wrapper"]))
def test_a_boolean_option_that_is_not_a_bool_is_refused(value, where):
    from npst3_gym.envs.vector import NPST3PointVectorEnv
    from npst3_gym.envs.wrappers import EnvOptions

    if value is None and where != "make":  # None means "keep the current one" in set_options
        value = "None"
    with pytest.raises(ValueError, match="time_feature must be True or False"):
        if where == "make":
            gym.make("NPST3-Point-v0", time_feature=value)
        elif where == "set_options":
            gym.make("NPST3-Point-v0").unwrapped.set_options(time_feature=value)
        elif where == "vector":
            NPST3PointVectorEnv(2, time_feature=value)
        else:
            EnvOptions(gym.make("NPST3-Point-v0"), time_feature=value)


@given(value=FLAG_VALUES, name=st.sampled_from(["loss_features", "reward_critic", "afterstate_critic"]))
def test_a_policy_flag_that_is_not_a_bool_is_refused(value, name):
    from npst3_gym.sb3.policies import NPST3Policy
    from npst3_gym.sb3.style_policy import policy_spaces

    kwargs = {"features_extractor_kwargs": {name: value}} if name == "loss_features" else {name: value}
    with pytest.raises(ValueError, match=f"{name} must be True or False"):
        NPST3Policy(*policy_spaces(True), lambda _: 0.0, preset="cpu", **kwargs)


_FIELD = st.one_of(
    st.sampled_from(["x", "y", "z", "t", "O", "0", "1.5", "nan", "inf", "-3", "x_mm", "1e3", "0x1"]),
    st.text(max_size=4),
)


@given(
    first=st.lists(_FIELD, min_size=1, max_size=4).map(",".join),
    rest=st.lists(st.tuples(*[st.integers(-50, 50)] * 3).map(lambda p: ",".join(map(str, p))), max_size=4),
)
def test_the_online_filter_drops_no_line_silently(untrained_policy, first, rest):
    import io

    from npst3_gym.stylize.online import _HEADER_NAME, OnlineStylizer, filter_stream

    lines = [first, *rest]
    written: list[str] = []
    try:
        filter_stream(OnlineStylizer(untrained_policy), io.StringIO("\n".join(lines) + "\n"), written.append)
    except ValueError as error:
        assert str(error).startswith("line ")
        return
    kept = [line.strip() for line in lines if line.strip()]
    assert len(written) == len(kept)  # every line gave one output line: a point, or the echoed header
    if not written:
        return
    for line in written[1:]:  # after the first line, only points
        assert len([float(v) for v in line.split(",")]) == 3
    try:
        [float(v) for v in written[0].split(",")]
    except ValueError:  # the first line was echoed: it must be a header of names
        fields = [f.strip() for f in kept[0].replace(";", ",").split(",")] if "," in kept[0] else kept[0].split()
        assert all(_HEADER_NAME.fullmatch(f) for f in fields), kept[0]
