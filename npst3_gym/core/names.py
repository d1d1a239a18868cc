"""The project's names and shared defaults, one place each: bodies (robots), their env ids, the bundled styles,
the default marker and joint of motion files, and the direct optimiser's default iterations."""

from __future__ import annotations

from typing import Literal, TypeAlias

#: A body's name (:data:`ROBOTS`).
Robot: TypeAlias = Literal["point", "panda", "teo"]
#: The bodies an NPST3 env can drive: the kinematic ``point`` and the simulated arms.
ROBOTS: tuple[Robot, ...] = ("point", "panda", "teo")

#: The env id of each body.
ENV_BY_ROBOT: dict[str, str] = {"point": "NPST3-Point-v0", "panda": "NPST3-Panda-v0", "teo": "NPST3-TEO-v0"}

#: The registered environment ids; ``gymnasium.make`` them after ``import npst3_gym``.
ENV_IDS: tuple[str, ...] = tuple(ENV_BY_ROBOT[robot] for robot in ROBOTS)

#: The bundled styles (emotions), in the order scripts and reports list them.
STYLES: tuple[str, ...] = ("angry", "happy", "calm", "sad")

#: The C3D marker read by default: the right hand's finger (the marker the bundled encoder was trained on).
DEFAULT_MARKER: str = "RFIN"
#: The BVH joint read by default: the right hand.
DEFAULT_JOINT: str = "Hand_R"

#: The direct optimiser's default iterations per window (step 0.2; 0.54 s per window on 2 cores).
OPTIMIZE_ITERATIONS: int = 60


def check_robot(robot: str) -> str:
    """``robot`` if it is one of :data:`ROBOTS`; else a ValueError that lists them."""
    if robot not in ROBOTS:
        raise ValueError(f"robot must be one of {list(ROBOTS)}; got {robot!r}")
    return robot


#: Kinds of bundled policies: ``"refined"`` (one per style: cloned from the optimiser, refined on the episode
#: loss) and ``"td3"`` (stock SB3 TD3, bundled for the styles where it reaches held-out gain >= 0.5).
PolicyKind: TypeAlias = Literal["refined", "td3"]
POLICY_KINDS: tuple[PolicyKind, ...] = ("refined", "td3")
