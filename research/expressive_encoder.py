"""An encoder trained with expressive motion among its data (issue 25's fourth idea), for the profile search.

The bundled encoder saw 3.6 minutes of plain C3D marker motion (CMU, HDM05). This one sees that and the right hand
of the Bandai-Namco clips whose style is *not* one the benchmark judges (dataset 2: walk and wave-right-hand acted
active, elderly, exhausted, feminine, masculine, normal, youthful; with ``--with-dataset-1``, also dataset 1's ten
actions acted in its other styles: proud, tired, childish, ...), as the benchmark reads a hand (relative to the hips,
in the body's heading frame: :func:`npst3_gym.evaluation.transfer.body_frame_hand`). No clip acted normal, angry,
happy or sad in dataset 1, which the judges are trained on and which the cases are cut from, is among them.

Research, not product: the data are CC BY-NC 4.0 and stay out of the project. The hand tracks are written as CSV
files under ``runs/`` (ignored by git), then the encoder is trained as the bundled one was (the same settings,
validation files and feature-scale match), and ``research.transfer_profiles`` judges the optimum under it
(candidates named "... expressive encoder ...").

    python -m research.expressive_encoder --data ../shared/data/human_motion --out runs/encoder-expressive-d2
"""

from __future__ import annotations

import argparse
import re
from pathlib import Path

import numpy as np

from npst3_gym.encoder.training import BUNDLED_RECIPE, TrainingConfig, train_encoder
from npst3_gym.evaluation import transfer

_NAME = re.compile(r"^(?P<set>dataset-[12])_(?P<action>[^_]+)_(?P<style>[^_]+)_\d+\.bvh(?:\.gz)?$")


def expressive_clips(bandai_namco: Path, with_dataset_1: bool) -> list[Path]:
    """The Bandai-Namco clips of dataset 2 (and, ``with_dataset_1``, dataset 1's clips in a style the benchmark does
    not judge), sorted."""
    chosen = []
    for path in sorted(bandai_namco.rglob("*.bvh*")):
        match = _NAME.match(path.name)
        if match is None:
            continue
        if match["set"] == "dataset-2" or (with_dataset_1 and match["style"] not in transfer.LABELS):
            chosen.append(path)
    return chosen


def write_hand_tracks(clips: list[Path], folder: Path) -> list[Path]:
    """Each clip's body-frame hand as ``t,x,y,z`` (s, mm) in ``folder`` (kept: a rerun reuses them)."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for clip in clips:
        target = folder / (clip.name.split(".bvh")[0] + ".csv")
        if not target.exists():
            hand_mm, rate_hz = transfer.body_frame_hand(clip)
            times = np.arange(len(hand_mm)) / rate_hz
            partial = target.with_suffix(".part")
            np.savetxt(partial, np.column_stack([times, hand_mm]), delimiter=",", header="t,x,y,z", comments="")
            partial.rename(target)
        written.append(target)
    return written


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, type=Path, help="the shared human_motion folder")
    parser.add_argument("--out", required=True, type=Path, help="the encoder's folder (weights, card, checkpoint)")
    parser.add_argument("--with-dataset-1", action="store_true", help="also dataset 1's unjudged styles")
    parser.add_argument("--epochs", type=int, default=1000)
    args = parser.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    clips = expressive_clips(args.data / "bandai_namco_bvh", args.with_dataset_1)
    tracks = write_hand_tracks(clips, args.out / "hand_tracks")
    print(f"{len(tracks)} expressive hand tracks", flush=True)
    plain = [str(args.data / pattern) for pattern in BUNDLED_RECIPE["inputs"]]
    config = TrainingConfig(
        epochs=args.epochs,
        markers=list(BUNDLED_RECIPE["markers"]),
        validation_files=list(BUNDLED_RECIPE["validation_files"]),
        feature_scale_reference=str(args.data.parent.parent / "reference/npst3/weights/autoencoder.h5"),
    )
    card = train_encoder(
        [*plain, *map(str, tracks)],
        args.out,
        config,
        progress=False,
        licence_notes=[*BUNDLED_RECIPE["licences"], "Bandai-Namco-Research-Motiondataset: CC BY-NC 4.0 (research)"],
        command="python -m research.expressive_encoder " + " ".join(map(str, argv or [])),
    )
    print({key: card[key] for key in ("train_mse_mm2", "validation_mse_mm2", "windows")}, flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
