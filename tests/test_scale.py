"""The optimize command's search space and storages (docs/scale.md): the journal file of one machine, shared by two
worker processes and resumed, and a real PostgreSQL server shared by two workers, one of them killed mid-trial."""

from __future__ import annotations

import contextlib
import math
import os
import pwd
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest
import yaml
from hypothesis import example, given, settings
from hypothesis import strategies as st
from processes import run, started, wait_for

from conftest import PROJECT
from npst3_gym.sb3.hyperparams.td3 import CPU, DEFAULTS, FLAT_OBSERVATION, RELATIVE_TO_FOLLOW
from npst3_gym.sb3.search import (
    REWARD_CRITIC_SETUP,
    SPACE,
    TARGET_NOISE_CLIP,
    FloatRange,
    check_params,
    default_storage,
    default_study_name,
    lever_wrappers,
    trial_env_wrappers,
    trial_hyperparams,
    with_callback,
)

ENV_OPTIONS = CPU["env_wrapper"][0]
#: The CPU profile at a tiny scale: 100 random steps, then TD3 updates; a trial is ``-n`` steps.
TINY_CONFIG = """
NPST3-Point-v0:
  n_timesteps: 100000
  policy: npst3_gym.sb3.policies.NPST3Policy
  policy_kwargs: {preset: cpu}
  learning_starts: 100
  buffer_size: 2000
  env_wrapper:
  - npst3_gym.envs.wrappers.EnvOptions: {action_mode: residual, time_feature: true}
  callback: npst3_gym.sb3.callbacks.LossTermsCallback
"""
STUDY = "NPST3-Point-v0-calm"
#: One tiny trial: 150 env steps (50 updates x gradient_steps), one evaluation of one 49-step episode.
OPTIMIZE = ["-m", "npst3_gym.sb3.zoo", "optimize", "--algo", "td3", "--env", "NPST3-Point-v0"]
OPTIMIZE += ["--env-kwargs", "style:'calm'", "-n", "150", "--n-evaluations", "1", "--eval-episodes", "1"]
OPTIMIZE += ["--conf-file", "tiny.yml", "-f", "logs"]
#: Trial parameters pinned in every subprocess test (``--fix``), so that no draw of the sampler makes a trial slow
#: (a TPE trial with batch 1024, 4 gradient steps, the loss features and the reward critic once ran > 300 s).
CHEAP = {"batch_size": "64", "gradient_steps": "1", "loss_features": "false", "reward_critic": "false", "n_steps": "1"}


def _cheap(**changes: str) -> list[str]:
    """``--fix NAME=VALUE`` arguments of :data:`CHEAP`, with ``changes`` (a value of "" unpins that name)."""
    pinned = {**CHEAP, **changes}
    return [item for name, value in pinned.items() if value for item in ("--fix", f"{name}={value}")]


PARAMS = {
    "learning_rate": 3e-4,
    "actor_lr_scale": 0.1,
    "afterstate_critic": True,
    "loss_features": False,
    "batch_size": 512,
    "tau": 0.01,
    "noise_std": 0.2,
    "target_policy_noise": 0.1,
    "gradient_steps": 2,
    "gamma": 0.95,
    "n_steps": 5,
    "relative": True,
    "reward_critic": False,
}


def _env() -> dict[str, str]:
    """This checkout's npst3_gym first (not an installed one), one thread per BLAS/torch pool."""
    path = os.pathsep.join(filter(None, [str(PROJECT), os.environ.get("PYTHONPATH")]))
    return {**os.environ, "PYTHONPATH": path, "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def _run(args: list[str], cwd: Path, returncode: int = 0) -> subprocess.CompletedProcess[str]:
    """``python ARGS`` in ``cwd`` to its end (killed with its children past the deadline), exiting ``returncode``."""
    from processes import run

    result = run([sys.executable, *args], cwd=cwd, env=_env())
    assert result.returncode == returncode, result.stdout[-3000:] + result.stderr[-3000:]
    return result


def _workers(args: list[str], cwd: Path, count: int) -> None:
    """``count`` worker processes of the same command, started at once, each to its end; on a failure or a
    timeout every worker (and every process it started) is killed."""
    from processes import DEADLINE_S, started

    with contextlib.ExitStack() as stack:
        processes = [
            stack.enter_context(
                started(
                    [sys.executable, *args],
                    cwd=cwd,
                    env=_env(),
                    stdout=subprocess.PIPE,
                    stderr=subprocess.STDOUT,
                    text=True,
                )
            )
            for _ in range(count)
        ]
        for process in processes:
            try:
                output, _ = process.communicate(timeout=DEADLINE_S)
            except subprocess.TimeoutExpired:
                raise AssertionError(f"a worker ran past {DEADLINE_S:.0f} s (all are killed)") from None
            assert process.returncode == 0, output[-4000:]


def _finished(study):
    import optuna

    return study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))


def _distinct(trials) -> bool:
    return len({tuple(sorted(trial.params.items())) for trial in trials}) == len(trials)


# ----------------------------------------------------------------------------- the search space


def test_a_trial_sets_the_cpu_profile_keys_and_its_wrappers():
    changes = trial_hyperparams(PARAMS, CPU)
    assert changes["policy_kwargs"] == {
        "preset": "cpu",
        "actor_lr_scale": 0.1,
        "afterstate_critic": True,
        "reward_critic": False,
        "features_extractor_kwargs": {"loss_features": False},
    }
    assert "callback" not in changes  # the base's callbacks stay
    assert changes["target_noise_clip"] == pytest.approx(TARGET_NOISE_CLIP * 0.1)
    assert changes["noise_type"] == "normal" and changes["noise_std"] == 0.2 and changes["n_steps"] == 5
    assert changes["env_wrapper"] == [ENV_OPTIONS, RELATIVE_TO_FOLLOW, FLAT_OBSERVATION]
    assert trial_hyperparams({**PARAMS, "n_steps": 1, "relative": False}, CPU)["env_wrapper"] == [ENV_OPTIONS]
    # a config that already has the levers gets them replaced, not doubled; FlatObservation stays last
    assert lever_wrappers([ENV_OPTIONS, FLAT_OBSERVATION, RELATIVE_TO_FOLLOW], relative=True, flat=True) == [
        ENV_OPTIONS,
        RELATIVE_TO_FOLLOW,
        FLAT_OBSERVATION,
    ]
    # the evaluation env scores every trial on the env's own reward
    assert trial_env_wrappers(changes["env_wrapper"], eval_env=True) == [ENV_OPTIONS, FLAT_OBSERVATION]
    assert trial_env_wrappers(changes["env_wrapper"], eval_env=False) == changes["env_wrapper"]
    assert set(PARAMS) == set(SPACE)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"learning_rate": 0.5}, "outside"),
        ({"tau": math.nan}, "outside"),
        ({"n_steps": True}, "not one of"),  # True == 1, but not an int of the space
        ({"batch_size": 100}, "not one of"),
        ({"relative": "os.system"}, "not one of"),
        ({"gamma": None}, "not one of"),
    ],
)
def test_a_stored_trial_outside_the_space_is_refused(change, message):
    with pytest.raises(ValueError, match=message):
        check_params({**PARAMS, **change})
    with pytest.raises(ValueError, match="missing"):
        check_params({key: value for key, value in PARAMS.items() if key != "gamma"})


def test_a_reward_critic_trial_trains_on_the_env_reward_and_sets_up_its_critic():
    changes = trial_hyperparams({**PARAMS, "reward_critic": True}, CPU)
    assert changes["policy_kwargs"]["reward_critic"] is True
    # the critic computes the env's own reward: RelativeToFollow is dropped whatever `relative` says
    assert changes["env_wrapper"] == [ENV_OPTIONS, FLAT_OBSERVATION]
    assert changes["callback"] == [CPU["callback"], REWARD_CRITIC_SETUP]
    assert with_callback([CPU["callback"], REWARD_CRITIC_SETUP], REWARD_CRITIC_SETUP) == [
        CPU["callback"],
        REWARD_CRITIC_SETUP,
    ]
    assert with_callback(None, REWARD_CRITIC_SETUP) == [REWARD_CRITIC_SETUP]


def test_a_trial_of_a_study_from_before_the_reward_critic_reads_back_without_it():
    earlier = {key: value for key, value in PARAMS.items() if key != "reward_critic"}
    assert check_params(earlier)["reward_critic"] is False


def test_the_space_holds_the_cpu_profile():
    for name, domain in SPACE.items():
        if name in CPU:
            value = CPU[name]
            assert domain.low <= value <= domain.high if isinstance(domain, FloatRange) else value in domain, name


def test_optimize_defaults_a_study_per_env_and_style_in_a_journal_file():
    from npst3_gym.sb3.zoo import _optimize_arguments, _option

    heartbeat, fixed, args = _optimize_arguments(
        ["--algo", "td3", "--env", "NPST3-Point-v0", "--env-kwargs", "style:'calm'"]
    )
    assert heartbeat == 60 and fixed == {}
    assert "--optimize-hyperparameters" in args and "--no-optim-plots" in args and _option(args, "--seed") == "0"
    assert _option(args, "--study-name") == STUDY == default_study_name("NPST3-Point-v0", "calm")
    assert _option(args, "--storage") == default_storage("logs", STUDY) == f"logs/optuna/{STUDY}.log"
    assert _option(args, "--num-threads") == "1" and _option(args, "--gym-packages") == "npst3_gym"
    given = ["--env", "NPST3-TEO-v0", "-f", "f", "--seed", "3", "--heartbeat", "0", "--storage", "sqlite:///s.db"]
    heartbeat, _, args = _optimize_arguments(given)
    assert heartbeat == 0 and _option(args, "--seed") == "3" and _option(args, "--storage") == "sqlite:///s.db"
    assert _option(args, "--study-name") == "NPST3-TEO-v0-happy"  # the env's default style
    assert default_study_name("NPST3-Panda-v0", "/data/my demo.csv") == "NPST3-Panda-v0-my_demo"
    for bad in (["--heartbeat", "-1"], ["--heartbeat", "x"], ["--resume", "logs/td3/NPST3-Point-v0_1"]):
        with pytest.raises(ValueError):
            _optimize_arguments(["--env", "NPST3-Point-v0", *bad])


def test_fix_pins_trial_parameters_and_refuses_what_is_not_in_the_space():
    from npst3_gym.sb3.zoo import _optimize_arguments

    given = ["--env", "NPST3-Point-v0", "--fix", "batch_size=256", "-n", "100", "--fix", "relative=True"]
    _, fixed, args = _optimize_arguments([*given, "--fix", "tau=0.01"])
    assert fixed == {"batch_size": 256, "relative": True, "tau": 0.01} and "--fix" not in args and "-n" in args
    for bad, message in (
        ("batch_size=100", "choose one of"),
        ("tau=1", "outside"),
        ("tau=x", "not a number"),
        ("seed=3", "NAME one of"),
        ("gamma", "NAME=VALUE"),
    ):
        with pytest.raises(ValueError, match=message):
            _optimize_arguments(["--env", "NPST3-Point-v0", "--fix", bad])
    with pytest.raises(ValueError, match="twice"):
        _optimize_arguments(["--env", "NPST3-Point-v0", "--fix", "tau=0.01", "--fix", "tau=0.02"])


def test_a_password_in_the_storage_url_is_warned_about(capsys):
    from npst3_gym.sb3.zoo import _optimize_arguments

    _optimize_arguments(["--env", "NPST3-Point-v0", "--storage", "postgresql+psycopg://npst3@db:5432/npst3"])
    assert capsys.readouterr().err == ""
    _optimize_arguments(["--env", "NPST3-Point-v0", "--storage", "postgresql+psycopg://npst3:pw@db:5432/npst3"])
    assert "~/.pgpass" in capsys.readouterr().err


@pytest.mark.slow
def test_the_old_dotted_path_runs_optimize_and_best_trial(tmp_path):
    for command, message in (
        (["optimize", "--env", "NPST3-Point-v0", "--heartbeat", "-1"], "--heartbeat must be >= 0"),
        (["best_trial", "--env", "NPST3-Point-v0", "-f", str(tmp_path)], "no study journal"),
    ):
        done = run([sys.executable, "-m", "npst3_gym.zoo", *command], env=_env(), timeout=120)
        assert done.returncode == 2 and message in done.stderr and "Traceback" not in done.stderr, done.stderr


@pytest.mark.slow
def test_the_search_module_imports_no_torch_rl_zoo3_or_optuna():
    code = "import sys, npst3_gym.sb3.search, npst3_gym.sb3.zoo\n"
    code += "print(sorted({'torch', 'rl_zoo3', 'optuna'} & set(sys.modules)))"
    done = run([sys.executable, "-c", code], env=_env(), timeout=120)
    assert done.stdout.strip() == "[]", done.stderr


def _study_of_two_trials(storage: str):
    """A study of this space with two finished trials, made in this process (no training)."""
    import optuna

    from npst3_gym.sb3.search import open_storage, suggest

    study = optuna.create_study(study_name=STUDY, storage=open_storage(storage), direction="maximize")
    study.optimize(lambda trial: float(suggest(trial)["learning_rate"]), n_trials=2)
    return study


def test_best_trial_writes_the_config_entry_of_the_best_trial(tmp_path, capsys):
    from npst3_gym.sb3.zoo import main

    storage = default_storage(tmp_path / "logs", STUDY)
    study = _study_of_two_trials(storage)
    out = tmp_path / "best.yml"
    args = ["best_trial", "--env", "NPST3-Point-v0", "--env-kwargs", "style:'calm'", "-f", str(tmp_path / "logs")]
    assert main([*args, "--out", str(out)]) == 0
    assert "wrote" in capsys.readouterr().out
    entry = yaml.safe_load(out.read_text())["NPST3-Point-v0"]
    point = DEFAULTS["NPST3-Point-v0"]  # the config entry of the env: hyperparams/td3.yml's
    assert entry == {**point, **trial_hyperparams(study.best_trial.params, point)}
    assert main([*args, "--trial", "0"]) == 0
    assert (
        yaml.safe_load(capsys.readouterr().out)["NPST3-Point-v0"]["learning_rate"]
        == study.trials[0].params["learning_rate"]
    )
    assert main([*args, "--trial", "7"]) == 2


def test_best_trial_refuses_a_study_outside_the_space(tmp_path, capsys):
    import optuna

    from npst3_gym.sb3.search import open_storage
    from npst3_gym.sb3.zoo import main

    storage = default_storage(tmp_path, STUDY)
    study = optuna.create_study(study_name=STUDY, storage=open_storage(storage), direction="maximize")
    study.add_trial(
        optuna.trial.create_trial(
            params={**PARAMS, "learning_rate": 0.9},
            distributions={
                name: optuna.distributions.FloatDistribution(0.0, 1.0)
                if isinstance(value, float)
                else optuna.distributions.CategoricalDistribution([value])
                for name, value in {**PARAMS, "learning_rate": 0.9}.items()
            },
            value=1.0,
        )
    )
    assert main(["best_trial", "--env", "NPST3-Point-v0", "--storage", storage, "--study-name", STUDY]) == 2
    assert "learning_rate=0.9 is outside" in capsys.readouterr().err


# ----------------------------------------------------------------------------- bad input, bounded trials


def _zoo_error(args: list[str], capsys) -> str:
    """The stderr of ``npst3_gym.zoo ARGS`` run in this process, which must exit 2 with one line and no traceback."""
    from npst3_gym.sb3.zoo import main

    assert main(args) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    return err


def _psycopg_url(port: int) -> str:
    pytest.importorskip("psycopg", reason="needs psycopg 3 (pip install npst3-gym[scale])")
    return f"postgresql+psycopg://postgres@127.0.0.1:{port}/npst3"


@pytest.mark.parametrize(
    ("given", "message"),
    [
        (["--n-trials", "0"], "--n-trials must be a whole number of trials >= 1"),
        (["--n-trials", "-1"], "--n-trials must be a whole number of trials >= 1"),
        (["--max-total-trials", "0"], "--max-total-trials must be"),
        (["-f", "A_FILE"], "is a file"),
        (["--env", "NPST3-Nothing-v0"], "--env NPST3-Nothing-v0: no such env"),
        (["--env-kwargs", "style:'nope'"], "unknown style 'nope'"),
        (["--conf-file", "missing.yml"], "--conf-file missing.yml: no such file"),
        (["--conf-file", "no_such_module.conf"], "no such file or importable module"),
        (["--storage", "CLOSED_PORT"], "cannot open it"),
        (["--storage", "/proc/npst3-read-only/study.log"], "cannot open it"),  # not writable, even by root
        (["--storage", "sqlite:////proc/npst3-read-only.db"], "cannot open it"),
        (["--storage", "nosuchdialect://host/db"], "cannot open it"),
        (["--storage", "study.db"], "cannot open it"),  # neither a .log path nor a URL
        (["--trial-timeout", "-1"], "--trial-timeout must be a number of seconds >= 0"),
        (["--trial-timeout", "soon"], "--trial-timeout must be a number of seconds >= 0"),
    ],
)
def test_optimize_refuses_bad_input_in_one_line(tmp_path, monkeypatch, capsys, given, message):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "A_FILE").write_text("not a folder")
    given = [_psycopg_url(_free_port()) if item == "CLOSED_PORT" else item for item in given]
    args = ["optimize", "--algo", "td3", "--env", "NPST3-Point-v0", "--env-kwargs", "style:'calm'", "-n", "100"]
    assert message in _zoo_error([*args, *given], capsys)
    assert not (tmp_path / "logs").exists()  # nothing started


def test_best_trial_does_not_overwrite_a_file_without_force(tmp_path, capsys):
    from npst3_gym.sb3.zoo import main

    _study_of_two_trials(default_storage(tmp_path / "logs", STUDY))
    capsys.readouterr()  # Optuna's log lines
    out = tmp_path / "best.yml"
    out.write_text("# my own notes\n")
    args = ["best_trial", "--env", "NPST3-Point-v0", "--env-kwargs", "style:'calm'", "-f", str(tmp_path / "logs")]
    assert "--force" in _zoo_error([*args, "--out", str(out)], capsys)
    assert out.read_text() == "# my own notes\n"
    assert main([*args, "--out", str(out), "--force"]) == 0
    assert "NPST3-Point-v0" in yaml.safe_load(out.read_text()) and "Slowest trial: " in out.read_text()
    assert "is a folder" in _zoo_error([*args, "--out", str(tmp_path), "--force"], capsys)


def test_the_summary_names_the_slowest_trial():
    import datetime

    import optuna

    from npst3_gym.sb3.search import slowest_trial_line

    study = optuna.create_study(direction="maximize")
    assert slowest_trial_line(study) == "Slowest trial: none finished yet"
    start = datetime.datetime(2026, 1, 1)
    for seconds, state in ((3.0, "COMPLETE"), (41.5, "PRUNED"), (7.25, "COMPLETE")):
        study.add_trial(
            optuna.trial.FrozenTrial(
                number=0,
                state=optuna.trial.TrialState[state],
                value=1.0 if state == "COMPLETE" else None,
                datetime_start=start,
                datetime_complete=start + datetime.timedelta(seconds=seconds),
                params={},
                distributions={},
                user_attrs={},
                system_attrs={},
                intermediate_values={},
                trial_id=0,
            )
        )
    assert slowest_trial_line(study) == "Slowest trial: 1 (PRUNED), 41.5 s"


def test_the_trial_time_limit_stops_training_on_the_first_step_past_it():
    """A fake clock: no wall-clock timing in the test."""
    from npst3_gym.sb3.search import TrialTimeout, trial_time_limit

    now = [100.0]
    callback = trial_time_limit(5.0, clock=lambda: now[0])
    assert callback._on_step() is True
    now[0] = 105.0
    assert callback._on_step() is True  # at the limit: not past it
    now[0] = 105.5
    with pytest.raises(TrialTimeout, match=r"stopped after 5\.5 s \(--trial-timeout 5\)") as stopped:
        callback._on_step()
    assert stopped.value.spent_s == pytest.approx(5.5)


def test_the_trial_timeout_is_taken_out_of_optimize_arguments():
    from npst3_gym.sb3.zoo import _trial_timeout_argument

    assert _trial_timeout_argument(["-n", "5", "--trial-timeout", "2.5"]) == (2.5, ["-n", "5"])
    assert _trial_timeout_argument(["-n", "5"]) == (0.0, ["-n", "5"])
    for bad in ("-1", "nan", "inf", "x"):
        with pytest.raises(ValueError, match="--trial-timeout"):
            _trial_timeout_argument(["--trial-timeout", bad])


@settings(max_examples=40, deadline=None)
@given(count=st.one_of(st.integers(-(10**6), 10**6).map(str), st.text(max_size=6)))
@example(count="²")  # str.isdigit() holds and int() fails: a random draw found it
@example(count="٣")  # an Arabic-Indic three: int() takes it, the zoo's command line should not
def test_n_trials_is_a_whole_number_at_least_one_or_a_one_line_error(count):
    from npst3_gym.sb3.zoo import _optimize_arguments

    whole = re.fullmatch(r"\+?[0-9]+", count) is not None and int(count) >= 1
    try:
        _optimize_arguments(["--env", "NPST3-Point-v0", "--n-trials", count])
    except ValueError as error:
        assert "\n" not in str(error)
        assert not whole or "--n-trials" not in str(error)
    else:
        assert whole


def test_prepare_study_makes_the_study_once_and_opens_it_again(tmp_path):
    import optuna

    from npst3_gym.sb3.search import prepare_study

    for storage in (str(tmp_path / "j" / "s.log"), f"sqlite:///{tmp_path / 's.db'}"):
        for _ in range(2):
            opened = prepare_study(storage, STUDY, heartbeat_s=0)
        assert optuna.get_all_study_names(opened) == [STUDY]
        assert optuna.load_study(study_name=STUDY, storage=opened).direction == optuna.study.StudyDirection.MAXIMIZE


# ----------------------------------------------------------------------------- one machine: the journal file


@pytest.mark.slow
def test_two_workers_share_the_journal_study_and_a_second_run_resumes_it(tmp_path):
    """Two processes (one trial each) on the default journal file, then a third run (two trials in two threads)
    goes on with the same study."""
    import optuna

    from npst3_gym.sb3.search import load_study, open_storage

    (tmp_path / "tiny.yml").write_text(TINY_CONFIG)
    _workers([*OPTIMIZE, "--n-trials", "1", *_cheap()], tmp_path, count=2)
    storage = str(tmp_path / default_storage("logs", STUDY))
    trials = _finished(load_study(storage, STUDY))
    assert len(trials) == 2 and _distinct(trials)  # the same --seed, but each worker samples its own

    # two trials at once, in threads, with two parameters pinned
    done = _run([*OPTIMIZE, "--n-trials", "2", "--n-jobs", "2", *_cheap(), "--fix", "relative=true"], tmp_path)
    assert "Number of finished trials:  4" in done.stdout
    study = load_study(storage, STUDY)
    assert len(_finished(study)) == 4 and _distinct(_finished(study))
    pinned = [trial.params for trial in _finished(study) if trial.number >= 2]
    assert [(params["batch_size"], params["relative"]) for params in pinned] == [(64, True), (64, True)]
    assert optuna.get_all_study_names(open_storage(storage)) == [STUDY]


@pytest.mark.slow
def test_a_reward_critic_trial_completes_on_a_config_without_its_setup_callback(tmp_path):
    """The tiny config names only LossTermsCallback: optimize adds RewardCriticSetup, so the critic gets its style."""
    from npst3_gym.sb3.search import load_study

    (tmp_path / "tiny.yml").write_text(TINY_CONFIG)
    pinned = [*_cheap(reward_critic="true"), "--fix", "relative=true"]  # otherwise a cheap trial
    _run([*OPTIMIZE, "--n-trials", "1", *pinned], tmp_path)
    trials = _finished(load_study(str(tmp_path / default_storage("logs", STUDY)), STUDY))
    assert len(trials) == 1 and trials[0].params["reward_critic"] is True


@pytest.mark.slow
def test_a_trial_past_its_time_limit_is_pruned_and_the_summary_names_it(tmp_path):
    """A trial of 100,000 env steps (far past the test's deadline if it ran) with a limit it passes at its first
    step: it is stopped and pruned, not timed."""
    import optuna

    from npst3_gym.sb3.search import load_study

    (tmp_path / "tiny.yml").write_text(TINY_CONFIG)
    long_trial = [*OPTIMIZE, "-n", "100000", "--n-trials", "1", *_cheap(), "--trial-timeout", "0.000001"]
    done = _run(long_trial, tmp_path)
    (trial,) = load_study(str(tmp_path / default_storage("logs", STUDY)), STUDY).trials
    assert trial.state == optuna.trial.TrialState.PRUNED and trial.user_attrs["timed_out_s"] > 0
    assert "Trial 0 pruned: trial stopped after" in done.stdout and "No trial of study" in done.stdout
    assert "Slowest trial: 0 (PRUNED), " in done.stdout


@pytest.mark.slow
def test_the_best_trial_and_a_trial_id_train_with_their_hyperparameters(tmp_path):
    from npst3_gym.sb3.style_policy import load_td3
    from npst3_gym.sb3.zoo import find_model

    storage = default_storage(tmp_path / "logs", STUDY)
    study = _study_of_two_trials(storage)
    (tmp_path / "tiny.yml").write_text(TINY_CONFIG)
    best = ["-m", "npst3_gym.sb3.zoo", "best_trial", "--env", "NPST3-Point-v0", "--env-kwargs", "style:'calm'"]
    _run([*best, "--conf-file", "tiny.yml", "--out", "best.yml"], tmp_path)
    train = ["-m", "npst3_gym.sb3.zoo", "train", "--algo", "td3", "--env", "NPST3-Point-v0", "--env-kwargs"]
    train += ["style:'calm'", "-n", "120", "--eval-freq", "-1", "--resume-every", "0"]
    _run([*train, "--conf-file", "best.yml", "-f", "a"], tmp_path)
    # rl_zoo3's own way: the trial's hyperparameters on the default config (trial 0 cannot: rl_zoo3 tests `if trial_id`)
    _run([*train, "-f", "b", "--storage", storage, "--study-name", STUDY, "--trial-id", "1"], tmp_path)
    for folder, trial in (("a", study.best_trial), ("b", study.trials[1])):
        model = load_td3(find_model(tmp_path / folder, "NPST3-Point-v0"), device="cpu")
        assert model.lr_schedule(1.0) == trial.params["learning_rate"]
        assert model.batch_size == trial.params["batch_size"]
        assert model.n_steps == trial.params["n_steps"] and model.gamma == trial.params["gamma"]
        assert model.policy.actor_lr_scale == trial.params["actor_lr_scale"]


# ----------------------------------------------------------------------------- several machines: PostgreSQL


def _postgres_binary(name: str) -> str | None:
    found = shutil.which(name)
    if found:
        return found
    candidates = sorted(Path("/usr/lib/postgresql").glob(f"*/bin/{name}"))
    return str(candidates[-1]) if candidates else None


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("127.0.0.1", 0))
        return int(probe.getsockname()[1])


@pytest.fixture(scope="module")
def postgres_url():
    """A throwaway PostgreSQL cluster on 127.0.0.1 (trust auth) with a database ``npst3``: its URL. The server
    runs as ``nobody`` where the tests run as root (initdb refuses root), and is stopped and deleted after."""
    pytest.importorskip("psycopg", reason="needs psycopg 3 (pip install npst3-gym[scale])")
    import psycopg

    initdb, pg_ctl = _postgres_binary("initdb"), _postgres_binary("pg_ctl")
    if initdb is None or pg_ctl is None:
        pytest.skip("needs the PostgreSQL server binaries initdb and pg_ctl")
    as_user: list[str] = []
    folder = Path(tempfile.mkdtemp(prefix="npst3-pg-"))
    if os.geteuid() == 0:
        runuser = shutil.which("runuser")
        try:
            nobody = pwd.getpwnam("nobody")
        except KeyError:
            nobody = None
        if runuser is None or nobody is None:
            shutil.rmtree(folder)
            pytest.skip("as root, needs runuser and the unprivileged user nobody to run the PostgreSQL server")
        os.chown(folder, nobody.pw_uid, nobody.pw_gid)
        as_user = [runuser, "-u", "nobody", "--"]
    data, port = folder / "data", _free_port()
    options = f"-p {port} -k {folder} -c listen_addresses=127.0.0.1 -c fsync=off"
    started = False
    try:
        for command in (
            [initdb, "-D", str(data), "-U", "postgres", "--auth=trust", "-E", "UTF8", "--no-instructions"],
            [pg_ctl, "-D", str(data), "-l", str(folder / "server.log"), "-w", "-t", "60", "-o", options, "start"],
        ):
            done = subprocess.run([*as_user, *command], capture_output=True, text=True, timeout=120)
            assert done.returncode == 0, done.stdout + done.stderr
        started = True
        with psycopg.connect(f"host=127.0.0.1 port={port} user=postgres dbname=postgres", autocommit=True) as db:
            db.execute("CREATE DATABASE npst3")
        yield f"postgresql+psycopg://postgres@127.0.0.1:{port}/npst3"
    finally:
        if started:
            subprocess.run([*as_user, pg_ctl, "-D", str(data), "-m", "fast", "-w", "stop"], capture_output=True)
        shutil.rmtree(folder, ignore_errors=True)


@pytest.fixture(scope="module")
def postgres_study(postgres_url, tmp_path_factory):
    """The study after three workers, started at the same moment on the fresh database (no tables, no study, no
    ``optuna create-study`` first), ran one tiny trial each: (URL, folder, trials)."""
    from npst3_gym.sb3.search import load_study

    folder = tmp_path_factory.mktemp("pg_workers")
    (folder / "tiny.yml").write_text(TINY_CONFIG)
    _workers([*OPTIMIZE, "--n-trials", "1", *_cheap(), "--storage", postgres_url, "--study-name", STUDY], folder, 3)
    return postgres_url, folder, _finished(load_study(postgres_url, STUDY))


@pytest.mark.slow
def test_three_workers_started_together_on_a_fresh_postgresql_database_all_finish(postgres_study):
    _, _, trials = postgres_study
    assert len(trials) == 3 and _distinct(trials)
    assert all(math.isfinite(trial.value) for trial in trials)


def _running_heartbeat_ages(url: str) -> list[float]:
    """The seconds since the last heartbeat of each RUNNING trial of the study's server (Optuna's tables)."""
    import sqlalchemy

    # Optuna stores the server's now() in a column without a time zone: the session's local time, as LOCALTIMESTAMP
    query = "SELECT EXTRACT(EPOCH FROM LOCALTIMESTAMP - h.heartbeat) FROM trial_heartbeats h "
    query += "JOIN trials t ON t.trial_id = h.trial_id WHERE t.state = 'RUNNING'"
    engine = sqlalchemy.create_engine(url)
    try:
        with engine.connect() as connection:
            return [float(age) for (age,) in connection.execute(sqlalchemy.text(query))]
    finally:
        engine.dispose()


@pytest.mark.slow
def test_workers_released_at_one_moment_on_fresh_databases_all_open_the_study(postgres_url):
    """Three processes per fresh database wait at a barrier (a file), then open the study at the same instant: on
    Optuna alone about 2 in 5 such workers crash on the schema race (IntegrityError creating alembic_version's
    type); :func:`~npst3_gym.sb3.search.prepare_study` serialises it."""
    import psycopg
    from processes import started, wait_for

    from npst3_gym.sb3.search import load_study

    admin = postgres_url.rsplit("/", 1)[0].replace("postgresql+psycopg://postgres@", "")
    host, port = admin.split(":")
    folder = Path(tempfile.mkdtemp(prefix="npst3-barrier-"))
    try:
        for round_ in range(3):
            with psycopg.connect(f"host={host} port={port} user=postgres dbname=postgres", autocommit=True) as db:
                db.execute(f"CREATE DATABASE barrier{round_}")
            url = postgres_url.rsplit("/", 1)[0] + f"/barrier{round_}"
            go = folder / f"go{round_}"
            code = "import pathlib, sys, time\nfrom npst3_gym.sb3.search import prepare_study\n"
            code += "pathlib.Path(sys.argv[1]).touch()\n"
            code += f"while not pathlib.Path({str(go)!r}).exists(): time.sleep(0.001)\n"
            code += f"prepare_study({url!r}, {STUDY!r}, 60)\n"
            with contextlib.ExitStack() as stack:
                ready = [folder / f"ready{round_}-{index}" for index in range(3)]
                workers = [
                    stack.enter_context(
                        started([sys.executable, "-c", code, str(path)], env=_env(), stderr=subprocess.PIPE, text=True)
                    )
                    for path in ready
                ]
                wait_for(lambda paths=ready: all(path.exists() for path in paths), "the three workers at the barrier")
                go.touch()
                for worker in workers:
                    _, err = worker.communicate(timeout=120)
                    assert worker.returncode == 0, err[-2000:]
            assert load_study(url, STUDY).direction.name == "MAXIMIZE"
    finally:
        shutil.rmtree(folder, ignore_errors=True)


@pytest.mark.slow
def test_a_killed_postgresql_worker_leaves_the_study_intact_and_its_trial_is_failed_later(postgres_study):
    import optuna

    from npst3_gym.sb3.search import load_study

    url, folder, before = postgres_study
    worker = [*OPTIMIZE, "--n-trials", "1", *_cheap(), "--storage", url, "--study-name", STUDY, "--heartbeat", "1"]
    killed = [*worker, "-n", "5000"]  # a long trial, to be killed in it
    with started([sys.executable, *killed], cwd=folder, env=_env(), stdout=subprocess.DEVNULL) as process:
        # in its trial: RUNNING, with a first heartbeat on the server (a trial without one never goes stale)
        wait_for(lambda: bool(_running_heartbeat_ages(url)), "the worker's trial to beat", process=process)
        process.send_signal(signal.SIGKILL)  # as a crash or a lost machine: no clean-up
        process.wait()
    study = load_study(url, STUDY)
    running = study.get_trials(states=(optuna.trial.TrialState.RUNNING,))
    assert len(running) == 1
    after = _finished(study)
    assert [(t.number, t.params, t.value) for t in after] == [(t.number, t.params, t.value) for t in before]

    # past the grace period (2 x the 1-s heartbeat) since the killed worker's last heartbeat, by the server's clock
    wait_for(lambda: min(_running_heartbeat_ages(url)) > 2.5, "the killed worker's heartbeat to be 2.5 s old")
    _run(worker, folder)
    study = load_study(url, STUDY)
    assert study.trials[running[0].number].state == optuna.trial.TrialState.FAIL
    assert len(_finished(study)) == len(before) + 1
