"""Online stylization: a teleoperation loop calls :meth:`OnlineStylizer.step` once per 10-Hz tick.

Each tick gives the operator's newest commanded point (mm) and returns the point to command. The
stylizer keeps the window state the policy observes: windows of 50 samples that share their
boundary sample (window k covers ticks 49k .. 49k + 49, as in :func:`npst3_gym.stylize.stylize`),
each expressed relative to the content's point at its start (the loss's motion frame is +-RT), the
generated motion continuing where the previous window ended. The policy only ever sees content
up to the current tick, so with ``ramp_ticks=0`` the stream gives the same motion as the offline
``policy`` stylizer on the point body, tick for tick (by default the style fades in over the first second).

The generated motion is assumed executed as commanded (the kinematic body); pass the measured
position with ``step(point, executed_mm=...)`` to close the loop on a real or simulated robot.

Latency: one tick is one actor forward pass plus a few numpy operations (benchmarks/online_latency.py).
torch's intra-op threads compete with other busy processes for single-sample inference; with one
thread (``torch.set_num_threads(1)``, which the ``npst3-gym online`` command sets) a tick stays
well under a millisecond on a 2-core machine even while another core is busy.
"""

from __future__ import annotations

import re
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from npst3_gym.core.motion import EPISODE_STEPS as SPAN
from npst3_gym.core.motion import MAX_PLAUSIBLE_MM, RT_MM, WINDOW_SAMPLES
from npst3_gym.core.stepping import commanded_point, observation
from npst3_gym.motions.readers import is_number
from npst3_gym.sb3.style_policy import StylePolicy, load_policy


class OnlineStylizer:
    """Stylize a content motion that arrives point by point (10 Hz).

    Args:
        policy: a :class:`StylePolicy` or anything :func:`npst3_gym.sb3.style_policy.load_policy` takes
            (a bundled style name, an actor ``.pt``, an SB3 ``.zip``).
        strength: 0 (the content) .. 1 (the policy's full style): the returned point is
            ``content + strength * (stylized - content)``; the window state keeps the full style.
        robot: which bundled policy to pick when ``policy`` is a style name.
        ramp_ticks: the style is faded in over the first ``ramp_ticks`` ticks of a motion (10 = 1 s): the
            returned point's style share grows linearly from 0 to ``strength``, so a teleoperated robot does
            not jerk at the start (the policy's first actions can step 30 mm for a 5-mm input). 0: full style
            from the first tick (the offline ``policy`` stylizer's motion, tick for tick).
    """

    def __init__(self, policy: Any, *, strength: float = 1.0, robot: str = "point", ramp_ticks: int = 10) -> None:
        if not (isinstance(strength, (int, float)) and 0.0 <= strength <= 1.0):
            raise ValueError(f"strength must be a number in [0, 1]; got {strength!r}")
        if isinstance(ramp_ticks, bool) or not isinstance(ramp_ticks, int) or ramp_ticks < 0:
            raise ValueError(f"ramp_ticks must be a whole number >= 0; got {ramp_ticks!r}")
        self.ramp_ticks = ramp_ticks
        self.policy: StylePolicy = load_policy(policy, robot)
        self.strength = float(strength)
        self._content = np.zeros((WINDOW_SAMPLES, 3))
        self._generated = np.zeros((WINDOW_SAMPLES, 3))
        self.reset()

    def reset(self) -> None:
        """Forget the motion so far: the next point starts a new motion (and a new window)."""
        self.ticks = 0
        self._n = 0  # samples of the current window generated so far
        self._origin = np.zeros(3)

    @property
    def window_index(self) -> int:
        """Index of the window the next tick belongs to."""
        return max(0, self.ticks - 1) // SPAN

    def _start_window(self, content_mm: NDArray[np.float64], generated_mm: NDArray[np.float64]) -> None:
        self._origin = content_mm.copy()
        self._content[:] = 0.0
        self._generated[:] = 0.0
        self._generated[0] = generated_mm - self._origin
        self._n = 1

    def step(self, point_mm: ArrayLike, executed_mm: ArrayLike | None = None) -> NDArray[np.float64]:
        """Feed the operator's newest point (3,) in mm; returns the point to command (3,) in mm.

        ``executed_mm``: where the robot actually is after the previous command (default: where it
        was commanded).
        """
        point = np.asarray(point_mm, dtype=np.float64)
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise ValueError(f"a content point must be 3 finite numbers in mm; got {_shown(point_mm)}")
        if float(np.max(np.abs(point))) > MAX_PLAUSIBLE_MM:
            raise ValueError(f"a content point must be in mm within +-{MAX_PLAUSIBLE_MM:g}; got {_shown(point_mm)}")
        if self.ticks == 0:
            self._start_window(point, point)
            self.ticks = 1
            return point.copy()
        if executed_mm is not None:
            executed = np.asarray(executed_mm, dtype=np.float64)
            if executed.shape != (3,) or not np.all(np.isfinite(executed)):
                raise ValueError(f"executed_mm must be 3 finite numbers in mm; got {executed_mm!r}")
            self._generated[self._n - 1] = executed - self._origin
        if self._n == WINDOW_SAMPLES:  # the previous tick ended a window: this one starts the next
            self._start_window(self._content[-1] + self._origin, self._generated[-1] + self._origin)
        n = self._n
        relative = point - self._origin
        if float(np.max(np.abs(relative))) > RT_MM:
            raise ValueError(
                f"the content moved {float(np.max(np.abs(relative))):.0f} mm from the window's start, more than "
                f"RT = {RT_MM:g} mm in 5 s; scale the operator's motion down"
            )
        self._content[n] = relative
        action = self.policy.act(observation(self._content, self._generated, n, self.policy.time_feature))
        commanded = commanded_point(action, self._generated[n - 1], self._content[n], self.policy.action_mode)
        self._generated[n] = commanded
        self._n = n + 1
        self.ticks += 1
        stylized = commanded + self._origin
        share = self.strength * (min(1.0, (self.ticks - 1) / self.ramp_ticks) if self.ramp_ticks else 1.0)
        return point + share * (stylized - point)


def filter_stream(stylizer: OnlineStylizer, lines: Any, write: Any, *, precision: int = 3) -> int:
    """Stylize CSV points line by line: each input line ``x,y,z`` (mm) gives one output line, flushed.

    ``lines``: text lines, or bytes lines (decoded as UTF-8 one by one, so an undecodable line is named).

    A header before the first point (a line of names such as ``x,y,z``: every field starts with a
    letter and none is a number) is echoed; blank lines are skipped. Raises ValueError naming the line
    for anything else that is not three numbers: a first line with a typo (``0,0,O``) is an error, not
    a header, so no point is dropped. Returns the number of points written.
    """
    written = 0
    header_allowed = True
    iterator = iter(lines)
    number = 0
    while True:
        number += 1
        try:
            raw = next(iterator)
            text = (raw.decode("utf-8") if isinstance(raw, bytes) else raw).strip()
        except StopIteration:
            break
        except UnicodeDecodeError as error:  # bytes that are not text: say where, as for any bad line
            raise ValueError(f"line {number}: not UTF-8 text ({error.reason}); expected x,y,z in mm") from None
        if not text:
            continue
        fields = [f.strip() for f in text.replace(";", ",").split(",")] if "," in text or ";" in text else text.split()
        try:
            point = np.array([float(f) for f in fields], dtype=np.float64)
        except ValueError:
            if header_allowed and all(_HEADER_NAME.fullmatch(f) and not is_number(f) for f in fields):
                header_allowed = False
                write(text + "\n")
                continue
            raise ValueError(
                f"line {number}: expected three numbers x,y,z in mm"
                + (" (or a header of names such as x,y,z)" if header_allowed else "")
                + f"; got {_shown(text)}"
            ) from None
        header_allowed = False
        if point.shape != (3,) or not np.all(np.isfinite(point)):
            raise ValueError(f"line {number}: expected three finite numbers x,y,z in mm; got {_shown(text)}")
        try:
            out = stylizer.step(point)
        except ValueError as error:
            raise ValueError(f"line {number}: {error}") from None
        write(",".join(f"{v:.{precision}f}" for v in out) + "\n")
        written += 1
    return written


#: A header field: a name (a letter or ``_`` first, then letters, digits and ``_ .()[]/-``), e.g. ``x``, ``x_mm``.
_HEADER_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_ .()\[\]/-]*")


def _shown(value: Any, limit: int = 60) -> str:
    """A value for an error message, cut to ``limit`` characters (an input line can be megabytes)."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 1] + "…"
