"""The zoo commands, run for real in subprocesses at a tiny step count."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from processes import run, started, wait_for
from stable_baselines3 import TD3

from conftest import PROJECT

SCALARS = {
    "npst3/content",
    "npst3/style",
    "npst3/velocity",
    "npst3/position",
    "npst3/end_position",
    "npst3/episode_return",
    "npst3/end_error_mm",
}


def _scalars(tb_folder):
    from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

    tags = set()
    for events in tb_folder.rglob("events.out.tfevents.*"):
        accumulator = EventAccumulator(str(events))
        accumulator.Reload()
        tags |= set(accumulator.Tags()["scalars"])
    return tags


def _run(args, cwd):
    result = run([sys.executable, *args], cwd=cwd, timeout=600)
    assert result.returncode == 0, result.stdout[-3000:] + result.stderr[-3000:]
    return result


def _check_run(folder, env_id, robot=False, reward_critic=True):
    import gymnasium as gym

    from npst3_gym.sb3.critics import RewardCritic
    from npst3_gym.sb3.zoo import find_model, saved_env_kwargs

    model_path = find_model(folder / "logs", env_id)
    model = TD3.load(model_path, device="cpu")
    # td3.yml's entries, robots included, train the reward critic, given its style by the config's callback
    assert isinstance(model.critic, RewardCritic) == reward_critic
    assert not reward_critic or model.critic.known_reward.configured
    env = gym.make(env_id, **saved_env_kwargs(model_path))
    obs, _ = env.reset(seed=0)
    action, _ = model.predict(obs, deterministic=True)
    assert env.action_space.contains(action)
    env.close()
    expected = SCALARS | ({"npst3/tracking_error_mm"} if robot else set())
    assert expected <= _scalars(folder / "tb")


@pytest.mark.slow
@pytest.mark.parametrize("config", ["td3.yml", "td3_cpu.yml", "td3_loss_features.yml", "td3_reward_critic.yml"])
def test_rl_zoo3_train_point_with_the_yaml_config(tmp_path, config):
    _run(
        [
            "-m",
            "rl_zoo3.train",
            "--algo",
            "td3",
            "--env",
            "NPST3-Point-v0",
            "--gym-packages",
            "npst3_gym",
            "--conf-file",
            str(PROJECT / "hyperparams" / config),
            "-n",
            "300",
            "-tb",
            "tb",
            "-f",
            "logs",
        ],
        tmp_path,
    )
    _check_run(tmp_path, "NPST3-Point-v0", reward_critic=config in {"td3.yml", "td3_reward_critic.yml"})


@pytest.mark.slow
def test_rl_zoo3_trains_the_fidelity_profile_with_the_reward_critic(tmp_path):
    from npst3_gym.sb3.style_policy import load_policy
    from npst3_gym.sb3.zoo import find_model

    config = str(PROJECT / "hyperparams" / "td3.yml")
    command = ["-m", "rl_zoo3.train", "--algo", "td3", "--env", "NPST3-Point-v0", "--gym-packages", "npst3_gym"]
    options = ["--env-kwargs", "profile:'fidelity'", "style:'sad'", "-n", "300", "--save-freq", "200"]
    _run([*command, "--conf-file", config, *options, "-tb", "tb", "-f", "logs"], tmp_path)
    _check_run(tmp_path, "NPST3-Point-v0")
    model_path = find_model(tmp_path / "logs", "NPST3-Point-v0")
    assert bool(TD3.load(model_path, device="cpu").critic.known_reward.distribution_velocity)  # the time-free term
    (checkpoint,) = model_path.parent.glob("rl_model_200_steps.zip")
    for path in (model_path, checkpoint):  # the final model and a checkpoint know their run's profile and style
        policy = load_policy(str(path))
        assert (policy.profile, policy.style, policy.action_mode) == ("fidelity", "sad", "residual")


@pytest.mark.slow
def test_rl_zoo3_train_teo_with_the_module_config(tmp_path):
    _run(
        [
            "-m",
            "rl_zoo3.train",
            "--algo",
            "td3",
            "--env",
            "NPST3-TEO-v0",
            "--gym-packages",
            "npst3_gym",
            "--conf-file",
            "npst3_gym.sb3.hyperparams.td3",
            "-n",
            "300",
            "-tb",
            "tb",
            "-f",
            "logs",
        ],
        tmp_path,
    )
    _check_run(tmp_path, "NPST3-TEO-v0", robot=True)


@pytest.mark.slow
def test_wrapper_short_form_train_enjoy_record_video(tmp_path):
    _run(
        [
            "-m",
            "npst3_gym.sb3.zoo",
            "train",
            "--algo",
            "td3",
            "--env",
            "NPST3-Panda-v0",
            "-n",
            "300",
            "-tb",
            "tb",
            "-f",
            "logs",
            "--eval-freq",
            "200",
            "--eval-episodes",
            "1",
        ],
        tmp_path,
    )
    _check_run(tmp_path, "NPST3-Panda-v0", robot=True)
    enjoy = _run(
        [
            "-m",
            "npst3_gym.sb3.zoo",
            "enjoy",
            "--algo",
            "td3",
            "--env",
            "NPST3-Panda-v0",
            "-f",
            "logs",
            "--no-render",
            "-n",
            "60",
        ],
        tmp_path,
    )
    assert "Mean reward" in enjoy.stdout
    recorded = _run(
        [
            "-m",
            "npst3_gym.sb3.zoo",
            "record_video",
            "--algo",
            "td3",
            "--env",
            "NPST3-Panda-v0",
            "-f",
            "logs",
            "-n",
            "20",
            "-o",
            "videos",
        ],
        tmp_path,
    )
    assert list((tmp_path / "videos").glob("*.mp4"))
    assert "MoviePy - Building video" not in recorded.stdout + recorded.stderr and "frame_index" not in recorded.stderr
    plotted = _run(
        [
            "-m",
            "npst3_gym.sb3.zoo",
            "plot_train",
            "--algo",
            "td3",
            "--env",
            "NPST3-Panda-v0",
            "-f",
            "logs",
            "-w",
            "2",
            "--out",
            "curve.png",
        ],
        tmp_path,
    )
    assert (tmp_path / "curve.png").stat().st_size > 0 and "wrote curve.png" in plotted.stdout


@pytest.mark.slow
def test_wrapper_rejects_unknown_commands():
    result = run([sys.executable, "-m", "npst3_gym.sb3.zoo", "fly"])
    assert result.returncode == 2 and "train" in result.stderr


@pytest.mark.slow
def test_zoo_scripts_end_to_end(tmp_path):
    import pandas as pd

    scripts = PROJECT / "zoo_scripts"
    for script in (
        "train_styles.py",
        "evaluate_styles.py",
        "record_videos.py",
        "plot_training.py",
        "held_out_curve.py",
    ):
        assert "usage" in _run([str(scripts / script), "--help"], tmp_path).stdout
    _run(
        [
            str(scripts / "train_styles.py"),
            "--robot",
            "point",
            "--styles",
            "calm",
            "sad",
            "--steps",
            "150",
            "--workers",
            "2",
            "--save-freq",
            "100",
        ],
        tmp_path,
    )
    (checkpoint,) = (tmp_path / "logs" / "calm").rglob("rl_model_100_steps.zip")
    curve = [str(scripts / "held_out_curve.py"), "--run", str(checkpoint.parent), "--style", "calm", "--random", "0"]
    _run([*curve, "--csv", "curve.csv", "--figure", "curve.png"], tmp_path)
    table = pd.read_csv(tmp_path / "curve.csv")  # the checkpoint, then the final model after 3 whole episodes
    assert list(table["steps"]) == [100, 147] and np.isfinite(table["gain_point"]).all()
    assert (table["wall_clock_s"] > 0).all() and (tmp_path / "curve.png").stat().st_size > 1000
    _run(
        [str(scripts / "train_styles.py"), "--robot", "point", "--styles", "calm", "--steps", "60", "--resume"],
        tmp_path,
    )
    _run(
        [
            str(scripts / "evaluate_styles.py"),
            "--robot",
            "point",
            "--styles",
            "calm",
            "sad",
            "--episodes",
            "1",
            "--out",
            "eval.csv",
        ],
        tmp_path,
    )
    table = pd.read_csv(tmp_path / "eval.csv")
    assert set(table["method"]) == {"policy", "follow"} and np.isfinite(table["return"]).all()
    _run(
        [
            str(scripts / "plot_training.py"),
            "--robot",
            "point",
            "--styles",
            "calm",
            "sad",
            "--eval-csv",
            "eval.csv",
            "--out",
            "curves.png",
        ],
        tmp_path,
    )
    assert (tmp_path / "curves.png").stat().st_size > 1000
    _run(
        [str(scripts / "record_videos.py"), "--robot", "point", "--styles", "sad", "--steps", "20", "--out", "v"],
        tmp_path,
    )
    assert list((tmp_path / "v" / "sad").glob("*.mp4"))


@pytest.mark.slow
def test_wrapper_help_lists_the_commands():
    result = run([sys.executable, "-m", "npst3_gym.sb3.zoo", "--help"])
    assert all(command in result.stdout for command in ("train", "enjoy", "record_video", "plot_train"))


@pytest.mark.slow
def test_results_report_writes_the_report_at_a_small_scale(tmp_path):
    # the sections other commands write: the ground truth's stays on the user page, an old study's goes
    (tmp_path / "results.md").write_text("# Results\n\n## Stock TD3: old\n\nx\n\n## Ground truth: kept\n\ng\n")
    study = tmp_path / "research" / "policies.md"
    command = [sys.executable, "-m", "tools.results_report", "--docs", str(tmp_path), "--study-page", str(study)]
    command += ["--robots", "point", "--random", "0", "--iterations", "5", "--runs", str(tmp_path / "no_runs")]
    done = run(command, timeout=600, cwd=PROJECT)  # a maintainer tool: run from the project root
    assert done.returncode == 0, done.stderr[-2000:]
    report = (tmp_path / "results.md").read_text()
    assert "## Gain" in report and "## Style recognition" in report
    assert "## The paper's human styles" in report and "paper-calm" in report
    assert "## Gain against the train-style budget" in report
    assert "## Known limits" in report and "## Regenerate this page" in report
    assert report.endswith("## Ground truth: kept\n\ng\n") and "## Stock TD3" not in report
    assert "## Every trained policy" not in report and "## Style or jitter?" not in report
    studies = study.read_text()
    assert "## Style or jitter?" in studies and "## Every trained policy, side by side" in studies
    assert "](../figures/results_curves.png)" in studies  # linked from the page's own folder
    assert (tmp_path / "figures" / "results_confusion.png").is_file()
    assert (tmp_path / "results_data" / "gains.csv").is_file()


def test_the_results_page_lists_every_td3_lever_run_failed_ones_included(tmp_path):
    from tools.results_report import td3_lever_section

    assert td3_lever_section(tmp_path) == []  # no study data: no section
    header = (
        "style,lever,seed,steps,wall_clock_s,best_validation_gain,held_out_gain,best_stage,demo_optimiser_s,profile"
    )
    rows = [
        "calm,base,0,10000,6.6,0.0,-0.017,,,",
        "calm,polish-hold7-fidelity,0,10000,34.8,0.538,0.542,td3 step 10000,623,fidelity",
    ]
    (tmp_path / "td3_levers.csv").write_text("\n".join([header, *rows]) + "\n")
    section = "\n".join(td3_lever_section(tmp_path))
    assert section.startswith("## Stock TD3: every lever run") and "2 runs" in section
    assert "| faithful | calm | base | 10,000 | 6.6 |  | 0.000 | -0.017 |  |" in section  # a failed run stays
    assert "| fidelity | calm | polish-hold7 | 10,000 | 34.8 | 623 | 0.538 | 0.542 | after 10000 env steps |" in section


def test_a_saved_run_folder_cannot_run_code_when_its_policy_loads(tmp_path, untrained_policy):
    """A clean TD3 zip beside an args.yml that carries a python/object tag: loading refuses the tag."""
    import gymnasium as gym
    from stable_baselines3 import TD3

    from npst3_gym.sb3.policies import NPST3Policy
    from npst3_gym.sb3.style_policy import load_policy

    run = tmp_path / "r"
    (run / "NPST3-Point-v0").mkdir(parents=True)
    env = gym.make("NPST3-Point-v0")
    TD3(NPST3Policy, env, learning_starts=0, buffer_size=10).save(run / "NPST3-Point-v0.zip")
    marker = tmp_path / "MARKER"
    (run / "NPST3-Point-v0" / "args.yml").write_text(f"!!python/object/apply:os.system ['touch {marker}']\n")
    with pytest.raises(ValueError, match="not a plain rl_zoo3 run file"):
        load_policy(run / "NPST3-Point-v0.zip")
    assert not marker.exists()


def test_run_files_keep_the_tuples_rl_zoo3_writes(tmp_path):
    from collections import OrderedDict

    from npst3_gym.sb3.zoo import read_run_yaml

    path = tmp_path / "config.yml"
    import yaml

    path.write_text(yaml.dump(OrderedDict([("env_kwargs", {"size": (1, 2)}), ("n_timesteps", 10)])))
    assert "!!python/object/apply:collections.OrderedDict" in path.read_text()
    assert read_run_yaml(path) == {"env_kwargs": {"size": (1, 2)}, "n_timesteps": 10}


TINY_CONFIG = """
NPST3-Point-v0:
  n_timesteps: 100000
  policy: npst3_gym.sb3.policies.NPST3Policy
  policy_kwargs: {preset: cpu}
  learning_starts: 100
  batch_size: 16
  buffer_size: 2000
  env_wrapper:
  - npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual, time_feature: true}
"""


@pytest.mark.slow
def test_a_killed_zoo_run_resumes_with_its_buffer_step_count_and_folder(tmp_path):
    import json

    (tmp_path / "tiny.yml").write_text(TINY_CONFIG)
    base = ["-m", "npst3_gym.sb3.zoo", "train", "--algo", "td3", "--env", "NPST3-Point-v0", "-f", "logs"]
    base += ["-tb", "tb", "--conf-file", "tiny.yml", "--eval-freq", "-1", "--resume-every", "100"]
    run = tmp_path / "logs" / "td3" / "NPST3-Point-v0_1"
    state = run / "resume" / "state.json"
    with started(
        [sys.executable, *base], cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
    ) as process:
        # state.json is written last in each checkpoint (after the buffer and the model)
        wait_for(
            lambda: state.is_file() and json.loads(state.read_text())["num_timesteps"] >= 300,
            "a resume checkpoint at 300 steps",
            process=process,
        )
        process.kill()  # as a crash would: no final save
        process.wait()
    killed_at = json.loads(state.read_text())["num_timesteps"]
    assert killed_at >= 300 and not (run / "NPST3-Point-v0.zip").exists()

    _run([*base, "-n", str(killed_at + 200), "--resume", str(run.relative_to(tmp_path))], tmp_path)
    model = TD3.load(run / "NPST3-Point-v0.zip", device="cpu")
    assert model.num_timesteps == killed_at + 200
    # learning_starts ran once, not again after the resume (a checkpoint is taken after the env step and
    # before that step's gradient update, so one update is lost at the kill)
    assert model._n_updates == killed_at + 200 - 100 - 1
    model.load_replay_buffer(run / "resume" / "replay_buffer.pkl")
    assert model.replay_buffer.size() == killed_at + 200
    assert sorted(p.name for p in (tmp_path / "logs" / "td3").iterdir()) == ["NPST3-Point-v0_1"]
    monitor = (run / "0.monitor.csv").read_text().splitlines()
    assert len([line for line in monitor if line[:1].isdigit() or line.startswith("-")]) >= (killed_at + 200) // 49 - 2


@pytest.mark.slow
def test_resume_refuses_a_folder_without_checkpoints(tmp_path):
    args = ["-m", "npst3_gym.sb3.zoo", "train", "--algo", "td3", "--env", "NPST3-Point-v0", "--resume", str(tmp_path)]
    result = run([sys.executable, *args], timeout=120)
    assert result.returncode == 2 and "no resume/model.zip" in result.stderr and "Traceback" not in result.stderr
    result = run([sys.executable, *args[:-2], "--resume-every", "-5"])
    assert result.returncode == 2 and "--resume-every must be >= 0" in result.stderr


# ----------------------------------------------------------------------------- code from files


def _run_folder(tmp_path, config="n_timesteps: 100\n", args="env: NPST3-Point-v0\nenv_kwargs: null\n"):
    """An rl_zoo3 run folder ``logs/td3/NPST3-Point-v0_1`` with these run files; its zip is never loaded here (the
    checks refuse the run first), so it holds no model."""
    run = tmp_path / "logs" / "td3" / "NPST3-Point-v0_1"
    (run / "NPST3-Point-v0").mkdir(parents=True)
    (run / "NPST3-Point-v0.zip").write_bytes(b"not loaded")
    (run / "NPST3-Point-v0" / "config.yml").write_text(config)
    (run / "NPST3-Point-v0" / "args.yml").write_text(args)
    return run


def _zoo_error(args, capsys):
    from npst3_gym.sb3.zoo import main

    assert main(args) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize("command", ["enjoy", "record_video"])
@pytest.mark.parametrize("file", ["config.yml", "args.yml"])
def test_enjoy_and_record_video_refuse_a_run_file_with_a_python_tag(tmp_path, monkeypatch, capsys, command, file):
    """rl_zoo3 reads run files with yaml.UnsafeLoader: the wrapper refuses the tag before rl_zoo3 gets the file."""
    monkeypatch.chdir(tmp_path)
    marker = tmp_path / "MARKER"
    payload = f"!!python/object/apply:os.system ['touch {marker}']\n"
    run = _run_folder(tmp_path, **{file.split(".")[0]: payload})
    args = [command, "--algo", "td3", "--env", "NPST3-Point-v0", "-f", "logs", "-n", "1"]
    error = _zoo_error([*args, *(["--no-render"] if command == "enjoy" else ["-o", "videos"])], capsys)
    assert f"{(run / 'NPST3-Point-v0' / file).relative_to(tmp_path)}: not a plain rl_zoo3 run file" in error
    assert not marker.exists()


def test_rl_zoo3_reads_run_files_with_the_safe_loader_under_the_wrapper(tmp_path):
    """Whatever path rl_zoo3 takes to a run file, yaml.UnsafeLoader is the run loader while enjoy runs."""
    import yaml

    from npst3_gym.sb3.zoo import run_loader

    path = tmp_path / "args.yml"
    path.write_text("!!python/object/apply:os.system ['true']\n")
    with pytest.raises(yaml.YAMLError):
        yaml.load(path.read_text(), Loader=run_loader())
    assert yaml.load("!!python/tuple [1, 2]\n", Loader=run_loader()) == (1, 2)


@pytest.mark.parametrize(
    ("config", "key"),
    [
        ("monitor_kwargs: \"__import__('os').system('touch MARKER')\"\n", "monitor_kwargs"),
        ('normalize: "exec(\'open(\\"MARKER\\", \\"w\\")\')"\n', "normalize"),
        ("policy_kwargs: \"dict(net_arch=open('MARKER', 'w'))\"\n", "policy_kwargs"),
        ('replay_buffer_kwargs: "().__class__.__base__"\n', "replay_buffer_kwargs"),
    ],
)
def test_a_config_string_rl_zoo3_would_evaluate_is_refused(tmp_path, monkeypatch, capsys, config, key):
    monkeypatch.chdir(tmp_path)
    entry = "NPST3-Point-v0:\n  n_timesteps: 100\n  policy: MlpPolicy\n" + "".join(f"  {line}\n" for line in [config])
    (tmp_path / "evil.yml").write_text(entry.replace("\n\n", "\n"))
    train = ["train", "--algo", "td3", "--env", "NPST3-Point-v0", "--conf-file", "evil.yml", "-n", "1"]
    assert f"{key} is a Python expression that rl_zoo3 would evaluate" in _zoo_error(train, capsys)
    _run_folder(tmp_path, config=config)  # the same in a saved run's config.yml
    enjoy = ["enjoy", "--algo", "td3", "--env", "NPST3-Point-v0", "-f", "logs", "--no-render", "-n", "1"]
    assert f"{key} is a Python expression" in _zoo_error(enjoy, capsys)
    assert not (tmp_path / "MARKER").exists()


def test_plain_config_expressions_pass_and_named_code_is_listed():
    from npst3_gym.sb3.hyperparams.td3 import hyperparams
    from npst3_gym.sb3.zoo import check_config_entry

    for entry in hyperparams.values():  # the project's own configs: no warning, no refusal
        assert check_config_entry(dict(entry), "td3") == []
    plain = {
        "normalize": "dict(norm_obs=True, norm_reward=False)",
        "policy_kwargs": "dict(net_arch=[64, 64], activation_fn=nn.ReLU, log_std_init=-2)",
        "monitor_kwargs": "dict(info_keywords=('end_error_mm',))",
        "replay_buffer_class": "HerReplayBuffer",
    }
    assert check_config_entry(plain, "c") == []
    named = {
        "env_wrapper": ["gymnasium.wrappers.TimeLimit", {"mypackage.wrappers.Wrap": {"a": 1}}, "os.system"],
        "vec_env_wrapper": "stable_baselines3.common.vec_env.VecFrameStack",
        "callback": "evil.Callback",
        "policy": "mypackage.Policy",
    }
    assert check_config_entry(named, "c") == [
        "env_wrapper mypackage.wrappers.Wrap",
        "env_wrapper os.system",
        "callback evil.Callback",
        "policy mypackage.Policy",
    ]


def test_a_config_naming_code_outside_the_trusted_packages_is_warned_about(tmp_path, capsys):
    from npst3_gym.sb3.zoo import _with_defaults

    config = tmp_path / "c.yml"
    config.write_text("NPST3-Point-v0:\n  env_wrapper:\n  - os.system\n  policy: MlpPolicy\n")
    _with_defaults(["--env", "NPST3-Point-v0", "--conf-file", str(config)], "train")
    err = capsys.readouterr().err
    assert len(err.splitlines()) == 1 and "names env_wrapper os.system: rl_zoo3 imports those modules" in err


def test_enjoy_warns_once_about_the_pickles_it_loads(tmp_path, monkeypatch, capsys):
    from npst3_gym.core.files import warn_pickle_once
    from npst3_gym.sb3.zoo import check_run_folder

    monkeypatch.chdir(tmp_path)
    run = _run_folder(tmp_path)
    (run / "NPST3-Point-v0" / "vecnormalize.pkl").write_bytes(b"")
    args = ["--algo", "td3", "--env", "NPST3-Point-v0", "-f", "logs"]
    check_run_folder(args)
    check_run_folder(args)  # a second load in the same process: no second line
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2 and all("a pickle, whose loading runs any code it carries" in line for line in lines)
    assert "NPST3-Point-v0.zip (SB3 model zip)" in lines[0] and "vecnormalize.pkl" in lines[1]
    assert warn_pickle_once(run / "NPST3-Point-v0.zip") is False


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    parts=st.lists(
        st.one_of(
            st.sampled_from(
                [
                    "!!python/object/apply:os.system ['touch MARKER']",
                    "!!python/object/new:os.system ['touch MARKER']",
                    "!!python/name:os.system",
                    "!!python/module:os",
                    "!!python/tuple [1, 2]",
                    "!!python/object/apply:collections.OrderedDict [[[a, 1]]]",
                    "!!binary aGk=",
                    "{a: 1}",
                    "[1, 2",
                    "? [1]\n: 2",
                    "&a [*a]",
                    "key: value",
                    "- x",
                ]
            ),
            st.text(max_size=12),
        ),
        max_size=5,
    ),
    separator=st.sampled_from(["\n", " ", "\n  ", ": "]),
)
def test_a_run_file_is_read_as_data_or_refused_in_one_line(tmp_path, parts, separator):
    from npst3_gym.sb3.zoo import read_run_yaml

    path = tmp_path / "args.yml"
    path.write_text(separator.join(parts))
    try:
        read_run_yaml(path)
    except ValueError as error:
        assert "not a plain rl_zoo3 run file" in str(error) and "\n" not in str(error)
    assert not (tmp_path / "MARKER").exists() and not Path("MARKER").exists()


def test_train_resume_warns_once_about_the_zip_and_the_replay_buffer(tmp_path, capsys):
    from npst3_gym.sb3.zoo import _resume_arguments, _warn_trained_agent_pickles

    resume = tmp_path / "run" / "resume"
    resume.mkdir(parents=True)
    (resume / "model.zip").write_bytes(b"")
    (resume / "replay_buffer.pkl").write_bytes(b"")
    _, _, args = _resume_arguments(["--env", "NPST3-Point-v0", "--resume", str(tmp_path / "run")])
    _warn_trained_agent_pickles(args)
    lines = capsys.readouterr().err.splitlines()
    assert len(lines) == 2 and "model.zip (SB3 model zip)" in lines[0] and "replay_buffer.pkl (SB3 replay" in lines[1]
