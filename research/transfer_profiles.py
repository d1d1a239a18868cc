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

import numpy as np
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

#: The velocity term replaced by a time-free one: name -> (velocity option, what is matched, weight, keep the
#: faithful term at its weight too). The distributions of the generated prefix's and the style prefix's step sizes
#: (and, with ``+acc``, of their second differences, which jitter inflates) are compared sorted (1-D Wasserstein-2).
DISTRIBUTION: dict[str, tuple[str, str, float, bool]] = {
    "velocity distribution, speed x10": ("absolute", "speed", 200.0, False),
    "velocity distribution, axes x5": ("absolute", "axes", 100.0, False),
    "velocity distribution, axes+acc x5": ("absolute", "axes+acc", 100.0, False),
    "velocity distribution, axes+acc x50": ("absolute", "axes+acc", 1000.0, False),
    "faithful + velocity distribution, axes+acc x5": ("absolute", "axes+acc", 100.0, True),
    "signed + velocity distribution, axes+acc x5": ("signed", "axes+acc", 100.0, True),
}

#: The content re-timed to the style's step sizes before the optimiser runs on it: name -> (the profile then
#: optimised, "-": the re-timed content followed, no optimiser; the timing: ``uniform``, one playback speed,
#: :func:`research.retiming.retime_to_style`, or ``monotone``, a free monotone timing,
#: :func:`research.retiming.warp_to_speeds`).
RETIMED: dict[str, tuple[str, str]] = {
    "retimed follow": ("-", "uniform"),
    "retimed faithful": ("faithful", "uniform"),
    "retimed fidelity": ("fidelity", "uniform"),
    "warped fidelity": ("fidelity", "monotone"),
    "warped faithful": ("faithful", "monotone"),
}

#: How far re-timing alone can go: the content, unstyled, re-timed to the style's or (an oracle no method has) to
#: the truth's own step sizes, uniformly (one playback speed, :func:`research.retiming.retiming_factor`) or with a
#: free monotone timing (:func:`research.retiming.warp_to_speeds`): name -> (target, timing).
RETIMING_BOUNDS: dict[str, tuple[str, str]] = {
    "retimed follow, to the truth (oracle)": ("truth", "uniform"),
    "warped follow, to the style": ("style", "monotone"),
    "warped follow, to the truth (oracle)": ("truth", "monotone"),
}

#: The fidelity loss plus a whole-window term on how the motion is perceived to move, whatever the order in time:
#: the sorted logarithms of its speeds, accelerations and jerks (each with its perceptual floor, 1 mm/s, 10 mm/s^2,
#: 100 mm/s^3) against the style's (a 1-D Wasserstein-2 distance per quantity). A log scale counts a hand that
#: stands still against one that creeps, and a burst against a steady pace, as a viewer does: name -> (weight, the
#: derivative orders matched).
LOG_KINEMATICS: dict[str, tuple[float, tuple[int, ...]]] = {
    "fidelity + log speed distribution x0.03": (0.03, (1,)),
    "fidelity + log speed distribution x0.1": (0.1, (1,)),
    "fidelity + log speed distribution x0.3": (0.3, (1,)),
    "fidelity + log speed distribution x1": (1.0, (1,)),
    "fidelity + log kinematics distribution x0.03": (0.03, (1, 2, 3)),
    "fidelity + log kinematics distribution x0.3": (0.3, (1, 2, 3)),
    "fidelity + log kinematics distribution x3": (3.0, (1, 2, 3)),
}
#: The same terms optimised with :data:`ROUGH_TERM_OPTIMISER` (the ones above: the default optimiser).
LOG_KINEMATICS_SLOW: dict[str, tuple[float, tuple[int, ...]]] = {
    "fidelity + log speed distribution x0.3, lr 0.02 x300": (0.3, (1,)),
    "fidelity + log kinematics distribution x0.3, lr 0.02 x300": (0.3, (1, 2, 3)),
}

#: The fidelity loss plus a whole-window term on the path's *shape*, whatever the order in time: the sorted
#: log(curvature + 1e-4 /mm) of the motion against the style's (a 1-D Wasserstein-2 distance), curvature
#: |v x a| / (|v|^3 + 1 (mm/s)^3) as the judges compute it. A diagnostic of the angry cases (forward, tune and
#: held-out) found the fidelity optimum far curvier than the angry style and truth (their straight strokes; +0.62
#: against -0.64 in the perceptual judge's standardised feature), and curvier than the style in every emotion: the
#: per-axis step distributions say nothing of how the axes' steps combine into a direction: name -> weight.
CURVATURE: dict[str, float] = {
    "fidelity + log curvature distribution x0.01": 0.01,
    "fidelity + log curvature distribution x0.03": 0.03,
    "fidelity + log curvature distribution x0.1": 0.1,
    "fidelity + log curvature distribution x0.3": 0.3,
}

#: Emotion as a change of the action, not a level: the style comes with its *reference*, the style's action acted
#: in the content's style (forward: the normal version of B; reverse: B in the content's emotion), and the term asks
#: the sorted log speeds, accelerations and jerks of the motion to differ from the content's as the style's differ
#: from the reference's (an analogy, content : motion :: reference : style). It needs a second demo per style, which
#: the benchmark has and NPST3 does not: name -> (weight, the fidelity loss's style weight, the optimiser's settings:
#: the default, or :data:`ROUGH_TERM_OPTIMISER`).
ANALOGY: dict[str, tuple[float, float, bool]] = {
    "fidelity + kinematic analogy x1": (1.0, 1.0, False),
    "fidelity + kinematic analogy x1, lr 0.02 x300": (1.0, 1.0, True),
    "fidelity without style + kinematic analogy x1, lr 0.02 x300": (1.0, 0.0, True),
}

#: The profile's loss on the features of an encoder trained with expressive motion among its data
#: (``python -m research.expressive_encoder``: the bundled encoder's C3D data plus Bandai-Namco clips in styles the
#: benchmark does not judge; dataset 2 only, or dataset 2 and dataset 1's other styles), so that its Gram matrices
#: may tell expressive manners apart: name -> (profile, the encoder's weights, relative to the repository).
ENCODERS: dict[str, tuple[str, str]] = {
    "fidelity, expressive encoder (dataset 2)": ("fidelity", "runs/encoder-expressive-d2/encoder.pt"),
    "faithful, expressive encoder (dataset 2)": ("faithful", "runs/encoder-expressive-d2/encoder.pt"),
    "fidelity, expressive encoder (datasets 1+2)": ("fidelity", "runs/encoder-expressive-d12/encoder.pt"),
    "faithful, expressive encoder (datasets 1+2)": ("faithful", "runs/encoder-expressive-d12/encoder.pt"),
}

#: The style Gram from every window of the style's demo instead of its first (issue 25's first idea): the fidelity
#: loss with its style term the mean of the style terms against each 5-s window of the style clip, 1 s apart (at most
#: this many, evenly spread; the first is the benchmark's own style window). A clip shorter than 5 s has one window
#: (angry and normal clips mostly: their median lengths are 3.7 and 3.9 s, sad's 8.1 s): name -> the most
#: windows.
MULTI_WINDOW: dict[str, int] = {"fidelity, style Gram over the style clip's windows (up to 6)": 6}

#: The fidelity profile with a lighter style term (the first round only made it heavier, x3 to x1000, on the
#: faithful loss): does the Gram term keep the optimum moving where the angry truth stops (section 9 of the
#: findings)? name -> weights overrides of the fidelity profile.
FIDELITY_WEIGHTS: dict[str, dict[str, float]] = {
    "fidelity, style x0.3": {"style": 0.3},
    "fidelity, style x0.1": {"style": 0.1},
    "fidelity without style": {"style": 0.0},
}

#: The fidelity loss plus a term on the *joint* distribution of the 3-D steps (the fourth round). The fidelity term
#: sorts each axis's step sizes on its own, so it cannot tell a straight stroke (the axes' steps together, along one
#: direction) from a curvy wander that moves every axis at other times, nor a burst-then-still hand from one that
#: keeps moving (section 9 of the findings: the optimum is curvier and moves at a higher median speed than the angry
#: truth). This term compares the signed steps (and second differences) of the generated and the style prefixes
#: projected on 13 fixed directions (the axes, the face and the body diagonals), each projection sorted: a sliced
#: Wasserstein-2 distance between the two sets of step vectors, whatever their order in time: name -> weight.
SLICED: dict[str, float] = {
    "fidelity + sliced step distribution x30": 30.0,
    "fidelity + sliced step distribution x100": 100.0,
    "fidelity + sliced step distribution x300": 300.0,
}

#: The fidelity loss plus a term on the window's extent (the fourth round): the squared differences (in RT) of the
#: generated window's per-axis ranges from the style's. The angry diagnostic (section 9 of the findings) found the
#: optimum far wider than the angry truth and centroid (+0.93 against +0.29 and +0.34 in the perceptual judge's
#: standardised extent): the content's path with the style action's excursions added on top: name -> weight.
EXTENT: dict[str, float] = {
    "fidelity + extent x1": 1.0,
    "fidelity + extent x10": 10.0,
    "fidelity + extent x100": 100.0,
}

#: Rows for comparison, not candidates: the unstyled content and the truth itself.
REFERENCES: tuple[str, ...] = ("follow (reference)", "truth (reference)")

LOG = Path(__file__).resolve().parent / "results" / "transfer_profiles.csv"


#: The selection rule of the ``fidelity`` profile (:func:`select_fidelity`), fixed before the search's candidates ran.
RULE = """on the tune split's forward cases, the candidate with the highest mean recognition over the three classifier
judges (nearest-centroid, 1-NN, perceptual), among those whose mean content error is within the truth's own (an actor's
emotional version of the action departs that far from the normal one); ties go to the larger perceptual closed share."""


#: The candidates the rule chose ``fidelity`` from (the first round: settings, smoothed and time-free velocity).
#: The second round (re-timing, the log-kinematics term) ran after the choice, to beat it: a second-round candidate
#: would replace ``fidelity`` only by beating it on the held-out split too (:func:`second_round`).
FIRST_ROUND: tuple[str, ...] = (*CANDIDATES, *SMOOTHED, *DISTRIBUTION)


def select_fidelity(table: pd.DataFrame, split: str = "tune", names: tuple[str, ...] = FIRST_ROUND) -> str:
    """The candidate that :data:`RULE` picks from the search's rows of ``names`` (``split``: the split it looks
    at)."""
    rows = table[(table["split"] == split) & (table["direction"] == "forward")]
    rows = rows[rows["candidate"].isin([*names, *REFERENCES])]
    rows = rows[rows["recognised_perceptual"].notna()]  # judged by all three judges
    truth = rows[rows["candidate"] == "truth (reference)"]
    candidates = rows[~rows["candidate"].isin([*REFERENCES, *RETIMING_BOUNDS])]  # the bounds see the truth
    if len(truth):
        candidates = candidates[candidates["content_error_mm"] <= float(truth["content_error_mm"].iloc[0])]
    if not len(candidates):
        raise ValueError(f"no candidate judged by all three judges on the {split} split")
    score = candidates[["recognised", "recognised_1nn", "recognised_perceptual"]].mean(axis=1)
    ranked = candidates.assign(score=score).sort_values(["score", "closed_perceptual_median"], ascending=False)
    return str(ranked["candidate"].iloc[0])


def second_round(table: pd.DataFrame) -> str:
    """The verdict on the second round: the rule's pick among its candidates on the tune split, and how it compares
    with the first round's on the held-out split (one sentence)."""
    names = tuple(
        name
        for name in (*RETIMED, *LOG_KINEMATICS, *LOG_KINEMATICS_SLOW, *CURVATURE)
        if name in set(table["candidate"])
    )
    if not names:
        return "No second-round candidate has run."
    pick, first = select_fidelity(table, names=names), select_fidelity(table)
    rows = table[(table["split"] == "held-out") & (table["direction"] == "forward")].set_index("candidate")
    judges = ["recognised", "recognised_1nn", "recognised_perceptual"]
    if pick not in rows.index or first not in rows.index:
        return f"The rule's pick of the second round, {pick}, has not run on the held-out split."
    mean_pick, mean_first = rows.loc[pick, judges].mean(), rows.loc[first, judges].mean()
    verdict = "replaces" if mean_pick > mean_first else "does not replace"
    return (
        f"The rule's pick of the second round on the tune split, {pick}, reads as the emotion in {mean_pick:.0%} of "
        f"the held-out forward cases (mean of the three judges) against {mean_first:.0%} for {first}: it {verdict} it."
    )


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


def retimed_method(profile: str, timing: str, iterations: int) -> transfer.Method:
    """The optimiser under ``profile`` (or, for "-", nothing) on the contents re-timed (``timing``) to their
    styles."""

    def run(contents, styles, cases):
        from npst3_gym.learn.optimize import optimize_windows
        from research.retiming import retime_to_style, warp_to_speeds

        retimed = retime_to_style(contents, styles) if timing == "uniform" else warp_to_speeds(contents, styles)
        if profile == "-":
            return retimed
        return optimize_windows(retimed, styles, profile=profile, iterations=iterations).generated_mm

    return run


def retiming_bound_method(data: transfer.TransferData, target: str, timing: str) -> transfer.Method:
    """The content re-timed (``timing``: ``uniform`` or ``monotone``) to the ``target``'s (``style`` or ``truth``)
    step sizes, with no optimiser."""

    def run(contents, styles, cases):
        from research.retiming import retime, retiming_factor, warp_to_speeds

        targets = styles if target == "style" else transfer.case_windows(data, cases)[2]
        if timing == "uniform":
            return retime(contents, retiming_factor(contents, targets))
        return warp_to_speeds(contents, targets)

    return run


#: The optimiser's settings for the log-kinematics and analogy terms: their jerk and log terms punish Adam's first
#: step at the default rate (0.2, which moves every step of the window at once), and at 60 iterations the optimum
#: stays worse than following on some windows; at rate 0.02 and 300 iterations the objective on 12 tune windows
#: falls to 3.3, against 6.2 at the default (the fidelity loss itself: 0.48 at the default, 0.54 at these).
ROUGH_TERM_OPTIMISER = {"learning_rate": 0.02, "iterations": 300}


def _sorted_log_kinematics(motion, orders=(1, 2, 3)):
    """(B, 50, 3) mm -> the sorted log(|d^k x| + 0.1 mm) of each order k, concatenated (B, 49 + 48 + 47)."""
    import torch

    parts = [torch.sort(torch.log(torch.diff(motion, n=k, dim=-2).norm(dim=-1) + 0.1), dim=-1).values for k in orders]
    return torch.cat(parts, dim=-1)


def style_clip_windows(clip_path: Path, most: int) -> np.ndarray:
    """The 5-s windows (K, 50, 3) of a style clip in human mm, 1 s apart (at most ``most``, evenly spread), each
    starting at the origin; the first is the benchmark's own (:func:`npst3_gym.evaluation.transfer.clip_window`)."""
    from npst3_gym.core.motion import RATE_HZ, WINDOW_SAMPLES, resample, split_windows

    hand_mm, rate_hz = transfer.body_frame_hand(clip_path)
    first = transfer.clip_window(hand_mm, rate_hz)[None]
    at_rate = resample(hand_mm, rate_hz=rate_hz, target_hz=RATE_HZ)
    later = split_windows(at_rate, stride=10)[1:] if len(at_rate) > WINDOW_SAMPLES else np.zeros((0, 50, 3))
    windows = np.concatenate([first, later - later[:, :1]])
    chosen = np.unique(np.linspace(0, len(windows) - 1, min(most, len(windows))).round().astype(int))
    return windows[chosen]


def multi_window_method(data_dir: Path, most: int, iterations: int) -> transfer.Method:
    """The optimiser on the fidelity loss whose style term is the mean over the style clip's windows
    (:data:`MULTI_WINDOW`, :func:`style_clip_windows`), each scaled by the case's factor and fitted in +-RT."""

    def run(contents, styles, cases):
        from dataclasses import replace

        import torch

        from npst3_gym.core.losses import resolve_loss
        from npst3_gym.core.motion import RT_MM, fit_in_threshold
        from npst3_gym.encoder import load_encoder
        from npst3_gym.learn.optimize import EpisodeLossTorch, optimize_windows

        paths = {(clip.action, clip.style): clip.path for clip in transfer.find_clips(data_dir)}
        per_case = []
        for case, style in zip(cases, styles, strict=True):
            windows = style_clip_windows(paths[(case.style_action, case.style_style)], most)
            factor = float(np.abs(style).max() / max(np.abs(windows[0]).max(), 1e-9))  # the case's scale
            per_case.append(fit_in_threshold(windows * factor, RT_MM, joint=False)[0])
        slots = max(len(w) for w in per_case)
        stacked = np.stack([np.concatenate([w, np.repeat(w[:1], slots - len(w), axis=0)]) for w in per_case])
        mask = torch.tensor([[k < len(w) for k in range(slots)] for w in per_case], dtype=torch.float32)
        encoder = load_encoder(None)
        weights, options = resolve_loss("fidelity")
        content_t = torch.as_tensor(contents)
        rest = EpisodeLossTorch(encoder, content_t, torch.as_tensor(styles), replace(weights, style=0.0), options)
        only_style = replace(weights, content=0.0, velocity=0.0, position=0.0, end_position=0.0)
        terms = [
            EpisodeLossTorch(encoder, content_t, torch.as_tensor(stacked[:, k]), only_style, options)
            for k in range(slots)
        ]

        def objective(generated):
            style = torch.stack([term(generated) for term in terms], dim=1)  # (B, slots)
            return rest(generated) + (style * mask).sum(dim=1) / mask.sum(dim=1)

        return optimize_windows(contents, styles, objective=objective, iterations=iterations).generated_mm

    return run


def analogy_method(data: transfer.TransferData, weight: float, style_weight: float, iterations: int, slow: bool):
    """The optimiser on the fidelity loss (its style weight ``style_weight``) plus ``weight`` x the kinematic
    analogy term (:data:`ANALOGY`); ``slow``: with :data:`ROUGH_TERM_OPTIMISER`."""
    settings = ROUGH_TERM_OPTIMISER if slow else {"iterations": iterations}

    def run(contents, styles, cases):
        import torch

        from npst3_gym.core.losses import resolve_loss
        from npst3_gym.encoder import load_encoder
        from npst3_gym.learn.optimize import EpisodeLossTorch, optimize_windows

        scales = transfer.case_windows(data, cases)[3]
        references = np.stack([data.windows[(c.style_action, c.content_style)] for c in cases]) * scales[:, None, None]
        weights, options = resolve_loss("fidelity", {"style": style_weight})
        content_t, style_t = torch.as_tensor(contents), torch.as_tensor(styles)
        episode = EpisodeLossTorch(load_encoder(None), content_t, style_t, weights, options)
        change = _sorted_log_kinematics(style_t) - _sorted_log_kinematics(torch.as_tensor(references))
        target = (_sorted_log_kinematics(content_t) + change).float()

        def objective(generated):
            return episode(generated) + weight * ((_sorted_log_kinematics(generated) - target) ** 2).mean(dim=-1)

        return optimize_windows(
            contents, styles, profile="fidelity", weights={"style": style_weight}, objective=objective, **settings
        ).generated_mm

    return run


def sorted_log_curvature(motion):
    """(B, 50, 3) mm at 10 Hz -> the sorted log(|v x a| / (|v|^3 + 1) + 1e-4), (B, 48): the judges' curvature (1/mm,
    :func:`npst3_gym.core.kinematics.window_features`) with a floor on |v|^3 ((mm/s)^3) that keeps a still hand's
    gradient finite."""
    import torch

    velocity = torch.diff(motion, dim=-2) * 10.0
    acceleration = torch.diff(velocity, dim=-2) * 10.0
    middle = velocity[..., 1:, :]
    turn = torch.sqrt((torch.linalg.cross(middle, acceleration, dim=-1) ** 2).sum(dim=-1) + 1e-12)
    speed = torch.sqrt((middle**2).sum(dim=-1) + 1e-12)
    return torch.sort(torch.log(turn / (speed**3 + 1.0) + 1e-4), dim=-1).values


def curvature_term(generated, style):
    """(B,): the mean squared difference of the motion's :func:`sorted_log_curvature` and the style's
    (:data:`CURVATURE`)."""
    return ((sorted_log_curvature(generated) - sorted_log_curvature(style)) ** 2).mean(dim=-1)


def slice_directions():
    """The (13, 3) unit directions of :data:`SLICED`: the 3 axes, the 6 face diagonals and the 4 body diagonals."""
    import itertools

    import torch

    rows = [v for v in itertools.product((-1, 0, 1), repeat=3) if any(v)]
    unique = [v for v in rows if next(c for c in v if c) > 0]  # one of each +-pair: a projection is signed
    directions = torch.tensor(unique, dtype=torch.float32)
    return directions / directions.norm(dim=-1, keepdim=True)


def sliced_terms(generated, style):
    """Per step (B, 49): the mean squared difference (in RT) of the sorted signed projections of the generated
    prefix's steps on :func:`slice_directions` and the style prefix's, and the same for the second differences
    from step 2 on (a sliced Wasserstein-2 distance between the prefixes' step vectors)."""
    import torch

    from npst3_gym.core.motion import RT_MM

    directions = slice_directions()
    total = torch.zeros(generated.shape[0], generated.shape[1] - 1)
    for order in (1, 2):
        g = (torch.diff(generated, n=order, dim=-2) / RT_MM) @ directions.T  # (B, M, 13)
        s = (torch.diff(style, n=order, dim=-2) / RT_MM) @ directions.T
        g, s = (x.transpose(1, 2).reshape(-1, x.shape[1]) for x in (g, s))
        g_sorted, valid = _sorted_prefixes(g)
        s_sorted, _ = _sorted_prefixes(s)
        squares = torch.where(valid, (g_sorted - s_sorted) ** 2, 0.0).sum(-1) / valid.sum(-1)
        total[:, order - 1 :] += squares.reshape(generated.shape[0], len(directions), -1).mean(dim=1)
    return total


def extent_term(generated, style):
    """(B,): the summed squared differences (RT) of the generated and the style windows' per-axis ranges
    (:data:`EXTENT`)."""
    from npst3_gym.core.motion import RT_MM

    def ranges(motion):
        return (motion.amax(dim=-2) - motion.amin(dim=-2)) / RT_MM

    return ((ranges(generated) - ranges(style)) ** 2).sum(dim=-1)


def log_kinematics_terms(generated, style, orders):
    """(B,): the mean squared difference of the sorted log(|d^k x / dt^k| + floor) of the generated and the style
    windows, summed over the orders k (floors: 1 mm/s, 10 mm/s^2, 100 mm/s^3; at 10 Hz, 0.1 mm per step^k)."""
    return sum(
        ((_sorted_log_kinematics(generated, (k,)) - _sorted_log_kinematics(style, (k,))) ** 2).mean(dim=-1)
        for k in orders
    )


def fidelity_plus_method(term, weight: float, iterations: int, slow: bool = False) -> transfer.Method:
    """The optimiser on the fidelity profile's episode loss plus ``weight`` x ``term(generated, style)`` ((B,) from
    the (B, 50, 3) mm windows, torch); ``slow``: with :data:`ROUGH_TERM_OPTIMISER`."""
    settings = ROUGH_TERM_OPTIMISER if slow else {"iterations": iterations}

    def run(contents, styles, cases):
        import torch

        from npst3_gym.core.losses import resolve_loss
        from npst3_gym.encoder import load_encoder
        from npst3_gym.learn.optimize import EpisodeLossTorch, optimize_windows

        weights, options = resolve_loss("fidelity")
        content_t, style_t = torch.as_tensor(contents), torch.as_tensor(styles)
        episode = EpisodeLossTorch(load_encoder(None), content_t, style_t, weights, options)
        style32 = style_t.float()

        def objective(generated):
            return episode(generated) + weight * term(generated, style32)

        return optimize_windows(contents, styles, profile="fidelity", objective=objective, **settings).generated_mm

    return run


def _sorted_prefixes(values):
    """(B, M) values -> their prefixes sorted, (B, M, M) (row m - 1: the first m values; the rest a large number),
    and the (M, M) mask of the prefixes' entries."""
    import torch

    size = values.shape[-1]
    valid = torch.arange(size)[None, :] < torch.arange(1, size + 1)[:, None]
    filled = torch.where(valid, values[:, None, :], torch.full_like(values[:, None, :], 1e6))
    return torch.sort(filled, dim=-1).values, valid


def distribution_terms(generated, style, matched: str):
    """Per step (B, 49): the mean squared difference of the sorted step sizes (in RT) of the generated prefix and
    the style prefix, per axis (``axes``) or as speeds (``speed``); ``+acc`` adds the same for second differences."""
    import torch

    from npst3_gym.core.motion import RT_MM

    total = torch.zeros(generated.shape[0], generated.shape[1] - 1)
    for order in (1, 2) if matched.endswith("+acc") else (1,):
        g = torch.diff(generated, n=order, dim=-2) / RT_MM
        s = torch.diff(style, n=order, dim=-2) / RT_MM
        if matched.startswith("axes"):
            g, s = (x.abs().transpose(1, 2).reshape(-1, x.shape[1]) for x in (g, s))
        else:
            g, s = g.norm(dim=-1), s.norm(dim=-1)
        g_sorted, valid = _sorted_prefixes(g)
        s_sorted, _ = _sorted_prefixes(s)
        squares = torch.where(valid, (g_sorted - s_sorted) ** 2, 0.0).sum(-1) / valid.sum(-1)
        if matched.startswith("axes"):
            squares = squares.reshape(generated.shape[0], 3, -1).mean(dim=1)
        total[:, order - 1 :] += squares
    return total


def distribution_method(velocity: str, matched: str, weight: float, keep: bool, iterations: int) -> transfer.Method:
    """The optimiser on the faithful loss whose velocity term is replaced by (``keep``: joined by) ``weight`` x
    :func:`distribution_terms`."""

    def run(contents, styles, cases):
        import torch

        from npst3_gym.core.losses import resolve_loss
        from npst3_gym.encoder import load_encoder
        from npst3_gym.learn.optimize import EpisodeLossTorch, optimize_windows

        weights, options = resolve_loss("faithful", None if keep else {"velocity": 0.0}, {"velocity": velocity})
        content_t, style_t = torch.as_tensor(contents), torch.as_tensor(styles)
        episode = EpisodeLossTorch(load_encoder(None), content_t, style_t, weights, options)
        style32 = style_t.float()

        def objective(generated):
            return episode(generated) + weight * distribution_terms(generated, style32, matched).sum(dim=-1)

        return optimize_windows(contents, styles, objective=objective, iterations=iterations).generated_mm

    return run


#: The heading of the search's section of docs/results.md.
HEADING = "## Ground truth: the profile search"


def write_report(log: Path, results_md: Path) -> None:
    """The search's table (every candidate judged by all three judges, both directions, the splits it ran on) and
    the selection rule's choice, as a section of results.md."""
    from npst3_gym.evaluation.reports import markdown_table, write_markdown_section

    table = pd.read_csv(log).drop_duplicates(["candidate", "direction", "split"], keep="last")
    table = table[table["recognised_perceptual"].notna()]
    table = table.sort_values(["split", "direction"], kind="stable", key=lambda c: c.map({"tune": 0, "held-out": 1}))
    table = table.assign(judges_mean=table[["recognised", "recognised_1nn", "recognised_perceptual"]].mean(axis=1))
    columns = ["candidate", "split", "direction", "judges_mean"]
    columns += ["recognised", "recognised_1nn", "recognised_perceptual"]
    columns += ["closed_median", "closed_perceptual_median", "content_error_mm", "end_error_mm", "jitter", "seconds"]
    formats = {c: ".0%" for c in columns if c.startswith(("recognised", "closed", "judges"))}
    formats.update({"jitter": ".2f", "content_error_mm": ".0f", "end_error_mm": ".0f", "seconds": ".0f"})
    section = "\n".join(
        [
            HEADING,
            "",
            "Generated by `python -m research.transfer_profiles --report docs` from the runs of "
            "`python -m research.transfer_profiles --data DIR [--split held-out --only NAME ...]` "
            "(`research/results/transfer_profiles.csv`; each candidate: the direct optimiser, 60 iterations, on every "
            "case of the split; the judges and errors as in the section above, errors in human mm). Candidates are "
            "the faithful loss with one or two settings changed, with a smoothed signed-velocity term added, or with "
            "its velocity term replaced (or joined) by a time-free one that matches the sorted step sizes and second "
            "differences of the generated and style prefixes (the first round); then, to beat the choice, the content "
            "re-timed to the style (one playback speed, or a free monotone timing) before the optimiser, and the "
            "fidelity loss plus a term on the sorted log speeds, accelerations and jerks (the second round); then the "
            "fidelity loss plus a curvature term, with a lighter style term, with the style term averaged over every "
            "window of the style clip, and "
            "the fidelity and faithful losses on the features of an encoder trained with expressive motion among its "
            "data (`research/expressive_encoder.py`; *dataset 2*: Bandai-Namco dataset 2, *datasets 1+2*: and "
            "dataset 1's styles that the judges do not use) (the third round); then the fidelity loss plus a sliced "
            "Wasserstein distance between the generated and the style prefixes' 3-D steps, or a term on the window's "
            "per-axis ranges against the style's (the fourth round). Rows "
            "marked *oracle* re-time the unstyled content to the truth's own step sizes, which no method knows: how "
            "far re-timing alone could go. Rows named *kinematic analogy* see a second demo, the style's action acted "
            "in the content's style, which NPST3 does not have: they test whether an emotion transfers as a change of "
            "the action rather than as its level, and are not candidates (some ran forward only; rows marked "
            "*lr 0.02 x300* used a slower optimiser that their rough terms need). `research/transfer_profiles.py` "
            "lists every candidate. "
            f"**Selection rule** (`select_fidelity`): {' '.join(RULE.split())} "
            f"**Chosen on the tune split from the first round: {select_fidelity(table)}.** {second_round(table)} "
            "Held-out rows were run after the choice, for the chosen candidate, the faithful loss and some of the "
            "second round's candidates, and mixed rows (forward only: A and B from different halves) for the chosen "
            "candidate, the faithful loss and the references; seconds are wall-clock on a 2-core machine shared with "
            "other jobs. What the numbers say: "
            "[research/results/transfer_findings.md](../research/results/transfer_findings.md).",
            "",
            markdown_table(table[columns], formats),
            "",
        ]
    )
    write_markdown_section(results_md, HEADING, section)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", help="folder of <set>_<action>_<style>_<NNN>.bvh[.gz] files (all but --report)")
    parser.add_argument("--split", default="tune", choices=transfer.SPLITS)
    parser.add_argument("--only", nargs="*", help="candidate names to run (default: all)")
    parser.add_argument("--iterations", type=int, default=OPTIMIZE_ITERATIONS)
    parser.add_argument("--directions", nargs="+", default=list(transfer.DIRECTIONS), choices=transfer.DIRECTIONS)
    parser.add_argument("--log", type=Path, default=LOG)
    parser.add_argument("--report", type=Path, help="only write the search's table into REPORT/results.md from --log")
    args = parser.parse_args(argv)
    if args.report is not None:
        write_report(args.log, args.report / "results.md")
        return 0
    if args.data is None:
        parser.error("--data DIR is required (a folder of <set>_<action>_<style>_<NNN>.bvh[.gz] files)")

    import torch

    torch.set_num_threads(1)
    data = transfer.load_transfer_data(args.data)
    done = set()
    if args.log.exists():
        previous = pd.read_csv(args.log)
        if "recognised_perceptual" in previous:  # rows judged before the perceptual judge existed are run again
            previous = previous[previous["recognised_perceptual"].notna()]
            done = set(zip(previous["candidate"], previous["split"], strict=True))
    args.log.parent.mkdir(parents=True, exist_ok=True)
    families = [REFERENCES, CANDIDATES, SMOOTHED, DISTRIBUTION, RETIMED, RETIMING_BOUNDS, LOG_KINEMATICS]
    families += [LOG_KINEMATICS_SLOW, ANALOGY, CURVATURE, ENCODERS, MULTI_WINDOW, FIDELITY_WEIGHTS, SLICED, EXTENT]
    for name in args.only or [name for family in families for name in family]:
        if (name, args.split) in done:
            continue
        started = time.perf_counter()
        if name in REFERENCES:
            profile, weights, options = "-", {}, {}
            method = transfer.follow_method if name.startswith("follow") else transfer.truth_method(data)
        elif name in DISTRIBUTION:
            velocity, matched, weight, keep = DISTRIBUTION[name]
            profile, weights = "faithful", {"velocity_distribution": weight, **({} if keep else {"velocity": 0.0})}
            options = {"velocity": velocity, "matched": matched}
            method = distribution_method(velocity, matched, weight, keep, args.iterations)
        elif name in RETIMED:
            profile, timing = RETIMED[name]
            weights, options = {}, {"content": f"re-timed ({timing}) to the style"}
            method = retimed_method(profile, timing, args.iterations)
        elif name in RETIMING_BOUNDS:
            target, timing = RETIMING_BOUNDS[name]
            profile, weights, options = "-", {}, {"content": f"re-timed ({timing}) to the {target}"}
            method = retiming_bound_method(data, target, timing)
        elif name in ANALOGY:
            weight, style_weight, slow = ANALOGY[name]
            profile, weights, options = "fidelity", {"analogy": weight, "style": style_weight}, {"reference": "B"}
            options.update(ROUGH_TERM_OPTIMISER if slow else {})
            method = analogy_method(data, weight, style_weight, args.iterations, slow)
        elif name in LOG_KINEMATICS or name in LOG_KINEMATICS_SLOW:
            slow = name in LOG_KINEMATICS_SLOW
            weight, orders = (LOG_KINEMATICS_SLOW if slow else LOG_KINEMATICS)[name]
            profile, weights, options = "fidelity", {"log_kinematics": weight}, {"orders": list(orders)}
            options.update(ROUGH_TERM_OPTIMISER if slow else {})
            method = fidelity_plus_method(
                lambda g, s, orders=orders: log_kinematics_terms(g, s, orders), weight, args.iterations, slow
            )
        elif name in CURVATURE:
            profile, weights, options = "fidelity", {"log_curvature": CURVATURE[name]}, {}
            method = fidelity_plus_method(curvature_term, CURVATURE[name], args.iterations)
        elif name in EXTENT:
            profile, weights, options = "fidelity", {"extent": EXTENT[name]}, {}
            method = fidelity_plus_method(extent_term, EXTENT[name], args.iterations)
        elif name in SLICED:
            profile, weights, options = "fidelity", {"sliced_steps": SLICED[name]}, {"directions": 13}
            method = fidelity_plus_method(lambda g, s: sliced_terms(g, s).sum(dim=-1), SLICED[name], args.iterations)
        elif name in ENCODERS:
            profile, encoder = ENCODERS[name]
            if not Path(encoder).is_file():
                print(f"skipped {name!r}: no {encoder} (python -m research.expressive_encoder)", flush=True)
                continue
            weights, options = {}, {"encoder": encoder}
            method = transfer.optimize_method(profile, encoder=encoder, iterations=args.iterations)
        elif name in FIDELITY_WEIGHTS:
            profile, weights, options = "fidelity", FIDELITY_WEIGHTS[name], {}
            method = transfer.optimize_method(profile, weights=weights, iterations=args.iterations)
        elif name in MULTI_WINDOW:
            profile, weights, options = "fidelity", {}, {"style_windows": MULTI_WINDOW[name]}
            method = multi_window_method(Path(args.data), MULTI_WINDOW[name], args.iterations)
        elif name in SMOOTHED:
            profile, samples, weight = SMOOTHED[name]
            weights, options = {"smoothed_velocity": weight}, {"smoothing_samples": samples}
            method = smoothed_velocity_method(profile, samples, weight, args.iterations)
        else:
            profile, weights, options = CANDIDATES[name]
            method = transfer.optimize_method(
                profile, weights=weights or None, options=options or None, iterations=args.iterations
            )
        table = transfer.run_benchmark(data, {name: (method, tuple(args.directions))}, splits=(args.split,))
        summary = transfer.summarise(table)
        summary.insert(0, "candidate", name)
        summary["settings"] = json.dumps({"profile": profile, "weights": weights, "options": options})
        summary["seconds"] = round(time.perf_counter() - started, 1)
        summary = summary.drop(columns="method")
        print(summary.to_string(index=False), flush=True)
        if args.log.exists():  # rewritten whole: a judge added since earlier rows leaves their cells empty
            summary = pd.concat([pd.read_csv(args.log), summary], ignore_index=True)
        summary.to_csv(args.log, index=False)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
