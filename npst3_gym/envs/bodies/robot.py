"""A generic PyBullet arm as a body: any URDF, its end-effector link, a home pose and a workspace scale.

The motion frame (mm, +-RT, x forward, y left, z up) is mapped onto the robot around the end
effector's home position: ``p_robot_m = home_ee_m + scale * p_mm / 1000`` (robot base frame,
metres). Each step solves position-only inverse kinematics (with the home pose as the null-space
rest pose), commands joint position control and simulates 0.1 s, then maps the executed
end-effector position back into the motion frame.

Panda and TEO are presets (:func:`panda_body`, :func:`teo_body`); another arm is a few keyword
arguments::

    RobotBody("kuka_iiwa/model.urdf", ee_link="lbr_iiwa_link_7", home=[0, 0.5, 0, -1.2, 0, 1.0, 0], scale=0.8)
"""

from __future__ import annotations

import math
import os
import sys
import warnings
import weakref
from collections.abc import Iterator, Mapping, Sequence
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import Any, Literal, NamedTuple

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.motion import RATE_HZ
from npst3_gym.core.options import check_flag
from npst3_gym.envs.bodies.base import Body

#: PyBullet's default simulation rate (Hz); 24 substeps make one 0.1-s control step.
SIM_HZ: float = 240.0
#: Constraint-solver iterations per simulation step. PyBullet's default is 50; with no contacts
#: only the joint motors use the solver, and 10 halves the step time for < 0.5 mm more lag on a
#: 5-s line (Panda: 1.16 vs 0.79 mm mean; measured, see docs/environments.md).
SOLVER_ITERATIONS: int = 10
#: Control steps used to bring the arm to a start point away from home, at reset.
SETTLE_STEPS: int = 30
#: Panda home H_A (rad): the grasp target 0.46 m in front of the base, 0.40 m up, hand down.
PANDA_HOME: tuple[float, ...] = (0.0, -0.3, 0.0, -2.2, 0.0, 1.9, math.pi / 4)
#: Panda finger opening held during the episode (m, each finger).
PANDA_FINGERS_M: float = 0.04
#: Which renderer draws ``rgb_array`` frames: ``"tiny"`` (PyBullet's CPU rasteriser, everywhere),
#: ``"egl"`` (PyBullet's eglRenderer plugin: OpenGL on the GPU, refused where only a software
#: OpenGL exists) or ``"auto"`` (EGL where the machine has a GPU OpenGL, else TINY). Both draw the
#: same scene: the same meshes, colours, floor and camera, without shadows.
Renderer = Literal["auto", "tiny", "egl"]
#: How the arm is drawn in ``rgb_array`` frames: ``"full"`` (the URDF's visual meshes; the Panda's are about
#: 120,000 triangles) or ``"fast"`` (each link drawn with its collision geometry, the Panda's about 3,400
#: triangles: the same silhouette in the URDF's plain colours). Only the picture differs: the physics are the same.
RenderQuality = Literal["full", "fast"]
#: Environment variable naming the folder where ``render_quality="fast"`` keeps the derived URDFs it writes
#: (default: ``$XDG_CACHE_HOME/npst3-gym/render``, else ``~/.cache/npst3-gym/render``).
RENDER_CACHE_ENV: str = "NPST3_RENDER_CACHE"
#: Environment variable that overrides ``renderer="auto"`` (``tiny`` or ``egl``), e.g. for a benchmark.
RENDERER_ENV: str = "NPST3_RENDERER"
#: Substrings of GL_RENDERER that name a software OpenGL (slower than TINY on a CPU: not used by "auto").
SOFTWARE_GL: tuple[str, ...] = ("llvmpipe", "softpipe", "swrast", "software")


class RobotBody(Body):
    """A PyBullet arm that tracks commanded motion-frame points.

    Args:
        urdf: a URDF path, or a path inside ``pybullet_data`` (``franka_panda/panda.urdf``).
        ee_link: the end-effector link, by name or index.
        home: home joint angles (rad) of the arm's movable joints, in joint order (the first
            ``len(home)`` movable joints unless ``arm_joints`` names them).
        scale: robot mm per motion-frame mm (1.0 maps +-300 mm to +-0.30 m).
        arm_joints: indices of the joints that ``home`` sets and IK drives.
        held_joints: other movable joints held at fixed positions ({index: position}), e.g. fingers.
        base_position: where the base sits in the world (m).
        ik_iterations: iterations of PyBullet's IK per step.
        solver_iterations: constraint-solver iterations per simulation step.
        gui: open the PyBullet GUI (``render_mode="human"``) instead of DIRECT mode.
        name: the body's name.
        camera: (distance m, yaw deg, pitch deg) of the rgb_array camera.
        camera_aim: where the camera looks, as the fraction of the way from the base to the home end-effector point.
        renderer: what draws ``rgb_array`` frames (:data:`Renderer`); ``make_body`` passes ``"auto"`` for
            ``render_mode="rgb_array"``. The EGL plugin is loaded before the robot (it sees only shapes made
            after it), which costs about 0.7 s: a body that never renders should keep ``"tiny"``.
        render_quality: how the arm is drawn (:data:`RenderQuality`); ``"fast"`` loads a copy of the URDF whose
            visuals are its collision geometry, written once to the render cache (:data:`RENDER_CACHE_ENV`).
    """

    tracks = True

    def __init__(
        self,
        urdf: str | os.PathLike[str],
        ee_link: str | int,
        home: Sequence[float],
        scale: float = 1.0,
        *,
        arm_joints: Sequence[int] | None = None,
        held_joints: Mapping[int, float] | None = None,
        base_position: Sequence[float] = (0.0, 0.0, 0.0),
        ik_iterations: int = 20,
        solver_iterations: int = SOLVER_ITERATIONS,
        gui: bool = False,
        name: str = "robot",
        camera: tuple[float, float, float] = (1.2, 50.0, -25.0),
        camera_aim: float = 0.55,
        renderer: Renderer = "tiny",
        render_quality: RenderQuality = "full",
    ) -> None:
        import pybullet_data

        pybullet = _import_pybullet()

        if not (isinstance(scale, (int, float)) and math.isfinite(scale) and scale > 0):
            raise ValueError(f"scale must be a positive number (robot mm per motion mm); got {scale!r}")
        if ik_iterations < 1:
            raise ValueError(f"ik_iterations must be >= 1; got {ik_iterations}")
        if render_quality not in ("full", "fast"):
            raise ValueError(f"render_quality must be 'full' or 'fast'; got {render_quality!r}")
        self.render_quality = render_quality
        self.name = name
        self.scale = float(scale)
        self.ik_iterations = int(ik_iterations)
        self.camera = camera
        self.camera_aim = float(camera_aim)
        self._p = pybullet
        gui = check_flag(gui, "gui")
        if gui and not has_display():  # PyBullet's GUI would wait for an X server forever
            warnings.warn(
                "render_mode='human' opens the PyBullet GUI, which needs a display (DISPLAY is not set): the "
                "env runs without a window; use render_mode='rgb_array' (frames as arrays) on a headless machine",
                stacklevel=2,
            )
            gui = False
        self._client = pybullet.connect(pybullet.GUI if gui else pybullet.DIRECT)
        # an env dropped without close() still gives its physics server back (~30-80 MB each)
        self._finalizer = weakref.finalize(self, _disconnect, pybullet, self._client)
        self._hardware_gl = False if gui else _load_egl(pybullet, self._client, renderer)
        self._markers: list[int] = []
        self._floor: list[int] = []
        #: per frame size (width, height): the camera matrices and, under TINY, the floor's frame and depth
        self._cameras: dict[tuple[int, int], _Camera] = {}
        self._floor_z: float | None = None
        self._base_m = np.asarray(base_position, dtype=np.float64)
        path = Path(urdf)
        search = [path, Path(pybullet_data.getDataPath()) / path]
        found = next((candidate for candidate in search if candidate.is_file()), None)
        if found is None:
            self.close()
            raise FileNotFoundError(f"URDF not found: {urdf} (looked at {', '.join(str(s) for s in search)})")
        p, client = self._p, self._client
        p.setGravity(0, 0, -9.81, physicsClientId=client)
        p.setTimeStep(1.0 / SIM_HZ, physicsClientId=client)
        p.setPhysicsEngineParameter(numSolverIterations=int(solver_iterations), physicsClientId=client)
        try:
            loaded = _fast_urdf(found) if render_quality == "fast" else found
            self._robot = p.loadURDF(
                str(loaded), basePosition=list(base_position), useFixedBase=True, physicsClientId=client
            )
        except p.error as error:
            self.close()
            raise ValueError(f"PyBullet cannot load {found}: {error}") from error
        self._substeps = round(SIM_HZ / RATE_HZ)

        infos = [
            p.getJointInfo(self._robot, j, physicsClientId=client)
            for j in range(p.getNumJoints(self._robot, physicsClientId=client))
        ]
        movable = [info[0] for info in infos if info[2] != p.JOINT_FIXED]
        self._ee = self._resolve_link(ee_link, infos)
        joints = list(arm_joints) if arm_joints is not None else movable[: len(home)]
        if len(joints) != len(home) or any(j not in movable for j in joints):
            self.close()
            raise ValueError(
                f"home has {len(home)} angles but the arm joints are {joints}; the URDF's movable joints are {movable}"
            )
        self._arm = joints
        self._home = np.asarray(home, dtype=np.float64)
        held = dict(held_joints or {})
        self._held = {j: float(held.get(j, 0.0)) for j in movable if j not in joints}
        lower, upper, effort = [], [], []
        for j in movable:
            low, high, force = infos[j][8], infos[j][9], infos[j][10]
            if high <= low:  # continuous joint
                low, high = -2 * math.pi, 2 * math.pi
            lower.append(low)
            upper.append(high)
            effort.append(force if force > 0 else 100.0)
        self._movable = movable
        self._lower, self._upper = np.array(lower), np.array(upper)
        self._efforts = np.array(effort)
        self._rest = [float(self._home[joints.index(j)]) if j in joints else self._held[j] for j in movable]
        self._arm_slots = [movable.index(j) for j in joints]
        self._set_home()
        self.home_ee_m = self._ee_position()

    @staticmethod
    def _resolve_link(link: str | int, infos: list[Any]) -> int:
        names = [info[12].decode() for info in infos]
        if isinstance(link, int) and not isinstance(link, bool):
            if not 0 <= link < len(infos):
                raise ValueError(f"ee_link index {link} out of range 0..{len(infos) - 1}; links are {names}")
            return link
        if link in names:
            return names.index(str(link))
        raise ValueError(f"ee_link {link!r} is not a link of the URDF; links are {names}")

    def _set_home(self) -> None:
        p, client = self._p, self._client
        for j in self._movable:
            value = float(self._home[self._arm.index(j)]) if j in self._arm else self._held[j]
            p.resetJointState(self._robot, j, value, 0.0, physicsClientId=client)
        targets = [self._rest[i] for i in range(len(self._movable))]
        p.setJointMotorControlArray(
            self._robot,
            self._movable,
            p.POSITION_CONTROL,
            targetPositions=targets,
            forces=list(self._efforts),
            physicsClientId=client,
        )

    def _ee_position(self) -> NDArray[np.float64]:
        state = self._p.getLinkState(self._robot, self._ee, computeForwardKinematics=True, physicsClientId=self._client)
        return np.asarray(state[4], dtype=np.float64)

    def to_robot_m(self, point_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        """Motion-frame mm → robot-base metres."""
        return self.home_ee_m + self.scale * np.asarray(point_mm, dtype=np.float64) / 1000.0

    def to_motion_mm(self, point_m: NDArray[np.float64]) -> NDArray[np.float64]:
        """Robot-base metres → motion-frame mm."""
        return (np.asarray(point_m, dtype=np.float64) - self.home_ee_m) * 1000.0 / self.scale

    def _control_step(self, target_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        p, client = self._p, self._client
        solution = p.calculateInverseKinematics(
            self._robot,
            self._ee,
            list(self.to_robot_m(target_mm)),
            lowerLimits=list(self._lower),
            upperLimits=list(self._upper),
            jointRanges=list(self._upper - self._lower),
            restPoses=self._rest,
            maxNumIterations=self.ik_iterations,
            residualThreshold=1e-5,
            physicsClientId=client,
        )
        q = np.asarray(solution, dtype=np.float64)
        if q.shape == (len(self._movable),) and np.all(np.isfinite(q)):
            q = np.clip(q, self._lower, self._upper)
            for slot, value in self._held_slots():
                q[slot] = value
            p.setJointMotorControlArray(
                self._robot,
                self._movable,
                p.POSITION_CONTROL,
                targetPositions=list(q),
                forces=list(self._efforts),
                physicsClientId=client,
            )
        # else: keep the previous joint targets; an unreachable point never produces NaN.
        for _ in range(self._substeps):
            p.stepSimulation(physicsClientId=client)
        return self.to_motion_mm(self._ee_position())

    def set_control_period(self, period_s: float) -> float:
        """Make :meth:`execute` move for ``period_s`` seconds (default 0.1 s, the 10-Hz episode step).

        The simulation step is shortened to divide the period into whole steps of at most
        1/240 s (20 ms → 5 steps of 4 ms). Returns the simulation step (s).
        """
        if not (isinstance(period_s, (int, float)) and math.isfinite(period_s) and 0 < period_s <= 1.0):
            raise ValueError(f"period_s must be a number of seconds in (0, 1]; got {period_s!r}")
        self._substeps = max(1, math.ceil(period_s * SIM_HZ - 1e-9))
        time_step = period_s / self._substeps
        self._p.setTimeStep(time_step, physicsClientId=self._client)
        return time_step

    def _held_slots(self) -> list[tuple[int, float]]:
        return [(self._movable.index(j), value) for j, value in self._held.items()]

    def reset(self, start_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        self._set_home()
        start = np.asarray(start_mm, dtype=np.float64)
        if np.allclose(start, 0.0):
            return self.to_motion_mm(self._ee_position())
        executed = start
        for _ in range(SETTLE_STEPS):
            executed = self._control_step(start)
        return executed

    def execute(self, target_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        return self._control_step(np.asarray(target_mm, dtype=np.float64))

    def render(
        self, width: int, height: int, content_mm: NDArray[np.float64], generated_mm: NDArray[np.float64]
    ) -> NDArray[np.uint8]:
        """A frame of the arm with the content (green) and generated (red) paths, a floor and a legend."""
        from npst3_gym.envs.drawing import annotate

        p, client = self._p, self._client
        if self._floor_z is None:  # under the arm's lowest point at frame one
            links = range(-1, p.getNumJoints(self._robot, physicsClientId=client))
            self._floor_z = min(p.getAABB(self._robot, link, physicsClientId=client)[0][2] for link in links)
        if self._hardware_gl and not self._floor:
            self._add_floor()
        camera = self._cameras.get((width, height)) or self._camera(width, height)
        self._place_markers(content_mm, generated_mm)
        # no segmentation mask: the frame needs only the colours (the pixels are the same, ~15 % faster)
        with _c_output() if self._hardware_gl else nullcontext():  # the EGL plugin reports its GL vendor
            image = p.getCameraImage(
                width,
                height,
                camera.view,
                camera.projection,
                shadow=0,
                renderer=p.ER_BULLET_HARDWARE_OPENGL if self._hardware_gl else p.ER_TINY_RENDERER,
                flags=p.ER_NO_SEGMENTATION_MASK,
                physicsClientId=client,
            )
        rgba = np.asarray(image[2], dtype=np.uint8).reshape(height, width, 4)
        if camera.floor_rgba is not None and camera.floor_depth is not None:
            # TINY drew only the arm and the markers; the floor, drawn once, shows wherever nothing is nearer
            # (pixels as 32-bit words: one np.where, ~1 ms, where a boolean-mask copy of RGB takes ~15 ms)
            nearer = np.asarray(image[3], dtype=np.float32).reshape(height, width) < camera.floor_depth
            rgba = np.where(nearer, rgba.view(np.uint32)[..., 0], camera.floor_rgba).view(np.uint8)
            rgba = rgba.reshape(height, width, 4)
        return annotate(rgba[..., :3], self.name)

    def _camera(self, width: int, height: int) -> _Camera:
        """The camera of ``width`` x ``height`` frames, computed once: the matrices and, under TINY, the floor.

        TINY spends about as long on the floor (it covers most pixels) as on the rest, and the floor never moves
        (nor the camera): it is drawn once, alone, in a second physics server, and each frame takes the floor's
        pixel wherever the frame's own depth is not nearer, which is what TINY's depth test picks when it draws
        both (the same pixels). The EGL plugin draws the floor in the scene (:meth:`_add_floor`).
        """
        p, client = self._p, self._client
        distance, yaw, pitch = self.camera
        # aimed between the base and the motion frame's centre: the arm and the whole path in view
        target = (1 - self.camera_aim) * self._base_m + self.camera_aim * np.asarray(self.home_ee_m)
        view = p.computeViewMatrixFromYawPitchRoll(list(target), distance, yaw, pitch, 0.0, 2, physicsClientId=client)
        projection = p.computeProjectionMatrixFOV(45.0, width / height, 0.05, 10.0, physicsClientId=client)
        camera = _Camera(view, projection, None, None)
        if not self._hardware_gl:
            with _c_output():
                helper = p.connect(p.DIRECT)
            try:
                _floor_body(p, helper, self._base_m, float(self._floor_z or 0.0), boxes=False)
                image = p.getCameraImage(
                    width,
                    height,
                    view,
                    projection,
                    shadow=0,
                    renderer=p.ER_TINY_RENDERER,
                    flags=p.ER_NO_SEGMENTATION_MASK,
                    physicsClientId=helper,
                )
            finally:
                _disconnect(p, helper)
            rgba = np.ascontiguousarray(np.asarray(image[2], dtype=np.uint8).reshape(height, width, 4))
            depth = np.asarray(image[3], dtype=np.float32).reshape(height, width)
            camera = _Camera(view, projection, rgba.view(np.uint32)[..., 0], depth)
        self._cameras[(width, height)] = camera
        return camera

    def _add_floor(self) -> None:
        """The floor in this body's own physics server (the EGL plugin's frames; TINY's: :meth:`_camera`)."""
        self._floor.append(
            _floor_body(self._p, self._client, self._base_m, float(self._floor_z or 0.0), boxes=self._hardware_gl)
        )

    def _place_markers(self, content_mm: NDArray[np.float64], generated_mm: NDArray[np.float64]) -> None:
        p, client = self._p, self._client
        count = len(content_mm)
        if not self._markers:
            radius = 0.009 * min(1.0, 0.5 + self.scale / 2)  # visible at the camera's distance, TEO's paths too
            green = p.createVisualShape(
                p.GEOM_SPHERE, radius=radius, rgbaColor=[0.1, 0.7, 0.2, 1], physicsClientId=client
            )
            red = p.createVisualShape(
                p.GEOM_SPHERE, radius=1.15 * radius, rgbaColor=[0.9, 0.2, 0.1, 1], physicsClientId=client
            )
            for shape in [green] * count + [red] * count:
                self._markers.append(
                    p.createMultiBody(
                        baseMass=0, baseVisualShapeIndex=shape, basePosition=[0, 0, -10], physicsClientId=client
                    )
                )
        hidden = [0.0, 0.0, -10.0]
        for index in range(count):
            p.resetBasePositionAndOrientation(
                self._markers[index], list(self.to_robot_m(content_mm[index])), [0, 0, 0, 1], physicsClientId=client
            )
            where = list(self.to_robot_m(generated_mm[index])) if index < len(generated_mm) else hidden
            p.resetBasePositionAndOrientation(self._markers[count + index], where, [0, 0, 0, 1], physicsClientId=client)

    def close(self) -> None:
        if getattr(self, "_client", None) is not None:
            self._finalizer()
            self._client = None

    @property
    def closed(self) -> bool:
        """Whether the physics server is given back (:meth:`close`)."""
        return getattr(self, "_client", None) is None


class _Camera(NamedTuple):
    """A frame size's camera: PyBullet's view and projection matrices and, under TINY, the floor drawn alone
    (its RGBA pixels as (H, W) 32-bit words, and its depth buffer)."""

    view: Any
    projection: Any
    floor_rgba: NDArray[np.uint32] | None
    floor_depth: NDArray[np.float32] | None


def _floor_body(pybullet: Any, client: int, base_m: NDArray[np.float64], floor_z: float, *, boxes: bool) -> int:
    """A visual-only checkerboard floor at height ``floor_z`` (m) under ``base_m`` (no collision shape).

    One body of 10 x 10 tiles of 0.25 m (it was 100 bodies). For TINY (``boxes=False``) its base is a mesh of
    the light tiles' top faces and a fixed link the dark ones' (two upward triangles a tile: the same pixels as
    the thin boxes, in two draws); the EGL plugin cannot draw a mesh given by vertices, so there (``boxes=True``)
    each tile is a thin box on a fixed link of the one body.
    """
    p = pybullet
    tile = 0.25
    shades = ([0.82, 0.82, 0.80, 1], [0.70, 0.70, 0.68, 1])
    cells = [(i, j) for i in range(-4, 6) for j in range(-5, 5)]
    if boxes:
        shapes_of = [
            p.createVisualShape(
                p.GEOM_BOX, halfExtents=[tile / 2, tile / 2, 0.002], rgbaColor=rgba, physicsClientId=client
            )
            for rgba in shades
        ]
        origin = [base_m[0], base_m[1], floor_z - 0.002]
        base = p.createVisualShape(p.GEOM_SPHERE, radius=1e-6, rgbaColor=[0, 0, 0, 0], physicsClientId=client)
        placed = [[(i + 0.5) * tile, (j + 0.5) * tile, 0.0] for i, j in cells]
        shapes = [shapes_of[(i + j) % 2] for i, j in cells]
    else:
        shapes = []
        for parity, rgba in enumerate(shades):
            vertices: list[list[float]] = []
            indices: list[int] = []
            for i, j in cells:
                if (i + j) % 2 == parity:
                    first, x, y = len(vertices), i * tile, j * tile
                    vertices += [[x, y, 0.0], [x + tile, y, 0.0], [x + tile, y + tile, 0.0], [x, y + tile, 0.0]]
                    indices += [first, first + 1, first + 2, first, first + 2, first + 3]
            shapes.append(
                p.createVisualShape(
                    p.GEOM_MESH,
                    vertices=vertices,
                    indices=indices,
                    normals=[[0.0, 0.0, 1.0]] * len(vertices),
                    uvs=[[0.0, 0.0]] * len(vertices),
                    rgbaColor=rgba,
                    physicsClientId=client,
                )
            )
        origin = [base_m[0], base_m[1], floor_z]
        base = shapes.pop(0)
        placed = [[0.0, 0.0, 0.0]]
    count = len(shapes)
    return int(
        p.createMultiBody(
            baseMass=0,
            baseVisualShapeIndex=base,
            basePosition=origin,
            linkMasses=[0] * count,
            linkCollisionShapeIndices=[-1] * count,
            linkVisualShapeIndices=shapes,
            linkPositions=placed,
            linkOrientations=[[0, 0, 0, 1]] * count,
            linkInertialFramePositions=[[0, 0, 0]] * count,
            linkInertialFrameOrientations=[[0, 0, 0, 1]] * count,
            linkParentIndices=[0] * count,
            linkJointTypes=[p.JOINT_FIXED] * count,
            linkJointAxis=[[0, 0, 1]] * count,
            physicsClientId=client,
        )
    )


def render_cache_dir() -> Path:
    """Where ``render_quality="fast"`` writes its derived URDFs (:data:`RENDER_CACHE_ENV`; outside the project)."""
    chosen = os.environ.get(RENDER_CACHE_ENV)
    if chosen:
        return Path(chosen)
    return Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache") / "npst3-gym" / "render"


def _fast_urdf(urdf: Path) -> Path:
    """A copy of ``urdf`` whose links are drawn with their collision geometry (``render_quality="fast"``).

    A link drawn by one ``<visual>`` mesh, with a ``<collision>`` beside it, is drawn with that collision's
    geometry and origin (its material stays; other links are drawn as they were); mesh file names become
    absolute (``package://`` and relative ones resolved beside ``urdf``), since the copy lives elsewhere. Links,
    joints, inertias and collision shapes are untouched: the physics are the same. The copy is written once to
    :func:`render_cache_dir` (named by a hash of the URDF's text and place, and of this rule's version) and
    reused (the temporary folder where that is not writable); nothing is copied from the URDF's meshes
    (pybullet_data's Panda is Apache-2.0, franka_panda/LICENSE.txt; the copy stays on the user's machine).
    A URDF that does not parse is returned as it is (PyBullet then says what is wrong).
    """
    import hashlib
    import xml.etree.ElementTree as ElementTree
    from copy import deepcopy

    from npst3_gym.core.files import atomic_write

    text = urdf.read_bytes()
    digest = hashlib.sha256(b"fast-urdf 1\n" + text + str(urdf.resolve()).encode()).hexdigest()[:16]
    target = render_cache_dir() / f"{urdf.stem}-fast-{digest}.urdf"
    if target.is_file():
        return target
    try:
        root = ElementTree.fromstring(text)
    except ElementTree.ParseError:
        return urdf
    folder = urdf.resolve().parent
    for link in root.iter("link"):
        visuals, collision = link.findall("visual"), link.find("collision")
        # only a link drawn by one mesh: primitives are cheap already, and several visuals (TEO's torso, head
        # and legs on one link) would all become the one collision shape, on top of each other
        if len(visuals) != 1 or visuals[0].find("geometry/mesh") is None:
            continue
        if collision is None or collision.find("geometry") is None:
            continue
        visual = visuals[0]
        for child in [child for child in visual if child.tag in ("geometry", "origin")]:
            visual.remove(child)
        for child in reversed([child for child in collision if child.tag in ("geometry", "origin")]):
            visual.insert(0, deepcopy(child))
    for mesh in root.iter("mesh"):
        name = mesh.get("filename", "")
        if name and not Path(name.removeprefix("package://")).is_absolute():
            mesh.set("filename", str(folder / name.removeprefix("package://")))

    def write(path: Path) -> None:
        ElementTree.ElementTree(root).write(path, encoding="utf-8", xml_declaration=True)

    try:
        return atomic_write(target, write)
    except OSError:  # a read-only home: the system's temporary folder instead
        import tempfile

        return atomic_write(Path(tempfile.gettempdir()) / "npst3-gym-render" / target.name, write)


@contextmanager
def _c_output() -> Iterator[list[str]]:
    """Catch what C code prints on stdout and stderr (PyBullet's build-time line, the EGL plugin's GL
    report), which would land inside progress bars and piped output; the list receives the text."""
    import ctypes
    import tempfile

    caught: list[str] = []
    sys.stdout.flush()
    sys.stderr.flush()
    saved = {fd: os.dup(fd) for fd in (1, 2)}
    with tempfile.TemporaryFile() as sink:
        try:
            for fd in saved:
                os.dup2(sink.fileno(), fd)
            yield caught
        finally:
            ctypes.CDLL(None).fflush(None)  # the C library's buffers, before the streams come back
            for fd, copy in saved.items():
                os.dup2(copy, fd)
                os.close(copy)
            sink.seek(0)
            caught.append(sink.read().decode(errors="replace"))


def _import_pybullet() -> Any:
    """``import pybullet`` without its "pybullet build time: ..." line. An import error still raises."""
    if "pybullet" in sys.modules:
        return sys.modules["pybullet"]
    with _c_output():
        import pybullet
    return pybullet


#: Whether this process found only a software OpenGL (then "auto" stops trying EGL); None: not tried yet.
_SOFTWARE_GL_ONLY: bool | None = None


def _has_gpu_device() -> bool:
    """A GPU's device node (NVIDIA, or a DRI render node): without one an OpenGL can only be software."""
    return os.path.exists("/dev/nvidia0") or any(Path("/dev/dri").glob("renderD*"))


def _load_egl(pybullet: Any, client: int, renderer: str) -> bool:
    """Load PyBullet's eglRenderer plugin into ``client`` where ``renderer`` asks for it and the OpenGL it
    finds runs on a GPU; True when frames are then drawn by it. ``"auto"`` falls back to TINY silently."""
    global _SOFTWARE_GL_ONLY
    if renderer not in ("auto", "tiny", "egl"):
        raise ValueError(f"renderer must be 'auto', 'tiny' or 'egl'; got {renderer!r}")
    if renderer == "auto":
        renderer = os.environ.get(RENDERER_ENV, "auto")
        if renderer == "auto" and (_SOFTWARE_GL_ONLY or not _has_gpu_device()):
            return False
    if renderer == "tiny":
        return False
    import importlib.util

    spec = importlib.util.find_spec("eglRenderer")
    plugin = -1
    with _c_output() as report:
        if spec is not None and spec.origin is not None:
            plugin = pybullet.loadPlugin(spec.origin, "_eglRendererPlugin", physicsClientId=client)
    gl = next((line for line in report[0].splitlines() if line.startswith("GL_RENDERER=")), "GL_RENDERER=")
    software = any(name in gl.lower() for name in SOFTWARE_GL)
    if plugin >= 0 and not software:
        return True
    if plugin >= 0:
        with _c_output():
            pybullet.unloadPlugin(plugin, physicsClientId=client)
    _SOFTWARE_GL_ONLY = True
    if renderer == "egl":
        warnings.warn(
            f"renderer='egl': no GPU OpenGL here ({gl.split('=', 1)[1] or 'no EGL plugin'}); frames are drawn "
            "by PyBullet's TINY renderer instead",
            stacklevel=3,
        )
    return False


def has_display() -> bool:
    """Whether a GUI window can open here (an X or Wayland display on Linux; always elsewhere)."""
    if not sys.platform.startswith("linux"):
        return True
    return bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def _disconnect(pybullet: Any, client: int) -> None:
    try:
        with _c_output():  # the EGL plugin says goodbye on stdout
            pybullet.disconnect(physicsClientId=client)
    except pybullet.error:
        pass


def panda_body(**overrides: Any) -> RobotBody:
    """The Franka Panda of ``pybullet_data``: end effector ``panda_grasptarget`` (link 11), home H_A, scale 1.0.

    With scale 1.0 the +-300 mm motion frame maps 1:1 onto a +-0.30 m cube around the home
    grasp point (0.46, 0, 0.40) m, all of which the arm reaches (robot fact sheet, section 3).
    """
    settings: dict[str, Any] = {
        "urdf": "franka_panda/panda.urdf",
        "ee_link": "panda_grasptarget",
        "home": PANDA_HOME,
        "scale": 1.0,
        "held_joints": {9: PANDA_FINGERS_M, 10: PANDA_FINGERS_M},
        "name": "panda",
        "camera": (1.6, 50.0, -22.0),
    }
    settings.update(overrides)
    return RobotBody(**settings)


def teo_body(**overrides: Any) -> RobotBody:
    """TEO's left arm (our URDF from public facts): end effector ``LeftHandTCP``, home H1, scale 0.5.

    The +-300 mm motion frame maps onto a +-0.15 m cube around the hand's home in front of the
    upper chest (0.41, 0.35, 0.43) m, reachable without touching the torso (fact sheet, section 8).
    """
    from npst3_gym.envs.bodies.teo_urdf import HOME_DEG, TCP_LINK, URDF_PATH

    settings: dict[str, Any] = {
        "urdf": URDF_PATH,
        "ee_link": TCP_LINK,
        "home": tuple(math.radians(value) for value in HOME_DEG),
        "scale": 0.5,
        "name": "teo",
        "camera": (1.0, 60.0, -15.0),
        "camera_aim": 0.9,
    }
    settings.update(overrides)
    return RobotBody(**settings)
