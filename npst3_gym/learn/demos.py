"""Demonstrations in TD3's replay buffer: the direct optimiser's transitions, each stored with the env's own reward.

TD3 is off-policy: it learns from any transition in its replay buffer. The direct optimiser
(:func:`npst3_gym.learn.optimize.optimize_windows`, about 0.3 s a window) finds the steps coordinated over
the whole window that exploration noise around the actor's action does not find. This module steps the
*real* env (the training env's twin: the same core, options and wrappers) with the optimiser's points, so
every stored observation, reward, next observation and done is exactly what the env gives:

- :func:`optimiser_episodes`: whole optimised episodes on training contents;
- :func:`dagger_relabels`: the actor's own episodes on new contents, and from the states it reached after
  ``prefixes`` samples the optimiser's best continuation (``optimize_windows(prefix_mm=..., prefix_samples=...)``),
  only the continuation's transitions stored;
- :class:`DemoCallback` (a zoo config's ``callback:``): fills the buffer before learning starts, optionally
  clones the actor on the demonstrations (a warm start), and optionally adds DAgger relabels alongside
  learning. With ``demo_share`` it swaps the model's buffer for a :class:`DemoReplayBuffer`, which keeps the
  demonstrations apart (never overwritten by the actor's data) and draws that share of every batch from them
  (decaying linearly to 0 over ``demo_decay_updates`` updates, if given); without it the demonstrations go
  into the model's own buffer and age out as it fills (first in, first out).

SB3's TD3 is unchanged: only the buffer's contents (and, with ``demo_share``, its sampling) differ. A point
the env cannot reach in one action (beyond +-AR of the content in residual mode) is clipped, and the env's
reward of what it did is stored. On a robot the optimiser's points are commanded and the executed motion
is what the env rewards.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import gymnasium as gym
import numpy as np
import torch
from numpy.typing import NDArray
from stable_baselines3.common.buffers import DictReplayBuffer, NStepReplayBuffer, ReplayBuffer
from stable_baselines3.common.callbacks import BaseCallback

from npst3_gym.core.content import cloning_seed, training_contents
from npst3_gym.core.motion import ACTION_BOUND_MM, WINDOW_SAMPLES
from npst3_gym.core.names import OPTIMIZE_ITERATIONS
from npst3_gym.envs.core import NPST3Env
from npst3_gym.learn.optimize import optimize_windows

#: Content seeds of the demonstrations: round 0 the whole optimised episodes, round ``DAGGER_ROUND + k`` the
#: k-th batch of DAgger relabels (:func:`npst3_gym.core.content.cloning_seed`), apart from train-style's clone rounds.
DAGGER_ROUND = 100
#: Samples of the actor's own motion kept before the optimiser continues (as train-style's DAgger rounds).
DEFAULT_PREFIXES = (8, 20, 32)


@dataclass
class DemoStats:
    """What the demonstrations cost and hold: counts, the optimiser's and the env's seconds, mean env return."""

    episodes: int = 0
    transitions: int = 0
    optimiser_s: float = 0.0
    env_s: float = 0.0
    returns: list[float] = field(default_factory=list)

    def merge(self, other: DemoStats) -> None:
        self.episodes += other.episodes
        self.transitions += other.transitions
        self.optimiser_s += other.optimiser_s
        self.env_s += other.env_s
        self.returns.extend(other.returns)

    def summary(self) -> dict[str, float]:
        """The counts and seconds, and the mean env return of the stored transitions' episodes (from their
        first stored step)."""
        return {
            "episodes": self.episodes,
            "transitions": self.transitions,
            "optimiser_s": round(self.optimiser_s, 2),
            "env_s": round(self.env_s, 2),
            "mean_return": float(np.mean(self.returns)) if self.returns else float("nan"),
        }


@dataclass
class Transitions:
    """Stored transitions' observations and actions (what :func:`clone_actor` regresses)."""

    observations: list[Any] = field(default_factory=list)
    actions: list[NDArray[np.float32]] = field(default_factory=list)

    def extend(self, other: Transitions) -> None:
        self.observations.extend(other.observations)
        self.actions.extend(other.actions)

    def __len__(self) -> int:
        return len(self.actions)


# ----------------------------------------------------------------------------- the env
#: Wrappers a twin env leaves out: SB3's Monitor (episode statistics of the training env only), Gymnasium's
#: checks, the time limit (an NPST3 episode ends at 49 steps by itself) and EnvOptions (set on the twin's core).
_SKIPPED_WRAPPERS = frozenset({"Monitor", "OrderEnforcing", "PassiveEnvChecker", "TimeLimit", "EnvOptions"})
#: Wrappers without arguments that a twin env applies again, in order.
_REBUILT_WRAPPERS = frozenset({"FlatObservation", "RelativeToFollow"})


def twin_env(env: Any) -> gym.Env[Any, Any]:
    """A new env built as ``env`` is (an NPST3 env, a wrapper of one or an SB3 VecEnv of one env): the core with
    the same constructor arguments and options, and the same observation and reward wrappers; what the
    demonstrations step, so the training env's episode is left as it is.

    Raises:
        ValueError: a VecEnv of more than one env or one that is not a plain list of envs (DummyVecEnv), a
            VecNormalize (its rewards are not the env's), or a wrapper this cannot rebuild.
    """
    if hasattr(env, "num_envs"):  # an SB3 VecEnv
        if type(env).__name__ == "VecNormalize" or hasattr(env, "obs_rms"):
            raise ValueError("demonstrations store the env's own reward: VecNormalize is not supported")
        if env.num_envs != 1 or not hasattr(env, "envs"):
            raise ValueError(
                f"demonstrations need a DummyVecEnv of one env (n_envs 1); got {type(env).__name__} of {env.num_envs}"
            )
        env = env.envs[0]
    chain: list[type] = []
    layer = env
    while isinstance(layer, gym.Wrapper):
        chain.append(type(layer))
        layer = layer.env
    core = layer
    if not isinstance(core, NPST3Env):
        raise ValueError(f"demonstrations are for NPST3 envs; got {type(core).__name__}")
    unknown = [w.__name__ for w in chain if _kind(w) is None]
    if unknown:
        raise ValueError(
            f"cannot rebuild the wrapper(s) {unknown} for demonstrations; "
            f"supported: {sorted(_SKIPPED_WRAPPERS | _REBUILT_WRAPPERS)}"
        )
    arguments: tuple[Any, ...] = core._ezpickle_args  # EzPickle keeps the constructor's arguments
    keywords: dict[str, Any] = core._ezpickle_kwargs
    twin = type(core)(*arguments, **keywords)
    twin.set_options(action_mode=core.action_mode, time_feature=core.time_feature)
    rebuilt: gym.Env[Any, Any] = twin
    for wrapper in reversed(chain):
        if _kind(wrapper) == "rebuilt":
            rebuilt = wrapper(rebuilt)
    return rebuilt


def _kind(wrapper: type) -> str | None:
    """``"skipped"`` or ``"rebuilt"`` for a wrapper class a twin env handles (by itself or a base class's name:
    rl_zoo3's PatchedTimeLimit is a TimeLimit), else None."""
    names = {base.__name__ for base in wrapper.__mro__}
    if wrapper.__name__ in _REBUILT_WRAPPERS:
        return "rebuilt"
    return "skipped" if names & _SKIPPED_WRAPPERS else None


def _core(env: gym.Env[Any, Any]) -> NPST3Env:
    core = env.unwrapped
    if not isinstance(core, NPST3Env):
        raise ValueError(f"demonstrations are for NPST3 envs; got {type(core).__name__}")
    return core


def point_action(core: NPST3Env, target_mm: NDArray[np.float64]) -> NDArray[np.float32]:
    """The action (clipped to [-1, 1]) that commands ``target_mm`` as the env's next point, in its action mode."""
    n = core.generated_mm.shape[0]
    base = core.content_mm[n] if core.action_mode == "residual" else core.generated_mm[-1]
    return np.clip((np.asarray(target_mm) - base) / ACTION_BOUND_MM, -1.0, 1.0).astype(np.float32)


def _batched(observation: Any) -> Any:
    if isinstance(observation, dict):
        return {key: np.asarray(value)[None] for key, value in observation.items()}
    return np.asarray(observation)[None]


def run_episode(
    env: gym.Env[Any, Any],
    buffer: Any,
    content_mm: NDArray[np.float64],
    targets_mm: NDArray[np.float64],
    *,
    prefix_actions: NDArray[np.float32] | None = None,
) -> tuple[Transitions, float]:
    """One episode of ``env`` on ``content_mm``: the ``prefix_actions`` first (not stored), then the actions that
    command ``targets_mm[n]`` at step n, each such transition added to ``buffer`` (its ``add_demo`` if it has one)
    as the env gives it. Returns the stored transitions and their summed env reward."""
    if getattr(buffer, "n_envs", 1) != 1:
        raise ValueError(f"demonstrations need a replay buffer of one env; this one has {buffer.n_envs}")
    space = env.action_space
    if not (isinstance(space, gym.spaces.Box) and np.all(space.low == -1.0) and np.all(space.high == 1.0)):
        raise ValueError("demonstrations need the NPST3 action space, a Box in [-1, 1]")
    add = getattr(buffer, "add_demo", buffer.add)
    core = _core(env)
    observation, _ = env.reset(options={"content": content_mm})
    fixed = 0 if prefix_actions is None else len(prefix_actions)
    stored, total = Transitions(), 0.0
    for step in range(WINDOW_SAMPLES - 1):
        if step < fixed:
            assert prefix_actions is not None
            action = np.asarray(prefix_actions[step], dtype=np.float32)
        else:
            action = point_action(core, targets_mm[step + 1])
        next_observation, reward, terminated, truncated, _ = env.step(action)
        if step >= fixed:
            done = bool(terminated or truncated)
            infos = [{"TimeLimit.truncated": bool(truncated and not terminated)}]
            add(
                _batched(observation),
                _batched(next_observation),
                action[None],
                np.array([reward]),
                np.array([done]),
                infos,
            )
            stored.observations.append(observation)
            stored.actions.append(action)
            total += float(reward)
        observation = next_observation
        if terminated or truncated:
            break
    return stored, total


def _optimise(core: NPST3Env, contents: NDArray[np.float64], iterations: int, **prefix: Any) -> tuple[Any, float]:
    started = time.perf_counter()
    result = optimize_windows(
        contents, core.style_mm, weights=core.weights, options=core.loss_options, iterations=iterations, **prefix
    )
    return result.generated_mm, time.perf_counter() - started


def optimiser_episodes(
    env: gym.Env[Any, Any],
    buffer: Any,
    contents_mm: NDArray[np.float64],
    *,
    iterations: int = OPTIMIZE_ITERATIONS,
) -> tuple[Transitions, DemoStats]:
    """Whole optimised episodes: the optimiser's motion for each content (B, 50, 3) mm under the env's loss,
    stepped through ``env`` and stored in ``buffer`` (49 transitions each)."""
    core = _core(env)
    contents = np.asarray(contents_mm, dtype=np.float64).reshape(-1, WINDOW_SAMPLES, 3)
    targets, seconds = _optimise(core, contents, iterations)
    stats, transitions = DemoStats(optimiser_s=seconds), Transitions()
    started = time.perf_counter()
    for content, target in zip(contents, targets, strict=True):
        stored, total = run_episode(env, buffer, content, target)
        transitions.extend(stored)
        stats.episodes += 1
        stats.transitions += len(stored)
        stats.returns.append(total)
    stats.env_s = time.perf_counter() - started
    return transitions, stats


def dagger_relabels(
    env: gym.Env[Any, Any],
    buffer: Any,
    model: Any,
    contents_mm: NDArray[np.float64],
    *,
    prefixes: Sequence[int] = DEFAULT_PREFIXES,
    iterations: int = OPTIMIZE_ITERATIONS,
) -> tuple[Transitions, DemoStats]:
    """DAgger relabels: ``model``'s actor (deterministic) runs an episode on each content; from the state it
    reached after each of ``prefixes`` samples (1..48) the optimiser continues best, and those continuations'
    transitions (50 - k each) are stored in ``buffer``."""
    if not prefixes or any(not 1 <= int(k) < WINDOW_SAMPLES - 1 for k in prefixes):
        raise ValueError(f"prefixes must be sample counts in 1..{WINDOW_SAMPLES - 2}; got {list(prefixes)}")
    core = _core(env)
    contents = np.asarray(contents_mm, dtype=np.float64).reshape(-1, WINDOW_SAMPLES, 3)
    started = time.perf_counter()
    visited, taken = [], []
    for content in contents:
        observation, _ = env.reset(options={"content": content})
        actions = []
        for _ in range(WINDOW_SAMPLES - 1):
            action, _ = model.predict(observation, deterministic=True)
            actions.append(np.asarray(action, dtype=np.float32))
            observation, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                break
        visited.append(core.generated_mm)
        taken.append(np.stack(actions))
    env_s = time.perf_counter() - started
    counts = np.asarray(list(prefixes), dtype=np.int64)
    repeated = np.repeat(contents, len(counts), axis=0)
    targets, seconds = _optimise(
        core,
        repeated,
        iterations,
        prefix_mm=np.repeat(np.stack(visited), len(counts), axis=0),
        prefix_samples=np.tile(counts, len(contents)),
    )
    stats, transitions = DemoStats(optimiser_s=seconds), Transitions()
    started = time.perf_counter()
    for index, (content, target) in enumerate(zip(repeated, targets, strict=True)):
        k = int(counts[index % len(counts)])
        stored, total = run_episode(env, buffer, content, target, prefix_actions=taken[index // len(counts)][: k - 1])
        transitions.extend(stored)
        stats.episodes += 1
        stats.transitions += len(stored)
        stats.returns.append(total)
    stats.env_s = env_s + time.perf_counter() - started
    return transitions, stats


def clone_actor(
    model: Any, data: Transitions, *, epochs: int = 20, batch_size: int = 256, seed: int = 0
) -> list[float]:
    """Behaviour cloning of ``model``'s actor on stored transitions (MSE on the actions, Adam at the actor's
    rate), then its target copied: the warm start. An :class:`~npst3_gym.sb3.policies.AnchoredActor` has its
    anchor cloned (its correction then starts again at zero, so TD3 corrects the clone within the bound).
    Returns each epoch's mean loss."""
    from npst3_gym.sb3.policies import AnchoredActor

    if not len(data):
        raise ValueError("no demonstrations to clone: store some first")
    actor = model.policy.actor
    anchored = isinstance(actor, AnchoredActor)
    network = actor.anchor_action if anchored else actor
    parameters = actor.anchor_parameters() if anchored else list(actor.parameters())
    if isinstance(data.observations[0], dict):
        observations: Any = {
            key: torch.as_tensor(np.stack([o[key] for o in data.observations])) for key in data.observations[0]
        }
    else:
        observations = torch.as_tensor(np.stack(data.observations))
    labels = torch.as_tensor(np.stack(data.actions))
    rate = model.policy.actor.optimizer.param_groups[0]["lr"]
    optimizer = torch.optim.Adam(parameters, lr=rate)
    generator = torch.Generator().manual_seed(seed)
    losses = []
    actor.train()
    for parameter in parameters if anchored else ():
        parameter.requires_grad_(True)
    for _ in range(epochs):
        order = torch.randperm(len(labels), generator=generator)
        total = 0.0
        for start in range(0, len(labels), batch_size):
            index = order[start : start + batch_size]
            batch = (
                {key: value[index] for key, value in observations.items()}
                if isinstance(observations, dict)
                else observations[index]
            )
            loss = torch.nn.functional.mse_loss(network(batch), labels[index])
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            total += loss.item() * len(index)
        losses.append(total / len(labels))
    actor.eval()
    if anchored:
        for parameter in parameters:
            parameter.requires_grad_(False)
        actor.restart_correction()
    model.policy.actor_target.load_state_dict(actor.state_dict())
    return losses


# ----------------------------------------------------------------------------- the buffer
class _DemoSampling:
    """Kept demonstrations beside SB3's replay buffer, and a share of every batch drawn from them (mixin)."""

    demos: Any
    demo_share: float
    demo_decay_updates: int | None
    samples: int

    #: The SB3 buffer class the demonstrations are kept in (the class's own base).
    demo_base: type

    def __init__(
        self,
        *args: Any,
        demo_share: float = 0.5,
        demo_decay_updates: int | None = None,
        demo_capacity: int = 10_000,
        **kwargs: Any,
    ) -> None:
        """SB3's buffer arguments, and: ``demo_share`` of every batch (0-1] drawn from the demonstrations, decayed
        linearly to 0 over ``demo_decay_updates`` sampled batches (None: kept), which hold up to ``demo_capacity``
        transitions."""
        super().__init__(*args, **kwargs)
        if not 0.0 < float(demo_share) <= 1.0:
            raise ValueError(f"demo_share must be in (0, 1]; got {demo_share!r}")
        if demo_decay_updates is not None and int(demo_decay_updates) <= 0:
            raise ValueError(
                f"demo_decay_updates must be a positive number of updates or None; got {demo_decay_updates!r}"
            )
        if int(demo_capacity) <= 0:
            raise ValueError(f"demo_capacity must be a positive number of transitions; got {demo_capacity!r}")
        self.demo_share, self.demo_decay_updates, self.samples = float(demo_share), demo_decay_updates, 0
        self.demos = self.demo_base(int(demo_capacity), **self.demo_buffer_kwargs())

    def demo_buffer_kwargs(self) -> dict[str, Any]:
        """The arguments the demonstrations' buffer shares with this one (spaces, device, envs)."""
        return _shape_kwargs(self)

    def current_share(self) -> float:
        """The demonstrations' share of the next batch."""
        if self.demo_decay_updates is None:
            return self.demo_share
        return self.demo_share * max(0.0, 1.0 - self.samples / self.demo_decay_updates)

    def add_demo(self, *args: Any, **kwargs: Any) -> None:
        """Store a demonstration transition (``add``'s arguments) apart from the actor's."""
        self.demos.add(*args, **kwargs)

    def demo_size(self) -> int:
        return int(self.demos.size())

    def sample(self, batch_size: int, env: Any = None) -> Any:
        own = super().size()  # type: ignore[misc]
        demos = self.demos.size()
        wanted = round(self.current_share() * batch_size) if demos else 0
        wanted = batch_size if own == 0 and demos else wanted
        self.samples += 1
        parts = []
        if wanted:
            parts.append(self.demos.sample(wanted, env=env))
        if batch_size - wanted:
            parts.append(super().sample(batch_size - wanted, env=env))  # type: ignore[misc]
        return parts[0] if len(parts) == 1 else _concatenate(parts)


def _concatenate(parts: list[Any]) -> Any:
    fields: dict[str, Any] = {}
    for name in parts[0]._fields:
        values = [getattr(part, name) for part in parts]
        if values[0] is None:
            fields[name] = None
        elif isinstance(values[0], dict):
            fields[name] = {key: torch.cat([value[key] for value in values]) for key in values[0]}
        else:
            fields[name] = torch.cat(values)
    return type(parts[0])(**fields)


class DemoReplayBuffer(_DemoSampling, ReplayBuffer):
    """SB3's ReplayBuffer with kept demonstrations (:class:`DemoCallback` builds it with ``demo_share``)."""

    demo_base = ReplayBuffer


class DemoDictReplayBuffer(_DemoSampling, DictReplayBuffer):
    """SB3's DictReplayBuffer with kept demonstrations."""

    demo_base = DictReplayBuffer


class DemoNStepReplayBuffer(_DemoSampling, NStepReplayBuffer):
    """SB3's NStepReplayBuffer (TD3's ``n_steps``, the flat observation) with kept demonstrations."""

    demo_base = NStepReplayBuffer

    def demo_buffer_kwargs(self) -> dict[str, Any]:
        return {**super().demo_buffer_kwargs(), "n_steps": self.n_steps, "gamma": self.gamma}


def _shape_kwargs(buffer: Any) -> dict[str, Any]:
    return {
        "observation_space": buffer.observation_space,
        "action_space": buffer.action_space,
        "device": buffer.device,
        "n_envs": buffer.n_envs,
        "handle_timeout_termination": buffer.handle_timeout_termination,
    }


def demo_buffer(buffer: Any, *, share: float, decay_updates: int | None = None, capacity: int = 10_000) -> Any:
    """A demonstration buffer in place of SB3's ``buffer`` (empty; the same size, spaces and n-step settings).

    Raises:
        ValueError: a buffer that is not SB3's ReplayBuffer, DictReplayBuffer or NStepReplayBuffer, one that
            already holds transitions, or ``optimize_memory_usage``.
    """
    if getattr(buffer, "optimize_memory_usage", False):
        raise ValueError("demonstrations: optimize_memory_usage is not supported")
    if buffer.size():
        raise ValueError("demonstrations: the replay buffer already holds transitions; swap it before learning")
    classes = {
        ReplayBuffer: DemoReplayBuffer,
        DictReplayBuffer: DemoDictReplayBuffer,
        NStepReplayBuffer: DemoNStepReplayBuffer,
    }
    if type(buffer) not in classes:
        raise ValueError(f"demonstrations: cannot keep demos beside a {type(buffer).__name__}")
    extra = {"n_steps": buffer.n_steps, "gamma": buffer.gamma} if isinstance(buffer, NStepReplayBuffer) else {}
    return classes[type(buffer)](
        buffer.buffer_size,
        buffer.observation_space,
        buffer.action_space,
        device=buffer.device,
        n_envs=buffer.n_envs,
        handle_timeout_termination=buffer.handle_timeout_termination,
        demo_share=share,
        demo_decay_updates=decay_updates,
        demo_capacity=capacity,
        **extra,
    )


# ----------------------------------------------------------------------------- the callback
class DemoCallback(BaseCallback):
    """Optimiser demonstrations in TD3's replay buffer. In a zoo config (``hyperparams/td3.yml``)::

        callback:
        - npst3_gym.sb3.callbacks.LossTermsCallback
        - npst3_gym.sb3.callbacks.RewardCriticSetup
        - npst3_gym.learn.demos.DemoCallback: {episodes: 100, clone_epochs: 20, dagger_every: 1000}

    Before the first step of a fresh run: ``episodes`` whole optimised episodes on training contents (seed
    ``seed``), stepped through a twin of the training env; with ``clone_epochs`` > 0 the actor is cloned on them
    (its target too), and then ``clone_rounds`` times relabelled by DAgger (``clone_round_episodes``, by default
    ``dagger_episodes``, of its episodes on new contents, the relabels stored too) and cloned again on everything.
    With ``dagger_every``: every that many env steps, at the end of an episode, ``dagger_episodes`` of the actor's
    own episodes on new contents, relabelled from ``prefixes``. With ``demo_share`` the model's buffer becomes a
    :class:`DemoReplayBuffer` (demonstrations kept apart, that share of each batch, decaying to 0 over
    ``demo_decay_updates`` updates if given); without, they go into the model's buffer and age out with it. A
    resumed run (``num_timesteps`` > 0) is not filled again. :attr:`stats` holds the counts and the optimiser's and
    env's seconds (logged as ``demos/*``).
    """

    def __init__(
        self,
        episodes: int = 100,
        *,
        clone_epochs: int = 0,
        clone_rounds: int = 0,
        clone_round_episodes: int | None = None,
        dagger_every: int | None = None,
        dagger_episodes: int = 8,
        prefixes: Sequence[int] = DEFAULT_PREFIXES,
        demo_share: float | None = None,
        demo_decay_updates: int | None = None,
        demo_capacity: int = 10_000,
        iterations: int = OPTIMIZE_ITERATIONS,
        seed: int = 0,
        verbose: int = 0,
    ) -> None:
        super().__init__(verbose)
        if int(episodes) < 0:
            raise ValueError(f"episodes must be >= 0; got {episodes!r}")
        if int(clone_epochs) < 0 or (clone_epochs and not episodes):
            raise ValueError(f"clone_epochs must be >= 0 and needs episodes > 0; got {clone_epochs!r}")
        if int(clone_rounds) < 0 or (clone_rounds and not clone_epochs):
            raise ValueError(f"clone_rounds must be >= 0 and needs clone_epochs > 0; got {clone_rounds!r}")
        if dagger_every is not None and int(dagger_every) <= 0:
            raise ValueError(f"dagger_every must be a positive number of env steps or None; got {dagger_every!r}")
        if int(dagger_episodes) <= 0:
            raise ValueError(f"dagger_episodes must be positive; got {dagger_episodes!r}")
        if demo_share is not None and not 0.0 < float(demo_share) <= 1.0:
            raise ValueError(f"demo_share must be in (0, 1] or None; got {demo_share!r}")
        self.episodes, self.clone_epochs, self.clone_rounds = int(episodes), int(clone_epochs), int(clone_rounds)
        self.clone_round_episodes = int(dagger_episodes if clone_round_episodes is None else clone_round_episodes)
        if self.clone_round_episodes <= 0:
            raise ValueError(f"clone_round_episodes must be positive; got {clone_round_episodes!r}")
        self.dagger_every = None if dagger_every is None else int(dagger_every)
        self.dagger_episodes, self.prefixes = int(dagger_episodes), tuple(int(k) for k in prefixes)
        self.demo_share, self.demo_decay_updates, self.demo_capacity = demo_share, demo_decay_updates, demo_capacity
        self.iterations, self.seed = int(iterations), int(seed)
        self.stats = DemoStats()
        self.clone_losses: list[float] = []
        self.env: gym.Env[Any, Any] | None = None
        self._batches = 0
        self._last_dagger = 0
        self._pending = False

    def _on_training_start(self) -> None:
        self.env = twin_env(self.training_env)
        self._last_dagger = self.num_timesteps
        if self.num_timesteps > 0:  # resumed: the buffer was saved with its demonstrations
            return
        model: Any = self.model  # an off-policy model: it has a replay buffer
        if self.demo_share is not None and not isinstance(model.replay_buffer, _DemoSampling):
            model.replay_buffer = demo_buffer(
                model.replay_buffer,
                share=float(self.demo_share),
                decay_updates=self.demo_decay_updates,
                capacity=self.demo_capacity,
            )
        if self.episodes:
            contents = training_contents(self.episodes, cloning_seed(self.seed, 0))
            data, stats = optimiser_episodes(self.env, model.replay_buffer, contents, iterations=self.iterations)
            self._record(stats)
            if self.clone_epochs:
                self.clone_losses = clone_actor(model, data, epochs=self.clone_epochs, seed=self.seed)
            for round_index in range(1, self.clone_rounds + 1):  # DAgger rounds of the warm start
                contents = training_contents(self.clone_round_episodes, cloning_seed(self.seed, round_index))
                relabels, stats = dagger_relabels(
                    self.env, model.replay_buffer, model, contents, prefixes=self.prefixes, iterations=self.iterations
                )
                data.extend(relabels)
                self._record(stats)
                self.clone_losses = clone_actor(model, data, epochs=self.clone_epochs, seed=self.seed + round_index)

    def _on_step(self) -> bool:
        if self.dagger_every is not None and self.num_timesteps - self._last_dagger >= self.dagger_every:
            dones = self.locals.get("dones")
            self._pending = self._pending or bool(dones is not None and np.any(dones))
        return True

    def _on_rollout_end(self) -> None:
        # after the step's transition is stored, so the actor's episode stays contiguous in the buffer
        if not self._pending or self.env is None:
            return
        self._pending = False
        self._last_dagger = self.num_timesteps
        self._batches += 1
        contents = training_contents(self.dagger_episodes, cloning_seed(self.seed, DAGGER_ROUND + self._batches))
        model: Any = self.model
        _, stats = dagger_relabels(
            self.env, model.replay_buffer, model, contents, prefixes=self.prefixes, iterations=self.iterations
        )
        self._record(stats)

    def _record(self, stats: DemoStats) -> None:
        self.stats.merge(stats)
        for key, value in self.stats.summary().items():
            self.logger.record(f"demos/{key}", value)
        if self.verbose:
            print(f"demonstrations: {self.stats.summary()}")

    def _on_training_end(self) -> None:
        if self.env is not None:
            self.env.close()
            self.env = None


__all__ = [
    "DEFAULT_PREFIXES",
    "DemoCallback",
    "DemoDictReplayBuffer",
    "DemoNStepReplayBuffer",
    "DemoReplayBuffer",
    "DemoStats",
    "Transitions",
    "clone_actor",
    "dagger_relabels",
    "demo_buffer",
    "optimiser_episodes",
    "point_action",
    "run_episode",
    "twin_env",
]
