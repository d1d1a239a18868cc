"""Bad input to the newer surfaces (issue 24, parts 4 and 5): a one-line error that says what to change."""

import json
import shutil
import sys

import gymnasium as gym
import numpy as np
import pytest

import npst3_gym  # noqa: F401


# ----------------------------------------------------------------------------- policy cards
@pytest.fixture
def actor_copy(tmp_path, untrained_policy):
    """A copy of an actor file and its card in tmp_path; returns (the .pt, its card as a dict)."""
    shutil.copy(untrained_policy, tmp_path / "a.pt")
    shutil.copy(untrained_policy.with_suffix(".json"), tmp_path / "a.json")
    return tmp_path / "a.pt", json.loads((tmp_path / "a.json").read_text())


@pytest.mark.parametrize(
    "edit",
    [
        lambda card: card.update(style="sad"),
        lambda card: card.update(action_mode="absolute"),
        lambda card: card.pop("style_window_mm"),
        lambda card: card.update(time_feature=False),
    ],
    ids=["style", "action_mode", "no_style_window_mm", "time_feature"],
)
def test_an_edited_card_does_not_load_as_another_policy(actor_copy, edit):
    from npst3_gym.sb3.style_policy import load_policy, write_card

    weights, card = actor_copy
    card["style_window_mm"] = np.zeros((50, 3)).tolist()  # as train-style writes it
    write_card(weights.with_suffix(".json"), card)
    assert load_policy(weights).style_mm.shape == (50, 3)  # sealed by write_card: loads
    edited = json.loads(weights.with_suffix(".json").read_text())
    edit(edited)
    weights.with_suffix(".json").write_text(json.dumps(edited, indent=2))
    with pytest.raises(ValueError, match="changed after it was written"):
        load_policy(weights)


def test_a_card_without_its_checksum_is_refused(actor_copy):
    from npst3_gym.sb3.style_policy import load_policy

    weights, card = actor_copy
    del card["card_sha256"]
    weights.with_suffix(".json").write_text(json.dumps(card))
    with pytest.raises(ValueError, match=r"lacks \['card_sha256'\]"):
        load_policy(weights)


@pytest.mark.parametrize(
    ("card", "message"),
    [
        ([1, 2, 3], "a model card is a JSON object; got a JSON list"),
        ({"policy_kwargs": [1]}, "policy_kwargs must be a JSON object"),
        ({"policy_kwargs": {"preset": "cpu", "bogus": 1}}, r"unknown policy_kwargs \['bogus'\]"),
        ({"policy_kwargs": {"preset": "cpu", "net_arch": "x"}}, "policy_kwargs do not make a policy"),
        ({"action_mode": "sideways"}, "action_mode must be one of"),
        ({"time_feature": "false"}, "time_feature must be true or false"),
    ],
)
def test_a_malformed_card_is_a_one_line_error_in_the_cli_too(actor_copy, capsys, card, message):
    from npst3_gym.cli import main
    from npst3_gym.sb3.style_policy import load_policy, seal_card

    weights, original = actor_copy
    text = json.dumps(card) if isinstance(card, list) else json.dumps(seal_card({**original, **card}))
    weights.with_suffix(".json").write_text(text)
    with pytest.raises(ValueError, match=message):
        load_policy(weights)
    out = weights.parent / "out"
    assert main(["stylize", "--method", "policy", "--policy", str(weights), "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    assert "a.json" in err


def test_the_bundled_cards_are_sealed():
    from npst3_gym.core.losses import PROFILE_NAMES
    from npst3_gym.sb3.style_policy import POLICY_KINDS, _bundled_folder, card_checksum, list_policies

    for kind in POLICY_KINDS:
        for profile in PROFILE_NAMES:
            for name in list_policies(kind, profile):
                card = json.loads((_bundled_folder(kind, profile) / f"{name}.json").read_text())
                assert card["card_sha256"] == card_checksum(card), name


@pytest.mark.parametrize("mode", ["x", "", "Residual", 1])
def test_an_unknown_action_mode_is_refused_for_every_source(untrained_policy, mode):
    from npst3_gym.sb3.style_policy import load_policy

    for source in ("happy", untrained_policy, load_policy(untrained_policy)):
        with pytest.raises(ValueError, match="action_mode must be one of"):
            load_policy(source, action_mode=mode)


@pytest.mark.parametrize("value", ["false", "True", 0, 1, None])
def test_a_style_policy_refuses_a_time_feature_that_is_not_a_bool(untrained_policy, value):
    from npst3_gym.sb3.style_policy import StylePolicy, load_policy

    with pytest.raises(ValueError, match="time_feature must be True or False"):
        StylePolicy(load_policy(untrained_policy).actor, "residual", value)


def test_an_action_mode_against_the_card_is_refused(untrained_policy):
    from npst3_gym.sb3.style_policy import load_policy

    assert load_policy(untrained_policy, action_mode="residual").action_mode == "residual"  # its own: fine
    with pytest.raises(ValueError, match="trained with action_mode 'residual'"):
        load_policy(untrained_policy, action_mode="absolute")


# ----------------------------------------------------------------------------- envs
@pytest.mark.parametrize("env_id", ["NPST3-Point-v0", "NPST3-Panda-v0"])
def test_stepping_a_closed_env_says_it_is_closed(env_id):
    env = gym.make(env_id)
    env.reset(seed=0)
    env.step(np.zeros(3, dtype=np.float32))
    env.close()
    with pytest.raises(RuntimeError, match="this env is closed"):
        env.step(np.zeros(3, dtype=np.float32))


# ----------------------------------------------------------------------------- stylize and train-style arguments
@pytest.mark.parametrize("iterations", [1.5, 0, -3, True, "60", None])
def test_stylize_iterations_must_be_a_positive_whole_number(iterations):
    from npst3_gym.stylize import stylize

    with pytest.raises(ValueError, match="iterations must be a whole number >= 1"):
        stylize("line", "happy", iterations=iterations)


@pytest.mark.parametrize("value", ["-3", "0.5", "nan", "inf", "x"])
def test_max_shrink_below_one_is_refused(tmp_path, capsys, value):
    from npst3_gym.cli import main
    from npst3_gym.motions.style_window import style_window

    with pytest.raises(SystemExit) as refused:
        main(["train-style", "--demo", "happy", "--name", "x", "--out", str(tmp_path), "--max-shrink", value])
    assert refused.value.code == 2 and "--max-shrink: must be a number >= 1" in capsys.readouterr().err
    with pytest.raises(ValueError, match="max_shrink must be a number >= 1"):
        style_window("happy", max_shrink=float(value) if value != "x" else value)


# ----------------------------------------------------------------------------- the online filter
@pytest.mark.parametrize("text", ["0,0,O\n1,1,1\n", "\x8b\x00\x1f,\x07\n1,1,1\n", "nan,inf,x\n", "O,0,0\n"])
def test_the_online_filter_refuses_a_bad_first_line_instead_of_echoing_it(untrained_policy, text):
    import io

    from npst3_gym.stylize.online import OnlineStylizer, filter_stream

    out: list[str] = []
    with pytest.raises(ValueError, match=r"^line 1: expected"):
        filter_stream(OnlineStylizer(untrained_policy), io.StringIO(text), out.append)
    assert out == []


def test_the_online_filter_echoes_a_header_of_names_only(untrained_policy):
    import io

    from npst3_gym.stylize.online import OnlineStylizer, filter_stream

    for header in ("x,y,z", "X_mm; Y_mm; Z_mm", "x y z", "pos.x,pos.y,pos.z"):
        out: list[str] = []
        assert filter_stream(OnlineStylizer(untrained_policy), io.StringIO(f"\n{header}\n0,0,0\n"), out.append) == 1
        assert out[0] == header + "\n"
    with pytest.raises(ValueError, match="line 2"):  # a second header is a bad line
        filter_stream(OnlineStylizer(untrained_policy), io.StringIO("x,y,z\nx,y,z\n"), [].append)


def test_the_online_cli_names_undecodable_bytes_on_one_line(untrained_policy, monkeypatch, capsys):
    import io

    from npst3_gym.cli import main

    monkeypatch.setattr(sys, "stdin", io.TextIOWrapper(io.BytesIO(b"0,0,0\n\xff\xfe\xfa\n"), encoding="utf-8"))
    assert main(["online", "--policy", str(untrained_policy)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[-1].startswith("npst3-gym online: error: line 2: not UTF-8 text")


# ----------------------------------------------------------------------------- motion files
@pytest.mark.parametrize("first", ["1.5,1.5,2", "2.5,2.5,2.5", "1e3,1e3,0"])
def test_a_headerless_csv_whose_first_row_repeats_a_value_is_read(tmp_path, first):
    from npst3_gym.motions.readers import read_csv

    path = tmp_path / "m.csv"
    path.write_text(f"{first}\n2,3,4\n3,4,5\n")
    recording = read_csv(path, rate_hz=10.0)
    np.testing.assert_allclose(recording.positions_mm[0], [float(v) for v in first.split(",")])
    assert recording.positions_mm.shape == (3, 3)


def test_a_headerless_csv_of_two_columns_says_it_needs_three(tmp_path):
    from npst3_gym.motions.readers import read_csv

    path = tmp_path / "m.csv"
    path.write_text("1,1\n2,2\n")
    with pytest.raises(ValueError, match="without a header needs exactly three columns"):
        read_csv(path, rate_hz=10.0)


def test_a_c3d_without_point_units_is_read_as_mm_with_a_warning(tmp_path):
    import ezc3d

    from npst3_gym.motions.readers import read_c3d

    c3d = ezc3d.c3d()  # ezc3d writes no POINT:UNITS value by default
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ("RFIN",)
    points = np.ones((4, 1, 200))
    points[:3, 0, :] = np.linspace(0.0, 100.0, 200)
    c3d["data"]["points"] = points
    c3d.write(str(tmp_path / "plain.c3d"))
    with pytest.warns(UserWarning, match="no POINT:UNITS value; reading the points as mm"):
        recording = read_c3d(tmp_path / "plain.c3d", "RFIN")
    np.testing.assert_allclose(recording.positions_mm[-1], [100.0, 100.0, 100.0])


# ----------------------------------------------------------------------------- the demo's output folder
def test_the_demo_refuses_to_replace_an_earlier_run_without_force(tmp_path, capsys, monkeypatch):
    from npst3_gym.cli import main

    (tmp_path / "terms.csv").write_text("edited by hand\n")
    assert main(["demo", "--out", str(tmp_path), "--no-stylize"]) == 2
    assert "pass --force" in capsys.readouterr().err
    assert (tmp_path / "terms.csv").read_text() == "edited by hand\n"
    assert main(["demo", "--out", str(tmp_path), "--no-stylize", "--force"]) == 0
    assert (tmp_path / "terms.csv").read_text().startswith("style,motion")


# ----------------------------------------------------------------------------- pickles and costs
def test_loading_an_sb3_zip_says_once_that_it_runs_code(monkeypatch, capsys):
    from pathlib import Path

    from npst3_gym.core import files
    from npst3_gym.sb3.style_policy import load_policy

    monkeypatch.setattr(files, "_PICKLES_WARNED", set())
    zip_path = Path(__file__).parent / "fixtures" / "td3_point_flat_layout.zip"
    load_policy(zip_path)
    load_policy(zip_path)
    err = capsys.readouterr().err
    assert err.count("a pickle, whose loading runs any code it carries") == 1 and zip_path.name in err


def test_the_policy_help_says_a_zip_runs_code():
    from npst3_gym.cli.main import build_parser

    commands = build_parser()._subparsers._group_actions[0].choices  # type: ignore[union-attr]
    for command in ("stylize", "online"):
        assert "runs any code" in " ".join(commands[command].format_help().split())


def test_a_long_stylize_job_says_its_cost_first(tmp_path, monkeypatch, capsys):
    import npst3_gym.stylize
    from npst3_gym.cli.stylize_job import run_stylize
    from npst3_gym.stylize.offline import estimate_seconds

    t = np.arange(100_000) / 10.0
    content = np.stack([t, 50.0 * np.sin(t / 5.0), 0.0 * t, 0.0 * t], axis=1)
    np.savetxt(tmp_path / "long.csv", content, delimiter=",", header="t,x,y,z", comments="", fmt="%.3f")

    def stop(*args, **kwargs):
        raise KeyboardInterrupt  # stands for the work: the estimate must come before it

    monkeypatch.setattr(npst3_gym.stylize, "stylize", stop)
    with pytest.raises(KeyboardInterrupt):
        run_stylize(str(tmp_path / "long.csv"), ["happy"], out=tmp_path / "out")
    err = capsys.readouterr().err
    minutes = estimate_seconds(100_000) / 60
    assert "npst3-gym stylize: 100000 samples" in err and f"expect about {minutes:.0f} min" in err
    assert 5 < minutes < 60  # 2041 windows of 60 iterations


def test_a_short_stylize_job_says_nothing_of_its_cost():
    from npst3_gym.cli.stylize_job import LONG_JOB_S
    from npst3_gym.stylize.offline import estimate_seconds

    assert estimate_seconds(50) < LONG_JOB_S and estimate_seconds(2000, method="policy") < LONG_JOB_S


# ----------------------------------------------------------------------------- argument errors cost no torch import
ARGUMENT_ERRORS = [
    ["stylize", "--style", "nope"],
    ["stylize", "--content", "missing.csv"],
    ["stylize", "--method", "policy", "--policy", "missing.pt"],
    ["stylize", "--policy", "x.pt"],
    ["stylize", "--iterations", "1.5"],
    ["demo", "--encoder", "missing.pt", "--out", "fresh"],
    ["online", "--style", "nope"],
    ["evaluate", "--style", "nope"],
    ["train-style", "--demo", "nope", "--name", "x", "--out", "run"],
    ["train-style", "--demo", "happy", "--name", "x", "--out", "run", "--max-shrink", "-3"],
]


@pytest.mark.slow
def test_an_argument_error_does_not_import_torch(tmp_path):
    from processes import run

    script = (
        "import json, sys\n"
        "from npst3_gym.cli import main\n"
        "for argv in json.loads(sys.argv[1]):\n"
        "    try:\n"
        "        code = main(argv)\n"
        "    except SystemExit as stop:\n"
        "        code = stop.code\n"
        "    assert code == 2, (argv, code)\n"
        "    assert 'torch' not in sys.modules, argv\n"
        "print('ok')\n"
    )
    done = run([sys.executable, "-c", script, json.dumps(ARGUMENT_ERRORS)], cwd=tmp_path, timeout=300)
    assert done.returncode == 0 and done.stdout.strip() == "ok", done.stderr[-2000:]
