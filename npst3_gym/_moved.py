"""The dotted paths of the flat layout (npst3-gym before the layered one): deprecated, removed in :data:`REMOVAL`.

SB3 zips pickle the policy class by its dotted path, zoo configs and saved rl_zoo3 runs name the
callback, the wrapper and the hyperparameter modules, and users' code imports the modules the
README showed. Each old path is an *alias* of the module that now holds it: importing it returns
that same module object (so classes are identical, pickles load, ``python -m`` runs it), and its
submodules follow (``npst3_gym.hyperparams.td3``). Importing an old path warns (``DeprecationWarning``,
naming the new path and the version that removes it), as Gymnasium and SB3 do. The package itself
reads every dotted name it is given (a zoo config's wrappers, callbacks and hyperparameter modules)
through :func:`normalise`, which warns once per old name and returns the new one.
"""

from __future__ import annotations

import importlib
import importlib.abc
import importlib.machinery
import importlib.util
import sys
import warnings
from collections.abc import Sequence
from types import CodeType, ModuleType

#: The version that removes the old paths (they were never in a published release).
REMOVAL = "0.2.0"

#: Old dotted path -> the module that holds it now.
MOVED: dict[str, str] = {
    "npst3_gym.motion": "npst3_gym.core.motion",
    "npst3_gym.content": "npst3_gym.core.content",
    "npst3_gym.losses": "npst3_gym.core.losses",
    "npst3_gym.stepping": "npst3_gym.core.stepping",
    "npst3_gym.kinematics": "npst3_gym.core.kinematics",
    "npst3_gym.readers": "npst3_gym.motions.readers",
    "npst3_gym.styles": "npst3_gym.motions.styles",
    "npst3_gym.style_generator": "npst3_gym.motions.style_generator",
    "npst3_gym.encoder_training": "npst3_gym.encoder.training",
    "npst3_gym.wrappers": "npst3_gym.envs.wrappers",
    "npst3_gym.policies": "npst3_gym.sb3.policies",
    "npst3_gym.callbacks": "npst3_gym.sb3.callbacks",
    "npst3_gym.hyperparams": "npst3_gym.sb3.hyperparams",
    "npst3_gym.zoo": "npst3_gym.sb3.zoo",
    "npst3_gym.style_policy": "npst3_gym.sb3.style_policy",
    "npst3_gym.optimize": "npst3_gym.learn.optimize",
    "npst3_gym.cloning": "npst3_gym.learn.cloning",
    "npst3_gym.refine": "npst3_gym.learn.refine",
    "npst3_gym.online": "npst3_gym.stylize.online",
    "npst3_gym.playback": "npst3_gym.stylize.playback",
    "npst3_gym.plots": "npst3_gym.stylize.plots",
    "npst3_gym.demo": "npst3_gym.cli.demo",
    "npst3_gym.stylize_job": "npst3_gym.cli.stylize_job",
}


def new_name(old: str) -> str | None:
    """The module an old dotted path (or a submodule of one) now names, or None if it did not move."""
    for prefix, target in MOVED.items():
        if old == prefix or old.startswith(prefix + "."):
            return target + old[len(prefix) :]
    return None


def _deprecation(old: str, new: str) -> str:
    return (
        f"{old} is the flat layout's path, deprecated and removed in npst3-gym {REMOVAL}: use {new} (an SB3 zip "
        "that stores the old path: load it and save it again; a zoo config: write the new path)"
    )


def _outside_the_package() -> int:
    """The stacklevel of the first caller outside npst3_gym: the warning names the user's line (their config
    reader, their script), not the package's own."""
    frame, level = sys._getframe(1), 1
    while frame.f_back is not None and frame.f_globals.get("__name__", "").startswith("npst3_gym"):
        frame, level = frame.f_back, level + 1
    return level


def normalise(dotted: str) -> str:
    """A dotted name (a module, or ``module.Attribute``) with an old path rewritten to the new one, warning
    (DeprecationWarning, at the first caller outside the package) when it rewrites; any other name as it is."""
    moved = new_name(dotted)
    if moved is None:
        return dotted
    warnings.warn(_deprecation(dotted, moved), DeprecationWarning, stacklevel=_outside_the_package())
    return moved


class _AliasLoader(importlib.abc.Loader):
    def __init__(self, target: str) -> None:
        self.target = target

    def create_module(self, spec: importlib.machinery.ModuleSpec) -> ModuleType:
        # stacklevel 2: warnings skips importlib's own frames, so this names the line that imports the old path
        warnings.warn(_deprecation(spec.name, self.target), DeprecationWarning, stacklevel=2)
        return importlib.import_module(self.target)

    def exec_module(self, module: ModuleType) -> None:
        """The target module is already executed."""

    def get_code(self, fullname: str) -> CodeType | None:
        """The target's code, for ``python -m OLD.PATH`` (runpy asks the loader for it)."""
        spec = importlib.util.find_spec(self.target)
        loader = spec.loader if spec is not None else None
        get_code = getattr(loader, "get_code", None)
        return get_code(self.target) if get_code is not None else None


class _AliasFinder(importlib.abc.MetaPathFinder):
    def find_spec(
        self, fullname: str, path: Sequence[str] | None, target: ModuleType | None = None
    ) -> importlib.machinery.ModuleSpec | None:
        moved = new_name(fullname)
        if moved is None:
            return None
        return importlib.util.spec_from_loader(fullname, _AliasLoader(moved))


_FINDER = _AliasFinder()


def install_aliases() -> None:
    """Make the old paths importable (first on ``sys.meta_path``: a package alias's submodules must
    resolve to the new modules, not be found a second time under the old name)."""
    if _FINDER not in sys.meta_path:
        sys.meta_path.insert(0, _FINDER)
