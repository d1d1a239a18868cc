"""Trained style policies: load one (bundled by style name, our actor file, or an SB3 zip), save one small.

A :class:`StylePolicy` is the actor of a TD3 model plus the env options it was trained with
(``action_mode``, ``time_feature``): what is needed to run it on any body, offline
(:func:`npst3_gym.stylize.stylize`) or online (:class:`npst3_gym.stylize.online.OnlineStylizer`).

Formats:

- **Actor file** (what the package bundles, written by :func:`save_policy`): ``NAME.pt`` holds the
  actor's tensors (``torch.save`` of a state dict, read with ``weights_only=True``: no code is run),
  ``NAME.json`` the model card (env options, network keywords, training facts, the ``.pt``'s sha256,
  checked on load). The card itself is covered by ``card_sha256``, the sha256 of its canonical JSON
  without that field (:func:`card_checksum`), checked on load too: an edited ``style``, a deleted
  ``style_window_mm`` or a switched ``action_mode`` is an error, not a different policy. Write a card
  with :func:`write_card` (which seals it). A few hundred kB instead of the 12-MB SB3 zip (which also
  holds the critics and the optimisers' states).
- **SB3 zip** (``TD3.save``, rl_zoo3 runs): read with ``TD3.load``, which unpickles parts of the
  file with cloudpickle — that runs code, so load zips only from sources you trust. The env
  options come from the rl_zoo3 run's config beside the zip (``npst3_gym.sb3.zoo.saved_env_kwargs``,
  read with a safe YAML loader that accepts only the tags rl_zoo3 writes);
  without one, ``time_feature`` is read from the observation space and ``action_mode`` defaults
  to the env's ``absolute`` unless given.
"""

from __future__ import annotations

import hashlib
import json
import os
from collections.abc import Mapping
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any, TypeAlias

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.files import PathLike, atomic_write, sha256, warn_pickle_once
from npst3_gym.core.losses import PROFILE_NAMES, ProfileName, loss_profile
from npst3_gym.core.motion import WINDOW_SAMPLES
from npst3_gym.core.names import ENV_BY_ROBOT, POLICY_KINDS, PolicyKind, check_robot
from npst3_gym.core.options import check_flag
from npst3_gym.core.stepping import ACTION_MODES, ActionMode
from npst3_gym.envs.spaces import action_space, observation_space
from npst3_gym.motions.styles import list_styles, load_style
from npst3_gym.sb3.zoo import saved_env_kwargs

FORMAT = "npst3-gym actor v1"
#: The card field holding the sha256 of the rest of the card (:func:`card_checksum`).
CARD_CHECKSUM = "card_sha256"
#: The keywords a card's ``policy_kwargs`` may hold (those :func:`save_policy` writes).
CARD_POLICY_KWARGS: frozenset[str] = frozenset({"preset", "net_arch", "features_extractor_kwargs", "anchor_bound"})


@dataclass
class StylePolicy:
    """A style policy: ``predict(obs, deterministic=True)`` as in SB3, and the env options it needs.

    Attributes:
        actor: the SB3 TD3 actor (torch module) mapping observations to actions in [-1, 1]^3.
        action_mode: ``"absolute"`` or ``"residual"`` (see npst3_gym.envs.core).
        time_feature: whether observations carry the ``step`` key.
        style: the style it was trained for, if known.
        card: the model card (training facts), if any.
    """

    actor: Any
    action_mode: str = "absolute"
    time_feature: bool = False
    style: str | None = None
    card: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.action_mode not in ACTION_MODES:
            raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}; got {self.action_mode!r}")
        self.time_feature = check_flag(self.time_feature, "time_feature")
        self.actor.eval()

    @property
    def profile(self) -> str:
        """The loss profile it was trained for (its card's ``profile``; ``faithful`` for a card without one)."""
        return loss_profile(self.card.get("profile")).name

    @property
    def env_options(self) -> dict[str, Any]:
        """The env keyword arguments this policy needs (pass them to ``gymnasium.make``): its action mode, time
        feature and loss profile (the reward it was trained for)."""
        return {"action_mode": self.action_mode, "time_feature": self.time_feature, "profile": self.profile}

    @property
    def style_mm(self) -> NDArray[np.float64]:
        """The style window (50, 3) mm it was trained for: from its card (``train-style`` records it), else the
        bundled style of its name."""
        if "style_window_mm" in self.card:
            return np.asarray(self.card["style_window_mm"], dtype=np.float64)
        if self.style is None:
            raise ValueError("this policy does not say which style it was trained for; pass style=... to make_env")
        return load_style(self.style)

    def make_env(self, robot: str = "point", style: Any = None, **kwargs: Any) -> Any:
        """The env this policy runs in: ``gymnasium.make`` of ``robot``'s env id with its action mode and time
        feature, and its own style (or ``style``: a bundled name, a demo file or a (50, 3) window in mm) for the
        reward. Other keyword arguments go to the env (``content``, ``render_mode``, ...)."""
        import gymnasium as gym

        env_id = ENV_BY_ROBOT[check_robot(robot)]
        return gym.make(env_id, style=self.style_mm if style is None else style, **self.env_options, **kwargs)

    @property
    def observation_keys(self) -> tuple[str, ...]:
        """The observation keys the actor reads."""
        return ("content", "generated", "step") if self.time_feature else ("content", "generated")

    def act(self, observation: dict[str, NDArray[np.float32]]) -> NDArray[np.float32]:
        """The deterministic action (3,) for one observation; the fast path of :meth:`predict`."""
        import torch

        keys = self.observation_keys
        missing = [key for key in keys if key not in observation]
        if missing:
            raise ValueError(
                f"the observation lacks {missing}; run the policy in the env it was trained in: policy.make_env(robot) "
                f"or gymnasium.make(env_id, **policy.env_options) = {self.env_options}"
            )
        with torch.no_grad():
            batch = {key: torch.as_tensor(observation[key], dtype=torch.float32)[None] for key in keys}
            return self.actor(batch)[0].numpy()

    def predict(
        self,
        observation: dict[str, NDArray[np.float32]],
        state: Any = None,
        episode_start: Any = None,
        deterministic: bool = True,
    ) -> tuple[NDArray[np.float32], None]:
        """SB3's ``predict``: actions for one observation (3,) or a batch of them (B, 3); TD3's actor is
        deterministic, so ``deterministic`` is accepted for compatibility only."""
        import torch

        content = np.asarray(observation["content"], dtype=np.float32)
        if content.shape == (WINDOW_SAMPLES, 3):
            return self.act(observation), None
        with torch.no_grad():
            batch = {k: torch.as_tensor(np.asarray(observation[k], dtype=np.float32)) for k in self.observation_keys}
            return self.actor(batch).numpy(), None


def policy_spaces(time_feature: bool) -> tuple[Any, Any]:
    """The observation and action spaces of the NPST3 envs (with or without the time feature)."""
    return observation_space(time_feature), action_space()


def _network_kwargs(policy: Any) -> dict[str, Any]:
    kwargs = {
        "preset": getattr(policy, "preset", "cpu"),
        "net_arch": policy.net_arch,
        "features_extractor_kwargs": dict(policy.features_extractor_kwargs),
    }
    if getattr(policy, "anchor_bound", None) is not None:  # an anchored actor: its anchor's weights are in its file
        kwargs["anchor_bound"] = policy.anchor_bound
    return json.loads(json.dumps(kwargs))  # tuples → lists; fails loudly on anything not JSON


def save_policy(
    model: Any, path: str | Path, *, action_mode: str, time_feature: bool | None = None, **card: Any
) -> Path:
    """Write a TD3 model's actor as ``path.pt`` + model card ``path.json``; returns the ``.pt`` path.

    Args:
        model: an SB3 TD3 model with an :class:`~npst3_gym.sb3.policies.NPST3Policy` (or its policy).
        path: where to write, with or without the ``.pt`` suffix.
        action_mode: the env action mode it was trained with.
        time_feature: whether it observes ``step`` (default: read from its observation space).
        card: more facts for the model card (style, steps, seed, wall-clock, evaluation numbers).
    """
    import torch

    policy = getattr(model, "policy", model)
    if action_mode not in ACTION_MODES:
        raise ValueError(f"action_mode must be one of {list(ACTION_MODES)}; got {action_mode!r}")
    if time_feature is None:  # the extractor knows, for the Dict and the flat layout alike
        time_feature = bool(policy.actor.features_extractor.has_step)
    weights = Path(path).with_suffix(".pt")
    weights.parent.mkdir(parents=True, exist_ok=True)
    state = {key: value.detach().cpu().clone() for key, value in policy.actor.state_dict().items()}
    torch.save(state, weights)
    payload = {
        "format": FORMAT,
        **card,
        "action_mode": action_mode,
        "time_feature": bool(time_feature),
        "policy_kwargs": _network_kwargs(policy),
        "weights": weights.name,
        "sha256": sha256(weights),
    }
    write_card(weights.with_suffix(".json"), payload)
    return weights


def card_checksum(card: Mapping[str, Any]) -> str:
    """The sha256 hex digest of a card's canonical JSON (sorted keys, no spaces) without ``card_sha256``."""
    body = {key: value for key, value in card.items() if key != CARD_CHECKSUM}
    text = json.dumps(body, sort_keys=True, separators=(",", ":"), default=float)
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def seal_card(card: Mapping[str, Any]) -> dict[str, Any]:
    """The card as JSON gives it back, with ``card_sha256`` set (:func:`card_checksum`)."""
    plain = json.loads(json.dumps({k: v for k, v in card.items() if k != CARD_CHECKSUM}, default=float))
    return {**plain, CARD_CHECKSUM: card_checksum(plain)}


def write_card(path: str | Path, card: Mapping[str, Any]) -> Path:
    """Write a sealed model card (:func:`seal_card`) to ``path`` atomically (``core.files.atomic_write``);
    returns the path. To re-seal a card edited on purpose: ``write_card(p, json.loads(p.read_text()))``."""
    text = json.dumps(seal_card(card), indent=2) + "\n"
    return atomic_write(path, lambda temporary: temporary.write_text(text))


def _check_card(card: Any, card_path: Path) -> dict[str, Any]:
    """The card, checked: a JSON object of our format, with its keys, its checksum and sane option values."""
    if not isinstance(card, dict):
        raise ValueError(f"{card_path}: a model card is a JSON object; got a JSON {type(card).__name__}")
    if card.get("format") != FORMAT:
        raise ValueError(
            f"{card_path}: not an npst3-gym actor card (format {card.get('format')!r}, expected {FORMAT!r})"
        )
    missing = [key for key in ("time_feature", "action_mode", "policy_kwargs", CARD_CHECKSUM) if key not in card]
    if missing:
        raise ValueError(f"{card_path}: the model card lacks {missing} (save_policy writes them)")
    if card[CARD_CHECKSUM] != card_checksum(card):
        raise ValueError(
            f"{card_path}: the model card was changed after it was written (its card_sha256 does not match); "
            "restore it, or re-seal a deliberate edit with npst3_gym.sb3.style_policy.write_card"
        )
    if card["action_mode"] not in ACTION_MODES:
        raise ValueError(f"{card_path}: action_mode must be one of {list(ACTION_MODES)}; got {card['action_mode']!r}")
    if not isinstance(card["time_feature"], bool):
        raise ValueError(f"{card_path}: time_feature must be true or false; got {card['time_feature']!r}")
    kwargs = card["policy_kwargs"]
    if not isinstance(kwargs, dict):
        raise ValueError(f"{card_path}: policy_kwargs must be a JSON object; got {kwargs!r}")
    unknown = sorted(set(kwargs) - CARD_POLICY_KWARGS)
    if unknown:
        raise ValueError(
            f"{card_path}: unknown policy_kwargs {unknown}; an actor card holds {sorted(CARD_POLICY_KWARGS)}"
        )
    return card


def policy_from_card(card: dict[str, Any]) -> Any:
    """A fresh :class:`~npst3_gym.sb3.policies.NPST3Policy` with the network and spaces an actor card
    describes (its weights untrained: load the actor's state dict into ``.actor``)."""
    from npst3_gym.sb3.policies import NPST3Policy

    return NPST3Policy(*policy_spaces(bool(card["time_feature"])), lambda _: 0.0, **card["policy_kwargs"])


def _load_actor_file(weights: Path) -> StylePolicy:
    import torch

    card_path = weights.with_suffix(".json")
    if not card_path.is_file():
        raise FileNotFoundError(f"{weights}: its model card {card_path.name} is missing (save_policy writes both)")
    try:
        card = _check_card(json.loads(card_path.read_text()), card_path)
    except (UnicodeDecodeError, json.JSONDecodeError) as error:
        raise ValueError(f"{card_path}: not a JSON model card ({error})") from error
    digest = sha256(weights)
    if digest != card.get("sha256"):
        raise ValueError(f"{weights}: sha256 {digest[:12]}… does not match its card's {str(card.get('sha256'))[:12]}…")
    try:
        policy = policy_from_card(card)
    except Exception as error:  # network keywords SB3 refuses (it asserts, raises TypeError, ...): name the card
        reason = f"{type(error).__name__}: {error}"
        raise ValueError(f"{card_path}: its policy_kwargs do not make a policy ({reason})") from error
    try:
        state = torch.load(weights, map_location="cpu", weights_only=True)
        policy.actor.load_state_dict(state)
    except Exception as error:  # a corrupt or foreign file: say which, not torch's internals
        raise ValueError(f"{weights}: cannot load the actor weights ({type(error).__name__}: {error})") from error
    return StylePolicy(policy.actor, card["action_mode"], bool(card["time_feature"]), card.get("style"), card)


def load_td3(path: PathLike, **kwargs: Any) -> Any:
    """``stable_baselines3.TD3.load(path, **kwargs)``, without SB3's false alarm on n-step models.

    A model trained with ``n_steps`` > 1 saves ``replay_buffer_class=NStepReplayBuffer`` with ``n_steps`` and
    ``gamma`` in its ``replay_buffer_kwargs``; loading it, SB3 warns that ``n_steps`` "is ignored because a custom
    replay_buffer_class was passed", although the saved kwargs do set the n-step returns up. Only that warning is
    silenced, and only when the loaded model's buffer kwargs carry its ``n_steps``.
    """
    import warnings

    from stable_baselines3 import TD3

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        model = TD3.load(Path(path), **kwargs)
    configured = model.replay_buffer_kwargs.get("n_steps") == model.n_steps
    for warning in caught:
        false_alarm = configured and "is ignored because a custom `replay_buffer_class`" in str(warning.message)
        if not false_alarm:
            warnings.warn_explicit(warning.message, warning.category, warning.filename, warning.lineno)
    return model


def _load_zip(path: Path, action_mode: str | None) -> StylePolicy:
    warn_pickle_once(path, "SB3 model zip")
    try:
        model = load_td3(path, device="cpu")
    except Exception as error:
        raise ValueError(f"{path}: not a loadable SB3 TD3 zip ({type(error).__name__}: {error})") from error
    saved = saved_env_kwargs(path)
    mode = action_mode or saved.get("action_mode", "absolute")
    actor = model.policy.actor
    from gymnasium import spaces

    if isinstance(model.observation_space, spaces.Box):  # trained on the flat layout (n-step returns)
        # the same weights in the Dict layout the env gives (the extractor reads both): as an actor file loads
        time_feature = bool(actor.features_extractor.has_step)
        policy = policy_from_card({"time_feature": time_feature, "policy_kwargs": _network_kwargs(model.policy)})
        policy.actor.load_state_dict(actor.state_dict())
        actor = policy.actor
    else:
        time_feature = "step" in getattr(model.observation_space, "spaces", {})
    card = {"source": str(path), **({"profile": saved["profile"]} if saved.get("profile") is not None else {})}
    return StylePolicy(actor, mode, time_feature, saved.get("style"), card)


def _bundled_folder(kind: str = "refined", profile: str | None = None) -> Path:
    """The package folder of the bundled policies of a kind trained on a loss profile (None: ``faithful``, the
    envs' default, on which every kind has its main set; another profile's set is a subfolder named after it)."""
    if kind not in POLICY_KINDS:
        raise ValueError(f"kind must be one of {list(POLICY_KINDS)}; got {kind!r}")
    profile_name = loss_profile(profile).name  # checks the name
    folder = Path(str(resources.files("npst3_gym") / "data" / "policies"))
    folder = folder if kind == "refined" else folder / kind
    return folder if profile_name == "faithful" else folder / profile_name


def bundled_policy_path(
    style: str, robot: str = "point", kind: str = "refined", profile: str | None = None
) -> Path | None:
    """The bundled actor file of a kind and loss profile (None: ``faithful``) for a style (the robot's own if one was
    trained, else the point body's); None if there is none."""
    folder = _bundled_folder(kind, profile)
    for name in (f"{style}_{robot}", f"{style}_point"):
        candidate = folder / f"{name}.pt"
        if candidate.is_file():
            return candidate
    return None


def list_policies(kind: str = "refined", profile: str | None = None) -> list[str]:
    """Names (``style_robot``) of the bundled policies of a kind (:data:`POLICY_KINDS`) trained on a loss profile
    (None: ``faithful``)."""
    folder = _bundled_folder(kind, profile)
    return sorted(p.stem for p in folder.glob("*.pt")) if folder.is_dir() else []


def bundled_sets() -> str:
    """The bundled policy sets, one phrase (``kind`` / ``profile``: how many), for error messages."""
    parts = []
    for kind in POLICY_KINDS:
        for profile in PROFILE_NAMES:
            count = len(list_policies(kind, profile))
            if count:
                parts.append(f"kind={kind!r} profile={profile!r}: {count}")
    return "bundled sets: " + ", ".join(parts)


def _agreeing(policy: StylePolicy, action_mode: str | None) -> StylePolicy:
    """The policy, if ``action_mode`` is None or its own (an actor file's card fixes it; only a zip needs it)."""
    if action_mode is not None and action_mode != policy.action_mode:
        raise ValueError(
            f"this policy was trained with action_mode {policy.action_mode!r} (its card says so); got "
            f"action_mode={action_mode!r}: leave it out (it is for SB3 zips without an rl_zoo3 config)"
        )
    return policy


#: What names a style policy: a bundled style name, an actor ``.pt`` (with its ``.json`` card), a ``train-style``
#: output folder, an SB3 TD3 ``.zip``, or a :class:`StylePolicy`.
PolicySource: TypeAlias = "str | os.PathLike[str] | StylePolicy"


def load_policy(
    source: PolicySource,
    robot: str = "point",
    *,
    action_mode: ActionMode | None = None,
    kind: PolicyKind = "refined",
    profile: ProfileName | None = None,
) -> StylePolicy:
    """Load a style policy.

    Args:
        source: a bundled style name (``"happy"``), an actor file (``.pt`` with its ``.json``), a
            ``train-style`` output folder (its ``actor.pt``), an SB3 TD3 ``.zip`` (unpickles: trusted files
            only), or a StylePolicy (returned as is).
        robot: the body it will run on (``point``, ``panda``, ``teo``): picks that robot's bundled
            policy where one exists, else the point body's.
        action_mode: for a zip without an rl_zoo3 config, the action mode it was trained with
            (``"absolute"`` or ``"residual"``); for any other source None or the policy's own (else ValueError).
        kind: for a bundled style name, which of :data:`POLICY_KINDS` (``"td3"``: stock TD3's, where bundled).
        profile: for a bundled style name, the loss profile the policy was trained on (None: ``faithful``, the
            envs' default; ``load_policy("happy", kind="td3", profile="fidelity")``); for any other source None
            (a file's card says its profile: ``.profile``).
    """
    if action_mode is not None and action_mode not in ACTION_MODES:
        raise ValueError(f"action_mode must be one of {list(ACTION_MODES)} or None; got {action_mode!r}")
    folder_source = isinstance(source, (str, os.PathLike)) and Path(source).is_dir()
    style_name = isinstance(source, str) and not source.endswith((".pt", ".zip")) and "/" not in source
    if profile is not None and (folder_source or not style_name):
        what = repr(str(source)) if isinstance(source, (str, os.PathLike)) else f"a {type(source).__name__}"
        raise ValueError(
            f"profile={profile!r} picks among the bundled policies of a style name; {what} is not one, and "
            "its card says its profile (StylePolicy.profile): leave profile out"
        )
    if isinstance(source, StylePolicy):
        return _agreeing(source, action_mode)
    check_robot(robot)
    if folder_source:  # a train-style output folder
        folder = Path(source)
        if not (folder / "actor.pt").is_file():
            raise FileNotFoundError(f"{folder}: no actor.pt in this folder (npst3-gym train-style writes one)")
        return _agreeing(_load_actor_file(folder / "actor.pt"), action_mode)
    if style_name:
        assert isinstance(source, str)
        if source not in list_styles():
            raise ValueError(f"unknown style {source!r}; bundled styles are {list_styles()} (or give a .pt/.zip file)")
        bundled = bundled_policy_path(source, robot, kind, profile)
        if bundled is None:
            on = "" if loss_profile(profile).name == "faithful" else f" trained on the {profile} profile"
            raise FileNotFoundError(
                f"no bundled {'' if kind == 'refined' else kind + ' '}policy{on} for style {source!r} "
                f"(bundled: {list_policies(kind, profile) or 'none'}; {bundled_sets()}); "
                "train one with `npst3-gym train-style --demo FILE --name NAME --out DIR` and pass that folder, "
                "or use method='optimize'"
            )
        loaded = _load_actor_file(bundled)
        if loaded.profile != loss_profile(profile).name:  # a file bundled into another profile's set
            raise ValueError(
                f"{bundled}: its card says it was trained on the {loaded.profile} profile, but it is in the "
                f"{loss_profile(profile).name} set; bundle it into its own profile's folder (tools/bundle_policies.py)"
            )
        return _agreeing(loaded, action_mode)
    path = Path(source)
    if not path.is_file():
        raise FileNotFoundError(f"policy file not found: {path}")
    if path.suffix == ".zip":
        return _load_zip(path, action_mode)
    if path.suffix == ".pt":
        return _agreeing(_load_actor_file(path), action_mode)
    raise ValueError(f"{path}: a policy is a bundled style name, an actor .pt file or an SB3 .zip")


def start_from(model: Any, init_policy: Any) -> Any:
    """Start a TD3 model's actor (and its target) from a trained policy (a bundled name, an actor file, a folder)."""
    source = load_policy(init_policy)
    if (source.action_mode, source.time_feature) != ("residual", True):
        raise ValueError(f"init_policy {init_policy!r}: needs residual actions and the time feature")
    from npst3_gym.sb3.policies import AnchoredActor, set_anchor

    try:
        if isinstance(model.policy.actor, AnchoredActor) and not isinstance(source.actor, AnchoredActor):
            set_anchor(model.policy.actor, source.actor.state_dict())  # the source becomes the anchor TD3 corrects
        else:
            model.policy.actor.load_state_dict(source.actor.state_dict())
    except RuntimeError:
        raise ValueError(f"init_policy {init_policy!r}: its actor is another network than the TD3 config's") from None
    model.policy.actor_target.load_state_dict(model.policy.actor.state_dict())
    return model
