"""train-style: any demo in, a policy out that beats following the content, resumable; and policies that
make their own env."""

import json
import signal
import subprocess
import sys

import numpy as np
import pytest
from processes import run, started, wait_for_file
from stable_baselines3 import TD3
from stable_baselines3.common.noise import OrnsteinUhlenbeckActionNoise

import npst3_gym
from npst3_gym.cli import main
from npst3_gym.core.losses import STYLIZE_PROFILE
from npst3_gym.envs.episode import follow_act, policy_act, run_episode
from npst3_gym.evaluation import held_out_contents
from npst3_gym.evaluation.train_style import train_style
from npst3_gym.motions.style_generator import generate_style
from npst3_gym.motions.style_window import style_window
from npst3_gym.motions.styles import load_style

pytestmark = pytest.mark.usefixtures("one_torch_thread")

#: A step budget (no wall-clock: the same run on a fast and a slow machine): one cloning round of 32 episodes,
#: then 10 refinement steps (about 20 s of CPU in all); cloning alone already beats following.
SMALL = {"steps": 10, "clone_episodes": 32, "dagger_rounds": 0}
SMALL_FLAGS = ["--steps", "10", "--clone-episodes", "32", "--dagger-rounds", "0"]


def _write_csv(path, motion_mm, rate_hz=10.0):
    times = np.arange(len(motion_mm)) / rate_hz
    rows = ["t,x,y,z"] + [f"{t:.3f},{x:.3f},{y:.3f},{z:.3f}" for t, (x, y, z) in zip(times, motion_mm, strict=True)]
    path.write_text("\n".join(rows) + "\n")
    return path


@pytest.fixture(scope="module")
def demo_csv(tmp_path_factory):
    """A 20-s demonstration that is none of the bundled ones (another seed of the generator's sad style)."""
    return _write_csv(tmp_path_factory.mktemp("demo") / "my_demo.csv", generate_style("sad", seconds=20, seed=7))


@pytest.fixture(scope="module")
def trained(demo_csv, tmp_path_factory):
    out = tmp_path_factory.mktemp("trained") / "mine"
    train_style(demo_csv, "mine", out=out, **SMALL, progress=False)
    return out


def test_the_auto_window_is_the_bundled_default_and_a_files_most_typical(demo_csv):
    np.testing.assert_allclose(style_window("calm").window_mm, load_style("calm"))
    chosen = style_window(demo_csv)
    assert chosen.windows == 4 and 0 <= chosen.index < 4 and chosen.shrink == 1.0
    np.testing.assert_allclose(style_window(demo_csv, 2).window_mm, load_style(str(demo_csv), window=2))


@pytest.mark.parametrize(
    ("motion", "window", "message"),
    [
        (np.vstack([np.zeros((50, 3)), np.linspace(0, 200, 50)[:, None] * np.ones(3)]), 0, "barely moves"),
        (np.cumsum(np.full((80, 3), 1.0), axis=0) * 0.001, "auto", "looks like metres"),
        (np.cumsum(np.full((80, 3), 60.0), axis=0), "auto", "motion frame"),
        (np.cumsum(np.full((120, 3), 1.0), axis=0), 5, "window 5 does not exist"),
    ],
)
def test_bad_demos_are_refused_with_what_to_change(tmp_path, motion, window, message):
    with pytest.raises(ValueError, match=message):
        style_window(_write_csv(tmp_path / "demo.csv", motion), window)


def test_a_short_demo_is_one_window_held_at_its_last_sample(tmp_path):
    gesture = np.linspace(0, 80, 33)[:, None] * np.array([1.0, 0.5, 0.2])  # a 3.3-s gesture
    with pytest.warns(UserWarning, match="lasts 3.3 s"):
        chosen = style_window(_write_csv(tmp_path / "bow.csv", gesture))
    assert chosen.windows == 1 and chosen.window_mm.shape == (50, 3)
    np.testing.assert_allclose(chosen.window_mm[33:], np.repeat(chosen.window_mm[32:33], 17, axis=0))
    assert chosen.classifier_windows().shape == (1, 50, 3)


def test_a_file_that_is_not_motion_is_refused_by_the_cli(tmp_path, capsys):
    bad = tmp_path / "noise.csv"
    bad.write_bytes(b"\x00\xff not a motion\n")
    assert main(["train-style", "--demo", str(bad), "--name", "x", *SMALL_FLAGS, "--out", str(tmp_path)]) == 2
    assert "npst3-gym train-style: error:" in capsys.readouterr().err


@pytest.mark.slow
def test_a_short_budget_writes_a_card_curve_and_log_and_beats_following(trained, demo_csv):
    card = json.loads((trained / "actor.json").read_text())
    assert card["demo"]["source"] == "my_demo.csv" and len(card["demo"]["sha256"]) == 64
    assert card["method"] == "refine" and card["budget_steps"] == 10 and card["budget_minutes"] is None
    assert card["profile"] == STYLIZE_PROFILE  # the card records the loss the policy was trained for
    assert card["validation"]["gain"] > 0.0 and 0.0 <= card["validation"]["recognised"] <= 1.0
    assert (trained / "curve.png").stat().st_size > 0 and any((trained / "tb").iterdir())
    policy = npst3_gym.load_policy(trained)
    np.testing.assert_allclose(policy.style_mm, style_window(demo_csv).window_mm, atol=1e-6)
    env = policy.make_env()
    contents = list(held_out_contents(random=3).values())
    mine = np.mean([run_episode(env, policy_act(policy), content=c).episode_return for c in contents])
    follow = np.mean([run_episode(env, follow_act(env), content=c).episode_return for c in contents])
    assert mine > follow, card["validation"]


@pytest.mark.slow
def test_resuming_with_a_longer_budget_goes_on_from_the_checkpoint(trained, demo_csv, tmp_path):
    import shutil

    copy = tmp_path / "again"
    shutil.copytree(trained, copy)
    before = json.loads((copy / "progress.json").read_text())
    train_style(demo_csv, "mine", out=copy, **(SMALL | {"steps": 20}), resume=True, progress=False)  # one more check
    after = json.loads((copy / "progress.json").read_text())
    assert after["wall_clock_s"] > before["wall_clock_s"] and len(after["curve"]) > len(before["curve"])
    assert after["curve"][: len(before["curve"])] == before["curve"]
    assert after["best"]["gain"] >= before["best"]["gain"] and after["refine_step"] == 20


@pytest.mark.slow
def test_resuming_another_style_into_the_same_folder_is_refused(trained, tmp_path):
    import shutil

    copy = tmp_path / "other"
    shutil.copytree(trained, copy)
    with pytest.raises(ValueError, match="another style window"):
        train_style("calm", "mine", out=copy, **SMALL, resume=True, progress=False)


@pytest.mark.slow
def test_stylize_and_online_take_the_trained_folder(trained, tmp_path, capsys):
    out = tmp_path / "stylized"
    command = ["stylize", "--content", "line", "--method", "policy", "--policy", str(trained), "--out", str(out)]
    assert main([*command, "--no-video"]) == 0
    assert (out / "stylized.csv").is_file() and "mine" in (out / "summary.csv").read_text()
    from npst3_gym.stylize.online import OnlineStylizer

    stylizer = OnlineStylizer(str(trained))
    points = [stylizer.step(np.array([k * 3.0, 0.0, 0.0])) for k in range(60)]
    assert np.all(np.isfinite(points))


def test_a_bundled_policy_runs_in_the_env_it_makes():
    """The README's five lines."""
    policy = npst3_gym.load_policy("happy")
    env = policy.make_env(robot="point")
    obs, _ = env.reset(seed=0)
    for _ in range(49):
        obs, reward, terminated, _, _ = env.step(policy.predict(obs)[0])
    assert terminated and np.isfinite(reward)
    env.close()


@pytest.mark.slow
def test_train_style_cli_resumes_after_a_kill(demo_csv, tmp_path):
    out = tmp_path / "killed"
    command = [sys.executable, "-m", "npst3_gym", "train-style", "--demo", str(demo_csv), "--name", "mine"]
    command += [*SMALL_FLAGS, "--out", str(out), "--no-held-out"]
    with started(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL) as process:
        # progress.json is written last in every checkpoint: once it is there, the first checkpoint is complete
        wait_for_file(out / "progress.json", process=process)
        process.send_signal(signal.SIGKILL)
        process.wait()
    killed = json.loads((out / "progress.json").read_text())
    assert killed["phase"] != "done"
    result = run([*command, "--resume"])
    assert result.returncode == 0, result.stderr
    done = json.loads((out / "progress.json").read_text())
    assert done["phase"] == "done" and done["curve"][: len(killed["curve"])] == killed["curve"]
    assert "validation gain" in result.stdout


@pytest.mark.parametrize(
    ("method", "config", "message"),
    [
        ("td3", {"batch_sise": 64}, "unknown key"),
        ("td3", {"policy": "MultiInputPolicy"}, "NPST3 policy"),
        ("td3", {"noise_type": "pink"}, "noise_type must be one of"),
        ("refine", {"batch_size": 64}, "for method 'td3'"),
    ],
)
def test_a_bad_td3_config_is_refused_before_any_work(demo_csv, tmp_path, method, config, message):
    with pytest.raises(ValueError, match=message):
        train_style(demo_csv, "mine", out=tmp_path / "x", method=method, td3_config=config, progress=False)
    assert not (tmp_path / "x").exists()


def test_every_lever_of_the_td3_study_is_a_config_train_style_takes():
    from npst3_gym.learn.train_style import td3_config_entry
    from research.levers import LEVERS, lever_config

    for name in LEVERS:
        config = td3_config_entry(lever_config(name, "calm"))
        assert config.get("init_policy") in (None, "calm"), name  # "{style}" filled in


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("NPST3-Point-v0:\n  batch_sise: 64\n", "unknown key"),
        ("- just a list\n", "expected a mapping"),
        ("key: [unclosed\n", "not a YAML file"),
    ],
)
def test_the_cli_refuses_a_bad_td3_config_in_one_line(demo_csv, tmp_path, capsys, text, message):
    config = tmp_path / "td3.yml"
    config.write_text(text)
    args = ["train-style", "--demo", str(demo_csv), "--name", "x", "--method", "td3", "--out", str(tmp_path / "o")]
    assert main([*args, "--td3-config", str(config)]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1


@pytest.mark.slow
def test_the_td3_method_takes_a_zoo_config_with_n_step_returns_and_the_relative_reward(demo_csv, tmp_path):
    from research.levers import lever_config

    # 2000 env steps (one check), learning from step 1900: 100 gradient steps show the rate as 1500 would
    config = {**lever_config("relative-n10"), "n_timesteps": 2000, "learning_starts": 1900, "batch_size": 64}
    config["noise_type"] = "ornstein-uhlenbeck"  # rl_zoo3's name: exploration that drifts, as the zoo builds it
    actor = train_style(demo_csv, "mine", out=tmp_path / "td3", method="td3", td3_config=config, progress=False)
    progress = json.loads((tmp_path / "td3" / "progress.json").read_text())
    assert progress["settings"]["n_steps"] == 10 and progress["td3_steps"] == 2000
    assert progress["settings"]["noise_type"] == "ornstein-uhlenbeck"
    noise = TD3.load(tmp_path / "td3" / "model.zip", device="cpu").action_noise
    assert isinstance(noise, OrnsteinUhlenbeckActionNoise) and np.allclose(noise._sigma, 0.1)
    assert progress["settings"]["env_wrapper"][-1] == "npst3_gym.envs.wrappers.FlatObservation"
    assert 90 <= progress["td3_updates"] <= 101  # one gradient step per env step after learning_starts
    policy = npst3_gym.load_policy(actor)  # the flat-layout actor runs in the Dict env it makes
    obs, _ = policy.make_env().reset(seed=0)
    assert policy.predict(obs)[0].shape == (3,)


@pytest.mark.slow
def test_several_envs_run_in_the_batched_vector_env_and_feed_a_reward_critic(demo_csv, tmp_path):
    from research.levers import lever_config

    config = {**lever_config("reward-critic"), "n_envs": 4, "n_timesteps": 2000, "learning_starts": 1800}
    config["batch_size"] = 64
    actor = train_style(demo_csv, "mine", out=tmp_path / "td3", method="td3", td3_config=config, progress=False)
    progress = json.loads((tmp_path / "td3" / "progress.json").read_text())
    assert progress["settings"]["vector_env"] == "batched" and progress["td3_steps"] == 2000
    assert 40 <= progress["td3_updates"] <= 51  # one update per vector step of 4 transitions after learning_starts
    model = TD3.load(tmp_path / "td3" / "model.zip", device="cpu")
    assert model.policy.critic.known_reward.configured  # the style reached the critic through the vector env
    policy = npst3_gym.load_policy(actor)
    assert policy.predict(policy.make_env().reset(seed=0)[0])[0].shape == (3,)
    # the run's last model loads with the run's env options (residual actions), read from its progress.json
    last = npst3_gym.load_policy(tmp_path / "td3" / "model.zip")
    assert (last.action_mode, last.time_feature, last.profile) == ("residual", True, "faithful")
    relative = {**lever_config("relative-envs4"), "n_timesteps": 2000, "learning_starts": 1900, "batch_size": 64}
    train_style(demo_csv, "mine", out=tmp_path / "relative", method="td3", td3_config=relative, progress=False)
    assert json.loads((tmp_path / "relative" / "progress.json").read_text())["settings"]["vector_env"] == "dummy"


@pytest.mark.slow
def test_the_td3_method_trains_stock_td3_and_never_keeps_worse_than_following(demo_csv, tmp_path):
    actor = train_style(demo_csv, "mine", out=tmp_path / "td3", method="td3", steps=500, progress=False)
    card = json.loads(actor.with_suffix(".json").read_text())
    assert card["method"] == "td3" and card["settings"]["batch_size"] == 256
    assert card["validation"]["gain"] >= 0.0  # it starts as follow and keeps the best
    stages = [row["stage"] for row in json.loads((tmp_path / "td3" / "progress.json").read_text())["curve"]]
    assert stages == ["td3 step 0", "td3 step 500"]
    # it ended between two checks (every 2,000 steps) and still kept its last model: a longer run goes on from it
    assert TD3.load(tmp_path / "td3" / "model.zip", device="cpu").num_timesteps == 500
    train_style(demo_csv, "mine", out=tmp_path / "td3", method="td3", steps=600, resume=True, progress=False)
    progress = json.loads((tmp_path / "td3" / "progress.json").read_text())
    assert [row["stage"] for row in progress["curve"]] == [*stages, "td3 step 600"] and progress["td3_steps"] == 600


def _train_style_cli(demo, out, *extra):
    return main(["train-style", "--demo", str(demo), "--name", "mine", *SMALL_FLAGS, "--out", str(out), *extra])


def _one_line_error(capsys):
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err and "weights_only" not in err, err
    return err


def test_an_out_folder_that_holds_another_run_is_refused_unless_resume_or_force(demo_csv, tmp_path, capsys):
    from npst3_gym.learn.train_style import claim_out_folder

    out = tmp_path / "run"
    (out / "tb").mkdir(parents=True)
    (out / "progress.json").write_text(json.dumps({"demo": {"source": "calm"}, "method": "refine", "phase": "done"}))
    (out / "actor.pt").write_bytes(b"another run's actor")
    (out / "notes.txt").write_text("the user's own")
    assert _train_style_cli(demo_csv, out) == 2
    err = _one_line_error(capsys)
    assert "holds a train-style run of demo 'calm'" in err and "--resume" in err and "--force" in err
    assert (out / "actor.pt").read_bytes() == b"another run's actor"
    assert _train_style_cli(demo_csv, out, "--resume", "--force") == 2
    assert "not both" in _one_line_error(capsys)
    claim_out_folder(out, resume=False, force=True)  # what --force does before the new run
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def _resumable_folder(out, demo, **files):
    """A folder that a resume of ``demo`` goes on from (in refinement: progress.json and checkpoint.pt written by a
    run), then ``files`` put in by hand."""
    from npst3_gym.learn.runs import RunFolder
    from npst3_gym.learn.train_style import window_digest

    run = RunFolder(out, resume=False)
    run.save_torch("checkpoint.pt", {"actor": {}, "optimizer": {}, "step": 10})
    run.progress.update(
        name="mine",
        method="refine",
        seed=0,
        minutes=None,
        steps=10,
        demo={"source": "my_demo.csv"},
        style_sha256=window_digest(style_window(demo).window_mm),
        phase="refine",
        plan={"episodes": 32, "rounds": 0, "dagger_episodes": 12, "epochs": [20]},
        refine_step=10,
        curve=[],
        best={"gain": 0.0},
    )
    run.save_progress()
    for name, payload in files.items():
        (out / name.replace("_", ".")).write_bytes(payload)
    return out


def test_resume_refuses_a_model_zip_the_run_did_not_write(demo_csv, tmp_path, capsys):
    out = _resumable_folder(
        tmp_path / "run", demo_csv, model_zip=b"PK a zip from elsewhere (a pickle: it could run code)"
    )
    assert _train_style_cli(demo_csv, out, "--resume") == 2
    assert "model.zip is not a file this run wrote" in _one_line_error(capsys)


def test_resume_on_a_damaged_checkpoint_is_a_one_line_error(demo_csv, tmp_path, capsys):
    out = _resumable_folder(tmp_path / "run", demo_csv)
    (out / "checkpoint.pt").write_bytes((out / "checkpoint.pt").read_bytes()[:50])
    assert _train_style_cli(demo_csv, out, "--resume") == 2
    assert "checkpoint.pt" in _one_line_error(capsys)


def test_the_cost_is_said_before_the_run_starts():
    from npst3_gym.learn.train_style import describe_budget

    huge = describe_budget("refine", 1e9, None)
    assert "1.9e+03 years" in huge and "until killed" in huge and "--steps" in huge
    short = describe_budget("refine", 0.3, None)
    assert "at most 18 s of wall-clock, set-up included" in short and "outside the budget" in short
    assert "full recipe (about 40 min" in describe_budget("refine", None, None)
    assert "at most 500 env steps" in describe_budget("td3", None, 500)


def test_a_csv_demo_without_a_time_column_takes_its_rate(tmp_path):
    from npst3_gym.cli.main import build_parser

    motion = generate_style("sad", seconds=12, seed=7)
    path = tmp_path / "no_time.csv"
    path.write_text("x,y,z\n" + "".join(f"{x:.3f},{y:.3f},{z:.3f}\n" for x, y, z in motion))
    with pytest.raises(ValueError, match="give rate_hz"):
        style_window(path)
    assert style_window(path, rate_hz=10.0).windows == 2
    args = build_parser().parse_args(
        ["train-style", "--demo", str(path), "--name", "x", "--out", "o", "--rate-hz", "10"]
    )
    assert args.rate_hz == 10.0


def test_an_old_dotted_path_of_env_options_keeps_the_batched_vector_env():
    from npst3_gym.learn.train_style import _batched_env_options

    old = [{"npst3_gym.wrappers.EnvOptions": {"action_mode": "residual", "time_feature": True}}]
    with pytest.warns(DeprecationWarning, match="npst3_gym.envs.wrappers.EnvOptions"):
        assert _batched_env_options(old) == {"action_mode": "residual", "time_feature": True}
    assert _batched_env_options([*old[:0], "npst3_gym.envs.wrappers.FlatObservation"]) is None
