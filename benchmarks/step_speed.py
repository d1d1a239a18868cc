"""Point env steps per second: today's step against the step before the streamed step of issue 17, in the same run.

Usage (from the project root):

    .venv/bin/python -m benchmarks.step_speed            # prints the figures and updates docs/performance.md

:class:`ReferencePointEnv` keeps the previous step as it was (content prefix features by 49
sequential appends at reset, the full 25 x 25 Gram and content difference every step, the
observation rebuilt and the position error summed over the whole prefix every step, ``np.clip``
calls), on the same weights, style and contents. Both envs run the same seeded random actions
with resets at episode ends, through ``gym.make``'s wrappers (``ReferencePointEnv`` is wrapped the
same way), alternating, median of ``--repeats``; the rewards of the two must agree to 1e-9
relative. numpy runs on one thread.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")  # before numpy: its BLAS reads it once
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import platform
import time
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium.wrappers import OrderEnforcing, PassiveEnvChecker, TimeLimit
from numpy.typing import NDArray

import npst3_gym  # noqa: F401 - registers the env ids
from benchmarks.env_speed import _write_section, alternating_medians, worst_relative_difference
from npst3_gym.core.losses import TERMS, EpisodeLoss
from npst3_gym.core.motion import ACTION_BOUND_MM, EPISODE_STEPS, RT_MM, WINDOW_SAMPLES
from npst3_gym.encoder.numpy_encoder import FEATURE_STEPS, KERNEL_SIZE
from npst3_gym.envs.core import NPST3PointEnv

ROOT = Path(__file__).resolve().parents[1]
HEADING = "## Point env step: before and after"
#: Issue 17: at least twice the previous step's rate in the same run (and >= 10 k steps/s on a quiet machine).
TARGET_RATIO = 2.0
TARGET_RATE = 10_000.0


class ReferenceStream:
    """The previous ``StreamingFeatures`` (one window; a matrix product per append; prefixes by appending)."""

    def __init__(self, kernel: NDArray[np.float64], bias: NDArray[np.float64]) -> None:
        channels = kernel.shape[1]
        taps = kernel.reshape(KERNEL_SIZE, 3, channels)
        self._reversed_taps = np.ascontiguousarray(taps[::-1])
        self._bias = bias
        self._hidden = np.empty((WINDOW_SAMPLES, channels))
        self._features = np.empty((FEATURE_STEPS, channels))
        self.length = 0
        self.reset()

    def reset(self) -> None:
        self._hidden[:] = self._bias
        self._features[:] = np.maximum(self._bias, 0.0)
        self.length = 0

    def append(self, point_mm: NDArray[np.float64]) -> NDArray[np.float64]:
        index = self.length
        half = KERNEL_SIZE // 2
        first_row, last_row = max(0, index - half), min(WINDOW_SAMPLES - 1, index + half)
        taps = self._reversed_taps[first_row - index + half : last_row - index + half + 1]
        self._hidden[first_row : last_row + 1] += np.asarray(point_mm, dtype=np.float64) @ taps
        first, last = first_row // 2, last_row // 2
        pairs = self._hidden[2 * first : 2 * last + 2].reshape(last - first + 1, 2, -1)
        self._features[first : last + 1] = np.maximum(pairs.max(axis=1), 0.0)
        self.length = index + 1
        return self._features

    def prefix_features(self, motion_mm: NDArray[np.float64], lengths: range) -> NDArray[np.float64]:
        self.reset()
        wanted = set(lengths)
        out = []
        for index in range(max(lengths)):
            features = self.append(motion_mm[index])
            if index + 1 in wanted:
                out.append(features.copy())
        self.reset()
        return np.stack(out)


def reference_linear_content(rng: np.random.Generator) -> NDArray[np.float64]:
    """The previous ``linear_content`` (a clip per sample); the same windows as today's for the same seed."""
    velocity = rng.uniform(-ACTION_BOUND_MM / 5, ACTION_BOUND_MM / 5, 3)
    points = np.zeros((WINDOW_SAMPLES, 3))
    for index in range(1, WINDOW_SAMPLES):
        if rng.random() < 0.02:
            velocity = rng.uniform(-ACTION_BOUND_MM / 5, ACTION_BOUND_MM / 5, 3)
        points[index] = np.clip(points[index - 1] + velocity, -RT_MM, RT_MM)
    return points


class ReferencePointEnv(NPST3PointEnv):
    """``NPST3-Point-v0`` with the previous reset and step, for the benchmark's baseline.

    Only what the benchmark runs: linear contents, zero padding, the point body, no reset options.
    """

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        if self.loss_options.padding != "zeros":
            raise ValueError("the reference step is the zero-padding one")
        self._ref_stream = ReferenceStream(self.encoder.kernel, self.encoder.bias)
        self._ref_prefixer = ReferenceStream(self.encoder.kernel, self.encoder.bias)
        lengths = range(2, WINDOW_SAMPLES + 1)
        self._ref_loss = EpisodeLoss(
            self._ref_prefixer.prefix_features(self.style_mm, lengths), self.style_mm, self.loss_options
        )
        self._ref_generated = np.zeros((WINDOW_SAMPLES, 3))

    def reset(
        self, *, seed: int | None = None, options: dict[str, Any] | None = None
    ) -> tuple[dict[str, NDArray[np.float32]], dict[str, Any]]:
        gym.Env.reset(self, seed=seed)
        self.content_mm = reference_linear_content(self.np_random)
        self._episode_count += 1
        features = self._ref_prefixer.prefix_features(self.content_mm, range(2, WINDOW_SAMPLES + 1))
        self._ref_loss.start(features, self.content_mm)
        self._ref_generated = np.zeros((WINDOW_SAMPLES, 3))
        self._ref_generated[0] = self.body.reset(self.content_mm[0])
        self._ref_stream.reset()
        self._ref_stream.append(self._ref_generated[0])
        self._n = 1
        return self._ref_observation(), {"generated_mm": self._ref_generated[:1].copy()}

    def step(self, action: Any) -> tuple[dict[str, NDArray[np.float32]], float, bool, bool, dict[str, Any]]:
        a = np.asarray(action, dtype=np.float64)
        if a.shape != (3,) or not np.all(np.isfinite(a)):
            raise ValueError("bad action")
        n = self._n
        a = np.clip(a, -1.0, 1.0)
        step_mm = a * 30.0
        if self.action_mode == "residual":
            step_mm = np.clip(self.content_mm[n] - self._ref_generated[n - 1] + step_mm, -30.0, 30.0)
        commanded = np.clip(self._ref_generated[n - 1] + step_mm, -RT_MM, RT_MM)
        executed = np.clip(np.asarray(commanded, dtype=np.float64), -RT_MM, RT_MM)
        self._ref_generated[n] = executed
        self._ref_stream.append(executed)
        self._n = n + 1
        terms = self._ref_loss(self._ref_stream._features, self._ref_generated[: self._n], self._n)
        reward = -float(terms @ self._weights)
        terminated = self._n == WINDOW_SAMPLES
        errors = np.linalg.norm(self._ref_generated[: self._n] - self.content_mm[: self._n], axis=1)
        info: dict[str, Any] = {
            "loss_terms": dict(zip(TERMS, (float(t) for t in terms), strict=True)),
            "generated_mm": self._ref_generated[: self._n].copy(),
            "position_error_mm": float(errors[-1]),
            "mean_position_error_mm": float(errors.mean()),
        }
        if terminated:
            info["end_error_mm"] = float(errors[-1])
        return self._ref_observation(), reward, terminated, False, info

    def _ref_observation(self) -> dict[str, NDArray[np.float32]]:
        n = self._n
        known = min(n + 1, WINDOW_SAMPLES)
        content = np.zeros((WINDOW_SAMPLES, 3), dtype=np.float32)
        content[:known] = self.content_mm[:known] / RT_MM
        generated = np.zeros((WINDOW_SAMPLES, 3), dtype=np.float32)
        generated[:n] = np.clip(self._ref_generated[:n] / RT_MM, -1.0, 1.0)
        obs = {"content": content, "generated": generated}
        if self.time_feature:
            obs["step"] = np.array([(n - 1) / EPISODE_STEPS], dtype=np.float32)
        return obs


def wrapped(env: gym.Env[Any, Any]) -> gym.Env[Any, Any]:
    """``env`` behind the wrappers ``gym.make("NPST3-Point-v0")`` puts around the env (same overhead for both)."""
    return TimeLimit(OrderEnforcing(PassiveEnvChecker(env)), max_episode_steps=EPISODE_STEPS)


def run(env: gym.Env[Any, Any], actions: NDArray[np.float32], seed: int) -> tuple[float, NDArray[np.float64]]:
    """Steps/s over ``actions`` (resets at episode ends included) and the rewards."""
    env.reset(seed=seed)
    rewards = np.empty(len(actions))
    started = time.perf_counter()
    for i, action in enumerate(actions):
        _, reward, terminated, truncated, _ = env.step(action)
        rewards[i] = reward
        if terminated or truncated:
            env.reset()
    return len(actions) / (time.perf_counter() - started), rewards


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--steps", type=int, default=4900, help="steps per repeat (a multiple of 49)")
    parser.add_argument("--repeats", type=int, default=5, help="alternating repeats per step (median reported)")
    parser.add_argument("--machine-note", default="", help="a sentence on the machine's load, for the report")
    parser.add_argument("--out", default=str(ROOT / "docs" / "performance.md"))
    args = parser.parse_args()
    load = os.getloadavg()[0]
    actions = np.random.default_rng(0).uniform(-1, 1, (args.steps, 3)).astype(np.float32)
    envs = {"previous step (reference)": wrapped(ReferencePointEnv()), "today's step": gym.make("NPST3-Point-v0")}
    for env in envs.values():  # warm-up episode
        run(env, actions[:EPISODE_STEPS], seed=1)
    ways = {name: (lambda env=env: run(env, actions, seed=0)) for name, env in envs.items()}
    (reference, today), (old, new) = alternating_medians(ways, args.repeats)
    worst = worst_relative_difference(new, old, floor=1e-300)
    same = worst <= 1e-9
    ratio = today / reference
    print(
        f"reference {reference:.0f} steps/s, today {today:.0f} steps/s, ratio {ratio:.2f}, "
        f"worst relative reward difference {worst:.1e}, load average {load:.2f}"
    )
    lines = [
        HEADING,
        "",
        "Generated by `.venv/bin/python -m benchmarks.step_speed` (`NPST3-Point-v0`, single process, numpy on one",
        f"thread, {args.steps} seeded random actions with resets, median of {args.repeats} alternating repeats;",
        "do not edit by hand). The reference is the step as it was before the streamed step of issue 17 (already",
        "torch-free), kept in the benchmark as `ReferencePointEnv` and run behind the same wrappers.",
        f"Machine: {platform.machine()}, {os.cpu_count()} cores, Python {platform.python_version()}, numpy "
        f"{np.__version__}, load average {load:.1f} when it started."
        f"{' ' + args.machine_note if args.machine_note else ''}",
        "",
        "| step | steps/s | µs per step |",
        "| --- | ---: | ---: |",
        f"| previous (reference) | {reference:.0f} | {1e6 / reference:.0f} |",
        f"| today | {today:.0f} | {1e6 / today:.0f} |",
        "",
        f"Today / previous: **{ratio:.2f}×** "
        f"(target ≥ {TARGET_RATIO:g}×: {'met' if ratio >= TARGET_RATIO else 'not met'}; "
        f"≥ {TARGET_RATE / 1000:g} k steps/s: {'met' if today >= TARGET_RATE else 'not met'} on this machine). "
        f"Rewards of the two agree to {worst:.1e} relative (required ≤ 1e-9: {'met' if same else 'NOT MET'}).",
    ]
    section = "\n".join(lines) + "\n"
    _write_section(Path(args.out), HEADING, section)
    print(section)
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
