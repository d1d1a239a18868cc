"""How closely the port reproduces the original NPST3 code's numbers (needs ../shared/reference/npst3).

    .venv/bin/python -m benchmarks.reference_agreement

Prints the largest deviation of the encoder features from expected/feat_*.npy, and of the per-step
terms and rewards of the four follow episodes (through the losses module and through NPST3-Point-v0)
from expected/ep_*__follow_*.npy, relative where the expected value exceeds 1e-9.
"""

from __future__ import annotations

import sys
from pathlib import Path

import gymnasium as gym
import numpy as np

from npst3_gym.core.losses import TERMS, episode_terms, reward
from npst3_gym.core.motion import pad
from npst3_gym.encoder import load_encoder

ROOT = Path(__file__).resolve().parents[1]

REFERENCE = ROOT.parent / "shared" / "reference" / "npst3"
STYLES = {"happy": "0_happy", "calm": "1_calm", "sad": "2_sad", "angry": "3_angry"}


def relative(values: np.ndarray, expected: np.ndarray) -> float:
    big = np.abs(expected) > 1e-9
    return float(np.max(np.abs(values - expected)[big] / np.abs(expected)[big])) if big.any() else 0.0


def main() -> int:
    if not REFERENCE.is_dir():
        print(f"needs {REFERENCE}", file=sys.stderr)
        return 2
    expected = REFERENCE / "expected"
    encoder = load_encoder(REFERENCE / "weights" / "autoencoder.h5")
    line = np.load(expected / "test_line_mm.npy")
    happy = np.load(expected / "style_0_happy_mm.npy")
    features = max(
        float(np.abs(encoder.features(line) - np.load(expected / "feat_line.npy")).max()),
        float(np.abs(encoder.features(pad(line[:26])) - np.load(expected / "feat_line_prefix26_zeropad.npy")).max()),
        float(np.abs(encoder.features(happy) - np.load(expected / "feat_style_0_happy.npy")).max()),
    )
    print(f"encoder features: max abs deviation {features:.2g} (bound 1e-4)")
    for name, key in STYLES.items():
        style = np.load(expected / f"style_{key}_mm.npy")
        generated = np.load(expected / f"ep_{name}__follow_generated_mm.npy")
        terms = episode_terms(generated, line, style, encoder.features)
        want_terms = np.load(expected / f"ep_{name}__follow_terms.npy")
        want_rewards = np.load(expected / f"ep_{name}__follow_rewards.npy")
        env = gym.make("NPST3-Point-v0", style=style, encoder=encoder, content=line)
        env.reset(seed=0)
        env_rewards, env_terms = [], []
        for action in np.diff(line, axis=0) / 30:
            _, r, _, _, info = env.step(action)
            env_rewards.append(r)
            env_terms.append([info["loss_terms"][t] for t in TERMS])
        print(
            f"{name}: losses module terms {relative(terms, want_terms):.2g}, rewards "
            f"{relative(reward(terms), want_rewards):.2g}; env terms {relative(np.array(env_terms), want_terms):.2g},"
            f" rewards {relative(np.array(env_rewards), want_rewards):.2g} (relative; bound 1e-5); "
            f"episode sum {float(reward(terms).sum()):.9f} vs {float(want_rewards.sum()):.9f}"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
