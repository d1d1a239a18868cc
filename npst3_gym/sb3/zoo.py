"""rl_zoo3 for the NPST3 envs without the flags (``python -m npst3_gym.sb3.zoo train|optimize|best_trial|enjoy|...``).

rl_zoo3 finds a custom env id only if its package is imported (``--gym-packages npst3_gym``, since
Gymnasium 1.x has no plugin auto-registration), reads its own ``td3.yml`` unless ``--conf-file``
is given, and its ``record_video`` script cannot import a custom package at all. This wrapper
supplies the package and the config, so that the short forms work::

    python -m npst3_gym.sb3.zoo train --algo td3 --env NPST3-Panda-v0 -tb runs/ -P
    python -m npst3_gym.sb3.zoo enjoy --algo td3 --env NPST3-Panda-v0 -f logs/ --no-render -n 490
    python -m npst3_gym.sb3.zoo record_video --algo td3 --env NPST3-Panda-v0 -f logs/ -n 490
    python -m npst3_gym.sb3.zoo plot_train --algo td3 --env NPST3-Panda-v0 -f logs/ --out curve.png

``train`` also writes a resume checkpoint (model, replay buffer, step count) into ``RUN/resume/`` every
``--resume-every`` env steps (default 10,000; 0: never), and ``--resume RUN`` (with the same command
line otherwise) goes on from it in the same run folder: the replay buffer, the step counter (no second
``learning_starts`` of random steps, ``-n`` stays the total), the monitor log (appended) and the
TensorBoard run (its newest) continue::

    python -m npst3_gym.sb3.zoo train --algo td3 --env NPST3-Point-v0 -f logs
    python -m npst3_gym.sb3.zoo train --algo td3 --env NPST3-Point-v0 -f logs --resume logs/td3/NPST3-Point-v0_1

``optimize`` is ``train --optimize`` with the NPST3 TD3 search space (:mod:`npst3_gym.sb3.search`) in a
study shared through a storage: by default the journal file ``<-f>/optuna/<env>-<style>.log`` (the processes
of one machine, and a killed search resumes), or ``--storage postgresql+psycopg://USER@HOST:PORT/DB`` for
several machines (``pip install npst3-gym[scale]``; ``--heartbeat S``, default 60 s, fails the trials of a dead
worker); ``--fix NAME=VALUE`` (repeatable) pins a parameter of the space for this worker's trials.
``best_trial`` prints the config entry of the study's best trial (``--trial N``: that one), or writes it to
``--out FILE`` for ``train --conf-file FILE`` (docs/scale.md)::

    python -m npst3_gym.sb3.zoo optimize --algo td3 --env NPST3-Point-v0 --env-kwargs style:"'calm'" -n 20000 \
        --n-trials 20 --n-evaluations 4 --eval-episodes 5 --pruner median
    python -m npst3_gym.sb3.zoo best_trial --env NPST3-Point-v0 --env-kwargs style:"'calm'" --out best.yml

Every other argument goes to rl_zoo3 unchanged. The default config is the Python module
``npst3_gym.sb3.hyperparams.td3`` (the CPU profile; ``--conf-file npst3_gym.sb3.hyperparams.td3_paper``
for the paper's settings, or any YAML file).
"""

from __future__ import annotations

import importlib
import re
import runpy
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

DEFAULT_CONFIG = "npst3_gym.sb3.hyperparams.td3"
COMMANDS = ("train", "optimize", "best_trial", "enjoy", "record_video", "plot_train")
#: How zoo configs name :class:`npst3_gym.envs.wrappers.EnvOptions` (runs saved before the layered layout: the first).
ENV_OPTIONS_WRAPPERS = frozenset({"npst3_gym.wrappers.EnvOptions", "npst3_gym.envs.wrappers.EnvOptions"})


def _option(args: list[str], *names: str) -> str | None:
    for index, arg in enumerate(args[:-1]):
        if arg in names:
            return args[index + 1]
    return None


def config_entry(config: str, env_id: str) -> dict[str, Any]:
    """``env_id``'s entry in a zoo config (a YAML/.py path or a module name), or its ``default`` entry."""
    if config.endswith((".yml", ".yaml")):
        import yaml

        entries = yaml.safe_load(Path(config).read_text())
    elif config.endswith(".py"):
        scope: dict[str, Any] = {}
        exec(Path(config).read_text(), scope)
        entries = scope["hyperparams"]
    else:
        entries = importlib.import_module(config).hyperparams
    return dict(entries.get(env_id, entries.get("default", {})))


def config_env_kwargs(config: str, env_id: str) -> dict[str, Any]:
    """The ``env_kwargs`` of ``env_id``'s entry in a zoo config (a YAML/.py path or a module name)."""
    return dict(config_entry(config, env_id).get("env_kwargs") or {})


def _with_defaults(args: list[str], command: str) -> list[str]:
    out = list(args)
    if command in ("train", "enjoy") and "--gym-packages" not in out:
        out += ["--gym-packages", "npst3_gym"]
    if command == "train":
        if "--num-threads" not in out:  # small networks: one torch thread (rl_zoo3's default is torch's)
            out += ["--num-threads", "1"]
        if _option(out, "--conf-file", "-conf") is None:
            out += ["--conf-file", DEFAULT_CONFIG]
        env_id = _option(out, "--env")
        if env_id:
            # rl_zoo3 gives a config's env_kwargs to the training env but not to its evaluation env,
            # whose observation space then differs; on the command line they reach both (and are
            # saved in args.yml, where enjoy and record_video find them). Given ones win.
            kwargs = config_env_kwargs(str(_option(out, "--conf-file", "-conf")), env_id)
            out = _merge_env_kwargs(out, kwargs)
    return out


def _merge_env_kwargs(args: list[str], defaults: dict[str, Any]) -> list[str]:
    if "--env-kwargs" not in args:
        extra = [f"{key}:{value!r}" for key, value in defaults.items()]
        return [*args, "--env-kwargs", *extra] if extra else args
    start = args.index("--env-kwargs") + 1
    end = start
    while end < len(args) and not args[end].startswith("-"):
        end += 1
    given = {token.split(":", 1)[0] for token in args[start:end]}
    extra = [f"{key}:{value!r}" for key, value in defaults.items() if key not in given]
    return args[:end] + extra + args[end:]


def _env_kwarg(args: Sequence[str], key: str) -> Any:
    """The value of ``key`` in an rl_zoo3 ``--env-kwargs key:value ...`` list (each value a Python literal, as
    rl_zoo3 reads it: ``style:"'calm'"``), or None."""
    import ast

    if "--env-kwargs" not in args:
        return None
    for token in args[list(args).index("--env-kwargs") + 1 :]:
        if token.startswith("-"):
            break
        name, _, text = token.partition(":")
        if name == key:
            try:
                return ast.literal_eval(text)
            except (ValueError, SyntaxError):
                return text
    return None


def _study(args: Sequence[str]) -> tuple[str, str]:
    """The study name and storage of an optimize/best_trial command line: given, or the defaults
    (``<env>-<style>``, the journal file ``<log folder>/optuna/<study>.log``)."""
    import inspect

    from npst3_gym.envs.core import NPST3Env
    from npst3_gym.sb3.search import default_storage, default_study_name

    study = _option(list(args), "--study-name")
    if study is None:
        env_id = _option(list(args), "--env")
        if env_id is None:
            raise ValueError("give --env (or --study-name and --storage)")
        style = _env_kwarg(args, "style")
        style = inspect.signature(NPST3Env).parameters["style"].default if style is None else style
        study = default_study_name(env_id, str(style))
    storage = _option(list(args), "--storage")
    if storage is None:
        storage = default_storage(_option(list(args), "-f", "--log-folder") or "logs", study)
    return study, storage


def _optimize_arguments(rest: list[str]) -> tuple[int, dict[str, Any], list[str]]:
    """``--heartbeat S`` and every ``--fix NAME=VALUE`` taken out (the pinned trial parameters), and rl_zoo3's
    train arguments for the search: ``--optimize``, no plots (rl_zoo3 would open them in a browser), ``--seed``
    :data:`~npst3_gym.sb3.search.STUDY_SEED`, the study."""
    from npst3_gym.sb3.search import HEARTBEAT_S, STUDY_SEED, parse_fixed

    heartbeat, rest = _pop_count(rest, "--heartbeat", HEARTBEAT_S, "seconds")
    fix_items: list[str] = []
    while "--fix" in rest:
        value, rest = _pop_option(rest, "--fix")
        if value is None:
            raise ValueError("--fix needs NAME=VALUE")
        fix_items.append(value)
    fixed = parse_fixed(fix_items)
    for name in ("--resume", "--resume-every", "-i", "--trained-agent"):
        if name in rest:
            raise ValueError(f"{name} is for train; optimize starts every trial from scratch")
    out = _with_defaults(rest, "train")
    if not {"-optimize", "--optimize-hyperparameters"} & set(out):
        out.append("--optimize-hyperparameters")
    if "--no-optim-plots" not in out:
        out.append("--no-optim-plots")
    if _option(out, "--seed") is None:
        out += ["--seed", str(STUDY_SEED)]
    study, storage = _study(out)
    if re.match(r"^[\w+.-]+://[^/@:]*:[^/@]*@", storage):
        print(
            "npst3_gym.zoo optimize: warning: the --storage URL holds a password, which rl_zoo3 saves in the study "
            "(its 'command' attribute); keep it in ~/.pgpass instead (docs/scale.md)",
            file=sys.stderr,
        )
    if _option(out, "--study-name") is None:
        out += ["--study-name", study]
    if _option(out, "--storage") is None:
        out += ["--storage", storage]
    return heartbeat, fixed, out


def _best_trial(args: list[str]) -> int:
    """``best_trial``: the config entry of a study's best trial (or ``--trial N``), as YAML."""
    import argparse

    import yaml

    from npst3_gym.sb3.search import trial_entry

    parser = argparse.ArgumentParser(prog="python -m npst3_gym.sb3.zoo best_trial", description=_best_trial.__doc__)
    parser.add_argument("--env", required=True, help="env id (the entry's key, and the default study name)")
    parser.add_argument("--env-kwargs", nargs="+", default=[], help="as given to optimize (its style names the study)")
    parser.add_argument("-f", "--log-folder", default="logs", help="optimize's log folder (the default storage)")
    parser.add_argument("--storage", help="default: <log folder>/optuna/<study>.log")
    parser.add_argument("--study-name", help="default: <env>-<style>")
    parser.add_argument("--trial", type=int, help="this trial's number instead of the best trial")
    parser.add_argument("--conf-file", default=DEFAULT_CONFIG, help="the config whose entry the trial changes")
    parser.add_argument("--out", type=Path, help="write a zoo config (YAML) there instead of printing it")
    options = parser.parse_args(args)
    study, storage = _study(args)
    entry, trial = trial_entry(storage, study, config_entry(options.conf_file, options.env), options.trial)
    text = (
        f"# Optuna study {study} ({storage}), trial {trial.number}: {trial.state.name}, value {trial.value}\n"
        + yaml.safe_dump({options.env: entry}, sort_keys=False, default_flow_style=None, width=120)
    )
    if options.out is None:
        print(text, end="")
    else:
        options.out.write_text(text)
        print(f"wrote {options.out} (trial {trial.number}, value {trial.value})")
    return 0


def find_model(log_folder: str | Path, env_id: str, algo: str = "td3") -> Path:
    """The final model of the newest run of ``env_id`` under an rl_zoo3 log folder."""
    runs = sorted(Path(log_folder, algo).glob(f"{env_id}_*"), key=lambda p: int(p.name.rsplit("_", 1)[1]))
    for run in reversed(runs):
        model = run / f"{env_id}.zip"
        if model.is_file():
            return model
    raise FileNotFoundError(f"no trained {algo} model for {env_id} under {log_folder} (train one first)")


def read_run_yaml(path: Path) -> Any:
    """A saved rl_zoo3 run's ``config.yml`` / ``args.yml``, read safely: YAML's safe types plus exactly the
    Python tags rl_zoo3 writes (``!!python/tuple`` and ``!!python/object/apply:collections.OrderedDict``, as
    plain tuples and dicts); any other tag (``!!python/object/apply:os.system``, ...) is refused, so a run
    folder from elsewhere cannot run code when its policy loads."""
    import yaml

    class RunLoader(yaml.SafeLoader):
        pass

    def ordered_dict(loader: yaml.SafeLoader, node: yaml.Node) -> dict[Any, Any]:
        (pairs,) = loader.construct_sequence(node, deep=True)
        return {key: value for key, value in pairs}

    RunLoader.add_constructor(
        "tag:yaml.org,2002:python/tuple",
        lambda loader, node: tuple(loader.construct_sequence(node, deep=True)),
    )
    RunLoader.add_constructor("tag:yaml.org,2002:python/object/apply:collections.OrderedDict", ordered_dict)
    try:
        return yaml.load(path.read_text(), Loader=RunLoader)
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: not a plain rl_zoo3 run file ({str(error).splitlines()[0]})") from error


def saved_env_kwargs(model_path: str | Path) -> dict[str, Any]:
    """The env keyword arguments a zoo run was trained with: its config's env_kwargs and EnvOptions
    wrapper, then its command line's env_kwargs (args.yml)."""

    run = Path(model_path).parent
    env_id = Path(model_path).stem
    kwargs: dict[str, Any] = {}
    entries: dict[str, Any] = {}
    config = run / env_id / "config.yml"
    if config.is_file():
        entries = dict(read_run_yaml(config))
        kwargs.update(entries.get("env_kwargs") or {})
    for wrapper in entries.get("env_wrapper") or []:
        for name in ENV_OPTIONS_WRAPPERS & set(wrapper if isinstance(wrapper, dict) else ()):
            kwargs.update({k: v for k, v in (wrapper[name] or {}).items() if v is not None})
    args = run / env_id / "args.yml"
    if args.is_file():
        kwargs.update(dict(read_run_yaml(args)).get("env_kwargs") or {})
    return kwargs


def _quiet_moviepy() -> None:
    """SB3's video recorder writes with MoviePy's default logger, a progress line per frame: silence it."""
    from moviepy.video.io.ImageSequenceClip import ImageSequenceClip

    write = ImageSequenceClip.write_videofile

    def quiet(self: Any, *args: Any, **kwargs: Any) -> Any:
        kwargs.setdefault("logger", None)
        return write(self, *args, **kwargs)

    ImageSequenceClip.write_videofile = quiet


def _plot_train_to_file(out: Path) -> Path:
    """rl_zoo3's plot_train, with the figure written to ``out`` (PNG) instead of a window: it works headless."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from rl_zoo3.plots.plot_train import plot_train

    def save(*args: Any, **kwargs: Any) -> None:
        plt.savefig(out, dpi=110, bbox_inches="tight")

    original, plt.show = plt.show, save
    try:
        plot_train()
    finally:
        plt.show = original
    if not out.is_file():
        raise RuntimeError("rl_zoo3 plot_train drew nothing: is there a monitor log under -f for this --env?")
    print(f"wrote {out}")
    return out


#: Env steps between resume checkpoints of ``train`` (``--resume-every``).
RESUME_EVERY = 10_000
RESUME_FOLDER = "resume"


def _pop_option(args: list[str], name: str) -> tuple[str | None, list[str]]:
    if name not in args:
        return None, args
    index = args.index(name)
    if index + 1 >= len(args):
        raise ValueError(f"{name} needs a value")
    return args[index + 1], args[:index] + args[index + 2 :]


def _pop_count(args: list[str], name: str, default: int, unit: str) -> tuple[int, list[str]]:
    """A whole number >= 0 (0: never) given as ``name N``, taken out of ``args``; ``default`` without it."""
    text, args = _pop_option(args, name)
    try:
        value = default if text is None else int(text)
    except ValueError:
        raise ValueError(f"{name} must be a whole number of {unit} (0: never); got {text!r}") from None
    if value < 0:
        raise ValueError(f"{name} must be >= 0 (0: never); got {value}")
    return value, args


def _resumable_train(resume: Path | None, every: int) -> None:
    """rl_zoo3's train with resume checkpoints every ``every`` steps, going on from ``resume`` (a run folder)."""
    import rl_zoo3.train
    from rl_zoo3.exp_manager import ExperimentManager

    from npst3_gym.sb3.callbacks import ResumeCheckpoints
    from npst3_gym.sb3.search import register_converter

    register_converter()  # --storage/--study-name/--trial-id: a trial of the optimize command

    class ResumableExperimentManager(ExperimentManager):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            super().__init__(*args, **kwargs)
            if resume is not None:  # the same folder: logs, monitor file and checkpoints go on
                self.save_path = str(resume)
                self.params_path = f"{self.save_path}/{self.env_name}"

        def _preprocess_hyperparams(self, hyperparams: dict[str, Any]) -> Any:
            result = super()._preprocess_hyperparams(hyperparams)
            if resume is not None:
                self.monitor_kwargs = {**dict(self.monitor_kwargs), "override_existing": False}
            return result

        def create_callbacks(self) -> None:
            super().create_callbacks()
            if every > 0:
                self.callbacks.append(ResumeCheckpoints(str(Path(self.save_path, RESUME_FOLDER)), every, self.verbose))

        def learn(self, model: Any) -> None:
            try:
                if resume is None:
                    super().learn(model)
                else:  # -n is the total: only the steps left, on the same counter (rl_zoo3's learn, resumed)
                    done = model.num_timesteps
                    print(f"resuming {self.save_path} at {done} env steps (of {self.n_timesteps})")
                    kwargs: dict[str, Any] = {"callback": self.callbacks}
                    if self.log_interval > -1:
                        kwargs["log_interval"] = self.log_interval
                    elif self.log_interval < -1:
                        kwargs["log_interval"] = None
                    try:
                        model.learn(max(0, self.n_timesteps - done), reset_num_timesteps=False, **kwargs)
                    except KeyboardInterrupt:
                        pass
                    finally:
                        self.callbacks[0].on_training_end()
                        model.env.close()
            finally:
                for callback in self.callbacks:  # the end of the run (or a Ctrl-C) is a checkpoint too
                    if isinstance(callback, ResumeCheckpoints):
                        callback.save_if_new()

    rl_zoo3.train.ExperimentManager = ResumableExperimentManager  # type: ignore[misc]
    rl_zoo3.train.train()


def _resume_arguments(rest: list[str]) -> tuple[Path | None, int, list[str]]:
    """``--resume RUN`` and ``--resume-every N`` taken out of the train arguments (and ``-i`` for rl_zoo3 added)."""
    resume_text, rest = _pop_option(rest, "--resume")
    every, rest = _pop_count(rest, "--resume-every", RESUME_EVERY, "env steps")
    if resume_text is None:
        return None, every, rest
    resume = Path(resume_text)
    model = resume / RESUME_FOLDER / "model.zip"
    if not model.is_file():
        raise ValueError(
            f"--resume {resume}: no {RESUME_FOLDER}/model.zip there; give the run folder an earlier train wrote "
            f"(logs/td3/<env>_<n>, with resume checkpoints: --resume-every > 0)"
        )
    if _option(rest, "-i", "--trained-agent") is not None:
        raise ValueError("--resume and -i/--trained-agent exclude each other (--resume continues its own model)")
    return resume, every, [*rest, "--trained-agent", str(model)]


def main(argv: Sequence[str] | None = None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0
    command, rest = args[0], args[1:]
    out = Path("plot_train.png")
    if command == "plot_train" and "--out" in rest:  # ours, not rl_zoo3's
        index = rest.index("--out")
        out, rest = Path(rest[index + 1]), rest[:index] + rest[index + 2 :]
    if command not in COMMANDS:
        print(f"npst3_gym.sb3.zoo: unknown command {command!r}; choose one of {', '.join(COMMANDS)}", file=sys.stderr)
        return 2
    if command == "best_trial":
        from sqlalchemy.exc import SQLAlchemyError  # a database storage that cannot be read (Optuna needs it)

        try:
            return _best_trial(rest)
        except (ValueError, FileNotFoundError, KeyError, ImportError, SQLAlchemyError) as error:
            print(f"npst3_gym.zoo best_trial: error: {error}", file=sys.stderr)
            return 2
    if command == "optimize":
        from npst3_gym.sb3.search import optimize

        try:
            heartbeat, fixed, train_args = _optimize_arguments(rest)
        except ValueError as error:
            print(f"npst3_gym.zoo optimize: error: {error}", file=sys.stderr)
            return 2
        sys.argv = ["rl_zoo3.train", *train_args]
        optimize(heartbeat, fixed)
        return 0
    resume, every = None, 0
    if command == "train":
        try:
            resume, every, rest = _resume_arguments(rest)
        except ValueError as error:
            print(f"npst3_gym.zoo train: error: {error}", file=sys.stderr)
            return 2
    sys.argv = [f"rl_zoo3.{command}", *_with_defaults(rest, command)]
    if command == "train":
        _resumable_train(resume, every)
    elif command == "enjoy":
        from rl_zoo3.enjoy import enjoy

        enjoy()
    elif command == "plot_train":
        try:
            _plot_train_to_file(out)
        except (RuntimeError, OSError, ValueError) as error:
            print(f"npst3_gym.zoo plot_train: error: {error}", file=sys.stderr)
            return 2
    else:  # record_video is a script: run it here, where npst3_gym is already imported
        _quiet_moviepy()
        runpy.run_module("rl_zoo3.record_video", run_name="__main__", alter_sys=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
