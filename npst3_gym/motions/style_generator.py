"""A seeded generator of expressive hand motion: the source of the bundled style demonstrations.

The bundled demos are synthetic (the original's human recordings are third-party data). Each
emotion is built from published kinematic findings on emotional arm movement:

- Pollick, Paterson, Bruderlin & Sanford (2001), "Perceiving affect from arm movement",
  Cognition 82: B51-B61: angry and happy movements are fast with high peak acceleration and
  jerk, sad movements slow; velocity drives the perceived activation (angry/happy vs sad/calm).
- Gross, Crane & Fredrickson (2012), "Effort-Shape and kinematic assessment of bodily
  expression of emotion during gait", Hum. Mov. Sci. 31: 202-221, and Crane & Gross (2007):
  anger is forceful and abrupt (high jerk), joy expansive and smooth-flowing, contentment
  (calm) slow and sustained, sadness slow, contracted and low (head and arms down).

So: **angry** is a train of short, forceful strikes out from a guard position and back, with
abrupt stops (minimum-jerk strokes of 0.22-0.45 s, brief holds, mostly forward); **happy** is large, smooth,
fast, rhythmic motion with an upward bounce; **calm** is a slow, smooth, sustained, wide
drift; **sad** is slow, small and low: a contracted motion that sinks, with hesitant small
corrections.

A human hand is never perfectly smooth: every style also carries a small *micro-motion*
(band-limited 1.5-4.5 Hz irregularity, physiological tremor and postural corrections; below
the 5-Hz Nyquist frequency of the 10-Hz demos). Each style has two calibration knobs, the scale
of its base shape and the amplitude of its micro-motion. They were fitted
(:func:`calibrate`) so that the median speed and median jerk of the 10-Hz demo match those of
the original four human demonstrations (processed as the original does: every 10th sample,
mm, joint scale factor), statistics only. Regenerate the bundled files with
``python -m npst3_gym.motions.style_generator generate --out style_demos``.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.kinematics import cross_validated_accuracy, motion_stats
from npst3_gym.core.motion import RATE_HZ, RT_MM, WINDOW_SAMPLES, fit_in_threshold, resample, split_windows
from npst3_gym.core.names import STYLES
from npst3_gym.motions.readers import read_vicon_log
from npst3_gym.motions.styles import PAPER_LOG_RATE_HZ, PAPER_STYLES

#: Internal simulation rate (Hz); the demos are sampled from it at 10 Hz.
FINE_HZ: float = 100.0
#: Length of each bundled demo (s): 12 consecutive 5-s windows.
DEMO_SECONDS: float = 60.0
#: Seed of the bundled demos.
DEMO_SEED: int = 2026


@dataclass(frozen=True)
class Calibration:
    """Scale of a style's base shape (x) and amplitude of its micro-motion (mm RMS per axis)."""

    amplitude: float
    micro_mm: float


#: Knobs found by :func:`calibrate` against the human demos' median speed and jerk (see style_demos/README.md).
CALIBRATION: dict[str, Calibration] = {
    "angry": Calibration(amplitude=1.9868, micro_mm=0.0009),
    "happy": Calibration(amplitude=0.7004, micro_mm=0.6904),
    "calm": Calibration(amplitude=1.0895, micro_mm=0.2513),
    "sad": Calibration(amplitude=1.2388, micro_mm=0.3493),
}


def _sinusoids(
    rng: np.random.Generator,
    t: NDArray[np.float64],
    band_hz: tuple[float, float],
    amplitude_mm: Sequence[float],
    count: int = 4,
) -> NDArray[np.float64]:
    """A smooth random path: per axis, ``count`` sinusoids with frequencies in ``band_hz``."""
    out = np.zeros((t.size, 3))
    for axis in range(3):
        frequencies = rng.uniform(*band_hz, count)
        phases = rng.uniform(0, 2 * np.pi, count)
        weights = rng.uniform(0.5, 1.0, count)
        weights /= np.sqrt(np.sum(weights**2))
        out[:, axis] = amplitude_mm[axis] * np.sum(
            weights[:, None] * np.sin(2 * np.pi * frequencies[:, None] * t[None, :] + phases[:, None]), axis=0
        )
    return out


def _through_targets(
    rng: np.random.Generator,
    t: NDArray[np.float64],
    next_target: Callable[[], NDArray[np.float64]],
    stroke_s: tuple[float, float],
    hold_s: tuple[float, float],
) -> NDArray[np.float64]:
    """Minimum-jerk strokes from the origin through successive targets, each followed by a hold."""
    out = np.zeros((t.size, 3))
    position, time = np.zeros(3), 0.0
    while time < t[-1]:
        target = next_target()
        duration = rng.uniform(*stroke_s)
        inside = (t >= time) & (t < time + duration)
        s = (t[inside] - time) / duration
        out[inside] = position + (10 * s**3 - 15 * s**4 + 6 * s**5)[:, None] * (target - position)
        position, time = target, time + duration
        hold = rng.uniform(*hold_s)
        out[(t >= time) & (t < time + hold)] = position
        time += hold
    out[t >= time] = position
    return out


def _strokes(
    rng: np.random.Generator,
    t: NDArray[np.float64],
    stroke_s: tuple[float, float],
    hold_s: tuple[float, float],
    reach_mm: Sequence[float],
    bias_mm: Sequence[float],
) -> NDArray[np.float64]:
    """Point-to-point minimum-jerk strokes to random targets, separated by holds."""

    def target() -> NDArray[np.float64]:
        return np.asarray(bias_mm) + rng.uniform(-1, 1, 3) * np.asarray(reach_mm)

    return _through_targets(rng, t, target, stroke_s, hold_s)


def _punches(
    rng: np.random.Generator,
    t: NDArray[np.float64],
    stroke_s: tuple[float, float],
    hold_s: tuple[float, float],
    length_mm: tuple[float, float],
) -> NDArray[np.float64]:
    """Strikes out from a guard position and back, mostly forward (+x): minimum-jerk strokes."""
    targets = []
    for index in range(int(t[-1] / stroke_s[0]) + 2):  # enough for the shortest strokes
        if index % 2:
            targets.append(rng.normal(0, 0.15, 3) * length_mm[0])  # back to the guard
        else:
            direction = rng.normal(0, 1, 3) + np.array([1.2, 0, 0])
            targets.append(direction / np.linalg.norm(direction) * rng.uniform(*length_mm))
    return _through_targets(rng, t, iter(targets).__next__, stroke_s, hold_s)


def _angry(rng: np.random.Generator, t: NDArray[np.float64]) -> NDArray[np.float64]:
    strikes = _punches(rng, t, stroke_s=(0.22, 0.45), hold_s=(0.0, 0.08), length_mm=(60, 90))
    return strikes + _sinusoids(rng, t, (0.1, 0.3), (20, 20, 15))


def _happy(rng: np.random.Generator, t: NDArray[np.float64]) -> NDArray[np.float64]:
    sweep = _sinusoids(rng, t, (0.25, 0.6), (90, 130, 60))
    bounce = np.zeros((t.size, 3))
    bounce[:, 2] = 25 * np.abs(np.sin(2 * np.pi * rng.uniform(0.9, 1.2) * t))  # upward hops
    return sweep + bounce


def _calm(rng: np.random.Generator, t: NDArray[np.float64]) -> NDArray[np.float64]:
    return _sinusoids(rng, t, (0.12, 0.3), (110, 135, 35), count=5)


def _sad(rng: np.random.Generator, t: NDArray[np.float64]) -> NDArray[np.float64]:
    drift = _sinusoids(rng, t, (0.15, 0.4), (60, 55, 25), count=3)
    sink = np.zeros((t.size, 3))
    sink[:, 2] = -40 * (1 - np.cos(2 * np.pi * t / 20.0)) / 2  # slumps down and recovers every 20 s
    hesitation = _strokes(rng, t, stroke_s=(0.6, 1.2), hold_s=(0.8, 2.5), reach_mm=(25, 25, 15), bias_mm=(0, 0, -10))
    return drift + sink + hesitation


DESCRIPTIONS: dict[str, str] = {
    "angry": "short, forceful strikes out from a guard position and back, mostly forward, with abrupt stops: "
    "fast, high acceleration, jerky",
    "happy": "large, smooth, fast rhythmic sweeps with an upward bounce: expansive and flowing",
    "calm": "slow, smooth, sustained wide drift",
    "sad": "slow, small and low: a contracted motion that sinks, with hesitant small corrections",
}

_SHAPES: dict[str, Callable[[np.random.Generator, NDArray[np.float64]], NDArray[np.float64]]] = {
    "angry": _angry,
    "happy": _happy,
    "calm": _calm,
    "sad": _sad,
}


def generate_style(
    style: str, *, seconds: float = DEMO_SECONDS, seed: int = DEMO_SEED, calibration: Calibration | None = None
) -> NDArray[np.float64]:
    """One synthetic demonstration: (N, 3) positions in mm at 10 Hz starting at the origin.

    Args:
        style: one of :data:`STYLES`.
        seconds: duration (s).
        seed: the random seed; the same seed gives the same motion.
        calibration: shape scale and micro-motion; default :data:`CALIBRATION` for the style.
    """
    if style not in _SHAPES:
        raise ValueError(f"unknown style {style!r}; the generator knows {list(STYLES)}")
    if seconds < WINDOW_SAMPLES / RATE_HZ:
        raise ValueError(f"seconds must be at least {WINDOW_SAMPLES / RATE_HZ:g} (one window); got {seconds}")
    knobs = calibration or CALIBRATION[style]
    rng = np.random.default_rng([seed, STYLES.index(style)])
    fine = np.arange(0, seconds + 1e-9, 1 / FINE_HZ)
    shape = _SHAPES[style](rng, fine)
    micro = _sinusoids(rng, fine, (1.5, 4.5), (1.0, 1.0, 1.0), count=12) * np.sqrt(2)  # 1 mm RMS per axis
    path = shape * knobs.amplitude + micro * knobs.micro_mm
    step = round(FINE_HZ / RATE_HZ)
    motion = path[::step][: round(seconds * RATE_HZ)]
    return motion - motion[0]


def calibrate(
    targets: dict[str, tuple[float, float]],
    *,
    iterations: int = 30,
    seed: int = DEMO_SEED,
    seconds: float = DEMO_SECONDS,
) -> dict[str, Calibration]:
    """Fit shape scale and micro-motion per style so that median speed and jerk (mm/s, mm/s^3) hit ``targets``.

    The base shape carries the speed and the micro-motion most of the jerk, so each iteration
    rescales the shape by the speed ratio and the micro-motion by the jerk ratio.
    """
    out = {}
    for style, (speed_target, jerk_target) in targets.items():
        knobs = Calibration(1.0, 1.0)
        for _ in range(iterations):
            stats = motion_stats(generate_style(style, seconds=seconds, seed=seed, calibration=knobs))
            amplitude = knobs.amplitude * speed_target / stats.speed_median
            micro = knobs.micro_mm * (jerk_target / stats.jerk_median) ** 1.5
            knobs = Calibration(amplitude, float(np.clip(micro, 0.0, 50.0)))
        out[style] = Calibration(round(knobs.amplitude, 4), round(knobs.micro_mm, 4))
    return out


def default_window(motion_mm: NDArray[np.float64]) -> int:
    """The window (index of consecutive 5-s windows) whose speed and jerk are nearest the demo's medians."""
    windows = split_windows(motion_mm)
    whole = motion_stats(motion_mm)
    scores = []
    for window in windows:
        stats = motion_stats(window)
        floor = 1e-9  # a window (or demo) at constant velocity has zero jerk
        scores.append(
            abs(np.log((stats.speed_median + floor) / (whole.speed_median + floor)))
            + abs(np.log((stats.jerk_median + floor) / (whole.jerk_median + floor)))
        )
    return int(np.argmin(scores))


def _write_demo(folder: Path, name: str, motion: NDArray[np.float64], meta: dict[str, Any]) -> list[Path]:
    """Write ``<name>.csv`` (t, x, y, z in s and mm, 10 Hz) and ``<name>.json`` (``meta`` plus the motion's
    kinematic statistics); returns both paths."""
    csv = folder / f"{name}.csv"
    times = np.arange(motion.shape[0]) / RATE_HZ
    lines = ["t,x,y,z"] + [f"{t:.1f},{x:.3f},{y:.3f},{z:.3f}" for t, (x, y, z) in zip(times, motion, strict=True)]
    csv.write_text("\n".join(lines) + "\n")
    stats = motion_stats(motion)
    meta = {
        **meta,
        "stats": {
            "speed_median_mm_s": round(stats.speed_median, 1),
            "jerk_median_mm_s3": round(stats.jerk_median, 1),
            "acceleration_median_mm_s2": round(stats.acceleration_median, 1),
            "extent_mm": round(stats.extent_mm, 1),
        },
    }
    card = folder / f"{name}.json"
    card.write_text(json.dumps(meta, indent=2) + "\n")
    return [csv, card]


def write_demos(out_dir: str | Path, *, seed: int = DEMO_SEED, seconds: float = DEMO_SECONDS) -> list[Path]:
    """Write ``<style>.csv`` (t, x, y, z in s and mm) and ``<style>.json`` (metadata) for each style."""
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for style in STYLES:
        motion = generate_style(style, seconds=seconds, seed=seed)
        worst = float(np.max(np.abs(split_windows(motion))))
        if worst > RT_MM:
            raise ValueError(f"generated {style} leaves +-RT inside a window ({worst:.0f} mm); lower its amplitude")
        meta = {
            "style": style,
            "rate_hz": RATE_HZ,
            "unit": "mm",
            "frame": "x forward, y left, z up; starts at the origin",
            "samples": int(motion.shape[0]),
            "duration_s": motion.shape[0] / RATE_HZ,
            "default_window": default_window(motion),
            "window_samples": WINDOW_SAMPLES,
            "description": DESCRIPTIONS[style],
            "provenance": "synthetic: npst3_gym.motions.style_generator.generate_style("
            f"{style!r}, seconds={seconds:g}, seed={seed}); "
            "no human recording is included",
            "calibration": {"amplitude": CALIBRATION[style].amplitude, "micro_mm": CALIBRATION[style].micro_mm},
        }
        written += _write_demo(folder, style, motion, meta)
    return written


def human_motions(styles_dir: str | Path) -> dict[str, NDArray[np.float64]]:
    """The original four human demos as the original processes them: every 10th sample, mm, and
    divided by the paper's joint factor (set by the sad window). Whole recordings, (N, 3) each."""
    motions, chosen_windows = {}, []
    for name, (file_name, chosen) in PAPER_STYLES.items():
        recording = read_vicon_log(Path(styles_dir) / file_name)
        motions[name] = resample(recording.positions_mm, rate_hz=PAPER_LOG_RATE_HZ, method="decimate")
        chosen_windows.append(split_windows(motions[name])[chosen])
    _, factor = fit_in_threshold(np.stack(chosen_windows))
    return {name: motion / float(factor) for name, motion in motions.items()}


#: The name prefix of the bundled human styles of the NPST3 paper.
PAPER_PREFIX = "paper-"
PAPER_ATTRIBUTION = (
    "human demonstration of the NPST3 authors (Fernandez-Fernandez et al., Neural Policy Style Transfer with "
    "TD3), file {file} of the original NPST3 repository's src/styles, GPL-3.0 like this project; a Vicon "
    "recording of a right hand"
)


def write_paper_demos(styles_dir: str | Path, out_dir: str | Path) -> list[Path]:
    """Write the paper's four human demonstrations as bundled styles ``paper-<style>.csv``/``.json``.

    Processed as the original processes them (:func:`human_motions`): every 10th sample of the ~100-Hz
    Vicon log, metres to mm, divided by the paper's joint factor (set by the sad window) so that the
    paper's windows fit +-RT, then moved to start at the origin; ``default_window`` is the window the
    paper used, so ``load_style("paper-<style>")`` is the paper's style window.
    """
    folder = Path(out_dir)
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    factor = _paper_factor(styles_dir)
    for style, motion in human_motions(styles_dir).items():
        name = PAPER_PREFIX + style
        file_name, window = PAPER_STYLES[style]
        motion = motion - motion[0]
        meta = {
            "style": name,
            "family": "paper",
            "rate_hz": RATE_HZ,
            "unit": "mm",
            "frame": "the original recording's Vicon frame; starts at the origin",
            "samples": int(motion.shape[0]),
            "duration_s": motion.shape[0] / RATE_HZ,
            "default_window": window,
            "window_samples": WINDOW_SAMPLES,
            "description": f"{style}: the paper's human demonstration",
            "provenance": PAPER_ATTRIBUTION.format(file=file_name),
            "processing": (
                f"npst3_gym.motions.style_generator.write_paper_demos: every 10th sample of the "
                f"{PAPER_LOG_RATE_HZ:g}-Hz log (as the original), m to mm, divided by {factor:.6f} (the paper's "
                f"joint factor: its four windows fit +-{RT_MM:g} mm), minus the first sample"
            ),
        }
        written += _write_demo(folder, name, motion, meta)
    return written


def _paper_factor(styles_dir: str | Path) -> float:
    chosen = []
    for file_name, window in PAPER_STYLES.values():
        recording = read_vicon_log(Path(styles_dir) / file_name)
        motion = resample(recording.positions_mm, rate_hz=PAPER_LOG_RATE_HZ, method="decimate")
        chosen.append(split_windows(motion)[window])
    return float(fit_in_threshold(np.stack(chosen))[1])


def human_targets(styles_dir: str | Path) -> dict[str, tuple[float, float]]:
    """Median speed (mm/s) and median jerk (mm/s^3) of each original human demo."""
    out = {}
    for name, motion in human_motions(styles_dir).items():
        stats = motion_stats(motion)
        out[name] = (stats.speed_median, stats.jerk_median)
    return out


def calibration_table(styles_dir: str | Path, demos_dir: str | Path) -> str:
    """Markdown table: each bundled demo's statistics beside its human counterpart's."""
    human = human_motions(styles_dir)
    rows = [
        "| style | source | median speed (mm/s) | median acceleration (mm/s²) | median jerk (mm/s³) | "
        "extent per 5-s window (mm) | speed ratio | jerk ratio |",
        "| --- | --- | ---: | ---: | ---: | ---: | ---: | ---: |",
    ]
    for name in STYLES:
        ours = motion_stats(_read_demo(Path(demos_dir) / f"{name}.csv"))
        theirs = motion_stats(human[name])
        rows.append(
            f"| {name} | human (original) | {theirs.speed_median:.0f} | {theirs.acceleration_median:.0f} | "
            f"{theirs.jerk_median:.0f} | {theirs.extent_mm:.0f} | | |"
        )
        rows.append(
            f"| {name} | synthetic (ours) | {ours.speed_median:.0f} | {ours.acceleration_median:.0f} | "
            f"{ours.jerk_median:.0f} | {ours.extent_mm:.0f} | {ours.speed_median / theirs.speed_median:.2f} | "
            f"{ours.jerk_median / theirs.jerk_median:.2f} |"
        )
    return "\n".join(rows)


def _read_demo(path: Path) -> NDArray[np.float64]:
    data = np.loadtxt(path, delimiter=",", skiprows=1)
    return data[:, 1:4]


def demo_accuracy(demos_dir: str | Path, folds: int = 4) -> float:
    """Cross-validated accuracy of the kinematic classifier on the demos' consecutive windows."""
    windows, labels = [], []
    for name in STYLES:
        cut = split_windows(_read_demo(Path(demos_dir) / f"{name}.csv"))
        windows.append(cut)
        labels += [name] * cut.shape[0]
    return cross_validated_accuracy(np.concatenate(windows), np.asarray(labels), folds=folds)


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m npst3_gym.motions.style_generator", description="Synthetic style demonstrations."
    )
    commands = parser.add_subparsers(dest="command", required=True)
    generate = commands.add_parser("generate", help="write the four demos (CSV + JSON)")
    generate.add_argument("--out", default="style_demos")
    generate.add_argument("--seed", type=int, default=DEMO_SEED)
    fit = commands.add_parser("calibrate", help="fit shape scale and micro-motion to the human demos' speed and jerk")
    fit.add_argument("--human", required=True, help="folder of the original's *.log styles")
    paper = commands.add_parser("paper", help="write the paper's four human demos as paper-<style> (CSV + JSON)")
    paper.add_argument("--human", required=True, help="folder of the original's *.log styles")
    paper.add_argument("--out", default="style_demos")
    table = commands.add_parser("table", help="print the calibration table and the classifier accuracy")
    table.add_argument("--human", required=True, help="folder of the original's *.log styles")
    table.add_argument("--demos", default="style_demos")
    args = parser.parse_args(argv)
    try:
        if args.command == "generate":
            for path in write_demos(args.out, seed=args.seed):
                print(path)
        elif args.command == "paper":
            for path in write_paper_demos(args.human, args.out):
                print(path)
        elif args.command == "calibrate":
            fitted = calibrate(human_targets(args.human))
            print(
                json.dumps({k: {"amplitude": v.amplitude, "micro_mm": v.micro_mm} for k, v in fitted.items()}, indent=2)
            )
        else:
            print(calibration_table(args.human, args.demos))
            print(
                f"\nkinematic classifier, 4-fold cross-validated accuracy on the demos' 5-s windows: "
                f"{demo_accuracy(args.demos):.1%}"
            )
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
