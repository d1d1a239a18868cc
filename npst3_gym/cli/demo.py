"""The main job on bundled defaults (``npst3-gym demo``): the NPST3 loss on a generated example.

For a seeded smooth content motion and each bundled style, with the bundled encoder, it scores
(:func:`npst3_gym.evaluation.demo.demo_scores`) two motions with the faithful NPST3 reward: *follow* (the
generated motion is the content) and *overlay* (the content plus the style window's deviation from its own
straight start-to-end line, each step clipped to the action bound). It writes ``terms.csv`` (one row per style and
motion: the episode sums of the weighted terms and the return) and ``motions.csv`` (every
motion, sample by sample, in mm) to the output folder, and prints the table.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from npst3_gym.core.content import smooth_content
from npst3_gym.core.motion import WINDOW_SAMPLES
from npst3_gym.core.names import Robot

DEMO_OUTPUTS: tuple[str, ...] = (
    "terms.csv",
    "motions.csv",
    "stylized/stylized.csv",
    "stylized/summary.csv",
    "stylized/stylized.png",
    "stylized/optimize/stylized.csv",
    "stylized/optimize/summary.csv",
    "stylized/optimize/stylized.png",
)


def run_demo(
    out_dir: Path,
    encoder: str | None = None,
    seed: int = 0,
    robot: Robot = "panda",
    stylize: bool = True,
    force: bool = False,
) -> list[dict[str, float | str]]:
    """Score follow and overlay motions for every bundled style; write CSVs to ``out_dir``; then (``stylize``)
    stylize the line in every style on ``robot`` into ``out_dir/stylized``; return the score rows.

    Raises FileExistsError, before any work, when ``out_dir`` holds a result of an earlier run (a user may have
    edited it) and ``force`` is False."""
    import pandas as pd

    existing = [name for name in DEMO_OUTPUTS if (Path(out_dir) / name).exists()]
    if existing and not force:
        raise FileExistsError(
            f"{out_dir} already holds {', '.join(existing[:3])}{' ...' if len(existing) > 3 else ''} from an earlier "
            "demo; choose another --out or pass --force to replace them"
        )
    if encoder is not None and not Path(encoder).is_file():  # before the encoder module imports torch (seconds)
        raise FileNotFoundError(f"encoder weight file not found: {encoder}")

    from npst3_gym.encoder import load_encoder
    from npst3_gym.evaluation.demo import demo_scores

    model = load_encoder(encoder)
    content = smooth_content(np.random.default_rng(seed))
    rows, motions = demo_scores(content, model)
    out_dir.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame(rows)
    table.to_csv(out_dir / "terms.csv", index=False)
    columns = {f"{key}_{axis}": value[:, i] for key, value in motions.items() for i, axis in enumerate("xyz")}
    pd.DataFrame({"t_s": np.arange(WINDOW_SAMPLES) / 10.0, **columns}).to_csv(out_dir / "motions.csv", index=False)
    print(f"encoder: {model.source}")
    print(table.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print(f"wrote {out_dir / 'terms.csv'} and {out_dir / 'motions.csv'}")
    if stylize:
        _stylize_all(out_dir / "stylized", robot, encoder)
    return rows


def _stylize_all(out_dir: Path, robot: Robot, encoder: str | None) -> None:

    from npst3_gym.cli.stylize_job import run_stylize
    from npst3_gym.motions.styles import list_styles
    from npst3_gym.sb3.style_policy import bundled_policy_path

    styles = list_styles("synthetic")
    with_policy = [s for s in styles if bundled_policy_path(s, robot) is not None]
    print(f"\nstylizing the line on {robot}: bundled policies for {', '.join(with_policy) or 'no style'}")
    if with_policy:
        run_stylize("line", with_policy, out=out_dir, method="policy", robot=robot, encoder=encoder, force=True)
    others = [s for s in styles if s not in with_policy]
    if others:
        run_stylize(
            "line", others, out=out_dir / "optimize", method="optimize", robot=robot, encoder=encoder, force=True
        )
