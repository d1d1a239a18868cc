"""How a bundled policy set reads on the ground-truth benchmark when the content is presented at another scale.

    python -m research.policy_scale --data ../shared/data/human_motion/bandai_namco_bvh/dataset-1 \
        --kind refined --scales 0.5 1 2

The benchmark scales each case (content, style, truth) by one factor (``transfer.scale_factor``: about 0.11 at the
median, set by the fastest hand steps) and the optimiser's style comes from the case, at that scale. A policy's
style is its own demo, at the amplitude it was trained at, so the share of the judged motion that is the policy's
residual depends on the case's factor. This runs the set's policies (angry, happy, sad) on every forward case's
content at ``k`` times the case's factor (``k`` = 1 is the benchmark), divides the motion back by the factor used,
and prints the three judges' recognition (all, and the perceptual judge's per emotion) and the content error
(human mm). It also prints how each policy's own demo (its 5-s windows at the median case factor) reads to judges
trained on every real clip.
"""

from __future__ import annotations

import argparse
from collections import Counter, defaultdict

import numpy as np
import torch

from npst3_gym.evaluation import transfer

JUDGE_KEYS = ("predicted", "predicted_1nn", "predicted_perceptual")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--data", required=True, help="the benchmark's BVH folder (benchmark-transfer's --data)")
    parser.add_argument("--kind", default="refined", choices=("refined", "td3"))
    parser.add_argument("--profile", default=None, help="the bundled set's profile (default: the kind's faithful)")
    parser.add_argument("--prefix", default="", help="the bundled names' prefix: 'paper-' for the paper's styles")
    parser.add_argument("--scales", nargs="+", type=float, default=[1.0], help="multiples k of the case's factor")
    parser.add_argument("--splits", nargs="+", default=["held-out", "tune"], choices=transfer.SPLITS)
    args = parser.parse_args()
    torch.set_num_threads(1)

    import gymnasium as gym

    from npst3_gym.core.motion import RT_MM
    from npst3_gym.envs.episode import policy_act, run_episode
    from npst3_gym.evaluation.metrics import demo_windows
    from npst3_gym.sb3.style_policy import list_policies, load_policy

    data = transfer.load_transfer_data(args.data)
    judges = transfer.Judges(data)
    available = {name.rsplit("_", 1)[0] for name in list_policies(args.kind, args.profile)}
    policies = {
        emotion: load_policy(args.prefix + emotion, "point", kind=args.kind, profile=args.profile)
        for emotion in transfer.EMOTIONS
        if args.prefix + emotion in available
    }
    print(f"set kind={args.kind} profile={args.profile or 'faithful'}: {sorted(policies)}")

    all_cases = transfer.transfer_cases(data.actions, "forward", splits=("tune", "held-out"))
    median_factor = float(np.median(transfer.case_windows(data, all_cases)[3]))
    keys = list(data.windows)
    windows = np.stack([data.windows[k] for k in keys])
    labels = np.array([label for _, label in keys])
    for emotion in policies:
        style = args.prefix + emotion
        demo = demo_windows(style) / median_factor
        read = {
            f: Counter(transfer.StyleClassifier(transfer.JUDGE_FLOORS[f]).fit(windows, labels).predict(demo))
            for f in transfer.JUDGE_FLOORS
        }
        print(
            f"demo {style} at the median factor {median_factor:.3f}: "
            + "; ".join(f"{f} {dict(sorted((str(k), v) for k, v in c.items()))}" for f, c in read.items())
        )

    for split in args.splits:
        cases = transfer.transfer_cases(data.actions, "forward", splits=(split,))
        contents, _, _, factors = transfer.case_windows(data, cases)
        human = contents / factors[:, None, None]
        for k in args.scales:
            hits: dict[str, list[bool]] = defaultdict(list)
            errors = []
            for emotion, policy in policies.items():
                env = gym.make("NPST3-Point-v0", **policy.env_options)
                try:
                    for index, case in enumerate(cases):
                        if case.target != emotion:
                            continue
                        factor = min(k * factors[index], RT_MM / float(np.abs(human[index]).max()))
                        motion = run_episode(env, policy_act(policy), content=human[index] * factor).generated_mm
                        judged = judges.judge(case, motion / factor)
                        for key in JUDGE_KEYS:
                            hits[key].append(judged[key] == emotion)
                        hits[emotion].append(judged["predicted_perceptual"] == emotion)
                        errors.append(judged["content_error_mm"])
                finally:
                    env.close()
            shares = " / ".join(f"{100 * np.mean(hits[key]):.0f}" for key in JUDGE_KEYS)
            by_emotion = ", ".join(f"{e} {100 * np.mean(hits[e]):.0f} %" for e in policies)
            print(
                f"{split}, k={k:g}: raw / 1-NN / perceptual {shares} %; perceptual by emotion: {by_emotion}; "
                f"content error {np.mean(errors):.0f} mm",
                flush=True,
            )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
