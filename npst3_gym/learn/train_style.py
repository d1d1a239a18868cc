"""The train-style trainer: a style policy from any demonstration in one call (``npst3-gym train-style``).

The demo (a bundled name or any file the readers accept) gives one 5-s style window: the one
picked by ``window``, or with ``window="auto"`` the most typical one — the window whose median
speed and jerk are nearest the whole demo's (:func:`npst3_gym.motions.style_window.style_window`).
A window that leaves +-RT is scaled down to fit, as the original does (the card records the factor).

Methods:

- ``refine`` (default): the recipe that made the bundled policies, as one anytime pipeline under a
  time budget. The actor starts as *follow the content* (residual actions, last layer zero), is
  cloned from the direct optimiser (round 0, then DAgger rounds relabelling the states it reaches),
  then refined by gradient descent on the episode loss through the kinematic body
  (:mod:`npst3_gym.learn.refine`, plus :data:`JERK_WEIGHT` x the deviation jerk, as the bundled happy
  and sad cards record). The actor is scored on the 16 validation contents after every round and
  every :data:`CHECK_EVERY` refinement steps; the best so far is always on disk as ``actor.pt`` +
  ``actor.json`` (never worse than following the content). Without a budget it runs the bundled
  recipe in full (256 episodes, 6 DAgger rounds, 1500 refinement steps; 38 min for calm on a 2-core
  CPU shared with a second run).
- ``td3``: stock SB3 TD3 with the zoo profile of ``NPST3-Point-v0`` (``hyperparams/td3.yml``: the CPU
  profile with the reward critic, :data:`npst3_gym.sb3.hyperparams.td3.REWARD_CRITIC`) on the point body,
  scored and checkpointed the same way.

The output folder holds ``actor.pt``/``actor.json`` (the model card: demo file and sha256, window,
method, settings, wall-clock, validation gain and recognition), ``curve.png`` (validation gain against
wall-clock), ``tb/`` (TensorBoard), ``progress.json`` and the checkpoints that ``resume=True`` goes on
from (a kill loses at most one round, :data:`CHECK_EVERY` refinement steps or :data:`TD3_CHECK_EVERY`
env steps; a TD3 run that ends between two checks keeps its last model, ``model.zip``, too).
``load_policy(out)`` loads the result.

This layer cannot judge style recognition (the classifier is in :mod:`npst3_gym.evaluation`): the ``recognise``
argument does, as :func:`npst3_gym.evaluation.train_style.train_style` (what the command runs) passes it.
"""

from __future__ import annotations

import math
import sys
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.files import PathLike
from npst3_gym.core.losses import STYLIZE_PROFILE, loss_profile
from npst3_gym.core.names import DEFAULT_JOINT, DEFAULT_MARKER, OPTIMIZE_ITERATIONS
from npst3_gym.motions.style_window import MAX_SHRINK, StyleWindow, style_window

METHODS: tuple[str, ...] = ("refine", "td3")
#: The deviation-jerk weight of the refinement loss (the bundled happy and sad policies' setting).
JERK_WEIGHT = 0.3
#: Refinement steps between validations and checkpoints.
CHECK_EVERY = 25
#: TD3 env steps between validations and checkpoints.
TD3_CHECK_EVERY = 2000
#: Keys a ``td3_config`` may hold beyond those of the CPU profile (SB3 TD3 arguments).
TD3_EXTRA_KEYS = frozenset(
    {
        "n_steps",
        "optimize_memory_usage",
        "replay_buffer_class",
        "replay_buffer_kwargs",
        "n_envs",
        "init_policy",
        "critic_warmup",
    }
)
#: The full recipe (no budget): as the bundled policies' cards record.
FULL_EPISODES, FULL_DAGGER_ROUNDS, FULL_DAGGER_EPISODES, FULL_REFINE_STEPS = 256, 6, 96, 1500
FULL_EPOCHS = (40, 40, 40, 40, 60, 60, 60)
DAGGER_PREFIXES = (8, 20, 32)

#: Judges a trained style at the end: ``(name, style window, motions (N, 50, 3) mm, contents (N, 50, 3) mm)`` ->
#: ``(recognised fraction, the classifier's cross-validated accuracy)``.
Recogniser = Callable[[str, StyleWindow, NDArray[np.float64], NDArray[np.float64]], tuple[float, float]]


@dataclass
class Budget:
    """Wall-clock budget across resumes (None: no limit)."""

    seconds: float | None
    elapsed: Callable[[], float]

    def left(self) -> float:
        return math.inf if self.seconds is None else self.seconds - self.elapsed()


def train_style(
    demo: PathLike,
    name: str,
    *,
    out: PathLike,
    window: int | str = "auto",
    marker: str = DEFAULT_MARKER,
    joint: str = DEFAULT_JOINT,
    max_shrink: float = MAX_SHRINK,
    method: str = "refine",
    minutes: float | None = None,
    steps: int | None = None,
    clone_episodes: int | None = None,
    dagger_rounds: int | None = None,
    resume: bool = False,
    force: bool = False,
    rate_hz: float | None = None,
    seed: int = 0,
    progress: bool = True,
    threads: int = 1,
    td3_config: Mapping[str, Any] | None = None,
    recognise: Recogniser | None = None,
    profile: str | None = None,
) -> Path:
    """Train a style policy for ``demo`` into the folder ``out``; returns the actor file (``out/actor.pt``).

    Args:
        demo: a bundled style name or a demonstration file.
        name: the style's name (written in the card; the recognition classifier learns the demo under it).
        out: the output folder.
        window: ``"auto"`` or a window index (see :func:`style_window`).
        marker, joint: the C3D marker or BVH joint of the demo.
        max_shrink: the most the window may be scaled down to fit +-RT (see :func:`style_window`).
        method: ``"refine"`` or ``"td3"`` (see the module docstring).
        minutes: the wall-clock budget (min), summed over resumes; None runs the full recipe.
        steps: a step budget, summed over resumes: refinement steps (method refine) or env steps (method td3,
            in place of the config's ``n_timesteps``); with ``minutes`` too, whichever ends first. A step budget
            gives the same result on a fast and a slow machine (tests use it).
        clone_episodes, dagger_rounds: method refine: the cloning's round-0 episodes and its DAgger rounds, in
            place of those of the full recipe or of the plan made from ``minutes``.
        resume: go on from the checkpoints in ``out`` (only files this run wrote: see
            :meth:`npst3_gym.learn.runs.RunFolder.verify`).
        force: replace the run already in ``out`` (without it, and without ``resume``, a folder that holds a
            run is refused: nothing is lost silently).
        rate_hz: the sampling rate of a CSV demo without a time column (Hz).
        seed: the training seed (contents, initialisation).
        progress: show a progress bar (ETA, current validation gain).
        threads: torch threads (1: the networks are small; more threads than free cores slow them down).
        td3_config: method ``td3``: an rl_zoo3 config entry (hyperparameters, ``policy_kwargs``,
            ``env_wrapper``, ``noise_std``, ``n_timesteps``) to use instead of the default
            :data:`npst3_gym.sb3.hyperparams.td3.REWARD_CRITIC` (``NPST3-Point-v0``'s entry of
            ``hyperparams/td3.yml``); keys it leaves out keep the default's values.
        recognise: judges the best actor's motions on the validation contents at the end (see :data:`Recogniser`);
            :func:`npst3_gym.evaluation.train_style.train_style` passes the style classifier's. None: the card
            records no recognition.
        profile: the loss profile the policy is trained for (:data:`npst3_gym.core.losses.PROFILES`; default
            :data:`npst3_gym.core.losses.STYLIZE_PROFILE`): the optimiser it clones, the refinement loss, the TD3
            env's reward and the validation all use it, and the card records it.
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {list(METHODS)}; got {method!r}")
    profile = loss_profile(STYLIZE_PROFILE if profile is None else profile).name
    if minutes is not None and not (isinstance(minutes, (int, float)) and math.isfinite(minutes) and minutes > 0):
        raise ValueError(f"minutes must be a positive number (or None for the full recipe); got {minutes!r}")
    for label, value, least in (
        ("steps", steps, 1),
        ("clone_episodes", clone_episodes, 1),
        ("dagger_rounds", dagger_rounds, 0),
    ):
        if value is not None and (isinstance(value, bool) or not isinstance(value, int) or value < least):
            raise ValueError(f"{label} must be a whole number >= {least} (or None); got {value!r}")
    if method != "refine" and (clone_episodes is not None or dagger_rounds is not None):
        raise ValueError("clone_episodes and dagger_rounds are for method 'refine' (td3 does not clone)")
    if td3_config is not None:
        if method != "td3":
            raise ValueError(f"td3_config is for method 'td3'; method {method!r} has its own recipe")
        td3_config_entry(td3_config)
    if not name or "/" in name:
        raise ValueError(f"name must be a non-empty word without '/'; got {name!r}")
    if rate_hz is not None and not (isinstance(rate_hz, (int, float)) and 0 < rate_hz < math.inf):
        raise ValueError(f"rate_hz must be a positive number of Hz; got {rate_hz!r}")
    chosen = style_window(demo, window, marker=marker, joint=joint, max_shrink=max_shrink, rate_hz=rate_hz)
    claim_out_folder(Path(out), resume=resume, force=force)
    import torch  # after the checks above: an argument error does not pay torch's import (seconds)

    from npst3_gym.learn.cloning import Validation
    from npst3_gym.learn.runs import RunFolder

    torch.set_num_threads(threads)
    run = RunFolder(out, resume=resume, requires=("checkpoint.pt",))
    if run.resuming:  # before anything is loaded: model.zip and replay.pkl are pickles
        run.verify(CHECKED_FILES)
    state: dict[str, Any] = run.progress
    if run.resuming and state.get("style_sha256") != window_digest(chosen.window_mm):
        raise ValueError(f"{out}: its checkpoint was trained on another style window; use a new --out or drop --resume")
    if run.resuming and state.get("profile", "faithful") != profile:
        raise ValueError(
            f"{out}: its checkpoint was trained for loss profile {state.get('profile', 'faithful')!r}; resume it "
            "with that --profile, or use a new --out"
        )
    if run.resuming and state.get("method") != method:
        raise ValueError(f"{out}: its checkpoint is of method {state.get('method')!r}; resume it with that method")
    if run.resuming and state.get("minutes") != minutes:  # a new budget: refinement replans its remaining steps
        state["minutes"] = minutes
        state.pop("refine_steps", None)
    if run.resuming and state.get("steps") != steps:  # a new step budget: the same
        state["steps"] = steps
        state.pop("refine_steps", None)
    if progress:  # the cost, before the work starts
        print(describe_budget(method, minutes, steps), file=sys.stderr)
    budget = Budget(None if minutes is None else 60.0 * float(minutes), run.elapsed_s)
    if not run.resuming:
        state.update(
            name=name,
            method=method,
            profile=profile,
            seed=seed,
            minutes=minutes,
            steps=steps,
            demo={
                "source": Path(chosen.source).name if chosen.sha256 else chosen.source,
                "sha256": chosen.sha256,
                "window": chosen.index,
                "windows": chosen.windows,
                "shrunk_by": chosen.shrink,
            },
            style_sha256=window_digest(chosen.window_mm),
            phase="start",
            curve=[],
            best={"gain": -math.inf},
        )
    validation = Validation.prepare(chosen.window_mm, profile=profile)
    state["validation"] = {"follow": validation.follow, "optimize": validation.optimize, "contents": 16}
    trainer = StyleTrainer(run, state, validation, chosen, budget, seed, progress, td3_config)
    trainer.clone_sizes = {"episodes": clone_episodes, "rounds": dagger_rounds}
    trainer.recognise = recognise
    try:
        if method == "refine":
            trainer.refine_recipe()
        else:
            trainer.td3()
    finally:
        trainer.close()
    return trainer.finish()


#: What a train-style run writes in its folder (``--force`` removes these, and nothing else).
RUN_FILES = (
    "progress.json",
    "checksums.json",
    "checkpoint.pt",
    "model.zip",
    "replay.pkl",
    "data.npz",
    "actor.pt",
    "actor.json",
    "curve.png",
    "tb",
)
#: The files a resume loads, checked against the run's checksums first.
CHECKED_FILES = ("checkpoint.pt", "model.zip", "replay.pkl", "data.npz")


def claim_out_folder(out: Path, *, resume: bool, force: bool) -> None:
    """Refuse an output folder that holds a run unless ``resume`` (go on with it) or ``force`` (replace it: its
    run files are removed, so that no file of the old run, ``tb/`` included, mixes with the new one)."""
    import json
    import shutil

    held = [name for name in RUN_FILES if (out / name).exists()]
    if resume and force:
        raise ValueError("give --resume (go on with the run in --out) or --force (replace it), not both")
    if not held or resume:
        return
    if force:
        for name in held:
            path = out / name
            if path.is_dir():
                shutil.rmtree(path)
            else:
                path.unlink()
        return
    what = "a train-style run"
    try:
        progress = json.loads((out / "progress.json").read_text())
        what += f" of demo {progress['demo']['source']!r} (method {progress['method']}, phase {progress['phase']})"
    except (OSError, ValueError, KeyError, TypeError):
        pass
    raise ValueError(
        f"{out} holds {what}; --resume goes on with it (the same demo), --force replaces it, or give a new --out"
    )


def describe_budget(method: str, minutes: float | None, steps: int | None) -> str:
    """What a train-style run of this budget will cost, said before it starts (one line)."""
    parts = []
    if steps is not None:
        parts.append(f"at most {steps} {'refinement' if method == 'refine' else 'env'} steps")
    if minutes is not None:
        span = minutes * 60.0
        human = f"{span:.0f} s" if span < 120 else f"{minutes:.0f} min" if minutes < 120 else f"{minutes / 60:.1f} h"
        if minutes > 60 * 24 * 365:
            human = f"{minutes / (60 * 24 * 365.25):.3g} years"
        elif minutes > 60 * 48:
            human = f"{minutes / (60 * 24):.1f} days"
        parts.append(f"at most {human} of wall-clock, set-up included")
    if not parts:
        parts.append(
            "the full recipe (about 40 min on 2 cores)" if method == "refine" else "the config's n_timesteps env steps"
        )
    line = f"train-style ({method}): {' and '.join(parts)}"
    if minutes is not None and minutes > 60 * 24:
        line += "; it runs until then or until killed (--resume goes on; --steps bounds it)"
    return line + ". The final scoring (recognition, held-out gain) comes after it, outside the budget."


def window_digest(array: NDArray[np.float64]) -> str:
    import hashlib

    return hashlib.sha256(np.ascontiguousarray(array, dtype=np.float64).tobytes()).hexdigest()


class StyleTrainer:
    """The state of one train-style run: scoring, keeping the best actor, checkpoints, the curve."""

    def __init__(
        self,
        run: Any,
        state: dict[str, Any],
        validation: Any,
        chosen: StyleWindow,
        budget: Budget,
        seed: int,
        bar: bool,
        td3_config: Mapping[str, Any] | None = None,
    ) -> None:
        from torch.utils.tensorboard import SummaryWriter
        from tqdm.auto import tqdm

        self.run, self.state, self.validation, self.chosen, self.budget, self.seed = (
            run,
            state,
            validation,
            chosen,
            budget,
            seed,
        )
        self.td3_config = td3_config
        #: how the best actor's motions are recognised at the end (None: not judged)
        self.recognise: Recogniser | None = None
        #: clone sizes given in place of the plan's (None: planned)
        self.clone_sizes: dict[str, int | None] = {}
        self.writer = SummaryWriter(str(run.file("tb")))
        total = None if budget.seconds is None else round(budget.seconds)
        form = "{l_bar}{bar}| {n:.0f}/{total_fmt} s [{elapsed}<{remaining}{postfix}]" if total else None
        self.bar = tqdm(total=total, disable=not bar, desc=f"train-style {state['name']}", unit="s", bar_format=form)
        self._shown = 0.0

    # ------------------------------------------------------------------ bookkeeping
    @property
    def profile(self) -> str:
        """The loss profile of the run (runs from before profiles: ``faithful``)."""
        return str(self.state.get("profile", "faithful"))

    def score(self, model: Any, label: str, actor: Any = None) -> float:
        """Score the actor on the validation contents; keep it as actor.pt when it is the best so far."""
        actor = actor if actor is not None else model.policy.actor
        value, gain = self.validation.score(actor)
        elapsed = self.run.elapsed_s()
        self.state["curve"].append({"stage": label, "wall_clock_s": elapsed, "return": value, "gain": gain})
        self.writer.add_scalar("validation/gain", gain, len(self.state["curve"]))
        self.writer.add_scalar("validation/return", value, len(self.state["curve"]))
        if gain > self.state["best"]["gain"]:
            self.state["best"] = {"gain": gain, "return": value, "stage": label, "wall_clock_s": elapsed}
            self._save_actor(model)
        self.tick(gain)
        return gain

    def tick(self, gain: float | None = None) -> None:
        now = self.run.elapsed_s()
        if self.bar.total is not None:
            self.bar.update(min(now, self.bar.total) - self._shown)
            self._shown = min(now, self.bar.total)
        if gain is not None:
            self.bar.set_postfix(gain=f"{gain:.3f}", best=f"{self.state['best']['gain']:.3f}")

    def _save_actor(self, model: Any) -> None:
        from npst3_gym.sb3.style_policy import save_policy

        save_policy(model, self.run.file("actor"), action_mode="residual", style=self.state["name"], **self._card())

    def _card(self) -> dict[str, Any]:
        return {
            "recipe": f"npst3-gym train-style, method {self.state['method']}",
            "demo": self.state["demo"],
            "style_window_mm": np.round(self.chosen.window_mm, 6).tolist(),
            "method": self.state["method"],
            "profile": self.profile,
            "seed": self.seed,
            "budget_minutes": self.state["minutes"],
            "budget_steps": self.state.get("steps"),
            "settings": self.state.get("settings", {}),
            "trained_on": "point",
            "wall_clock_s": self.run.elapsed_s(),
            "validation": {**self.state["validation"], **self.state["best"]},
        }

    def close(self) -> None:
        self.bar.close()
        self.writer.close()

    def finish(self) -> Path:
        """Recognition of the best actor (by :attr:`recognise`, if given), the final card, the curve; returns the
        actor file."""
        import torch

        from npst3_gym.learn.rollout import rollout
        from npst3_gym.sb3.style_policy import load_policy, write_card

        actor_file = self.run.file("actor.pt")
        policy = load_policy(actor_file)
        if self.recognise is not None:
            with torch.no_grad():
                motions = rollout(policy.actor, torch.as_tensor(self.validation.contents)).numpy()
            recognised, accuracy = self.recognise(self.state["name"], self.chosen, motions, self.validation.contents)
            self.state["best"].update(recognised=recognised, classifier_accuracy=accuracy)
        self.state["phase"] = "done"
        self.run.save_progress()
        card = policy.card
        card["validation"] = {**self.state["validation"], **self.state["best"]}
        card["wall_clock_s"] = self.run.elapsed_s()
        write_card(actor_file.with_suffix(".json"), card)  # sealed again: load_policy checks its card_sha256
        plot_curve(self.state["curve"], self.run.file("curve.png"), self.state)
        return actor_file

    # ------------------------------------------------------------------ refine recipe
    def _new_model(self) -> Any:
        import gymnasium as gym
        from stable_baselines3 import TD3

        from npst3_gym.core.names import ENV_BY_ROBOT
        from npst3_gym.sb3.policies import NPST3Policy, follow_start

        env = gym.make(
            ENV_BY_ROBOT["point"],
            style=self.chosen.window_mm,
            action_mode="residual",
            time_feature=True,
            profile=self.profile,
        )
        model = TD3(NPST3Policy, env, seed=self.seed, device="cpu", policy_kwargs={"preset": "cpu"})
        return follow_start(model)

    def refine_recipe(self) -> None:
        from npst3_gym.learn.cloning import Dataset, clone_style
        from npst3_gym.learn.refine import RefineSettings, refine_actor
        from npst3_gym.sb3.style_policy import load_td3

        state, run, budget = self.state, self.run, self.budget
        if "plan" not in state:
            state["plan"] = self._clone_plan()
        plan = state["plan"]
        state["settings"] = {"clone": plan, "jerk_weight": JERK_WEIGHT}
        if run.resuming and run.exists("model.zip"):
            model = load_td3(run.file("model.zip"), device="cpu")
        else:
            model = self._new_model()
        if state["phase"] == "start":
            self.score(model, "follow (start)")
            state["phase"] = "clone"
            self._checkpoint_clone(model, None)
        data = Dataset()
        if run.exists("data.npz") and state["phase"] == "clone":
            saved = run.load_arrays("data.npz")
            data.add({k: saved[k] for k in ("content", "generated", "step")}, saved["actions"])
        while state["phase"] == "clone":
            round_index = int(state.get("rounds_done", 0))
            if round_index > plan["rounds"] or (round_index > 0 and budget.left() < 0.55 * (budget.seconds or 0)):
                state["phase"] = "refine"
                break
            epochs = plan["epochs"][min(round_index, len(plan["epochs"]) - 1)]
            clone_style(
                model,
                self.chosen.window_mm,
                episodes=plan["episodes"],
                dagger_rounds=round_index,
                dagger_episodes=plan["dagger_episodes"],
                prefixes=DAGGER_PREFIXES,
                epochs=epochs,
                seed=self.seed,
                data=data,
                first_round=round_index,
                profile=self.profile,
            )
            state["rounds_done"] = round_index + 1
            self.score(model, f"clone round {round_index}")
            self._checkpoint_clone(model, data)
        # refinement starts from the best actor so far (cloning may have lost to following)
        from npst3_gym.sb3.style_policy import load_policy

        actor = model.policy.actor
        if "refine_step" not in state:
            actor.load_state_dict(load_policy(run.file("actor.pt")).actor.state_dict())
        optimizer_state = None
        if run.exists("checkpoint.pt") and "refine_step" in state:
            saved = run.load_torch("checkpoint.pt")
            actor.load_state_dict(saved["actor"])
            optimizer_state = saved["optimizer"]
        first = int(state.get("refine_step", 0))
        limit = state.get("steps")
        steps = int(state.get("refine_steps", limit or (FULL_REFINE_STEPS if budget.seconds is None else 10**6)))
        while first < steps and budget.left() > 0:
            settings = RefineSettings(steps=steps, seed=self.seed, jerk_weight=JERK_WEIGHT, profile=self.profile)
            chunk_start = time.perf_counter()
            stop = min(first + CHECK_EVERY, steps)
            optimizer = refine_actor(
                actor,
                self.chosen.window_mm,
                settings,
                optimizer_state=optimizer_state,
                first_step=first,
                stop_step=stop,
            )
            optimizer_state = optimizer.state_dict()
            if "refine_steps" not in state and budget.seconds is not None:
                per_step = (time.perf_counter() - chunk_start) / (stop - first)
                steps = max(stop + 1, stop + int(budget.left() / (per_step * (1 + 1 / CHECK_EVERY))))
                steps = steps if limit is None else min(steps, int(limit))
            state["refine_steps"] = steps
            state["settings"]["refine"] = settings.as_dict() | {"steps": steps}
            first = stop
            state["refine_step"] = first
            model.policy.actor_target.load_state_dict(actor.state_dict())
            self.score(model, f"refine step {first}")
            run.save_torch("checkpoint.pt", {"actor": actor.state_dict(), "optimizer": optimizer_state, "step": first})
            run.save_progress()
        if run.exists("model.zip"):
            run.file("model.zip").unlink()  # cloning's TD3 zip is only needed while cloning

    def _label_seconds(self) -> float:
        """Seconds the optimiser needs per window (measured on the validation contents' preparation)."""
        cached = self.state.get("label_seconds")
        if cached:
            return float(cached)
        from npst3_gym.core.content import training_contents
        from npst3_gym.learn.optimize import optimize_windows

        started = time.perf_counter()
        optimize_windows(training_contents(8, self.seed + 99), self.chosen.window_mm, iterations=OPTIMIZE_ITERATIONS)
        seconds = (time.perf_counter() - started) / 8
        self.state["label_seconds"] = seconds
        return seconds

    def _clone_plan(self) -> dict[str, Any]:
        """The cloning's sizes: the full recipe's, or planned from the budget's minutes (the optimiser's measured
        seconds per window), with :attr:`clone_sizes`' entries in their place."""
        given = {key: value for key, value in self.clone_sizes.items() if value is not None}
        if self.budget.seconds is None:
            plan = {
                "episodes": FULL_EPISODES,
                "rounds": FULL_DAGGER_ROUNDS,
                "dagger_episodes": FULL_DAGGER_EPISODES,
                "epochs": list(FULL_EPOCHS),
            }
            if given:  # a smaller clone than the full recipe's: DAgger rounds in proportion, 20 epochs
                episodes = int(given.get("episodes", FULL_EPISODES))
                dagger = int(np.clip(episodes * FULL_DAGGER_EPISODES // FULL_EPISODES, 8, FULL_DAGGER_EPISODES))
                plan.update(dagger_episodes=dagger, epochs=[20])
            return plan | given
        label_seconds = self._label_seconds()
        budget = self.budget.seconds
        episodes = int(given.get("episodes", np.clip(0.2 * budget / label_seconds, 32, FULL_EPISODES)))
        dagger = int(np.clip(0.08 * budget / (label_seconds * len(DAGGER_PREFIXES)), 8, FULL_DAGGER_EPISODES))
        rounds = int(np.clip((0.4 * budget - episodes * label_seconds) / (dagger * 3 * label_seconds), 0, 6))
        return {"episodes": episodes, "rounds": rounds, "dagger_episodes": dagger, "epochs": [20]} | given

    def _checkpoint_clone(self, model: Any, data: Any) -> None:
        self.run.save_model("model.zip", model)
        if data is not None and len(data):
            self.run.save_arrays("data.npz", actions=data.actions, **data.observations)
        # RunFolder resumes only with checkpoint.pt beside progress.json: a marker of the phase
        self.run.save_torch("checkpoint.pt", {"phase": self.state["phase"]})
        self.run.save_progress()

    # ------------------------------------------------------------------ td3
    def td3(self) -> None:
        import gymnasium as gym
        from stable_baselines3 import TD3
        from stable_baselines3.common.callbacks import BaseCallback, CallbackList
        from stable_baselines3.common.env_util import make_vec_env

        from npst3_gym.core.names import ENV_BY_ROBOT
        from npst3_gym.envs.wrappers import apply_wrappers
        from npst3_gym.sb3.noise import action_noise
        from npst3_gym.sb3.policies import NPST3Policy, follow_start, scalable_actor_optimizer
        from npst3_gym.sb3.style_policy import load_td3, start_from

        state, run, budget = self.state, self.run, self.budget
        config = td3_config_entry(self.td3_config)
        ours = ("env_wrapper", "callback", "monitor_kwargs", "policy", "init_policy", "critic_warmup", "n_envs")
        settings = {k: v for k, v in config.items() if k not in ours}
        total = int(settings.pop("n_timesteps"))
        if state.get("steps") is not None:  # the step budget in place of the config's
            total = int(state["steps"])
        if budget.seconds is not None:  # a replay buffer no larger than the run (it is saved with each checkpoint)
            settings["buffer_size"] = int(min(settings["buffer_size"], max(10_000, 300 * budget.seconds)))
        if state.get("steps") is not None:
            settings["buffer_size"] = int(min(settings["buffer_size"], max(10_000, total)))
        noise_std = float(settings.pop("noise_std"))
        noise_type = str(settings.pop("noise_type"))
        warmup = int(config.get("critic_warmup", 0))
        state["settings"] = {
            **settings,
            "n_timesteps": total,
            "noise_std": noise_std,
            "noise_type": noise_type,
            "env_wrapper": config["env_wrapper"],
            "init_policy": config.get("init_policy"),
            "critic_warmup": warmup,
            "n_envs": int(config.get("n_envs", 1)),
            "callback": config.get("callback"),
        }

        def make_env() -> Any:
            return apply_wrappers(
                gym.make(ENV_BY_ROBOT["point"], style=self.chosen.window_mm, profile=self.profile),
                config["env_wrapper"],
            )

        probe = make_env()
        core = probe.unwrapped
        if (core.action_mode, core.time_feature) != ("residual", True):
            raise ValueError("td3_config: env_wrapper must give residual actions and the time feature (EnvOptions)")
        probe.close()
        n_envs = state["settings"]["n_envs"]
        if n_envs < 1 or TD3_CHECK_EVERY % n_envs:
            raise ValueError(
                f"td3_config: n_envs must divide {TD3_CHECK_EVERY} (the steps between checks); got {n_envs}"
            )
        # several envs: n_envs transitions per gradient update with train_freq 1; the batched vector env where
        # the wrappers are only env options (it has those built in), else SB3's DummyVecEnv of wrapped envs
        batched = _batched_env_options(config["env_wrapper"]) if n_envs > 1 else None
        if batched is not None:
            from stable_baselines3.common.vec_env import VecMonitor

            from npst3_gym.sb3.vector import SB3VectorEnv

            vector = gym.make_vec(
                ENV_BY_ROBOT["point"],
                num_envs=n_envs,
                vectorization_mode="vector_entry_point",
                style=self.chosen.window_mm,
                profile=self.profile,
                **batched,
            )
            env: Any = VecMonitor(SB3VectorEnv(vector))
        else:
            env = make_vec_env(make_env, n_envs=n_envs, seed=self.seed) if n_envs > 1 else make_env()
        state["settings"]["vector_env"] = "batched" if batched is not None else ("dummy" if n_envs > 1 else "none")
        if run.resuming and run.exists("model.zip"):
            model = load_td3(run.file("model.zip"), env=env, device="cpu")
            if run.exists("replay.pkl"):
                model.load_replay_buffer(run.file("replay.pkl"))
        else:
            noise = action_noise(noise_type, noise_std)
            model = TD3(NPST3Policy, env, seed=self.seed, device="cpu", action_noise=noise, **settings)
            model = (
                follow_start(model) if config.get("init_policy") is None else start_from(model, config["init_policy"])
            )
            state["phase"] = "td3"
            self.score(model, "td3 step 0")
        from npst3_gym.sb3.critics import configure_reward_critic

        configure_reward_critic(model, env)  # a reward critic's style: the run's (a no-op for other critics)
        trainer = self
        actor_optimizer = scalable_actor_optimizer(model)
        actor_scale = actor_optimizer.lr_scale

        extra = config_callbacks(config.get("callback"))

        def keep_stats() -> None:
            for callback in extra:
                if hasattr(callback, "stats"):
                    state.setdefault("callbacks", {})[type(callback).__name__] = callback.stats.summary()

        def save_checkpoint(model: Any) -> None:
            run.save_replay_buffer("replay.pkl", model)
            run.save_model("model.zip", model)
            state["td3_steps"] = model.num_timesteps
            state["td3_updates"] = int(model._n_updates)
            keep_stats()
            run.save_torch("checkpoint.pt", {"phase": "td3", "steps": model.num_timesteps})
            run.save_progress()

        class Checkpoints(BaseCallback):
            def _on_training_start(self) -> None:
                # a callback that changed the actor before the first step (a demonstrations' warm start): scored
                if self.num_timesteps == 0 and any(getattr(c, "clone_epochs", 0) for c in extra):
                    trainer.score(self.model, "td3 demos 0")
                keep_stats()

            def _on_step(self) -> bool:
                # critic warm-up: the actor stays as it is until the critic has had `warmup` updates
                actor_optimizer.lr_scale = 0.0 if self.model._n_updates < warmup else actor_scale
                if self.num_timesteps % TD3_CHECK_EVERY == 0:
                    trainer.score(self.model, f"td3 step {self.num_timesteps}")
                    save_checkpoint(self.model)
                trainer.tick()
                return budget.left() > 0

        left = total - int(state.get("td3_steps", 0))
        if left > 0:
            model.learn(left, callback=CallbackList([*extra, Checkpoints()]), reset_num_timesteps=False)
        last = f"td3 step {model.num_timesteps}"
        if state["curve"][-1]["stage"] != last:  # not scored by the check it ended on (nor before a resume)
            self.score(model, last)
        if model.num_timesteps != state.get("td3_steps"):  # it stopped between checks (--steps, --minutes): kept too
            save_checkpoint(model)
        env.close()


def td3_config_entry(td3_config: Mapping[str, Any] | None) -> dict[str, Any]:
    """The Point env's zoo entry (:data:`npst3_gym.sb3.hyperparams.td3.DEFAULTS`) with ``td3_config``'s entries,
    checked."""
    from npst3_gym.core.names import ENV_BY_ROBOT
    from npst3_gym.sb3.hyperparams.td3 import DEFAULTS
    from npst3_gym.sb3.noise import NOISE_TYPES

    default = DEFAULTS[ENV_BY_ROBOT["point"]]
    config = {**default, **dict(td3_config or {})}
    unknown = sorted(set(config) - set(default) - TD3_EXTRA_KEYS)
    if unknown:
        raise ValueError(
            f"td3_config: unknown key(s) {unknown}; the keys are those of a zoo TD3 entry {sorted(default)}"
        )
    if config["policy"] != default["policy"]:
        raise ValueError(f"td3_config: policy must be {default['policy']} (the NPST3 policy); got {config['policy']!r}")
    if config["noise_type"] not in NOISE_TYPES:
        raise ValueError(
            f"td3_config: noise_type must be one of {list(NOISE_TYPES)} (rl_zoo3's names); got {config['noise_type']!r}"
        )
    return config


#: Callbacks of a zoo entry that train-style's td3 method runs itself (the reward critic's set-up) or leaves out
#: (the TensorBoard loss terms: it logs its own curve).
OWN_CALLBACKS = frozenset({"npst3_gym.sb3.callbacks.LossTermsCallback", "npst3_gym.sb3.callbacks.RewardCriticSetup"})


def config_callbacks(entry: Any) -> list[Any]:
    """The callbacks a zoo entry's ``callback`` names (as rl_zoo3 makes them: a dotted class name or a one-key
    mapping to its keyword arguments), except :data:`OWN_CALLBACKS`; e.g. the demonstrations'
    (:class:`npst3_gym.learn.demos.DemoCallback`)."""
    import importlib

    from npst3_gym.envs.wrappers import wrapper_entries

    callbacks = []
    for name, kwargs in wrapper_entries(entry):
        if name in OWN_CALLBACKS:
            continue
        module, _, attribute = name.rpartition(".")
        try:
            callback_class = getattr(importlib.import_module(module), attribute)
        except (ImportError, AttributeError, ValueError):
            raise ValueError(f"td3_config: callback names {name!r}, which is not an importable class") from None
        callbacks.append(callback_class(**kwargs))
    return callbacks


def _batched_env_options(env_wrapper: Any) -> dict[str, Any] | None:
    """The env options of a zoo ``env_wrapper`` entry made only of ``EnvOptions`` (the batched vector env takes
    them as arguments), or None where it has other wrappers."""
    from npst3_gym.envs.wrappers import wrapper_entries

    options: dict[str, Any] = {}
    for name, kwargs in wrapper_entries(env_wrapper):
        if name != "npst3_gym.envs.wrappers.EnvOptions":
            return None
        options.update(kwargs)
    return options


def plot_curve(curve: list[dict[str, Any]], path: Path, state: dict[str, Any]) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(6, 3.5))
    axes.plot([row["wall_clock_s"] / 60 for row in curve], [row["gain"] for row in curve], marker=".")
    axes.axhline(0.0, color="grey", lw=0.8, ls="--", label="follow the content")
    axes.axhline(1.0, color="grey", lw=0.8, ls=":", label="direct optimiser")
    axes.set_xlabel("wall-clock (min)")
    axes.set_ylabel("validation gain")
    axes.set_title(f"train-style {state['name']} ({state['method']})")
    axes.legend(loc="lower right", fontsize=8)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)


__all__ = [
    "CHECKED_FILES",
    "METHODS",
    "RUN_FILES",
    "Budget",
    "Recogniser",
    "StyleTrainer",
    "claim_out_folder",
    "config_callbacks",
    "describe_budget",
    "plot_curve",
    "td3_config_entry",
    "train_style",
    "window_digest",
]
