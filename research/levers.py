"""The levers of the TD3 study: each changes the CPU profile (npst3_gym.sb3.hyperparams.td3.CPU) in one way.

Research, not product: ``python -m research.td3_levers`` trains them and ``python -m research.td3_report``
writes their table; a test checks that every lever is a config ``npst3-gym train-style --method td3`` takes.
"""

from __future__ import annotations

import copy
from typing import Any

from npst3_gym.sb3.hyperparams.td3 import CPU, FLAT_OBSERVATION, RELATIVE_TO_FOLLOW, REWARD_CRITIC

#: The demonstrations' callback (npst3_gym.learn.demos): optimiser transitions in TD3's replay buffer.
DEMOS = "npst3_gym.learn.demos.DemoCallback"
HOLD_NOISE = "npst3_gym.sb3.callbacks.HoldActionNoise"


def _wrappers(*extra: str) -> list[Any]:
    return [*CPU["env_wrapper"], *extra]


def _demos(critic: dict[str, Any] | None = None, **demos: Any) -> dict[str, Any]:
    """A demonstrations lever: the reward critic's profile (or ``critic``'s policy_kwargs), the DemoCallback with
    ``demos``, and TD3 learning from the first step (no random-action warm-up: the buffer holds the demos)."""
    return {
        "policy_kwargs": critic or {"preset": "cpu", "reward_critic": True},
        "learning_starts": 0,
        "callback": [*REWARD_CRITIC["callback"], {DEMOS: {"episodes": 200, **demos}}],  # ``demos`` may override
    }


def _anchored(policy: dict[str, Any] | None = None, **config: Any) -> dict[str, Any]:
    """A trust-region polisher of the style's bundled actor: the reward critic, the actor a correction of at most
    0.15 per axis of its frozen start at a tenth of the critic's rate after 2,000 critic-only updates; ``policy``
    changes its policy_kwargs, ``config`` the rest."""
    policy_kwargs = {"preset": "cpu", "reward_critic": True, "anchor_bound": 0.15, "actor_lr_scale": 0.1}
    return {
        "init_policy": "{style}",
        "critic_warmup": 2000,
        **config,
        "policy_kwargs": {**policy_kwargs, **(policy or {})},
    }


#: The reward critic's policy_kwargs with the actor at a tenth of the critic's rate.
_CRITIC_ACTOR01 = {"preset": "cpu", "reward_critic": True, "actor_lr_scale": 0.1}

#: The demonstrations levers' common settings: 200 optimised episodes; clone: the actor warm-started by cloning
#: them (40 epochs); dagger: 24 relabels (8 of the actor's episodes x 3 prefixes) every 500 env steps.
_CLONE = {"clone_epochs": 40}
_DAGGER = {"dagger_every": 500, "dagger_episodes": 8}
#: The reward critic's policy_kwargs with the actor at a hundredth of the critic's rate.
_CRITIC_ACTOR001 = {"preset": "cpu", "reward_critic": True, "actor_lr_scale": 0.01}
#: The `demos1000-*` levers' demonstrations: 1,000 optimised episodes, half of each batch from a 60,000-transition
#: store of them, and the DAgger relabels.
_DEMOS1000 = {"episodes": 1000, "demo_share": 0.5, "demo_capacity": 60_000, **_DAGGER}


def _held(lever: dict[str, Any], hold_steps: int) -> dict[str, Any]:
    """``lever`` with its Gaussian exploration noise held for ``hold_steps`` env steps (HoldActionNoise)."""
    return {**lever, "callback": [*lever["callback"], {HOLD_NOISE: {"hold_steps": hold_steps}}]}


#: The levers of the TD3 study (``python -m research.td3_levers``, research/results/td3.md): each changes the CPU
#: profile in one way (or combines the ones that won), at equal env steps.
# the clone of 1,000 optimised episodes, held while the critic learns it: 2,000 critic-only updates, then the actor at
# 1/100 of the critic's rate (the `demos1000-clone-dagger-share0.5-warmup-actor0.01` lever and its variants)
_CLONE_HELD: dict[str, Any] = {**_demos(_CRITIC_ACTOR001, **_DEMOS1000, **_CLONE), "critic_warmup": 2000}

# the `demos1000-clone6-dagger-share0.5-warmup-actor0.01` lever (why: at its entry) and its variants
_CLONE6_HELD: dict[str, Any] = {
    **_demos(
        _CRITIC_ACTOR001,
        **{**_DEMOS1000, "demo_capacity": 120_000},
        clone_rounds=6,
        clone_round_episodes=96,
        **_CLONE,
    ),
    "critic_warmup": 2000,
}
# the `demos1000-dagger-share0.5-actor0.1` lever: TD3 from the follow start with the 1,000 episodes
_DEMOS1000_ACTOR01: dict[str, Any] = _demos(_CRITIC_ACTOR01, **_DEMOS1000)

LEVERS: dict[str, dict[str, Any]] = {
    "base": {},
    "relative": {"env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "n10": {"n_steps": 10, "env_wrapper": _wrappers(FLAT_OBSERVATION)},
    "n49": {"n_steps": 49, "env_wrapper": _wrappers(FLAT_OBSERVATION)},
    "relative-n10": {"n_steps": 10, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW, FLAT_OBSERVATION)},
    "relative-n49": {"n_steps": 49, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW, FLAT_OBSERVATION)},
    "relative-batch1024": {"batch_size": 1024, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "relative-lr3e-4": {"learning_rate": 3.0e-4, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "relative-grad4": {"gradient_steps": 4, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "relative-tnoise0.05": {
        "target_policy_noise": 0.05,
        "target_noise_clip": 0.15,
        "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW),
    },
    "relative-noise0.2": {"noise_std": 0.2, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    "relative-actor0.1": {
        "policy_kwargs": {"preset": "cpu", "actor_lr_scale": 0.1},
        "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW),
    },
    "relative-gamma0.9": {"gamma": 0.9, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    # four envs: four transitions (four contents' worth of data) per gradient update; compare at equal updates
    "relative-envs4": {"n_envs": 4, "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW)},
    # what the reward is computed from as inputs: the encoder's features (content difference, Gram) to both networks
    "loss-features": {"policy_kwargs": {"preset": "cpu", "features_extractor_kwargs": {"loss_features": True}}},
    "relative-loss-features": {
        "policy_kwargs": {"preset": "cpu", "features_extractor_kwargs": {"loss_features": True}},
        "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW),
    },
    # the critic judges the afterstate (the point the action moves to is in its input): dQ/da through the stepping rule
    "afterstate": {"policy_kwargs": {"preset": "cpu", "afterstate_critic": True}},
    "afterstate-loss-features": {
        "policy_kwargs": {
            "preset": "cpu",
            "afterstate_critic": True,
            "features_extractor_kwargs": {"loss_features": True},
        }
    },
    # the critic computes the known step reward exactly and learns only the rest (npst3_gym.sb3.critics)
    "reward-critic": {"policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    "reward-critic-gamma0.9": {"gamma": 0.9, "policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    # gamma 0: TD3's target is the step reward, the learned part fits r - r = 0, and the actor climbs the exact
    # step reward: it learns the one-step greedy policy (itself above following: research/results/notes.md)
    "reward-critic-gamma0": {"gamma": 0.0, "policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    "reward-critic-loss-features": {
        "policy_kwargs": {"preset": "cpu", "reward_critic": True, "features_extractor_kwargs": {"loss_features": True}}
    },
    # the actor at 1/10 of the critic's rate: smaller steps along the exact reward's gradient
    "reward-critic-actor0.1": {"policy_kwargs": _CRITIC_ACTOR01},
    # four envs (the batched vector env): four transitions per gradient update, a quarter of the updates at equal steps
    "reward-critic-envs4": {"n_envs": 4, "policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    # the same, the actor held still for the first 2,000 updates while the learned part of the critic settles
    "reward-critic-warmup": {"critic_warmup": 2000, "policy_kwargs": {"preset": "cpu", "reward_critic": True}},
    # TD3 as a polisher of the style's bundled (refined) actor: the critic learns it first, the actor moves slowly
    "polish": {
        "init_policy": "{style}",
        "critic_warmup": 2000,
        "policy_kwargs": {"preset": "cpu", "actor_lr_scale": 0.01},
        "env_wrapper": _wrappers(RELATIVE_TO_FOLLOW),
    },
    "reward-critic-polish": {
        "init_policy": "{style}",
        "critic_warmup": 2000,
        "policy_kwargs": _CRITIC_ACTOR001,
    },
    # the polisher in a trust region: the actor a correction of at most 0.15 per axis (action units) of its frozen
    # start (npst3_gym.sb3.policies.AnchoredActor), so a critic that cannot yet judge the start cannot walk it away
    "anchored-polish": _anchored(),
    # the same in a trust region a fifth as wide (0.9 mm): does TD3 lose the start by a wrong direction (as much
    # as the bound allows) or by too long a step along a right one (a loss that shrinks with the bound's square)?
    "anchored-polish-bound0.03": _anchored({"anchor_bound": 0.03}),
    # the same with exploration and target smoothing inside the bound: the critic learns the value of (nearly) the
    # actor itself, not of a policy jittering by +-0.5 that calm and sad punish (target noise 0.2 clipped at 0.5)
    "anchored-polish-lownoise": _anchored(noise_std=0.03, target_policy_noise=0.02, target_noise_clip=0.05),
    # the trust region with a pessimistic actor: five learned heads, the actor climbs r + their minimum
    # (npst3_gym.sb3.critics.RewardCritic): anchor_drift found the correction following the learned part's dq/da
    # where it disagrees with the returns, so climb only where an ensemble agrees
    "anchored-polish-pessimistic5": _anchored({"n_critics": 5, "pessimistic_actor": True}),
    # the trust region with a critic trained four times as much at the same number of actor updates (4 gradient
    # steps per env step, the actor every 8th: half an actor update per env step, as with the default delay 2), and
    # the critic-only warm-up as long in env steps (8,000 updates): does a more accurate critic point the right way?
    "anchored-polish-critic4x": _anchored(critic_warmup=8000, gradient_steps=4, policy_delay=8),
    # the trust region, undiscounted: the step reward is the loss of the window so far, so an early step's effect is
    # spread over every later step's reward, and gamma 0.99 weighs the last (the whole window's) by 0.99^48 = 0.62
    # where the gain (an undiscounted return) weighs it 1; the episode is 49 steps, so gamma 1 is well defined
    "anchored-polish-gamma1": _anchored(gamma=1.0),
    # the trust region with gamma 0: the learned part fits 0 and the correction climbs the known step reward alone;
    # if it loses what every gamma-0.99 variant loses, the learned part does not set the correction's direction
    "anchored-polish-gamma0": _anchored(gamma=0.0),
    # demonstrations in the replay buffer (npst3_gym.learn.demos, issue 27): optimiser episodes and DAgger relabels,
    # each transition the env's own; `share0.5`: kept apart, half of every batch; without it mixed in, aging out
    "demos": _demos(),
    "demos-share0.5": _demos(demo_share=0.5),
    "demos-clone-share0.5": _demos(demo_share=0.5, **_CLONE),
    "demos-clone-dagger-share0.5": _demos(demo_share=0.5, **_CLONE, **_DAGGER),
    "demos-dagger-share0.5-actor0.1": _demos(_CRITIC_ACTOR01, demo_share=0.5, **_DAGGER),
    "demos-clone-dagger-share0.5-actor0.1": _demos(_CRITIC_ACTOR01, demo_share=0.5, **_CLONE, **_DAGGER),
    # the warm start cloned again after 3 DAgger rounds of 32 contents x 3 prefixes (the relabels stored too)
    "demos-clone3-dagger-share0.5-actor0.1": _demos(
        _CRITIC_ACTOR01,
        demo_share=0.5,
        clone_rounds=3,
        clone_round_episodes=32,
        **_CLONE,
        **_DAGGER,
    ),
    # the clone's held-out gain is below its validation gain (calm 0.28 / 0.39, sad 0.37 / 0.53) and TD3 lowers it:
    # five times the optimiser's episodes for the clone to generalise, and the clone kept while the critic learns it
    # (the actor held still for 2,000 updates, then at 1/100 of the critic's rate)
    "demos1000-clone-dagger-share0.5-warmup-actor0.01": _CLONE_HELD,
    # the clone's held-out gain still lags its validation gain (calm 0.36 / 0.43 on fidelity): the warm start
    # relabelled by DAgger as train-style's full recipe relabels (6 rounds of 96 contents x 3 prefixes), every
    # relabel kept (the demonstrations' store doubled to hold them), then held as its twin holds it
    "demos1000-clone6-dagger-share0.5-warmup-actor0.01": _CLONE6_HELD,
    # the same with the noise held for 7 steps (the -hold7 lever of the one-round clone)
    "demos1000-clone6-dagger-share0.5-warmup-actor0.01-hold7": _held(_CLONE6_HELD, 7),
    # the same with exploration that drifts over the episode (SB3's Ornstein-Uhlenbeck noise, rl_zoo3's
    # `noise_type: ornstein-uhlenbeck`): per-step noise never improves on following calm or sad on fidelity, noise
    # held over a few steps improves on it in half the samples (research/chunk_noise.py, research/results/notes.md)
    "demos1000-clone-dagger-share0.5-warmup-actor0.01-ou": {**_CLONE_HELD, "noise_type": "ornstein-uhlenbeck"},
    # SB3's OU noise stays below 0.07 within an episode (less exploration, not held noise): the entry's own
    # Gaussian noise (std 0.1) held for 7 steps (npst3_gym.sb3.callbacks.HoldActionNoise), the hold with which a
    # perturbation of following improves on it in half of the samples (research/chunk_noise.py)
    "demos1000-clone-dagger-share0.5-warmup-actor0.01-hold7": _held(_CLONE_HELD, 7),
    # held for 16 steps: from a good start a longer hold improves on it more often (research/chunk_noise.py)
    "demos1000-clone-dagger-share0.5-warmup-actor0.01-hold16": _held(_CLONE_HELD, 16),
    # five times the optimiser's episodes from the follow start, without the clone: the lever with which TD3 itself
    # learns calm and sad (demos-dagger-share0.5-actor0.1) with more of the coordinated steps it cannot find alone
    "demos1000-dagger-share0.5-actor0.1": _DEMOS1000_ACTOR01,
    # the same from the follow start with the noise held for 7 steps: where a held perturbation of following
    # improves on it in half of the samples and a per-step one never does (research/chunk_noise.py)
    "demos1000-dagger-share0.5-actor0.1-hold7": _held(_DEMOS1000_ACTOR01, 7),
    # the style's bundled (refined) actor as the start in place of the clone (on fidelity calm's scores 0.472
    # held-out, above every calm clone), the optimiser's transitions in the buffer, held as the clone is held, and
    # the noise held for 7 steps: the lever with which TD3 climbed above its calm start (research/results/notes.md)
    "demos1000-dagger-share0.5-warmup-actor0.01-polish-hold7": _held(
        {**_demos(_CRITIC_ACTOR001, **_DEMOS1000), "critic_warmup": 2000, "init_policy": "{style}"}, 7
    ),
    # the same warm start, but TD3 corrects the clone within a trust region (npst3_gym.sb3.policies.AnchoredActor:
    # the clone is the frozen anchor, the actor at most 0.15 per axis from it), where the unbounded actor lost it
    "demos1000-clone-dagger-share0.5-warmup-anchored": {
        **_demos(
            {"preset": "cpu", "reward_critic": True, "anchor_bound": 0.15, "actor_lr_scale": 0.1},
            **_DEMOS1000,
            **_CLONE,
        ),
        "critic_warmup": 2000,
    },
    "demos-clone-dagger-share0.5-decay": _demos(demo_share=0.5, demo_decay_updates=5000, **_CLONE, **_DAGGER),
    "demos-clone-dagger": _demos(**_CLONE, **_DAGGER),
    "demos-clone-dagger-share0.5-nocritic": _demos({"preset": "cpu"}, demo_share=0.5, **_CLONE, **_DAGGER),
    "demos-clone-dagger-share0.5-n10": {
        **_demos({"preset": "cpu"}, demo_share=0.5, **_CLONE, **_DAGGER),
        "n_steps": 10,
        "env_wrapper": _wrappers(FLAT_OBSERVATION),
    },
}


def lever_config(name: str, style: str | None = None) -> dict[str, Any]:
    """The CPU profile changed by one lever of :data:`LEVERS` (a full train-style TD3 config); ``style`` fills
    the polisher's ``init_policy`` (the style's bundled policy)."""
    if name not in LEVERS:
        raise ValueError(f"unknown lever {name!r}; choose one of {sorted(LEVERS)}")
    config = copy.deepcopy({**CPU, **LEVERS[name]})  # the levers share their dicts: a run may not change them
    if config.get("init_policy") == "{style}":
        if style is None:
            raise ValueError(f"lever {name!r} starts from the style's bundled policy: give the style")
        config["init_policy"] = style
    return config
