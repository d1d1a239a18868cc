"""The robot frames (issue 26): the floor is one body, the frame's pixels are those of the 100-body floor, and the
renderer choice falls back to TINY where no GPU OpenGL exists."""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from benchmarks.render_speed import BeforeBody, panda
from npst3_gym.envs.bodies import robot
from npst3_gym.envs.core import make_body


def _frame(body: robot.RobotBody) -> np.ndarray:
    content = np.zeros((50, 3))
    content[:, 0] = np.linspace(-150.0, 150.0, 50)
    return body.render(160, 120, content, content[:20])


def test_the_floor_is_one_body_with_the_old_floors_pixels():
    before, after = panda(BeforeBody, "tiny"), panda(robot.RobotBody, "tiny")
    try:
        old, new = _frame(before), _frame(after)
        assert len(before._floor) == 100 and len(after._floor) == 1
        assert np.array_equal(old, new)
    finally:
        before.close()
        after.close()


def test_auto_renders_with_tiny_without_a_gpu_and_egl_warns(monkeypatch):
    monkeypatch.setattr(robot, "_has_gpu_device", lambda: False)
    monkeypatch.delenv(robot.RENDERER_ENV, raising=False)
    body = make_body("panda", "rgb_array")
    assert body._hardware_gl is False  # type: ignore[attr-defined]
    body.close()
    monkeypatch.setattr(robot, "SOFTWARE_GL", ("",))  # every OpenGL counts as software here
    with pytest.warns(UserWarning, match="no GPU OpenGL"):
        body = robot.panda_body(renderer="egl")
    assert body._hardware_gl is False
    assert _frame(body).shape == (120, 160, 3)
    body.close()


def test_renderer_must_be_a_known_name():
    with pytest.raises(ValueError, match="renderer must be"):
        robot.panda_body(renderer="vulkan")  # type: ignore[arg-type]
