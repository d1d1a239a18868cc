"""Search for the ``fidelity`` loss profile on the ground-truth transfer benchmark's *tune* split.

Each candidate (a profile with weights/options overridden) is optimised on every tune case (forward and
reverse) and judged (:mod:`npst3_gym.evaluation.transfer`); rows are appended to
``research/results/transfer_profiles.csv`` as each candidate finishes, and a rerun skips the candidates done
(resumes after a kill). ``--split held-out`` scores the chosen profiles on the held-out split instead.

    python -m research.transfer_profiles --data ../shared/data/human_motion/bandai_namco_bvh/dataset-1
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import pandas as pd

from npst3_gym.core.names import OPTIMIZE_ITERATIONS
from npst3_gym.evaluation import transfer

#: name -> (profile, weights overrides, options overrides)
CANDIDATES: dict[str, tuple[str, dict[str, float], dict[str, str]]] = {
    "faithful": ("faithful", {}, {}),
    "signed": ("faithful", {}, {"velocity": "signed"}),
    "style x10": ("faithful", {"style": 10.0}, {}),
    "style x100": ("faithful", {"style": 100.0}, {}),
    "style x1000": ("faithful", {"style": 1000.0}, {}),
    "signed, style x100": ("faithful", {"style": 100.0}, {"velocity": "signed"}),
    "signed, velocity x5": ("faithful", {"velocity": 100.0}, {"velocity": "signed"}),
    "signed, velocity x25": ("faithful", {"velocity": 500.0}, {"velocity": "signed"}),
    "velocity x5": ("faithful", {"velocity": 100.0}, {}),
    "content x0.1": ("faithful", {"content": 10.0}, {}),
    "signed, content x0.1": ("faithful", {"content": 10.0}, {"velocity": "signed"}),
    "last padding": ("faithful", {}, {"padding": "last"}),
    "style x3": ("faithful", {"style": 3.0}, {}),
    "signed, style x3": ("faithful", {"style": 3.0}, {"velocity": "signed"}),
    "signed, style x10": ("faithful", {"style": 10.0}, {"velocity": "signed"}),
    "signed, velocity x5, position x10": ("faithful", {"velocity": 100.0, "position": 1.0}, {"velocity": "signed"}),
    "signed, velocity x25, position x10": ("faithful", {"velocity": 500.0, "position": 1.0}, {"velocity": "signed"}),
}

#: Loss ideas beyond the profiles' settings, measured through ``optimize_windows(objective=...)``: name ->
#: (profile, smoothing samples k, weight of the smoothed signed-velocity term).
SMOOTHED: dict[str, tuple[str, int, float]] = {
    "faithful + smoothed velocity (k=5) x100": ("faithful", 5, 100.0),
    "faithful + smoothed velocity (k=5) x1000": ("faithful", 5, 1000.0),
    "signed + smoothed velocity (k=5) x1000": ("signed", 5, 1000.0),
}

LOG = Path(__file__).resolve().parent / "results" / "transfer_profiles.csv"


def smoothed_velocity_method(profile: str, samples: int, weight: float, iterations: int) -> transfer.Method:
    """The optimiser on the profile's episode loss plus ``weight`` x the mean squared difference of the generated
    motion's and the style's signed steps, each averaged over ``samples`` consecutive steps (in RT), summed over
    the window's steps like the other terms."""

    def run(contents, styles, cases):
        import torch

        from npst3_gym.core.losses import resolve_loss
        from npst3_gym.core.motion import RT_MM
        from npst3_gym.encoder import load_encoder
        from npst3_gym.learn.optimize import EpisodeLossTorch, optimize_windows

        options = {"velocity": "signed"} if profile == "signed" else None
        weights, loss_options = resolve_loss("faithful", None, options)
        content_t, style_t = torch.as_tensor(contents), torch.as_tensor(styles)
        episode = EpisodeLossTorch(load_encoder(None), content_t, style_t, weights, loss_options)
        kernel = torch.full((3, 1, samples), 1.0 / samples)

        def smooth_steps(motions):
            steps = torch.diff(motions.float(), dim=-2) / RT_MM  # (B, 49, 3)
            return torch.nn.functional.conv1d(steps.transpose(1, 2), kernel, groups=3).transpose(1, 2)

        target = smooth_steps(style_t)

        def objective(generated):
            miss = (smooth_steps(generated) - target).square().mean(dim=-1).sum(dim=-1)
            return episode(generated) + weight * miss

        return optimize_windows(contents, styles, objective=objective, iterations=iterations).generated_mm

    return run


#: The heading of the search's section of docs/results.md.
HEADING = "## Ground truth: the profile search"


def write_report(log: Path, results_md: Path) -> None:
    """The search's table (every candidate, both directions, the splits it ran on) as a section of results.md."""
    from npst3_gym.evaluation.reports import markdown_table, write_markdown_section

    table = pd.read_csv(log).drop_duplicates(["candidate", "direction", "split"], keep="last")
    table = table.sort_values(["split", "direction"], kind="stable", key=lambda c: c.map({"tune": 0, "held-out": 1}))
    columns = ["candidate", "split", "direction", "recognised", "recognised_1nn", "closed_median"]
    columns += ["content_error_mm", "end_error_mm", "jitter", "truth_jitter", "seconds"]
    formats = {"recognised": ".0%", "recognised_1nn": ".0%", "closed_median": ".0%", "jitter": ".2f"}
    formats.update({"truth_jitter": ".2f", "content_error_mm": ".0f", "end_error_mm": ".0f", "seconds": ".0f"})
    section = "\n".join(
        [
            HEADING,
            "",
            "Generated by `python -m research.transfer_profiles --report docs` from the runs of "
            "`python -m research.transfer_profiles --data DIR [--split held-out --only NAME ...]` "
            "(`research/results/transfer_profiles.csv`; each candidate: the direct optimiser, 60 iterations, on every "
            "case of the split; the judges and errors as in the section above, errors in human mm). Candidates are "
            "the faithful loss with one or two settings changed, or with a smoothed signed-velocity term added "
            "(`research/transfer_profiles.py` lists them); the `fidelity` profile is the tune split's most often "
            "recognised candidate (ties: the larger closed share); the held-out rows of three candidates were run "
            "during the search for information and did not enter the rule; "
            "seconds are wall-clock on a 2-core machine shared with other jobs.",
            "",
            markdown_table(table[columns], formats),
            "",
        ]
    )
    write_markdown_section(results_md, HEADING, section)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="folder of <set>_<action>_<style>_<NNN>.bvh[.gz] files")
    parser.add_argument("--split", default="tune", choices=transfer.SPLITS)
    parser.add_argument("--only", nargs="*", help="candidate names to run (default: all)")
    parser.add_argument("--iterations", type=int, default=OPTIMIZE_ITERATIONS)
    parser.add_argument("--log", type=Path, default=LOG)
    parser.add_argument("--report", type=Path, help="only write the search's table into REPORT/results.md from --log")
    args = parser.parse_args(argv)
    if args.report is not None:
        write_report(args.log, args.report / "results.md")
        return 0

    import torch

    torch.set_num_threads(1)
    data = transfer.load_transfer_data(args.data)
    done = set()
    if args.log.exists():
        previous = pd.read_csv(args.log)
        done = set(zip(previous["candidate"], previous["split"], strict=True))
    args.log.parent.mkdir(parents=True, exist_ok=True)
    for name in args.only or [*CANDIDATES, *SMOOTHED]:
        if (name, args.split) in done:
            continue
        started = time.perf_counter()
        if name in SMOOTHED:
            profile, samples, weight = SMOOTHED[name]
            weights, options = {"smoothed_velocity": weight}, {"smoothing_samples": samples}
            method = smoothed_velocity_method(profile, samples, weight, args.iterations)
        else:
            profile, weights, options = CANDIDATES[name]
            method = transfer.optimize_method(
                profile, weights=weights or None, options=options or None, iterations=args.iterations
            )
        table = transfer.run_benchmark(data, {name: (method, transfer.DIRECTIONS)}, splits=(args.split,))
        summary = transfer.summarise(table)
        summary.insert(0, "candidate", name)
        summary["settings"] = json.dumps({"profile": profile, "weights": weights, "options": options})
        summary["seconds"] = round(time.perf_counter() - started, 1)
        summary = summary.drop(columns="method")
        summary.to_csv(args.log, mode="a", header=not args.log.exists(), index=False)
        print(summary.to_string(index=False), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
