"""One source per fact (issue 26): the marker, the joint and the optimiser's iterations are named once, in
npst3_gym.core.names, and every public signature and command takes them from there; the single and the vector
env read their options through one builder (envs.core.env_config)."""

import inspect

from npst3_gym.core import names


def _default(function, parameter):
    return inspect.signature(function).parameters[parameter].default


def test_marker_and_joint_defaults_come_from_core_names():
    from npst3_gym.motions import contents, readers, styles

    for function in (readers.read_c3d, readers.read_motion, styles.load_style, contents.load_content):
        assert _default(function, "marker") is names.DEFAULT_MARKER
    for function in (readers.read_bvh, readers.read_motion, styles.load_style, contents.load_content):
        assert _default(function, "joint") is names.DEFAULT_JOINT


def test_the_optimisers_iterations_come_from_core_names():
    from npst3_gym.learn import cloning, optimize
    from npst3_gym.stylize import offline

    for function in (optimize.optimize_windows, offline.stylize, offline.estimate_seconds, cloning.clone_style):
        assert _default(function, "iterations") == names.OPTIMIZE_ITERATIONS


def test_the_commands_take_the_same_defaults():
    from npst3_gym.cli.main import build_parser

    commands = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    stylize = commands["stylize"].parse_args(["--content", "line", "--style", "happy"])
    assert (stylize.marker, stylize.joint, stylize.iterations) == (
        names.DEFAULT_MARKER,
        names.DEFAULT_JOINT,
        names.OPTIMIZE_ITERATIONS,
    )


def test_the_single_and_the_vector_env_read_their_options_through_one_builder():
    import numpy as np

    from npst3_gym.envs.core import NPST3PointEnv, env_config
    from npst3_gym.envs.vector import NPST3PointVectorEnv

    config = env_config("calm", None, "smooth", {"style": 2.0}, None, "paper")
    single = NPST3PointEnv(style="calm", content="smooth", weights={"style": 2.0}, profile="paper")
    vector = NPST3PointVectorEnv(2, style="calm", content="smooth", weights={"style": 2.0}, profile="paper")
    for env in (single, vector):
        assert (env.profile, env.weights, env.loss_options) == (config.profile, config.weights, config.loss_options)
        np.testing.assert_array_equal(env.style_mm, config.style_mm)
        assert env._content_source == config.content_source


def test_no_signature_writes_the_defaults_as_literals():
    import re
    from pathlib import Path

    package = Path(names.__file__).resolve().parents[1]
    pattern = re.compile(r'(marker: str = "RFIN"|joint: str = "Hand_R"|iterations: int = 60\b|iterations=60\b)')
    found = [
        f"{p.relative_to(package)}: {m.group(0)}"
        for p in package.rglob("*.py")
        for m in pattern.finditer(p.read_text())
    ]
    assert found == [], f"use npst3_gym.core.names' constants: {found}"
