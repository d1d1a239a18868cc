"""Refine a style policy by gradient descent on the NPST3 episode loss, through the kinematic body.

On the point body an episode is a differentiable function of the actor's weights: step n observes
content[0 : n + 1] and generated[0 : n] (:func:`npst3_gym.core.stepping.observation`), the actor answers
a in [-1, 1]^3, and the next point is ``clip(g[n-1] + clip(c[n] - g[n-1] + AR a, +-AR), +-RT)``
(residual mode; ``clip(g[n-1] + AR a, +-RT)`` in absolute mode). The episode loss (minus the return
the envs sum) is :class:`npst3_gym.learn.optimize.EpisodeLossTorch`, the direct optimiser's. So the exact
gradient of the return with respect to the weights comes by backpropagation through the 49 steps
(an analytic policy gradient: no critic, no exploration noise), on fresh random training contents
every step.

Why it is here: behaviour cloning (:mod:`npst3_gym.learn.cloning`) regresses on the optimiser's actions,
but the faithful velocity term leaves each step's sign free, so the optimum has many equally good
back-and-forth variants; regression averages them towards small steps and loses most of the
velocity reward. Descending the return itself lets the actor commit to one variant. It starts best
from a cloned actor (research/results/policies.md has the measured curves).

The actor stays a stock SB3 TD3 actor (:class:`npst3_gym.sb3.policies.NPST3Policy`), so it saves as an
actor file or a TD3 zip, and TD3 can train it further.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, replace
from typing import Any

import numpy as np
import torch
from numpy.typing import NDArray

from npst3_gym.core.content import refine_seed, training_contents
from npst3_gym.core.losses import loss_profile, resolve_loss
from npst3_gym.core.motion import ACTION_BOUND_MM, WINDOW_SAMPLES
from npst3_gym.core.stepping import ACTION_MODES
from npst3_gym.encoder import load_encoder
from npst3_gym.learn.optimize import EpisodeLossTorch
from npst3_gym.learn.rollout import rollout


@dataclass(frozen=True)
class RefineSettings:
    """How to refine.

    Attributes:
        steps: gradient steps (each on ``batch`` fresh training contents).
        batch: contents per step.
        learning_rate: Adam's step size at the start; it decays on a cosine to
            ``final_fraction`` x that at the last step.
        final_fraction: the last step's learning rate over the first's.
        max_grad_norm: gradients are clipped to this global norm.
        seed: picks the training contents (:func:`npst3_gym.core.content.refine_seed`).
        signed_share: the training loss is (1 - share) x the faithful episode loss + share x the loss
            with the paper text's signed velocity term. 0 (default) trains for the faithful reward
            alone; a share > 0 breaks the faithful term's sign symmetry towards the demo's own step
            directions, trading some faithful return for motions that keep the demo's shape (less
            back-and-forth). The policy is still judged on the faithful reward.
        jerk_weight: adds ``jerk_weight`` x :func:`deviation_jerk` (the mean squared third difference
            of the motion's deviation from its content, in action bounds) to the training loss. The
            faithful loss is nearly indifferent to step-to-step jitter (its velocity term is sign-free),
            so its optimum and the policies trained on it shake where the demos glide; a small weight
            removes the jitter at almost no cost in return (research/results/policies.md has the measured
            trade-off). 0 (default) leaves the loss as it is.
        profile: the loss profile of the episode loss (:data:`npst3_gym.core.losses.PROFILES`); ``signed_share``
            mixes in the same profile with the signed velocity term.
        action_mode, time_feature: the env options of the actor.
    """

    steps: int = 1500
    batch: int = 64
    learning_rate: float = 5e-4
    final_fraction: float = 0.1
    max_grad_norm: float = 1.0
    seed: int = 0
    signed_share: float = 0.0
    jerk_weight: float = 0.0
    profile: str = "faithful"
    action_mode: str = "residual"
    time_feature: bool = True

    def __post_init__(self) -> None:
        loss_profile(self.profile)  # an unknown name fails here, not at the first step
        if self.steps < 0 or self.batch < 1:
            raise ValueError(f"steps must be >= 0 and batch >= 1; got steps={self.steps}, batch={self.batch}")
        if not (self.learning_rate > 0 and 0 < self.final_fraction <= 1 and self.max_grad_norm > 0):
            raise ValueError("learning_rate and max_grad_norm must be > 0 and final_fraction in (0, 1]")
        if not 0.0 <= self.signed_share <= 1.0:
            raise ValueError(f"signed_share must be in [0, 1]; got {self.signed_share}")
        if not (self.jerk_weight >= 0 and math.isfinite(self.jerk_weight)):
            raise ValueError(f"jerk_weight must be a finite number >= 0; got {self.jerk_weight}")
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}; got {self.action_mode!r}")

    def rate(self, step: int) -> float:
        """The learning rate of step ``step`` (0-based)."""
        progress = step / max(self.steps - 1, 1)
        fraction = self.final_fraction + (1 - self.final_fraction) * 0.5 * (1 + math.cos(math.pi * progress))
        return self.learning_rate * fraction

    def as_dict(self) -> dict[str, Any]:
        """The settings as a JSON-friendly dict (for model cards)."""
        return asdict(self)


def training_batch(settings: RefineSettings, step: int) -> NDArray[np.float64]:
    """The training contents (batch, 50, 3) mm of refinement step ``step``: the same on every resume."""
    return training_contents(settings.batch, refine_seed(settings.seed, step))


def deviation_jerk(generated_mm: torch.Tensor, content_mm: torch.Tensor) -> torch.Tensor:
    """Per motion (B,): the mean over the window of |third difference of (generated - content)|^2,
    the deviation measured in action bounds (:data:`~npst3_gym.core.motion.ACTION_BOUND_MM`), so dimensionless.

    In residual mode the deviation at step n is the step's action times the bound (when no clip
    binds), so this is the actions' roughness: 0 for actions that change linearly over time.
    """
    deviation = (generated_mm - content_mm) / ACTION_BOUND_MM
    return (torch.diff(deviation, n=3, dim=-2) ** 2).sum(dim=-1).mean(dim=-1)


def training_losses(
    encoder: Any, contents: torch.Tensor, style: torch.Tensor, settings: RefineSettings
) -> Callable[[torch.Tensor], torch.Tensor]:
    """The training loss of ``settings`` as a function of motions (B, 50, 3) mm for ``contents`` (B, 50, 3)
    mm and a style (1, 50, 3) mm, one value per motion (B,): the episode loss (faithful and
    signed-velocity mixed by ``settings.signed_share``) plus ``settings.jerk_weight`` x
    :func:`deviation_jerk`. Also an ``objective`` for :func:`npst3_gym.learn.optimize.optimize_windows`."""
    weights, options = resolve_loss(settings.profile)
    shares = {options.velocity: 1.0 - settings.signed_share}
    shares["signed"] = shares.get("signed", 0.0) + settings.signed_share
    terms = [
        (share, EpisodeLossTorch(encoder, contents, style, weights, replace(options, velocity=velocity)))
        for velocity, share in shares.items()
        if share > 0
    ]

    def losses(generated: torch.Tensor) -> torch.Tensor:
        total = sum((share * loss_fn(generated) for share, loss_fn in terms), generated.new_zeros(generated.shape[0]))
        if settings.jerk_weight > 0:
            total = total + settings.jerk_weight * deviation_jerk(generated, contents.to(generated.dtype))
        return total

    return losses


def refine_actor(
    actor: torch.nn.Module,
    style_mm: NDArray[np.float64],
    settings: RefineSettings,
    *,
    encoder: Any = None,
    optimizer_state: dict[str, Any] | None = None,
    first_step: int = 0,
    stop_step: int | None = None,
    on_step: Callable[[int, float, torch.optim.Optimizer], None] | None = None,
) -> torch.optim.Optimizer:
    """Refine ``actor`` in place for ``settings.steps`` steps (from ``first_step``, for resuming).

    Each step rolls the actor out on fresh training contents (:func:`training_batch`), computes the
    mean :func:`training_losses` of ``style_mm`` (50, 3) mm (the paper's weights; the faithful loss mixed
    with the signed-velocity one by ``settings.signed_share``, plus the jerk penalty) and takes one Adam step.
    ``on_step(step, loss, optimizer)`` is called after each step (validation, checkpoints);
    ``optimizer_state`` restores Adam's moments on resume; ``stop_step`` ends the run early (before that
    step) while keeping the schedule of ``settings.steps``. Returns the optimizer.
    """
    model = load_encoder(encoder)
    style = torch.as_tensor(np.asarray(style_mm, dtype=np.float32))[None]
    if style.shape != (1, WINDOW_SAMPLES, 3) or not torch.isfinite(style).all():
        raise ValueError(f"style_mm must be a finite (50, 3) window; got {tuple(style.shape[1:])}")
    optimizer = torch.optim.Adam(actor.parameters(), lr=settings.rate(first_step))
    if optimizer_state is not None:
        optimizer.load_state_dict(optimizer_state)
    actor.train()
    for step in range(first_step, settings.steps if stop_step is None else min(stop_step, settings.steps)):
        for group in optimizer.param_groups:
            group["lr"] = settings.rate(step)
        contents = torch.as_tensor(training_batch(settings, step), dtype=torch.float32)
        generated = rollout(actor, contents, action_mode=settings.action_mode, time_feature=settings.time_feature)
        loss = training_losses(model, contents, style, settings)(generated).mean()
        optimizer.zero_grad()
        loss.backward()
        torch.nn.utils.clip_grad_norm_(actor.parameters(), settings.max_grad_norm)
        optimizer.step()
        if on_step is not None:
            actor.eval()
            on_step(step, float(loss.item()), optimizer)
            actor.train()
    actor.eval()
    return optimizer
