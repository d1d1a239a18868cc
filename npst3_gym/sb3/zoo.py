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
worker); ``--fix NAME=VALUE`` (repeatable) pins a parameter of the space for this worker's trials;
``--trial-timeout S`` prunes a trial whose training runs past S seconds. Workers may start together on a fresh
database: each makes the tables and the study safely itself. ``best_trial`` prints the config entry of the
study's best trial (``--trial N``: that one), or writes it to ``--out FILE`` (an existing file only with
``--force``) for ``train --conf-file FILE`` (docs/scale.md)::

    python -m npst3_gym.sb3.zoo optimize --algo td3 --env NPST3-Point-v0 --env-kwargs style:"'calm'" -n 20000 \
        --n-trials 20 --n-evaluations 4 --eval-episodes 5 --pruner median
    python -m npst3_gym.sb3.zoo best_trial --env NPST3-Point-v0 --env-kwargs style:"'calm'" --out best.yml

``enjoy`` and ``record_video`` read the run's ``config.yml`` / ``args.yml`` safely (a Python tag other than
rl_zoo3's is a one-line error), and every command says so on one line before it loads a pickle (a model zip,
a replay buffer); a config string rl_zoo3 would evaluate must be a plain expression (docs/README.md, "what is
safe"). Every other argument goes to rl_zoo3 unchanged. The default config is the Python module
``npst3_gym.sb3.hyperparams.td3`` (the CPU profile; ``--conf-file npst3_gym.sb3.hyperparams.td3_paper``
for the paper's settings, or any YAML file).
"""

from __future__ import annotations

import contextlib
import importlib
import io
import json
import math
import re
import runpy
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from npst3_gym._moved import normalise

DEFAULT_CONFIG = "npst3_gym.sb3.hyperparams.td3"
COMMANDS = ("train", "optimize", "best_trial", "enjoy", "record_video", "plot_train")
#: How zoo configs name :class:`npst3_gym.envs.wrappers.EnvOptions` (an old run's flat-layout name is normalised to it).
ENV_OPTIONS_WRAPPER = "npst3_gym.envs.wrappers.EnvOptions"


def _option(args: list[str], *names: str) -> str | None:
    """The value of the last of ``names`` given (argparse's rule: the last one wins), or None."""
    for index in reversed(range(len(args) - 1)):
        if args[index] in names:
            return args[index + 1]
    return None


def read_config(config: str, *, option: str = "--conf-file") -> dict[str, Any]:
    """The mapping a zoo config holds: a YAML file (``.yml``, ``.yaml`` or any other existing file but ``.py``), a
    ``.py`` file's ``hyperparams`` (executed, as rl_zoo3 does), or an importable module's ``hyperparams``.

    Raises:
        ValueError: no such file or module, or not a mapping (the message starts with ``option`` and the name).
    """
    is_yaml = config.endswith((".yml", ".yaml")) or (Path(config).is_file() and not config.endswith(".py"))
    if config.endswith((".yml", ".yaml", ".py")) and not Path(config).is_file():
        raise ValueError(f"{option} {config}: no such file (give a zoo config .yml/.py or a module name)")
    if is_yaml:
        import yaml

        try:
            entries = yaml.safe_load(Path(config).read_text())
        except (yaml.YAMLError, OSError, UnicodeDecodeError) as error:
            reason = str(error).splitlines()[0] if str(error) else type(error).__name__
            raise ValueError(f"{option} {config}: not a YAML file ({reason})") from None
    elif config.endswith(".py"):
        scope: dict[str, Any] = {}
        exec(Path(config).read_text(), scope)
        entries = scope.get("hyperparams")
    else:
        try:
            entries = getattr(importlib.import_module(normalise(config)), "hyperparams", None)
        except ImportError:
            raise ValueError(
                f"{option} {config}: no such file or importable module (give a zoo config .yml/.py or a module name)"
            ) from None
    if not isinstance(entries, dict):
        raise ValueError(f"{option} {config}: expected a mapping (a zoo config: env ids to their entries)")
    return entries


def config_entry(config: str, env_id: str) -> dict[str, Any]:
    """``env_id``'s entry in a zoo config (a YAML/.py path or a module name: :func:`read_config`), or its
    ``default`` entry.

    Raises:
        ValueError: no such file or module, a file that is not a zoo config (a mapping of env ids to entries),
            or an entry that is not a mapping.
    """
    entries = read_config(config)
    entry = entries.get(env_id, entries.get("default", {}))
    if not isinstance(entry, dict):
        raise ValueError(f"--conf-file {config}: the entry of {env_id} is not a mapping of hyperparameters")
    return dict(entry)


#: Top-level packages whose classes a zoo config may name (env and vec-env wrappers, callbacks, policy) without a
#: warning: rl_zoo3 imports any module a config names and calls what it names there.
TRUSTED_PACKAGES = frozenset({"npst3_gym", "gymnasium", "stable_baselines3", "sb3_contrib", "rl_zoo3"})
#: The config keys whose string values rl_zoo3 evaluates as Python (``eval``) in training or in enjoy.
EVALUATED_KEYS = ("normalize", "monitor_kwargs", "policy_kwargs", "replay_buffer_class", "replay_buffer_kwargs")
#: The config keys whose entries name a class that rl_zoo3 imports and calls.
NAMED_KEYS = ("env_wrapper", "vec_env_wrapper", "callback")


def _plain_expression(text: str) -> bool:
    """Whether rl_zoo3's ``eval`` of ``text`` runs no code: literals, names and (non-dunder) attributes of them,
    containers, arithmetic, and calls of ``dict`` only (``dict(norm_obs=True)``, ``dict(activation_fn=nn.ReLU)``)."""
    import ast

    try:
        tree = ast.parse(text, mode="eval")
    except SyntaxError:
        return False
    allowed = (
        ast.Expression, ast.Constant, ast.Name, ast.Load, ast.Attribute, ast.List, ast.Tuple, ast.Dict, ast.Set,
        ast.keyword, ast.UnaryOp, ast.BinOp, ast.USub, ast.UAdd, ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow,
        ast.Call,
    )  # fmt: skip
    for node in ast.walk(tree):
        if not isinstance(node, allowed):
            return False
        if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name) and node.func.id == "dict"):
            return False
        if isinstance(node, (ast.Name, ast.Attribute)) and "__" in getattr(node, "id", getattr(node, "attr", "")):
            return False
    return True


def check_config_entry(entry: dict[str, Any], source: str) -> list[str]:
    """The code a zoo config entry makes rl_zoo3 run. A string that rl_zoo3 evaluates (:data:`EVALUATED_KEYS`)
    and that is more than a plain expression (:func:`_plain_expression`) is refused; the classes named outside
    :data:`TRUSTED_PACKAGES` (:data:`NAMED_KEYS` and a dotted ``policy``) are returned, for a warning.

    Raises:
        ValueError: an evaluated string that calls or imports (``"__import__('os').system(...)"``).
    """
    from npst3_gym.envs.wrappers import wrapper_entries

    for key in EVALUATED_KEYS:
        value = entry.get(key)
        if isinstance(value, str) and not _plain_expression(value):
            raise ValueError(
                f"{source}: {key} is a Python expression that rl_zoo3 would evaluate ({value[:60]!r}); "
                "write it as a YAML mapping instead"
            )
    named: list[str] = []
    for key in NAMED_KEYS:
        try:
            pairs = wrapper_entries(entry.get(key))
        except (TypeError, ValueError, StopIteration, AttributeError):
            raise ValueError(
                f"{source}: {key} must be a dotted class name, a one-key mapping or a list of them"
            ) from None
        named += [f"{key} {name}" for name, _ in pairs if name.split(".")[0] not in TRUSTED_PACKAGES]
    policy = entry.get("policy")
    if isinstance(policy, str) and "." in policy and policy.split(".")[0] not in TRUSTED_PACKAGES:
        named.append(f"policy {policy}")
    return named


def _warn_named_code(named: list[str], source: str) -> None:
    if named:
        print(
            f"npst3_gym.zoo: warning: {source} names {', '.join(named)}: rl_zoo3 imports those modules and calls "
            f"them (code from outside {', '.join(sorted(TRUSTED_PACKAGES))} runs)",
            file=sys.stderr,
        )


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
            config = str(_option(out, "--conf-file", "-conf"))
            entry = config_entry(config, env_id)
            _warn_named_code(check_config_entry(entry, f"--conf-file {config}"), f"--conf-file {config}")
            out = _merge_env_kwargs(out, dict(entry.get("env_kwargs") or {}))
    return out


def _gym_packages(args: list[str]) -> list[str]:
    if "--gym-packages" not in args:
        return []
    names = []
    for token in args[args.index("--gym-packages") + 1 :]:
        if token.startswith("-"):
            break
        names.append(token)
    return names


def check_command_line(args: list[str]) -> None:
    """The mistakes of a train/optimize/enjoy/record_video command line that rl_zoo3 would end in a traceback:
    ``-f`` naming a file, an ``--env`` that no imported gym package registers, an unknown NPST3 style.

    Raises:
        ValueError: a one-line reason.
    """
    folder = _option(args, "-f", "--log-folder", "--folder")
    if folder is not None and Path(folder).exists() and not Path(folder).is_dir():
        raise ValueError(f"-f {folder} is a file; give the log folder (a folder, made if absent)")
    env_id = _option(args, "--env")
    if env_id is None or ":" in env_id:  # "module:Env-v0": Gymnasium imports the module itself
        return
    import gymnasium

    for package in _gym_packages(args):
        try:
            importlib.import_module(package)
        except ImportError:
            raise ValueError(f"--gym-packages {package}: no such module") from None
    if env_id not in gymnasium.envs.registry:
        known = sorted(name for name in gymnasium.envs.registry if name.startswith("NPST3-"))
        raise ValueError(f"--env {env_id}: no such env (NPST3's: {', '.join(known)}; others need --gym-packages)")
    style = _env_kwarg(args, "style")
    if style is not None and env_id.startswith("NPST3-"):
        from npst3_gym.motions.styles import load_style

        try:
            load_style(style)
        except (ValueError, OSError, TypeError) as error:
            raise ValueError(f"--env-kwargs style: {str(error).splitlines()[0]}") from None


def _merge_env_kwargs(args: list[str], defaults: dict[str, Any]) -> list[str]:
    if "--env-kwargs" not in args:
        extra = [f"{key}:{value!r}" for key, value in defaults.items()]
        return [*args, "--env-kwargs", *extra] if extra else args
    start = len(args) - list(reversed(args)).index("--env-kwargs")  # the last one: rl_zoo3 keeps it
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
    last = len(args) - 1 - list(reversed(args)).index("--env-kwargs")  # rl_zoo3 keeps the last --env-kwargs
    for token in args[last + 1 :]:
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
    for name in ("--n-trials", "--max-total-trials"):
        text = _option(rest, name)
        if text is not None and not (re.fullmatch(r"\+?[0-9]+", text) and int(text) >= 1):  # str.isdigit: "²"
            raise ValueError(f"{name} must be a whole number of trials >= 1; got {text!r}")
    check_command_line(rest)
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


def _trial_timeout_argument(rest: list[str]) -> tuple[float, list[str]]:
    """``--trial-timeout S`` taken out of optimize's arguments: the wall-clock seconds a trial may train (0: no
    limit, the default)."""
    text, rest = _pop_option(rest, "--trial-timeout")
    if text is None:
        return 0.0, rest
    try:
        seconds = float(text)
    except ValueError:
        seconds = math.nan
    if not (math.isfinite(seconds) and seconds >= 0):
        raise ValueError(f"--trial-timeout must be a number of seconds >= 0 (0: no limit); got {text!r}")
    return seconds, rest


def _best_trial(args: list[str]) -> int:
    """``best_trial``: the config entry of a study's best trial (or ``--trial N``), as YAML."""
    import argparse

    import yaml

    from npst3_gym.sb3.search import load_study, slowest_trial_line, trial_entry

    parser = argparse.ArgumentParser(prog="python -m npst3_gym.sb3.zoo best_trial", description=_best_trial.__doc__)
    parser.add_argument("--env", required=True, help="env id (the entry's key, and the default study name)")
    parser.add_argument("--env-kwargs", nargs="+", default=[], help="as given to optimize (its style names the study)")
    parser.add_argument("-f", "--log-folder", default="logs", help="optimize's log folder (the default storage)")
    parser.add_argument("--storage", help="default: <log folder>/optuna/<study>.log")
    parser.add_argument("--study-name", help="default: <env>-<style>")
    parser.add_argument("--trial", type=int, help="this trial's number instead of the best trial")
    parser.add_argument("--conf-file", default=DEFAULT_CONFIG, help="the config whose entry the trial changes")
    parser.add_argument("--out", type=Path, help="write a zoo config (YAML) there instead of printing it")
    parser.add_argument("--force", action="store_true", help="with --out: replace an existing file")
    options = parser.parse_args(args)
    if options.out is not None and options.out.is_dir():
        raise ValueError(f"--out {options.out} is a folder; give a file path")
    if options.out is not None and options.out.exists() and not options.force:
        raise ValueError(f"--out {options.out} exists; give another path, or --force to replace it")
    study, storage = _study(args)
    entry, trial = trial_entry(storage, study, config_entry(options.conf_file, options.env), options.trial)
    text = (
        f"# Optuna study {study} ({storage}), trial {trial.number}: {trial.state.name}, value {trial.value}\n"
        f"# {slowest_trial_line(load_study(storage, study))}\n"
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

    try:
        return yaml.load(path.read_text(), Loader=run_loader())
    except yaml.YAMLError as error:
        raise ValueError(f"{path}: not a plain rl_zoo3 run file ({str(error).splitlines()[0]})") from None


_RUN_LOADER: type | None = None


def run_loader() -> type:
    """The YAML loader of :func:`read_run_yaml`: the safe loader plus the two Python tags rl_zoo3 writes. The
    ``enjoy`` and ``record_video`` commands give it to rl_zoo3 in place of ``yaml.UnsafeLoader``."""
    global _RUN_LOADER
    if _RUN_LOADER is None:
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
        _RUN_LOADER = RunLoader
    return _RUN_LOADER


def check_run_folder(args: list[str]) -> None:
    """Before rl_zoo3's ``enjoy`` or ``record_video`` loads a run: the run's ``config.yml`` and ``args.yml`` read
    with :func:`read_run_yaml` (a Python tag other than rl_zoo3's refused), an evaluated string of its config
    refused (:func:`check_config_entry`), a warning line for the classes it names outside the trusted packages,
    and one for each pickle that rl_zoo3 will load (the model zip, ``vecnormalize.pkl``). The run is found as
    rl_zoo3 finds it (``-f``, ``--algo``, ``--env``, ``--exp-id``, ``--load-best``, ...); a run it cannot find is
    left to rl_zoo3's own error.

    Raises:
        ValueError: a run file with a Python tag, or a config with an evaluated expression (one line).
    """
    import argparse

    from rl_zoo3.utils import EnvironmentName, get_model_path

    from npst3_gym.core.files import warn_pickle_once

    parser = argparse.ArgumentParser(add_help=False)
    parser.add_argument("--env", type=EnvironmentName, default="CartPole-v1")
    parser.add_argument("-f", "--folder", default="rl-trained-agents")
    parser.add_argument("--algo", default="ppo")
    parser.add_argument("--exp-id", type=int, default=0)
    parser.add_argument("--load-best", action="store_true")
    parser.add_argument("--load-checkpoint", type=int)
    parser.add_argument("--load-last-checkpoint", action="store_true")
    known, _ = parser.parse_known_args(args)
    try:
        with contextlib.redirect_stdout(io.StringIO()):  # its "Loading latest experiment" line: rl_zoo3 prints it
            _, model_path, log_path = get_model_path(
                known.exp_id,
                known.folder,
                known.algo,
                known.env,
                known.load_best,
                None if known.load_checkpoint is None else str(known.load_checkpoint),
                known.load_last_checkpoint,
            )
    except (AssertionError, ValueError, OSError):
        return  # rl_zoo3 says what is missing
    stats = Path(log_path, known.env)
    config = stats / "config.yml"
    if config.is_file():
        entry = read_run_yaml(config)
        if not isinstance(entry, dict):
            raise ValueError(f"{config}: not a plain rl_zoo3 run file (not a mapping)")
        _warn_named_code(check_config_entry(entry, str(config)), str(config))
    if (stats / "args.yml").is_file():
        read_run_yaml(stats / "args.yml")
    if Path(model_path).is_file():
        warn_pickle_once(model_path, "SB3 model zip")
    if (stats / "vecnormalize.pkl").is_file():
        warn_pickle_once(stats / "vecnormalize.pkl", "rl_zoo3 VecNormalize statistics")


def saved_env_kwargs(model_path: str | Path) -> dict[str, Any]:
    """The env keyword arguments a zoo run was trained with: its config's env_kwargs and EnvOptions
    wrapper, then its command line's env_kwargs (args.yml). ``model_path``: the run's ``<env id>.zip``, or one of
    its checkpoints (``rl_model_<steps>_steps.zip``: the run folder's one ``<env id>/`` settings folder is read),
    or a ``train-style --method td3`` run's ``model.zip`` (its ``progress.json``: the EnvOptions of its
    ``env_wrapper`` and its profile)."""

    run = Path(model_path).parent
    progress = run / "progress.json"
    if Path(model_path).name == "model.zip" and progress.is_file():
        return _train_style_env_kwargs(progress)
    env_id = Path(model_path).stem
    if not (run / env_id).is_dir():  # a checkpoint: its run's settings folder, if there is exactly one
        settings = [folder for folder in run.iterdir() if (folder / "config.yml").is_file()] if run.is_dir() else []
        if len(settings) == 1:
            env_id = settings[0].name
    kwargs: dict[str, Any] = {}
    entries: dict[str, Any] = {}
    config = run / env_id / "config.yml"
    if config.is_file():
        entries = dict(read_run_yaml(config))
        kwargs.update(entries.get("env_kwargs") or {})
    kwargs.update(_env_options(entries.get("env_wrapper")))
    args = run / env_id / "args.yml"
    if args.is_file():
        kwargs.update(dict(read_run_yaml(args)).get("env_kwargs") or {})
    return kwargs


def _env_options(env_wrapper: Any) -> dict[str, Any]:
    """The options of the EnvOptions wrapper in a config's ``env_wrapper`` list (none: {})."""
    options: dict[str, Any] = {}
    for wrapper in env_wrapper or []:
        for name, given in wrapper.items() if isinstance(wrapper, dict) else ():
            if normalise(name) == ENV_OPTIONS_WRAPPER:
                options.update({k: v for k, v in (given or {}).items() if v is not None})
    return options


def _train_style_env_kwargs(progress: Path) -> dict[str, Any]:
    try:
        state = json.loads(progress.read_text())
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{progress}: not a train-style progress file ({error})") from error
    kwargs = _env_options((state.get("settings") or {}).get("env_wrapper"))
    if state.get("profile") is not None:
        kwargs["profile"] = state["profile"]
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


def _warn_trained_agent_pickles(train_args: list[str]) -> None:
    """train ``-i``/``--resume``: the one-line warnings for the zip and the replay buffer rl_zoo3 will unpickle."""
    from npst3_gym.core.files import warn_pickle_once

    agent = _option(train_args, "-i", "--trained-agent")
    if agent is None or not Path(agent).is_file():
        return
    warn_pickle_once(agent, "SB3 model zip")
    buffer = Path(agent).parent / "replay_buffer.pkl"  # rl_zoo3 loads the one beside the agent
    if buffer.is_file():
        warn_pickle_once(buffer, "SB3 replay buffer")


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
        from npst3_gym.sb3.search import optimize, prepare_study

        try:
            trial_timeout, rest = _trial_timeout_argument(rest)
            heartbeat, fixed, train_args = _optimize_arguments(rest)
            # the tables and the study made here, once and safely, before rl_zoo3 (workers may start together)
            storage = prepare_study(
                str(_option(train_args, "--storage")), str(_option(train_args, "--study-name")), heartbeat
            )
        except ValueError as error:
            print(f"npst3_gym.zoo optimize: error: {error}", file=sys.stderr)
            return 2
        sys.argv = ["rl_zoo3.train", *train_args]
        optimize(heartbeat, fixed, storage=storage, trial_timeout_s=trial_timeout)
        return 0
    resume, every = None, 0
    try:
        if command == "train":
            resume, every, rest = _resume_arguments(rest)
        if command in ("train", "enjoy", "record_video"):
            check_command_line(_with_defaults(rest, "enjoy"))
        train_args = _with_defaults(rest, command)
        if command in ("enjoy", "record_video"):
            check_run_folder(train_args)
    except ValueError as error:
        print(f"npst3_gym.zoo {command}: error: {error}", file=sys.stderr)
        return 2
    sys.argv = [f"rl_zoo3.{command}", *train_args]
    if command == "train":
        _warn_trained_agent_pickles(train_args)
        _resumable_train(resume, every)
        return 0
    if command == "plot_train":
        try:
            _plot_train_to_file(out)
        except (RuntimeError, OSError, ValueError) as error:
            print(f"npst3_gym.zoo plot_train: error: {error}", file=sys.stderr)
            return 2
        return 0
    import yaml

    # rl_zoo3 reads run files with yaml.UnsafeLoader (enjoy, record_video, get_saved_hyperparams): the run loader
    # instead, whatever path it takes to them
    unsafe, yaml.UnsafeLoader = yaml.UnsafeLoader, run_loader()
    try:
        if command == "enjoy":
            from rl_zoo3.enjoy import enjoy

            enjoy()
        else:  # record_video is a script: run it here, where npst3_gym is already imported
            _quiet_moviepy()
            runpy.run_module("rl_zoo3.record_video", run_name="__main__", alter_sys=True)
    except yaml.YAMLError as error:  # a run file that check_run_folder did not see (rl_zoo3 found another)
        print(
            f"npst3_gym.zoo {command}: error: not a plain rl_zoo3 run file ({str(error).splitlines()[0]})",
            file=sys.stderr,
        )
        return 2
    finally:
        yaml.UnsafeLoader = unsafe
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
