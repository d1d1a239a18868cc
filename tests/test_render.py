"""The robot frames (issue 26): the floor is drawn once, the frame's pixels are those of the 100-body floor, the
renderer choice falls back to TINY where no GPU OpenGL exists, and render_quality="fast" draws the arm's collision
geometry without changing how it moves."""

import numpy as np
import pytest

pytest.importorskip("pybullet")

from benchmarks.render_speed import BeforeBody, panda
from npst3_gym.envs.bodies import robot
from npst3_gym.envs.core import make_body
from npst3_gym.envs.drawing import annotate, draw_legend


def _frame(body: robot.RobotBody) -> np.ndarray:
    content = np.zeros((50, 3))
    content[:, 0] = np.linspace(-150.0, 150.0, 50)
    return body.render(160, 120, content, content[:20])


def test_the_floor_drawn_once_gives_the_old_floors_pixels():
    before, after = panda(BeforeBody, "tiny"), panda(robot.RobotBody, "tiny")
    try:
        old, new = _frame(before), _frame(after)
        assert len(before._floor) == 100 and after._floor == []  # TINY: drawn once, in a second physics server
        assert after._cameras[(160, 120)].floor_rgba is not None
        assert np.array_equal(old, new)
        assert np.array_equal(_frame(after), new)  # the next frame reuses the floor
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


def test_the_legend_is_pasted_with_pillows_pixels():
    frame = np.random.default_rng(0).integers(0, 256, (120, 160, 3), dtype=np.uint8)
    assert np.array_equal(annotate(frame, "panda"), draw_legend(frame, "panda"))
    assert np.array_equal(annotate(frame[:, ::-1], "teo"), draw_legend(frame[:, ::-1], "teo"))


def test_fast_quality_draws_the_collision_geometry_and_moves_the_same(tmp_path, monkeypatch):
    monkeypatch.setenv(robot.RENDER_CACHE_ENV, str(tmp_path))
    full, fast = robot.panda_body(), robot.panda_body(render_quality="fast")
    try:
        (urdf,) = tmp_path.glob("panda-fast-*.urdf")  # the derived URDF lives in the cache, not the project
        assert "meshes/visual" not in urdf.read_text()
        frame = _frame(fast)
        floor = fast._cameras[(160, 120)].floor_rgba
        assert floor is not None
        empty = floor.view(np.uint8).reshape(120, 160, 4)[..., :3]
        assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
        drawn = (frame != annotate(empty, "panda")).any(axis=2).sum()
        assert drawn > 500  # the arm and the paths over the floor (the legend alike in both)
        assert not np.array_equal(frame, _frame(full))  # other meshes
        targets = np.stack([np.linspace(-150, 150, 8), np.zeros(8), np.linspace(-60, 60, 8)], axis=1)
        for body in (full, fast):
            body.reset(targets[0])
        assert all(np.array_equal(full.execute(t), fast.execute(t)) for t in targets)
    finally:
        full.close()
        fast.close()


def test_render_quality_must_be_a_known_name():
    with pytest.raises(ValueError, match="render_quality must be"):
        robot.panda_body(render_quality="draft")


def test_fast_quality_keeps_links_drawn_by_primitives(tmp_path, monkeypatch):
    monkeypatch.setenv(robot.RENDER_CACHE_ENV, str(tmp_path))
    full, fast = robot.teo_body(), robot.teo_body(render_quality="fast")
    try:  # TEO's URDF draws its links with boxes and cylinders, several on one link: nothing to simplify
        assert np.array_equal(_frame(full), _frame(fast))
    finally:
        full.close()
        fast.close()
