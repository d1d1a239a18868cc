"""The ``npst3-gym stylize`` job: stylize one content in one or more styles, write CSVs, a plot and videos.

Output folder contents:

- ``stylized.csv``: ``t_s``, the content and each style's motion (``<name>_x_mm`` ...), 10 Hz;
- ``summary.csv``: per style the episode loss against following the content, the end-point and
  mean position errors (mm), and for robots the playback's mean tracking error (mm);
- ``stylized.png``: the content against every stylized motion (like the paper's Fig. 4);
- for ``--robot panda|teo``: ``<style>_<robot>.mp4`` (or ``.gif``), the motion played the paper's
  way (stretched to twice its duration, commanded every 20 ms), and ``<style>_<robot>_playback.csv``
  with the commanded and executed points.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from npst3_gym.core.losses import STYLIZE_PROFILE, loss_profile
from npst3_gym.core.motion import RATE_HZ, RT_MM
from npst3_gym.core.names import DEFAULT_JOINT, DEFAULT_MARKER, OPTIMIZE_ITERATIONS, Robot

if TYPE_CHECKING:
    from npst3_gym.stylize.offline import Method


def run_stylize(
    content: str,
    styles: Sequence[str] | Mapping[str, Any],
    *,
    out: Path,
    method: Method = "optimize",
    policy: str | None = None,
    robot: Robot = "point",
    strength: float = 1.0,
    iterations: int = OPTIMIZE_ITERATIONS,
    video: bool = True,
    rate_hz: float | None = None,
    encoder: Any = None,
    force: bool = False,
    marker: str = DEFAULT_MARKER,
    joint: str = DEFAULT_JOINT,
    profile: str | None = None,
    content_scale: float = 1.0,
    kind: str = "refined",
) -> list[dict[str, Any]]:
    """Run the job (see the module docstring); returns the summary rows.

    ``styles``: bundled names or demo files, or name -> anything ``load_style`` takes (a (50, 3) window in mm).
    ``marker``, ``joint``: the C3D marker or BVH joint of content and style files.
    ``profile``: the loss profile of ``optimize`` and of the summary's losses (default: ``stylize``'s). With
    ``method="policy"``: the profile the bundled policies were trained on (default ``faithful``), and the summary's
    (default: the policy's own, from its card).
    ``kind``: with ``method="policy"`` and no ``policy`` file, which bundled policies (``refined`` or ``td3``).
    ``content_scale``: a factor on the content's positions (``load_content``'s ``scale``); the outputs are in
    the scaled frame.
    """
    import pandas as pd
    from tqdm.auto import tqdm

    from npst3_gym.motions.contents import load_content
    from npst3_gym.stylize import score as score_motion
    from npst3_gym.stylize import stylize
    from npst3_gym.stylize.offline import ContentTooFastError, estimate_seconds
    from npst3_gym.stylize.playback import playback
    from npst3_gym.stylize.plots import plot_stylized, save

    if not styles:
        raise ValueError("give at least one style")
    if policy is not None and len(styles) > 1:
        raise ValueError("--policy names one policy file: give one --style with it")
    if kind != "refined" and (method != "policy" or policy is not None):
        raise ValueError(f"--kind {kind} picks the bundled policies of --method policy: drop --kind, or --policy FILE")
    from npst3_gym.motions.styles import list_styles, load_style

    named: dict[str, Any] = dict(styles) if isinstance(styles, Mapping) else {_style_label(s): s for s in styles}
    for name, style in named.items():  # every style read before any work is done; files become windows
        window = load_style(style, marker=marker, joint=joint)
        if not (isinstance(style, str) and style in list_styles()):
            named[name] = window
    policies: dict[str, Any] = {}
    if method == "policy":  # every policy loaded before any work is done: a missing one is named at once
        from npst3_gym.sb3.style_policy import load_policy

        for name, style in named.items():
            if policy is not None:
                policies[name] = load_policy(policy, robot)
            elif isinstance(style, str):
                policies[name] = load_policy(style, robot, kind=kind, profile=profile)  # type: ignore[arg-type]
            else:
                raise ValueError(f"style {name!r} is a demo file, not a bundled style: give --policy with it")
    existing = [name for name in ("stylized.csv", "summary.csv", "stylized.png") if (out / name).exists()]
    if existing and not force:
        raise FileExistsError(f"{out} already holds {', '.join(existing)}; choose another --out or pass --force")
    motion = load_content(content, rate_hz=rate_hz, marker=marker, joint=joint, scale=content_scale)
    label = Path(content).stem if Path(content).suffix else content
    expected = len(named) * estimate_seconds(len(motion), method=method, robot=robot, iterations=iterations)
    if expected >= LONG_JOB_S:  # say the cost before a long job starts (a 100k-sample content: tens of minutes)
        print(
            f"npst3-gym stylize: {len(motion)} samples ({len(motion) / RATE_HZ / 60:.0f} min of motion) in "
            f"{len(named)} style(s) with {method}: expect about {_duration(expected)} on a quiet 2-core machine "
            "(a busy one: several times that); the progress bar shows the real ETA. Ctrl-C stops it",
            file=sys.stderr,
            flush=True,
        )
    out.mkdir(parents=True, exist_ok=True)
    stylized: dict[str, np.ndarray] = {}
    rows: list[dict[str, Any]] = []
    for name, style in tqdm(named.items(), desc=f"stylizing {label}", unit="style", disable=len(named) == 1):
        scored_on = profile if profile is not None or method != "policy" else policies[name].profile
        try:
            result = stylize(
                motion,
                style,
                method=method,
                policy=policies.get(name),
                robot=robot,
                strength=strength,
                iterations=iterations,
                encoder=encoder,
                progress=True,
                profile=profile,
            )
        except ContentTooFastError as error:  # its factor is on the scaled content: say the flag's whole value
            if content_scale == 1.0:
                raise
            fits = math.floor(RT_MM / error.reach_mm * content_scale * 1000) / 1000
            raise ValueError(
                f"the content moves {error.reach_mm:.0f} mm within window {error.window} at --content-scale "
                f"{content_scale:g}, more than RT = {RT_MM:g} mm in 5 s; pass --content-scale {fits:g} or less, "
                "or slow it down"
            ) from None
        stylized[name] = result
        row: dict[str, Any] = {
            "style": name,
            "method": method,
            "robot": robot,
            "strength": strength,
            "profile": loss_profile(STYLIZE_PROFILE if scored_on is None else scored_on).name,
            "content_scale": content_scale,
        }
        if method == "policy":
            row["policy"] = f"bundled {kind}" if policy is None else str(policy)
        row.update(score_motion(result, motion, style, encoder, scored_on))
        if robot != "point":
            played = playback(
                result, robot, points=10 * len(result), video=out / f"{name}_{robot}.mp4" if video else None
            )
            pd.DataFrame(
                {
                    "t_s": played.times_s,
                    **{f"commanded_{a}_mm": played.commanded_mm[:, i] for i, a in enumerate("xyz")},
                    **{f"executed_{a}_mm": played.executed_mm[:, i] for i, a in enumerate("xyz")},
                    "tracking_error_mm": played.tracking_error_mm,
                }
            ).to_csv(out / f"{name}_{robot}_playback.csv", index=False)
            row["playback_tracking_error_mm"] = float(played.tracking_error_mm.mean())
            row["video"] = played.video.name if played.video is not None else ""
        rows.append(row)
    columns = {"t_s": np.arange(len(motion)) / RATE_HZ}
    for name, array in {"content": motion, **stylized}.items():
        columns.update({f"{name}_{axis}_mm": array[:, i] for i, axis in enumerate("xyz")})
    pd.DataFrame(columns).to_csv(out / "stylized.csv", index=False)
    summary = pd.DataFrame(rows)
    summary.to_csv(out / "summary.csv", index=False)
    title = f"{label}: {method}" + (f" on {robot}" if robot != "point" else "") + f", strength {strength:g}"
    save(plot_stylized(motion, stylized, title), out / "stylized.png")
    print(summary.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print(f"wrote {', '.join(sorted(p.name for p in out.iterdir()))} to {out}")
    return rows


#: A job expected to take at least this long (s) says so before it starts.
LONG_JOB_S = 60.0


def _duration(seconds: float) -> str:
    """A duration for people: ``"45 s"``, ``"12 min"``, ``"3.1 h"``."""
    if seconds < 90:
        return f"{seconds:.0f} s"
    if seconds < 5400:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.1f} h"


def _style_label(style: str) -> str:
    """A style's column name: a bundled name as it is, a demo file by its stem."""
    return Path(style).stem if Path(style).suffix else style
