"""How much of the judges' reading of the real clips is the padding: leave-one-action-out recall per label of the
nearest-centroid judges (raw and perceptual floors) on the benchmark's windows as they are (clips shorter than 5 s
padded with their last sample) and on each window's active part only (the trailing padding cut off).

    python -m research.padding_check --data ../shared/data/human_motion/bandai_namco_bvh/dataset-1
"""

from __future__ import annotations

import argparse

import numpy as np

from npst3_gym.core.kinematics import window_features
from npst3_gym.evaluation import transfer


def active_length(window_mm: np.ndarray) -> int:
    """Samples up to and including the last one that differs from the window's final sample (>= 4)."""
    moving = np.flatnonzero(np.any(window_mm != window_mm[-1], axis=1))
    return max(4, int(moving[-1]) + 2 if len(moving) else 4)


def recall(data: transfer.TransferData, floors: str, cut: bool) -> dict[str, float]:
    """Leave-one-action-out recall of each label; ``cut``: features of the active parts only."""
    floor = transfer.JUDGE_FLOORS[floors]

    def features(key: tuple[str, str]) -> np.ndarray:
        window = data.windows[key]
        return window_features(window[: active_length(window)] if cut else window, floors=floor)[0]

    hits = {label: 0 for label in transfer.LABELS}
    for action in data.actions:
        keys = [(a, label) for a in data.actions if a != action for label in transfer.LABELS]
        train = np.stack([features(k) for k in keys])
        labels = np.array([label for _, label in keys])
        # the judge's rule (StyleClassifier's) on features: scaled by the pooled within-label spread, nearest centroid
        names = sorted(set(labels.tolist()))
        within = np.concatenate([train[labels == name] - train[labels == name].mean(axis=0) for name in names])
        mean, scale = train.mean(axis=0), np.maximum(within.std(axis=0), 1e-9)
        scaled = (train - mean) / scale
        centroids = np.stack([scaled[labels == name].mean(axis=0) for name in names])
        for label in transfer.LABELS:
            point = (features((action, label)) - mean) / scale
            hits[label] += names[int(np.argmin(np.linalg.norm(centroids - point, axis=1)))] == label
    return {label: hits[label] / len(data.actions) for label in transfer.LABELS}


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="folder of <set>_<action>_<style>_<NNN>.bvh[.gz] files")
    args = parser.parse_args()
    data = transfer.load_transfer_data(args.data)
    lengths = {label: [active_length(data.windows[(a, label)]) / 10 for a in data.actions] for label in transfer.LABELS}
    print("median active part (s):", {label: float(np.median(v)) for label, v in lengths.items()})
    print("judge       windows        " + "  ".join(f"{label:>6}" for label in transfer.LABELS) + "    all")
    for floors in ("raw", "perceptual"):
        for cut in (False, True):
            shares = recall(data, floors, cut)
            row = "  ".join(f"{shares[label]:6.0%}" for label in transfer.LABELS)
            windows = "active part" if cut else "padded"
            print(f"{floors:10s}  {windows:12s}  {row}  {np.mean(list(shares.values())):5.0%}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
