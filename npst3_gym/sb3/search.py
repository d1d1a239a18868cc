"""The NPST3 TD3 search space and Optuna storages of ``python -m npst3_gym.sb3.zoo optimize`` (docs/scale.md).

rl_zoo3's ``train --optimize`` runs the search: it creates the study (``--storage``, ``--study-name``), asks its
sampler for each trial's hyperparameters (``rl_zoo3.hyperparams_opt.HYPERPARAMS_SAMPLER[algo]``), trains
``-n`` env steps and evaluates ``--n-evaluations`` times on ``--eval-episodes`` episodes (the mean return of
the last evaluation is the objective, maximised; ``--pruner median`` stops a trial whose evaluation is below
the median of the others' at the same step). :func:`optimize` runs it with these changes, all inside this
process:

- ``HYPERPARAMS_SAMPLER["td3"]`` samples :data:`SPACE` (and ``HYPERPARAMS_CONVERTER["td3"]`` reads it back
  for ``train --trial-id``, see :func:`register_converter`);
- the trial's env wrappers are sampled too (``RelativeToFollow``, and ``FlatObservation`` where ``n_steps`` >
  1): rl_zoo3 builds every trial's envs with the config's one wrapper, and gives every other sampled key to
  the TD3 constructor, so the sampled wrapper list is kept per trial (per thread, for ``--n-jobs``) and used
  by that trial's envs;
- the evaluation env never has ``RelativeToFollow``: every trial is scored on the env's own reward, so that
  returns compare across trials (within one study: the style is fixed);
- the sampler is seeded from the OS, not from ``--seed``: workers started with the same ``--seed`` (the
  wrapper's default is :data:`STUDY_SEED`, so that every trial trains and is evaluated on the same content
  sequence) would otherwise propose the same parameters;
- the study's storage is opened by :func:`open_storage` (rl_zoo3 gives a URL string to Optuna): a journal
  file for a ``.log`` path, as rl_zoo3 does, and otherwise an ``RDBStorage`` with a heartbeat, so that a
  trial whose worker died is failed by the next worker instead of staying RUNNING for ever.
"""

from __future__ import annotations

import contextlib
import copy
import math
import re
import threading
import time
import warnings
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from npst3_gym.envs.wrappers import entry_items, wrapper_entries
from npst3_gym.sb3.hyperparams.td3 import CPU, FLAT_OBSERVATION, RELATIVE_TO_FOLLOW, REWARD_CRITIC_SETUP

if TYPE_CHECKING:
    import optuna


@dataclass(frozen=True)
class FloatRange:
    """A float searched in ``[low, high]`` (``log``: uniformly in log space)."""

    low: float
    high: float
    log: bool = False


#: The search space: trial parameter name -> a float range, or the choices of a categorical.
SPACE: dict[str, FloatRange | tuple[Any, ...]] = {
    "learning_rate": FloatRange(1e-4, 3e-3, log=True),  # the critic's Adam step size (CPU profile: 1e-3)
    "actor_lr_scale": FloatRange(0.01, 1.0, log=True),  # the actor's step size / the critic's (CPU: 1)
    "batch_size": (64, 128, 256, 512, 1024),  # transitions per update (CPU: 256)
    "tau": FloatRange(0.001, 0.05, log=True),  # Polyak coefficient of the target networks (CPU: 0.005)
    "noise_std": FloatRange(0.02, 0.4),  # exploration noise std, in units of AR = 30 mm (CPU: 0.1)
    "target_policy_noise": FloatRange(0.02, 0.3),  # units of AR (CPU: 0.2); its clip is TARGET_NOISE_CLIP x it
    "gradient_steps": (1, 2, 4),  # updates per env step (CPU: 1)
    "gamma": (0.9, 0.95, 0.98, 0.99),  # per env step; an episode is 49 steps (CPU: 0.99)
    "n_steps": (1, 5, 10),  # n-step returns; > 1 adds the FlatObservation wrapper (CPU: 1)
    "relative": (False, True),  # train on RelativeToFollow's reward (the return over following's)
    "afterstate_critic": (False, True),  # the critic judges the afterstate (NPST3Policy's afterstate_critic)
    "loss_features": (False, True),  # the encoder's features as inputs (TwinConvExtractor's loss_features)
    # the critic computes the known step reward (NPST3Policy's reward_critic; it judges the afterstate itself, and
    # it computes the env's own reward, so a trial with it trains without RelativeToFollow whatever ``relative`` says)
    "reward_critic": (False, True),
}
#: The value of a parameter added to :data:`SPACE` after a study began, for that study's earlier trials.
ADDED_LATER: dict[str, Any] = {"reward_critic": False}
#: ``target_noise_clip`` / ``target_policy_noise`` (the CPU profile's 0.5 / 0.2).
TARGET_NOISE_CLIP = 2.5
#: The default ``--seed`` of ``optimize``: the training and evaluation envs of every trial draw the same
#: contents (their RNG seeded with it), so trials are compared on the same episodes.
STUDY_SEED = 0
#: The default heartbeat of a database storage (s): a RUNNING trial whose worker has not written for
#: twice as long is failed by the next worker that starts a trial (``--heartbeat``; 0: none).
HEARTBEAT_S = 60


def suggest(trial: optuna.Trial) -> dict[str, Any]:
    """A trial's parameters drawn from :data:`SPACE` (the names are :data:`SPACE`'s)."""
    params: dict[str, Any] = {}
    for name, domain in SPACE.items():
        if isinstance(domain, FloatRange):
            params[name] = trial.suggest_float(name, domain.low, domain.high, log=domain.log)
        else:
            params[name] = trial.suggest_categorical(name, list(domain))
    return params


def parse_fixed(items: list[str]) -> dict[str, Any]:
    """``--fix NAME=VALUE`` items as the trial parameters they pin (e.g. ``batch_size=256``, ``relative=true``):
    each a name of :data:`SPACE` given once, a float in its range or one of a categorical's choices."""
    fixed: dict[str, Any] = {}
    for item in items:
        name, sep, text = item.partition("=")
        if not sep or name not in SPACE:
            raise ValueError(f"--fix {item!r}: give NAME=VALUE with NAME one of {', '.join(SPACE)}")
        if name in fixed:
            raise ValueError(f"--fix {name} is given twice")
        domain = SPACE[name]
        if isinstance(domain, FloatRange):
            try:
                value: Any = float(text)
            except ValueError:
                raise ValueError(f"--fix {item!r}: {text!r} is not a number") from None
            if not (math.isfinite(value) and domain.low <= value <= domain.high):
                raise ValueError(f"--fix {item!r}: outside the space's [{domain.low}, {domain.high}]")
        else:
            by_text = {str(choice).lower(): choice for choice in domain}
            if text.lower() not in by_text:
                raise ValueError(f"--fix {item!r}: choose one of {', '.join(str(c).lower() for c in domain)}")
            value = by_text[text.lower()]
        fixed[name] = value
    return fixed


def check_params(params: Mapping[str, Any]) -> dict[str, Any]:
    """A stored trial's parameters, checked against :data:`SPACE` (each present, a float finite and in its
    range, a categorical one of its choices): a study from elsewhere yields only values of this space."""
    checked: dict[str, Any] = {}
    for name, domain in SPACE.items():
        if name not in params and name not in ADDED_LATER:
            raise ValueError(f"trial parameter {name!r} is missing: not a study of this search space")
        value = params.get(name, ADDED_LATER.get(name))
        if isinstance(domain, FloatRange):
            number = float(value)
            if not (math.isfinite(number) and domain.low <= number <= domain.high):
                raise ValueError(f"trial parameter {name}={value!r} is outside [{domain.low}, {domain.high}]")
            checked[name] = number
        else:
            if value not in domain or type(value) is not type(domain[0]):
                raise ValueError(f"trial parameter {name}={value!r} is not one of {list(domain)}")
            checked[name] = value
    return checked


def lever_wrappers(base: Any, relative: bool, flat: bool) -> list[Any]:
    """A zoo config's ``env_wrapper`` list without ``RelativeToFollow`` and ``FlatObservation``, then those asked
    for (``FlatObservation`` last, as TD3's ``n_steps`` needs)."""
    items = entry_items(base)
    names = [name for name, _ in wrapper_entries(items)]
    levers = (RELATIVE_TO_FOLLOW, FLAT_OBSERVATION)
    kept = [copy.deepcopy(item) for item, name in zip(items, names, strict=True) if name not in levers]
    return [*kept, *([RELATIVE_TO_FOLLOW] if relative else []), *([FLAT_OBSERVATION] if flat else [])]


def trial_env_wrappers(wrappers: list[Any], eval_env: bool) -> list[Any]:
    """A trial's wrappers for its training env, or for its evaluation env: without ``RelativeToFollow``, so that
    every trial is scored on the env's own reward."""
    return [item for item in wrappers if item != RELATIVE_TO_FOLLOW] if eval_env else list(wrappers)


def with_callback(callback: Any, name: str) -> Any:
    """A zoo config's ``callback`` entry (None, a name, a mapping or a list of them: the format of ``env_wrapper``)
    with ``name`` added if absent."""
    if name in (entry for entry, _ in wrapper_entries(callback)):
        return callback
    return [*entry_items(callback), name]


def trial_hyperparams(params: Mapping[str, Any], base: Mapping[str, Any]) -> dict[str, Any]:
    """The zoo config keys a trial sets (YAML-ready), on top of the config entry ``base``: its ``policy_kwargs``
    (preset kept; ``actor_lr_scale``, ``afterstate_critic``, ``reward_critic`` and ``loss_features`` set), its
    ``env_wrapper`` (the levers replaced) and, with the reward critic, its ``callback`` (RewardCriticSetup
    added) are merged."""
    p = check_params(params)
    reward_critic = p["reward_critic"]
    policy_kwargs = base.get("policy_kwargs") or {}
    if not isinstance(policy_kwargs, Mapping):
        raise ValueError(f"the config's policy_kwargs must be a mapping to add actor_lr_scale; got {policy_kwargs!r}")
    trial: dict[str, Any] = {
        "learning_rate": p["learning_rate"],
        "batch_size": p["batch_size"],
        "tau": p["tau"],
        "gamma": p["gamma"],
        "gradient_steps": p["gradient_steps"],
        "noise_type": "normal",
        "noise_std": p["noise_std"],
        "target_policy_noise": p["target_policy_noise"],
        "target_noise_clip": TARGET_NOISE_CLIP * p["target_policy_noise"],
        "n_steps": p["n_steps"],
        "policy_kwargs": {
            **dict(policy_kwargs),
            "actor_lr_scale": p["actor_lr_scale"],
            "afterstate_critic": p["afterstate_critic"],
            "reward_critic": reward_critic,
            "features_extractor_kwargs": {
                **dict(policy_kwargs.get("features_extractor_kwargs") or {}),
                "loss_features": p["loss_features"],
            },
        },
        "env_wrapper": lever_wrappers(
            base.get("env_wrapper"), relative=p["relative"] and not reward_critic, flat=p["n_steps"] > 1
        ),
    }
    if reward_critic:
        trial["callback"] = with_callback(base.get("callback"), REWARD_CRITIC_SETUP)
    return trial


def _slug(text: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", text).strip("_.") or "study"


def default_study_name(env_id: str, style: str) -> str:
    """``<env id>-<style>`` (a style file: its stem), e.g. ``NPST3-Point-v0-calm``: one study per env and style."""
    return f"{_slug(env_id)}-{_slug(Path(str(style)).stem)}"


def default_storage(log_folder: str | Path, study_name: str) -> str:
    """The embedded storage of a study: the journal file ``<log folder>/optuna/<study>.log``."""
    return str(Path(log_folder, "optuna", f"{study_name}.log"))


def open_storage(storage: str, heartbeat_s: int | None = None) -> optuna.storages.BaseStorage:
    """An Optuna storage: a path ending in ``.log`` is a journal file (JSON lines, appended under a file lock:
    the processes of one machine share it; its folder is made), anything else a database URL
    (``sqlite:///file.db``, ``postgresql+psycopg://user@host:port/db``) with a heartbeat every
    ``heartbeat_s`` seconds (None or 0: none; the journal file has no heartbeat)."""
    import optuna

    if storage.endswith(".log"):
        Path(storage).parent.mkdir(parents=True, exist_ok=True)
        from optuna.storages.journal import JournalFileBackend

        return optuna.storages.JournalStorage(JournalFileBackend(storage))
    if not heartbeat_s:
        return optuna.storages.RDBStorage(storage)
    with warnings.catch_warnings():  # the heartbeat is "experimental" in Optuna 5.1
        warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
        return optuna.storages.RDBStorage(storage, heartbeat_interval=heartbeat_s)


#: The PostgreSQL advisory lock (a 64-bit key; any fixed number) that serialises schema and study creation.
SCHEMA_LOCK_KEY = 0x4E50535433_0001
#: Attempts at creating the schema and study on a database without advisory locks (SQLite, MySQL, ...).
CREATE_ATTEMPTS = 5


def prepare_study(storage: str, study_name: str, heartbeat_s: int | None = None) -> optuna.storages.BaseStorage:
    """The opened storage of ``study_name`` (see :func:`open_storage`), its tables and the study made if absent
    (direction: maximize), safe when several workers start at once on a fresh database: on PostgreSQL under an
    advisory lock (Optuna's own table creation races: two workers both create ``alembic_version``), elsewhere with
    a few retries.

    Raises:
        ValueError: a storage that cannot be opened (an unreachable server, a read-only folder, an unknown
            dialect or driver), with a one-line reason.
    """
    import optuna
    from sqlalchemy.exc import DBAPIError, SQLAlchemyError

    def create() -> optuna.storages.BaseStorage:
        opened = open_storage(storage, heartbeat_s)
        optuna.create_study(storage=opened, study_name=study_name, direction="maximize", load_if_exists=True)
        return opened

    try:
        if storage.endswith(".log"):  # the journal file: appended under a file lock
            return create()
        from sqlalchemy.engine import make_url

        if make_url(storage).get_backend_name() == "postgresql":
            with _advisory_lock(storage):
                return create()
        attempt = 1
        while True:
            try:
                return create()
            except DBAPIError:  # from the database (a concurrent CREATE TABLE); not a bad URL or a missing driver
                if attempt >= CREATE_ATTEMPTS:
                    raise
                time.sleep(0.2 * attempt)  # the other worker's CREATE TABLE ends
                attempt += 1
    except (SQLAlchemyError, OSError, ImportError, ValueError) as error:
        reason = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        raise ValueError(
            f"--storage {storage}: cannot open it ({reason}); give a journal file path ending in .log in a writable "
            "folder, or a reachable database URL such as postgresql+psycopg://USER@HOST:PORT/DB (docs/scale.md)"
        ) from None


@contextlib.contextmanager
def _advisory_lock(url: str) -> Iterator[None]:
    """PostgreSQL's session advisory lock :data:`SCHEMA_LOCK_KEY`, held on a connection of its own."""
    from sqlalchemy import create_engine, text
    from sqlalchemy.pool import NullPool

    engine = create_engine(url, poolclass=NullPool)
    try:
        with engine.connect() as connection:
            connection.execute(text("SELECT pg_advisory_lock(:key)"), {"key": SCHEMA_LOCK_KEY})
            connection.commit()
            try:
                yield
            finally:
                connection.execute(text("SELECT pg_advisory_unlock(:key)"), {"key": SCHEMA_LOCK_KEY})
                connection.commit()
    finally:
        engine.dispose()


class TrialTimeout(Exception):
    """A trial ran past ``--trial-timeout``: raised from its training callback, turned into a pruned trial."""

    def __init__(self, spent_s: float, limit_s: float) -> None:
        super().__init__(f"trial stopped after {spent_s:.1f} s (--trial-timeout {limit_s:g})")
        self.spent_s = spent_s
        self.limit_s = limit_s


#: Optuna's ``Study.best_trial`` error for a study without a completed trial (rl_zoo3 asks for it at the end).
NO_COMPLETE_TRIAL = "No trials are completed yet."
#: How a zoo config's ``callback`` list names :func:`trial_time_limit` (rl_zoo3 builds it per trial).
TIME_LIMIT = "npst3_gym.sb3.search.trial_time_limit"


def trial_time_limit(seconds: float, clock: Callable[[], float] = time.monotonic) -> Any:
    """An SB3 callback that raises :class:`TrialTimeout` at the first env step after ``seconds`` of wall clock
    (``clock``, in s) since it was made (rl_zoo3 makes a trial's callbacks when the trial starts training)."""
    from stable_baselines3.common.callbacks import BaseCallback

    class TrialTimeLimit(BaseCallback):
        def __init__(self) -> None:
            super().__init__()
            self.start_s = clock()

        def _on_step(self) -> bool:
            spent = clock() - self.start_s
            if spent > seconds:
                raise TrialTimeout(spent, seconds)
            return True

    return TrialTimeLimit()


def trial_seconds(trial: optuna.trial.FrozenTrial) -> float | None:
    """The wall-clock seconds a finished trial ran (None while it runs)."""
    if trial.datetime_start is None or trial.datetime_complete is None:
        return None
    return (trial.datetime_complete - trial.datetime_start).total_seconds()


def slowest_trial_line(study: optuna.Study) -> str:
    """One line of a study's summary: its slowest finished trial (number, state, seconds), or that none finished."""
    timed = [
        (seconds, trial) for trial in study.get_trials(deepcopy=False) if (seconds := trial_seconds(trial)) is not None
    ]
    if not timed:
        return "Slowest trial: none finished yet"
    seconds, trial = max(timed, key=lambda pair: pair[0])
    return f"Slowest trial: {trial.number} ({trial.state.name}), {seconds:.1f} s"


def load_study(storage: str, study_name: str) -> optuna.Study:
    """An existing study (a journal file that does not exist is an error, not a new empty study)."""
    import optuna

    if storage.endswith(".log") and not Path(storage).is_file():
        raise FileNotFoundError(f"no study journal {storage} (run optimize first, or give --storage)")
    return optuna.load_study(study_name=study_name, storage=open_storage(storage))


def trial_entry(
    storage: str, study_name: str, base: Mapping[str, Any], trial_number: int | None = None
) -> tuple[dict[str, Any], optuna.trial.FrozenTrial]:
    """A full zoo config entry: ``base`` with the best trial's (or trial ``trial_number``'s) hyperparameters."""
    study = load_study(storage, study_name)
    if trial_number is None:
        trial = study.best_trial
    else:
        trials = {trial.number: trial for trial in study.trials}
        if trial_number not in trials:
            raise ValueError(f"study {study_name} has no trial {trial_number} (it has {len(trials)})")
        trial = trials[trial_number]
    return {**copy.deepcopy(dict(base)), **trial_hyperparams(trial.params, base)}, trial


def register_converter() -> None:
    """rl_zoo3's ``train --storage S --study-name N --trial-id K`` reads a trial of this space (on the CPU
    profile's policy preset and env wrappers) instead of failing on rl_zoo3's own TD3 parameter names."""
    from rl_zoo3 import hyperparams_opt

    def convert(sampled_params: dict[str, Any]) -> dict[str, Any]:
        return trial_hyperparams(sampled_params, CPU)

    hyperparams_opt.HYPERPARAMS_CONVERTER["td3"] = convert


def optimize(
    heartbeat_s: int | None,
    fixed: Mapping[str, Any] | None = None,
    storage: optuna.storages.BaseStorage | None = None,
    trial_timeout_s: float = 0.0,
) -> None:
    """rl_zoo3's ``train`` (``sys.argv`` holds its arguments, ``--optimize`` among them) with this search space,
    the sampled wrappers, the plain-reward evaluation env, an OS-seeded sampler and the storage ``storage`` (from
    :func:`prepare_study`; None: :func:`open_storage` of ``--storage``). ``fixed`` (from :func:`parse_fixed`) pins
    some parameters of every trial of this worker (Optuna's ``PartialFixedSampler``): they are stored in each
    trial's parameters like sampled ones. ``trial_timeout_s`` > 0 stops a trial's training after that many seconds
    (wall clock, checked every env step): the trial is pruned, with its seconds in the user attribute
    ``timed_out_s``. The summary ends with the slowest trial's seconds (:func:`slowest_trial_line`)."""
    import optuna
    import rl_zoo3.train
    from rl_zoo3 import hyperparams_opt
    from rl_zoo3.exp_manager import ExperimentManager
    from rl_zoo3.utils import get_wrapper_class

    from npst3_gym.sb3.noise import action_noise

    local = threading.local()  # the running trial's wrappers (Optuna runs --n-jobs trials in threads)

    class SearchExperimentManager(ExperimentManager):
        def __init__(self, *args: Any, **kwargs: Any) -> None:
            self.config_entry: dict[str, Any] = {}
            super().__init__(*args, **kwargs)
            hyperparams_opt.HYPERPARAMS_SAMPLER["td3"] = self.sample_td3

        @property
        def env_wrapper(self) -> Any:
            return getattr(local, "env_wrapper", None) or self._config_env_wrapper

        @env_wrapper.setter
        def env_wrapper(self, value: Any) -> None:
            self._config_env_wrapper = value

        def read_hyperparameters(self) -> tuple[dict[str, Any], dict[str, Any]]:
            hyperparams, saved = super().read_hyperparameters()
            self.config_entry = copy.deepcopy(dict(hyperparams))
            return hyperparams, saved

        def sample_td3(
            self, trial: optuna.Trial, n_actions: int, n_envs: int, additional_args: dict[Any, Any]
        ) -> dict[str, Any]:
            """rl_zoo3's sampler call: the TD3 keyword arguments of a trial (its wrappers kept for its envs)."""
            base = {**self.config_entry, "policy_kwargs": self._hyperparams.get("policy_kwargs") or {}}
            hyperparams = trial_hyperparams(suggest(trial), base)
            local.wrappers = hyperparams.pop("env_wrapper")
            hyperparams.pop("callback", None)
            # rl_zoo3 runs the config's callbacks in every trial: a reward critic needs its setup among them (it is a
            # no-op for the other critics)
            self.specified_callbacks = with_callback(self.specified_callbacks, REWARD_CRITIC_SETUP)
            named = [name for name, _ in wrapper_entries(self.specified_callbacks)]
            if trial_timeout_s > 0 and TIME_LIMIT not in named:
                self.specified_callbacks = [*entry_items(self.specified_callbacks), time_limit]
            std = hyperparams.pop("noise_std")
            hyperparams["action_noise"] = action_noise(hyperparams.pop("noise_type"), std, n_actions)
            return hyperparams

        def create_envs(self, n_envs: int, eval_env: bool = False, no_log: bool = False) -> Any:
            wrappers = getattr(local, "wrappers", None)
            if wrappers is None:
                return super().create_envs(n_envs, eval_env=eval_env, no_log=no_log)
            local.env_wrapper = get_wrapper_class({"env_wrapper": trial_env_wrappers(wrappers, eval_env)})
            try:
                return super().create_envs(n_envs, eval_env=eval_env, no_log=no_log)
            finally:
                local.env_wrapper = None

        def objective(self, trial: optuna.Trial) -> float:
            try:
                return float(super().objective(trial))
            except TrialTimeout as stopped:  # rl_zoo3 closed the trial's envs on the way out
                print(f"Trial {trial.number} pruned: {stopped}", flush=True)
                trial.set_user_attr("timed_out_s", round(stopped.spent_s, 3))
                raise optuna.TrialPruned(str(stopped)) from None
            finally:
                local.wrappers = None

        def _create_sampler(self, sampler_method: str) -> Any:
            seed, self.seed = self.seed, None  # type: ignore[assignment]
            try:
                sampler = super()._create_sampler(sampler_method)
            finally:
                self.seed = seed
            if not fixed:
                return sampler
            with warnings.catch_warnings():  # "experimental" since Optuna 2.4, and still in 5.1
                warnings.simplefilter("ignore", optuna.exceptions.ExperimentalWarning)
                return optuna.samplers.PartialFixedSampler(dict(fixed), sampler)

        def hyperparameters_optimization(self) -> None:
            if self.storage is None:
                raise ValueError("optimize needs a storage (the zoo wrapper gives one)")
            opened = open_storage(self.storage, heartbeat_s) if storage is None else storage
            print(f"Optuna study {self.study_name} in {self.storage}")
            create = optuna.create_study

            def create_study(*args: Any, **kwargs: Any) -> optuna.Study:
                return create(*args, **{**kwargs, "storage": opened})

            optuna.create_study = create_study  # rl_zoo3 would give Optuna the URL (no heartbeat)
            try:
                super().hyperparameters_optimization()
            except ValueError as error:  # rl_zoo3 asks for the best trial: none when every trial was pruned or failed
                study = optuna.load_study(study_name=str(self.study_name), storage=opened)
                complete = study.get_trials(deepcopy=False, states=(optuna.trial.TrialState.COMPLETE,))
                if complete or str(error) != NO_COMPLETE_TRIAL:  # another error (an objective's) propagates
                    raise
                print(f"No trial of study {self.study_name} completed ({len(study.trials)} pruned, failed or running)")
            finally:
                optuna.create_study = create
            print(slowest_trial_line(optuna.load_study(study_name=str(self.study_name), storage=opened)))

    time_limit = {TIME_LIMIT: {"seconds": float(trial_timeout_s)}}
    register_converter()
    rl_zoo3.train.ExperimentManager = SearchExperimentManager  # type: ignore[misc]
    rl_zoo3.train.train()
