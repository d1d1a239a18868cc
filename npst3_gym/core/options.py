"""Checks of option values that come from keyword arguments or configs (YAML, JSON, the command line)."""

from __future__ import annotations

from typing import Any

import numpy as np


def check_flag(value: Any, name: str) -> bool:
    """``value`` as a bool; raises ValueError for anything but ``True``/``False`` (numpy's included).

    ``bool("false")`` is True, so a string such as ``"false"`` from a config would silently switch an
    option on: it is refused, as are numbers and None.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    raise ValueError(f"{name} must be True or False; got {value!r} ({type(value).__name__}); write it without quotes")
