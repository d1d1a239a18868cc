"""Training the motion autoencoder on motion-capture recordings (``python -m npst3_gym.encoder.training``).

The data path follows the original: every recording is resampled to 10 Hz, cut into 50-sample
windows, each window is moved to start at the origin and, if it leaves +-RT, scaled down to fit
(one factor per window). The autoencoder is trained on raw millimetres with Adam (lr 1e-4),
batch 256 and the mean squared error, as in the paper.

More windows come from a configurable stride and from *decimation phases*: a 120-Hz recording
gives 12 different 10-Hz sample grids (offsets of 0..11 input samples). Optional augmentation
(random rotation about the vertical axis, mirroring left-right, amplitude scaling) is drawn anew
for every batch. The train/validation split is **by file**, so that no validation window shares
a recording with a training window.

Training writes, in its output folder: ``encoder.pt`` (weights, see
:func:`npst3_gym.encoder.save_weights`), ``model_card.json`` (data files with sha256, window
counts, settings, seed, MSEs, library versions), ``checkpoint.pt`` (resumable every
``checkpoint_every`` epochs, so a crash loses at most that many) and TensorBoard logs in ``tb/``.
"""

from __future__ import annotations

import argparse
import glob
import json
import math
import os
import platform
import sys
import time
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from npst3_gym.core.files import PathLike, atomic_write, sha256
from npst3_gym.core.motion import RATE_HZ, RT_MM, WINDOW_SAMPLES, fit_in_threshold, resample, split_windows
from npst3_gym.core.names import DEFAULT_JOINT, DEFAULT_MARKER
from npst3_gym.encoder import MotionAutoencoder, bundled_weights_path, export_safetensors, load_encoder, save_weights
from npst3_gym.motions.readers import Recording, read_motion


@dataclass
class TrainingConfig:
    """Settings of an encoder training run (all recorded in the model card)."""

    epochs: int = 1000
    batch_size: int = 256
    learning_rate: float = 1e-4
    stride: int = 10
    phases: bool = True
    validation_fraction: float = 0.2
    validation_files: list[str] = field(default_factory=list)
    seed: int = 0
    rotate: bool = True
    mirror: bool = True
    scale_range: tuple[float, float] = (0.7, 1.3)
    markers: list[str] = field(default_factory=lambda: [DEFAULT_MARKER])
    joint: str = DEFAULT_JOINT
    checkpoint_every: int = 25
    feature_scale_reference: str | None = None

    def __post_init__(self) -> None:
        if self.epochs < 1:
            raise ValueError(f"epochs must be >= 1; got {self.epochs}")
        if self.batch_size < 1:
            raise ValueError(f"batch_size must be >= 1; got {self.batch_size}")
        if not 0 < self.learning_rate < 1:
            raise ValueError(f"learning_rate must be in (0, 1); got {self.learning_rate}")
        if self.stride < 1:
            raise ValueError(f"stride must be a positive number of samples; got {self.stride}")
        if not 0 <= self.validation_fraction < 1:
            raise ValueError(f"validation_fraction must be in [0, 1); got {self.validation_fraction}")
        low, high = self.scale_range
        if not 0 < low <= high:
            raise ValueError(f"scale_range must be (low, high) with 0 < low <= high; got {self.scale_range}")
        if self.checkpoint_every < 1:
            raise ValueError(f"checkpoint_every must be >= 1; got {self.checkpoint_every}")


@dataclass
class FileWindows:
    """The windows cut from one recording."""

    path: str
    sha256: str
    windows: NDArray[np.float64]
    duration_s: float
    tracks: list[str]


def expand_inputs(inputs: Sequence[PathLike]) -> list[Path]:
    """Paths and glob patterns → sorted, de-duplicated existing files."""
    files: list[Path] = []
    for item in inputs:
        text = str(item)
        matches = sorted(glob.glob(text, recursive=True)) if glob.has_magic(text) else [text]
        if not matches:
            raise FileNotFoundError(f"no motion file matches {text!r}")
        for match in matches:
            path = Path(match)
            if not path.is_file():
                raise FileNotFoundError(f"motion file not found: {path}")
            files.append(path)
    unique = sorted(set(files))
    if not unique:
        raise ValueError("no motion files given; pass paths or globs such as 'data/**/*.c3d'")
    return unique


def recording_windows(recording: Recording, *, stride: int, phases: bool, rt_mm: float = RT_MM) -> NDArray[np.float64]:
    """Windows (K, 50, 3) in mm of one recording: 10 Hz, each zero-started and fitted in +-RT.

    With ``phases`` a recording sampled at ``r`` Hz contributes ``round(r / 10)`` sample grids
    (offsets of 0..k-1 input samples), each resampled with the anti-alias low-pass.
    """
    rate = recording.rate_hz
    if rate is None and recording.timestamps_s is not None:
        rate = (len(recording.timestamps_s) - 1) / recording.duration_s
    offsets = range(max(1, round(rate / RATE_HZ))) if (phases and rate) else range(1)
    grids = []
    for offset in offsets:
        positions = recording.positions_mm[offset:]
        if positions.shape[0] < 2:
            continue
        if recording.rate_hz is not None:
            motion = resample(positions, rate_hz=recording.rate_hz)
        else:
            motion = resample(positions, timestamps_s=recording.timestamps_s[offset:])  # type: ignore[index]
        cut = split_windows(motion, stride=stride)
        if cut.shape[0]:
            grids.append(cut)
    if not grids:
        return np.zeros((0, WINDOW_SAMPLES, 3))
    windows, _ = fit_in_threshold(np.concatenate(grids), rt_mm, joint=False)
    return windows


def load_windows(files: Sequence[Path], config: TrainingConfig) -> list[FileWindows]:
    """Read every file (each C3D marker in ``config.markers``, the BVH ``config.joint``) into windows."""
    out = []
    for path in files:
        is_c3d = path.suffix.lower() == ".c3d"
        tracks = config.markers if is_c3d else [config.joint]
        pieces, duration = [], 0.0
        for track in tracks:
            recording = read_motion(path, marker=track, joint=track)
            duration = recording.duration_s
            pieces.append(recording_windows(recording, stride=config.stride, phases=config.phases))
        out.append(FileWindows(str(path), sha256(path), np.concatenate(pieces), duration, list(tracks)))
    return out


def split_by_file(items: list[FileWindows], config: TrainingConfig) -> tuple[list[FileWindows], list[FileWindows]]:
    """Train and validation files: ``config.validation_files`` (names or paths) if given, else a seeded draw."""
    if config.validation_files:
        wanted = set(config.validation_files)
        validation = [i for i in items if i.path in wanted or Path(i.path).name in wanted]
        found = {Path(i.path).name for i in validation} | {i.path for i in validation}
        missing = sorted(wanted - found)
        if missing:
            raise ValueError(f"validation files {missing} are not among the inputs")
    else:
        count = round(config.validation_fraction * len(items))
        if config.validation_fraction > 0 and len(items) > 1:
            count = min(max(count, 1), len(items) - 1)
        order = np.random.default_rng(config.seed).permutation(len(items))
        validation = [items[i] for i in sorted(order[:count])]
    names = {i.path for i in validation}
    train = [i for i in items if i.path not in names]
    if not any(i.windows.shape[0] for i in train):
        raise ValueError("no training windows: the training files are all shorter than 5 s at 10 Hz")
    return train, validation


def augment(batch: Any, generator: Any, config: TrainingConfig) -> Any:
    """Random rotation about z, mirroring (y → -y) and amplitude scaling of a (B, 50, 3) torch batch."""
    import torch

    size = batch.shape[0]
    out = batch
    if config.rotate:
        angle = torch.rand(size, generator=generator) * (2 * math.pi)
        cos, sin = torch.cos(angle), torch.sin(angle)
        x, y = out[..., 0], out[..., 1]
        out = torch.stack([cos[:, None] * x - sin[:, None] * y, sin[:, None] * x + cos[:, None] * y, out[..., 2]], -1)
    if config.mirror:
        flip = torch.where(torch.rand(size, generator=generator) < 0.5, -1.0, 1.0)
        out = torch.stack([out[..., 0], out[..., 1] * flip[:, None], out[..., 2]], -1)
    low, high = config.scale_range
    if high > low:
        out = out * (low + (high - low) * torch.rand(size, generator=generator))[:, None, None]
    largest = out.abs().amax(dim=(1, 2)).clamp_min(1e-9)
    return out / torch.clamp(largest / RT_MM, min=1.0)[:, None, None]  # keep the +-RT fit after scaling


def _mse(module: Any, windows: NDArray[np.float64], batch_size: int = 1024) -> float:
    import torch

    if windows.shape[0] == 0:
        return float("nan")
    total = 0.0
    module.eval()
    with torch.inference_mode():
        for start in range(0, windows.shape[0], batch_size):
            chunk = torch.from_numpy(windows[start : start + batch_size].astype(np.float32))
            total += float(((module(chunk) - chunk) ** 2).sum())
    return total / (windows.shape[0] * WINDOW_SAMPLES * 3)


def library_versions() -> dict[str, str]:
    """Versions of the libraries that shape a trained encoder."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("npst3-gym", "torch", "numpy", "scipy", "ezc3d", "bvhio"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = "not installed"
    return out


def train_encoder(
    inputs: Sequence[PathLike],
    output_dir: PathLike,
    config: TrainingConfig | None = None,
    *,
    resume: bool = True,
    progress: bool = True,
    licence_notes: Sequence[str] = (),
    command: str = "",
) -> dict[str, Any]:
    """Train the autoencoder on motion files and write weights, model card and logs to ``output_dir``.

    Args:
        inputs: motion files or glob patterns (C3D, BVH(.gz), CSV, Vicon .log).
        output_dir: folder for ``encoder.pt``, ``model_card.json``, ``checkpoint.pt`` and ``tb/``.
        config: training settings (defaults: the paper's 1000 epochs, batch 256, lr 1e-4).
        resume: continue from ``output_dir/checkpoint.pt`` if one with the same settings exists.
        progress: show a tqdm progress bar.
        licence_notes: lines copied into the model card (the data's licences).
        command: the command line that ran the training, for the model card.

    Returns:
        The model card (also written as JSON).
    """
    import torch
    from torch.utils.tensorboard import SummaryWriter
    from tqdm import tqdm

    cfg = config or TrainingConfig()
    out = Path(output_dir)
    out.mkdir(parents=True, exist_ok=True)
    files = expand_inputs(inputs)
    items = load_windows(files, cfg)
    train_items, validation_items = split_by_file(items, cfg)
    train = np.concatenate([i.windows for i in train_items]).astype(np.float32)
    validation = (
        np.concatenate([i.windows for i in validation_items]) if validation_items else np.zeros((0, WINDOW_SAMPLES, 3))
    )

    torch.manual_seed(cfg.seed)
    module = MotionAutoencoder()
    optimizer = torch.optim.Adam(module.parameters(), lr=cfg.learning_rate)
    generator = torch.Generator().manual_seed(cfg.seed)
    # A checkpoint is resumed only under the same training settings; the epoch count may grow and
    # the feature-scale post-processing may change.
    post = {"epochs", "feature_scale_reference"}
    settings = json.dumps({k: v for k, v in asdict(cfg).items() if k not in post}, sort_keys=True)
    start_epoch, history = 0, []
    checkpoint = out / "checkpoint.pt"
    if resume and checkpoint.is_file():
        state = torch.load(checkpoint, map_location="cpu", weights_only=True)
        if state.get("settings") == settings:
            module.load_state_dict(state["model"])
            optimizer.load_state_dict(state["optimizer"])
            generator.set_state(state["generator"])
            torch.set_rng_state(state["torch_rng"])
            start_epoch, history = int(state["epoch"]), json.loads(state["history"])
    writer = SummaryWriter(str(out / "tb"))
    data = torch.from_numpy(train)
    started = time.time()
    bar = tqdm(
        range(start_epoch, cfg.epochs),
        initial=start_epoch,
        total=cfg.epochs,
        disable=not progress,
        desc="train-encoder",
        unit="epoch",
    )
    for epoch in bar:
        module.train()
        order = torch.randperm(data.shape[0], generator=generator)
        running = 0.0
        for begin in range(0, data.shape[0], cfg.batch_size):
            batch = augment(data[order[begin : begin + cfg.batch_size]], generator, cfg)
            loss = torch.mean((module(batch) - batch) ** 2)
            optimizer.zero_grad()
            loss.backward()
            optimizer.step()
            running += loss.item() * batch.shape[0]
        train_loss = running / data.shape[0]
        writer.add_scalar("mse_mm2/train_augmented", train_loss, epoch + 1)
        last = epoch + 1 == cfg.epochs
        if (epoch + 1) % cfg.checkpoint_every == 0 or last:
            validation_mse = _mse(module, validation)
            history.append(
                {"epoch": epoch + 1, "train_augmented_mse_mm2": train_loss, "validation_mse_mm2": validation_mse}
            )
            writer.add_scalar("mse_mm2/validation", validation_mse, epoch + 1)
            bar.set_postfix(train=f"{train_loss:.1f}", val=f"{validation_mse:.1f}")
            state = {
                "settings": settings,
                "epoch": epoch + 1,
                "model": module.state_dict(),
                "optimizer": optimizer.state_dict(),
                "generator": generator.get_state(),
                "torch_rng": torch.get_rng_state(),
                "history": json.dumps(history),
            }
            atomic_write(checkpoint, lambda temporary: torch.save(state, temporary))  # noqa: B023 (called at once)
    writer.close()

    card: dict[str, Any] = {
        "model": "npst3-gym MotionAutoencoder (Conv1d 3-256 k5, MaxPool 2, Dropout 0.2, Upsample 2, Conv1d 256-3 k5)",
        "input": f"(B, {WINDOW_SAMPLES}, 3) positions in mm at {RATE_HZ:g} Hz, "
        f"each window zero-started and fitted in +-{RT_MM:g} mm",
        "config": asdict(cfg),
        "epochs_trained": cfg.epochs,
        "resumed_from_epoch": start_epoch,
        "seconds_this_run": round(time.time() - started, 1),
        "train_mse_mm2": _mse(module, train.astype(np.float64)),
        "validation_mse_mm2": _mse(module, validation),
        "history": history,
        "windows": {"train": int(train.shape[0]), "validation": int(validation.shape[0])},
        "files": [
            {
                "path": _portable(i.path),
                "sha256": i.sha256,
                "split": "validation" if i in validation_items else "train",
                "tracks": i.tracks,
                "duration_s": round(i.duration_s, 3),
                "windows": int(i.windows.shape[0]),
            }
            for i in items
        ],
        "licences": list(licence_notes),
        "libraries": library_versions(),
        "command": command,
    }
    if cfg.feature_scale_reference:
        card["feature_scale"] = match_feature_scale(module, train.astype(np.float64), cfg.feature_scale_reference)
    weights = save_weights(module, out / "encoder.pt", {"model_card": "model_card.json"})
    card["weights_sha256"] = sha256(weights)
    (out / "model_card.json").write_text(json.dumps(card, indent=2) + "\n")
    return card


def feature_rms(module: Any, windows: NDArray[np.float64]) -> float:
    """Root mean square of the encoder features over windows (B, 50, 3) in mm."""
    import torch

    with torch.inference_mode():
        features = module.eval().features(torch.from_numpy(windows.astype(np.float32)))
    return float(torch.sqrt(torch.mean(features.double() ** 2)))


def match_feature_scale(module: Any, windows: NDArray[np.float64], reference: PathLike) -> dict[str, Any]:
    """Rescale ``module``'s features so that their RMS over ``windows`` equals the reference encoder's.

    The loss weights of the paper (content 100, style 1, ...) were tuned on the authors' encoder,
    whose feature scale is an accident of its training; matching one statistic on our own
    training windows keeps those weights meaningful. Reconstructions do not change.
    """
    target = feature_rms(load_encoder(reference).module, windows)
    before = feature_rms(module, windows)
    module.rescale_features(target / before)
    return {
        "reason": "match the feature RMS of the reference encoder on the training windows, so that the paper's "
        "loss weights balance the terms as they did with the original encoder",
        "reference": _portable(str(reference)),
        "reference_sha256": sha256(reference),
        "feature_rms_before": before,
        "feature_rms_target": target,
        "factor": target / before,
    }


def _portable(path: str) -> str:
    """A path relative to the working directory when below it (model cards should not hold home folders)."""
    try:
        return os.path.relpath(path)
    except ValueError:
        return path


#: The recipe of the bundled encoder: folders and globs under a human-motion data folder, and settings.
BUNDLED_RECIPE: dict[str, Any] = {
    "inputs": ["cmu_mocap_c3d/*.c3d", "hdm05_c3d/*.c3d"],
    "markers": ["RFIN", "LFIN"],
    "validation_files": ["85_12.c3d", "HDM_mm_01-02_03_120.c3d"],
    "out": "runs/encoder-bundled",
    "licences": [
        "CMU Graphics Lab Motion Capture Database (mocap.cs.cmu.edu; created with funding from NSF EIA-0196217): "
        "free for research, may be included in commercial products, not resold as data",
        "HDM05 (Mueller et al., Univ. Bonn tech. report CG-2007-2, 2007): CC BY-SA 3.0",
    ],
}


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m npst3_gym.encoder.training", description=__doc__.split("\n\n")[0])
    parser.add_argument("inputs", nargs="*", help="motion files or glob patterns (quote globs)")
    parser.add_argument(
        "--bundled",
        metavar="DATA_DIR",
        help="use the bundled encoder's recipe on DATA_DIR (../shared/data/human_motion): its files, markers, "
        "validation files, licences and output folder",
    )
    parser.add_argument("--out", help="output folder (weights, model card, checkpoint, tb/)")
    parser.add_argument("--epochs", type=int, default=1000)
    parser.add_argument("--batch-size", type=int, default=256)
    parser.add_argument("--lr", type=float, default=1e-4)
    parser.add_argument("--stride", type=int, default=10, help="samples between window starts at 10 Hz")
    parser.add_argument("--no-phases", action="store_true", help="one 10-Hz grid per recording")
    parser.add_argument("--validation-fraction", type=float, default=0.2)
    parser.add_argument("--validation-files", nargs="*", default=[], help="file names held out for validation")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--no-augment", action="store_true", help="no rotation, mirroring or scaling")
    parser.add_argument("--markers", nargs="+", default=[DEFAULT_MARKER], help="C3D marker labels to use")
    parser.add_argument("--joint", default=DEFAULT_JOINT, help="BVH joint name")
    parser.add_argument("--checkpoint-every", type=int, default=25, help="epochs between checkpoints")
    parser.add_argument(
        "--match-feature-scale",
        metavar="ENCODER",
        help="after training, rescale the features to the RMS that this encoder (.pt or Keras .h5) gives on the "
        "training windows (the reconstruction is unchanged)",
    )
    parser.add_argument("--fresh", action="store_true", help="ignore an existing checkpoint")
    parser.add_argument("--licence", action="append", default=[], help="a licence line for the model card")
    parser.add_argument(
        "--install",
        action="store_true",
        help="also copy weights (and their safetensors copy) and card into the package",
    )
    args = parser.parse_args(argv)
    if args.bundled:
        args.inputs = [str(Path(args.bundled) / pattern) for pattern in BUNDLED_RECIPE["inputs"]]
        args.markers = BUNDLED_RECIPE["markers"]
        args.validation_files = BUNDLED_RECIPE["validation_files"]
        args.licence = BUNDLED_RECIPE["licences"]
        args.out = args.out or BUNDLED_RECIPE["out"]
    if not args.inputs or not args.out:
        parser.error("give motion files and --out, or --bundled DATA_DIR")
    try:
        config = TrainingConfig(
            epochs=args.epochs,
            batch_size=args.batch_size,
            learning_rate=args.lr,
            stride=args.stride,
            phases=not args.no_phases,
            validation_fraction=args.validation_fraction,
            validation_files=list(args.validation_files),
            seed=args.seed,
            rotate=not args.no_augment,
            mirror=not args.no_augment,
            scale_range=(1.0, 1.0) if args.no_augment else (0.7, 1.3),
            markers=list(args.markers),
            joint=args.joint,
            checkpoint_every=args.checkpoint_every,
            feature_scale_reference=args.match_feature_scale,
        )
        card = train_encoder(
            args.inputs,
            args.out,
            config,
            resume=not args.fresh,
            licence_notes=args.licence,
            command=" ".join(["python -m npst3_gym.encoder.training", *map(str, argv or sys.argv[1:])]),
        )
    except (ValueError, FileNotFoundError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    print(json.dumps({k: card[k] for k in ("train_mse_mm2", "validation_mse_mm2", "windows", "weights_sha256")}))
    if args.install:
        target = bundled_weights_path()
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_bytes((Path(args.out) / "encoder.pt").read_bytes())
        (target.parent / "encoder_model_card.json").write_text((Path(args.out) / "model_card.json").read_text())
        print(f"installed {target} and {export_safetensors()}")  # the envs load the safetensors copy
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
