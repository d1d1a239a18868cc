"""The ``npst3-gym`` command line (also ``python -m npst3_gym``).

Commands import what they need when they run, so ``--help`` is instant. Errors in the input
(a missing file, a bad array, an unknown name) print one line on stderr and exit with code 2.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from npst3_gym.core.losses import PROFILE_NAMES, STYLIZE_PROFILE
from npst3_gym.core.motion import RATE_HZ
from npst3_gym.core.names import DEFAULT_JOINT, DEFAULT_MARKER, OPTIMIZE_ITERATIONS, POLICY_KINDS, ROBOTS
from npst3_gym.learn.train_style import METHODS as TRAIN_METHODS  # numpy only
from npst3_gym.stylize.offline import METHODS  # numpy only: --help stays instant

#: The commands that run torch networks (``--threads`` applies to them).
TORCH_COMMANDS = frozenset({"demo", "stylize", "online", "evaluate", "train-style", "benchmark-transfer"})


def _demo(args: argparse.Namespace) -> int:
    from npst3_gym.cli.demo import run_demo

    run_demo(
        out_dir=Path(args.out),
        encoder=args.encoder,
        seed=args.seed,
        robot=args.robot,
        stylize=not args.no_stylize,
        force=args.force,
    )
    return 0


def _train_encoder(args: argparse.Namespace) -> int:
    from npst3_gym.encoder.training import main as train_main

    return train_main(args.rest)


def _style_names(requested: Sequence[str]) -> list[str]:
    from npst3_gym.motions.styles import list_styles

    return list_styles() if list(requested) == ["all"] else list(requested)


def _positive_int(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be >= 1; got {text}")
    return value


def _non_negative(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be >= 0; got {text}")
    return value


def _stylize(args: argparse.Namespace) -> int:
    if args.policy is not None and args.method != "policy":
        raise ValueError("--policy needs --method policy (the optimize method uses no policy)")
    from npst3_gym.cli.stylize_job import run_stylize

    styles: list[str] | dict[str, Any] = _style_names(args.style or ["happy"])
    if args.policy is not None and args.style is None:  # the policy's own style
        from npst3_gym.sb3.style_policy import load_policy

        loaded = load_policy(args.policy, args.robot)
        styles = {loaded.style or "policy": loaded.style_mm}
    run_stylize(
        args.content,
        styles,
        out=Path(args.out),
        method=args.method,
        policy=args.policy,
        robot=args.robot,
        strength=args.strength,
        iterations=args.iterations,
        video=not args.no_video,
        rate_hz=args.rate_hz,
        encoder=args.encoder,
        force=args.force,
        marker=args.marker,
        joint=args.joint,
        profile=args.profile,
        content_scale=args.content_scale,
        kind=args.kind,
    )
    return 0


def _policy_entries(entries: Sequence[str]) -> dict[str, dict[str, str]]:
    """``NAME:LABEL=SOURCE`` entries as name -> label -> source."""
    policies: dict[str, dict[str, str]] = {}
    for entry in entries:
        name, _, rest = entry.partition(":")
        label, _, source = rest.partition("=")
        if not (name and label and source):
            raise ValueError(f"--policy {entry!r}: write NAME:LABEL=SOURCE, e.g. mine:happy=runs/happy")
        policies.setdefault(name, {})[label] = source
    return policies


def _benchmark_transfer(args: argparse.Namespace) -> int:
    from npst3_gym.cli.benchmark_job import run_benchmark_job

    run_benchmark_job(
        data=Path(args.data),
        out=Path(args.out),
        profiles=args.profiles,
        families=args.families,
        policies=_policy_entries(args.policy),
        splits=args.splits,
        iterations=args.iterations,
        docs=None if args.docs is None else Path(args.docs),
        force=args.force,
        command="npst3-gym " + " ".join(sys.argv[1:]) if sys.argv[1:] else "npst3-gym benchmark-transfer",
    )
    return 0


def _online(args: argparse.Namespace) -> int:
    from npst3_gym.stylize.online import OnlineStylizer, filter_stream

    if args.policy is not None:
        if args.kind != "refined" or args.profile is not None:
            raise ValueError("--kind and --profile pick a bundled policy: drop them with --policy FILE")
        source: Any = args.policy
        label = args.policy
    else:
        from npst3_gym.sb3.style_policy import load_policy

        source = load_policy(args.style, args.robot, kind=args.kind, profile=args.profile)
        label = f"{args.style} ({args.kind}, {source.profile})"
    stylizer = OnlineStylizer(source, strength=args.strength, robot=args.robot, ramp_ticks=args.ramp_ticks)
    print(f"npst3-gym online: {label}, reading x,y,z lines", file=sys.stderr)

    def write(line: str) -> None:
        sys.stdout.write(line)
        sys.stdout.flush()

    try:
        # bytes, decoded line by line: a line that is not UTF-8 is named by its number
        filter_stream(stylizer, getattr(sys.stdin, "buffer", sys.stdin), write)
    except BrokenPipeError:  # the reader went away: stop quietly, as Unix filters do
        sys.stderr.close()
    return 0


def _styles(args: argparse.Namespace) -> int:
    from npst3_gym.motions.styles import bundled_demo, list_styles
    from npst3_gym.sb3.style_policy import list_policies

    sets = {(kind, profile): list_policies(kind, profile) for kind in POLICY_KINDS for profile in PROFILE_NAMES}
    for name in list_styles():
        motion, metadata = bundled_demo(name)
        robots = [p.split("_", 1)[1] for p in sets["refined", "faithful"] if p.startswith(name + "_")]
        others = [  # the other bundled sets that hold this style, as --kind/--profile name them
            f"--kind {kind}{'' if profile == 'faithful' else ' --profile ' + profile}"
            for (kind, profile), names in sets.items()
            if (kind, profile) != ("refined", "faithful") and any(p.startswith(name + "_") for p in names)
        ]
        print(
            f"{name:6s} {len(motion) / RATE_HZ:.0f} s demo, default window {metadata.get('default_window', 0)}; "
            f"policies: {', '.join(robots) or 'none'}" + (f"; also {', '.join(others)}" if others else "")
        )
    return 0


def _evaluate(args: argparse.Namespace) -> int:
    from npst3_gym.evaluation import held_out_contents, run_evaluation, write_evaluation

    styles = _style_names(args.style)
    from npst3_gym.motions.styles import list_styles

    unknown = [s for s in styles if s not in list_styles()]
    if unknown:  # before any work (and before torch's import)
        raise ValueError(f"unknown style(s) {unknown}; bundled styles are {list_styles()} (or 'all')")
    if args.policy_dir is None:
        policies: dict[str, str | None] = {s: (None if args.no_policy else s) for s in styles}
    else:
        folder = Path(args.policy_dir)
        policies = {s: str(folder / f"{s}_point.pt") for s in styles}
        missing = [p for p in policies.values() if p is not None and not Path(p).is_file()]
        if missing:
            raise FileNotFoundError(f"no policy file {missing[0]} (the folder must hold <style>_point.pt actor files)")
    contents = held_out_contents(random=args.random)
    partial = Path(args.out) / "episodes_partial.csv"  # what a stopped run measured
    result = run_evaluation(
        policies, robots=args.robots, contents=contents, iterations=args.iterations, partial=partial
    )
    write_evaluation(result, Path(args.out))
    print(result.gains.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    recognition = result.diagonals().pivot_table(index=["robot", "style"], columns="method", values="recognised")
    print(f"style recognition (classifier cross-validated accuracy on the demos {result.classifier_accuracy:.1%}):")
    print(recognition.to_string(float_format=lambda v: f"{v:.0%}"))
    print(f"wrote {args.out}")
    return 0


def _train_style(args: argparse.Namespace) -> int:
    from npst3_gym.evaluation.train_style import held_out_gain, train_style

    window: int | str = args.window if args.window == "auto" else _window_index(args.window)
    actor = train_style(
        args.demo,
        args.name,
        out=Path(args.out),
        window=window,
        marker=args.marker,
        joint=args.joint,
        max_shrink=args.max_shrink,
        method=args.method,
        minutes=args.minutes,
        steps=args.steps,
        clone_episodes=args.clone_episodes,
        dagger_rounds=args.dagger_rounds,
        resume=args.resume,
        force=args.force,
        rate_hz=args.rate_hz,
        seed=args.seed,
        threads=args.threads,
        td3_config=None if args.td3_config is None else _read_td3_config(Path(args.td3_config)),
        profile=args.profile,
    )
    from npst3_gym.sb3.style_policy import load_policy

    card = load_policy(actor).card
    validation = card["validation"]
    print(
        f"{args.name}: validation gain {validation['gain']:.3f}, recognised {validation['recognised']:.0%} "
        f"({card['wall_clock_s'] / 60:.1f} min); wrote {actor} and {actor.with_suffix('.json').name}"
    )
    if not args.no_held_out:
        style_mm = load_policy(actor).style_mm
        print(f"{args.name}: held-out gain over following the content {held_out_gain(actor, style_mm):.3f}")
    return 0


def _read_td3_config(path: Path) -> dict[str, Any]:
    """A TD3 config for ``train-style --method td3``: a mapping of settings, or a zoo config (its NPST3-Point-v0
    entry), read as every zoo config is (:func:`npst3_gym.sb3.zoo.read_config`: YAML, ``.py`` or a module)."""
    from npst3_gym.sb3.zoo import read_config

    if not path.is_file():
        raise ValueError(f"--td3-config {path}: no such file")
    data = read_config(str(path), option="--td3-config")
    entry = data.get("NPST3-Point-v0", data)
    if not isinstance(entry, dict):
        raise ValueError(f"--td3-config {path}: expected a mapping of TD3 settings (or a zoo config)")
    return dict(entry)


def _window_index(text: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise ValueError(f"--window must be 'auto' or a window index (0, 1, ...); got {text!r}") from None


def _positive_float(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a positive number; got {text!r}") from None
    if not 0.0 < value < float("inf"):  # NaN fails too
        raise argparse.ArgumentTypeError(f"must be a positive number; got {text}")
    return value


def _shrink_factor(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number >= 1 (1: no shrinking); got {text!r}") from None
    if not (value >= 1.0 and value != float("inf")):  # NaN fails too
        raise argparse.ArgumentTypeError(f"must be a number >= 1 (1: no shrinking); got {text}")
    return value


def _positive_fraction(text: str) -> float:
    value = float(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1]; got {text}")
    return value


def build_parser() -> argparse.ArgumentParser:
    from importlib.metadata import version

    parser = argparse.ArgumentParser(
        prog="npst3-gym", description="Neural Policy Style Transfer with TD3 (NPST3) tools."
    )
    parser.add_argument("--version", action="version", version=f"npst3-gym {version('npst3-gym')}")
    parser.add_argument(
        "--threads",
        type=_positive_int,
        default=1,
        help="torch threads (default 1: the networks are small, and more threads than free cores slow them 7-22x)",
    )
    commands = parser.add_subparsers(dest="command", required=True)

    demo = commands.add_parser(
        "demo",
        help="score a generated content motion against each bundled style with the bundled encoder",
        description="The main job on bundled defaults: generate a content motion, compute the NPST3 loss terms "
        "and reward of following it exactly and of a naive stylization for every bundled style, and write a "
        "CSV table and the motions to --out; then stylize the line in all four styles on a robot with the bundled "
        "policies (plots and videos in --out/stylized).",
    )
    demo.add_argument("--out", default="npst3_out", help="output folder (default: npst3_out)")
    demo.add_argument("--encoder", default=None, help="encoder weights (.pt of ours or Keras .h5); default: bundled")
    demo.add_argument("--seed", type=int, default=0, help="seed of the generated content motion")
    demo.add_argument("--robot", choices=ROBOTS, default="panda", help="robot of the stylization")
    demo.add_argument("--no-stylize", action="store_true", help="only the scores, no stylization")
    demo.add_argument("--force", action="store_true", help="replace the results of an earlier demo in --out")
    demo.set_defaults(handler=_demo)

    stylize = commands.add_parser(
        "stylize",
        help="stylize a content motion (example or file) in one or more styles; write CSV, PNG and videos",
        description="Stylize a content motion with direct optimisation or a trained policy, on the kinematic "
        "point or a simulated robot, and write stylized.csv, summary.csv, stylized.png and (robots) videos.",
    )
    stylize.add_argument(
        "--content", default="line", help="example (line, sine, circle) or motion file (default: line)"
    )
    stylize.add_argument(
        "--style",
        nargs="+",
        default=None,
        help="style names or files, or 'all' (default: the --policy's own style, else happy)",
    )
    stylize.add_argument("--method", choices=METHODS, default="optimize")
    stylize.add_argument(
        "--policy",
        default=None,
        help="policy (.pt actor, train-style folder or SB3 .zip); default: bundled. An SB3 .zip is unpickled, "
        "which runs any code it carries: pass only zips you trust",
    )
    stylize.add_argument("--robot", choices=ROBOTS, default="point")
    stylize.add_argument("--out", default="npst3_out", help="output folder (default: npst3_out)")
    stylize.add_argument("--strength", type=_positive_fraction, default=1.0, help="0 (content) .. 1 (full style)")
    stylize.add_argument(
        "--iterations", type=_positive_int, default=OPTIMIZE_ITERATIONS, help="optimiser iterations per window"
    )
    stylize.add_argument(
        "--profile",
        choices=PROFILE_NAMES,
        default=None,
        help=f"loss profile that optimize minimises and the summary scores (default {STYLIZE_PROFILE}; "
        "faithful: the original code's, paper: the paper's text, fidelity: transfers acted emotions best); with "
        "--method policy: the profile the bundled policies were trained on (default faithful) and the summary's "
        "(default: the policy's own)",
    )
    stylize.add_argument(
        "--kind",
        choices=POLICY_KINDS,
        default="refined",
        help="with --method policy: which bundled policies (refined: every style; td3: stock TD3's, where bundled)",
    )
    stylize.add_argument("--no-video", action="store_true", help="skip the robot videos")
    stylize.add_argument(
        "--rate-hz", type=_positive_float, default=None, help="a CSV content's rate when it has no t column"
    )
    stylize.add_argument(
        "--content-scale",
        type=_positive_float,
        default=1.0,
        help="factor on the content's positions about its start (default 1); below 1 fits a motion captured in a "
        "room (a walk's metres) into the robot's frame. The outputs are in the scaled frame",
    )
    stylize.add_argument("--encoder", default=None, help="encoder weights; default: bundled")
    stylize.add_argument("--force", action="store_true", help="overwrite the results already in --out")
    stylize.add_argument(
        "--marker", default=DEFAULT_MARKER, help=f"C3D marker of content and style files (default {DEFAULT_MARKER})"
    )
    stylize.add_argument(
        "--joint", default=DEFAULT_JOINT, help=f"BVH joint of content and style files (default {DEFAULT_JOINT})"
    )
    stylize.set_defaults(handler=_stylize)

    online = commands.add_parser(
        "online",
        help="stdin/stdout filter: x,y,z content lines at 10 Hz in, stylized x,y,z lines out",
        description="Read content points (mm) as CSV lines on stdin, one per 10-Hz tick, and write the stylized "
        "point for each on stdout as it comes (flushed), for a pipe between a teleoperation device and a robot.",
    )
    online.add_argument("--style", default="happy", help="bundled style whose policy to use (default: happy)")
    online.add_argument(
        "--policy",
        default=None,
        help="policy (.pt actor, train-style folder or SB3 .zip; a .zip is unpickled, which runs any code it "
        "carries: only zips you trust)",
    )
    online.add_argument("--robot", choices=ROBOTS, default="point", help="which bundled policy")
    online.add_argument(
        "--kind", choices=POLICY_KINDS, default="refined", help="which bundled policies (refined, or td3 where bundled)"
    )
    online.add_argument(
        "--profile",
        choices=PROFILE_NAMES,
        default=None,
        help="the loss profile the bundled policy was trained on (default faithful)",
    )
    online.add_argument("--strength", type=_positive_fraction, default=1.0, help="0 (content) .. 1 (full style)")
    online.add_argument(
        "--ramp-ticks", type=_non_negative, default=10, help="ticks over which the style fades in (default 10 = 1 s)"
    )
    online.set_defaults(handler=_online)

    evaluate = commands.add_parser(
        "evaluate",
        help="evaluate style policies against follow-the-content and direct optimisation on held-out contents",
        description="Returns, loss terms, gain, content fidelity and kinematic style recognition (confusion matrices) "
        "of follow, policy and optimize on the seeded held-out contents (line, sine, circle, random linear, smooth).",
    )
    evaluate.add_argument("--style", nargs="+", default=["all"], help="style names or 'all' (default: all)")
    evaluate.add_argument("--policy-dir", default=None, help="folder of <style>_point.pt actor files; default: bundled")
    evaluate.add_argument("--no-policy", action="store_true", help="only follow and optimize (no trained policy)")
    evaluate.add_argument("--robots", nargs="+", choices=ROBOTS, default=["point"])
    evaluate.add_argument(
        "--random", type=_non_negative, default=20, help="random linear and smooth contents each (default 20)"
    )
    evaluate.add_argument(
        "--iterations", type=_positive_int, default=OPTIMIZE_ITERATIONS, help="optimiser iterations per window"
    )
    evaluate.add_argument("--out", default="npst3_out/evaluation", help="output folder")
    evaluate.set_defaults(handler=_evaluate)

    train_style = commands.add_parser(
        "train-style",
        help="train a style policy from a demonstration (a bundled name or a CSV/C3D/BVH/Vicon file)",
        description="Train a style policy for one demonstration: clone the direct optimiser (with DAgger) and refine "
        "the actor through the kinematic body (method refine), or stock SB3 TD3 (method td3), within --minutes "
        "(default: the full recipe of the bundled policies, about 40 min on 2 cores). The best actor on the validation "
        "contents so far is always in --out (actor.pt, actor.json); --resume goes on after a kill.",
    )
    train_style.add_argument("--demo", required=True, help="bundled style name or demonstration file")
    train_style.add_argument("--name", required=True, help="the style's name (model card, recognition label)")
    train_style.add_argument("--window", default="auto", help="'auto' (the most typical 5-s window) or its index")
    train_style.add_argument("--marker", default=DEFAULT_MARKER, help=f"C3D marker (default {DEFAULT_MARKER})")
    train_style.add_argument("--joint", default=DEFAULT_JOINT, help=f"BVH joint (default {DEFAULT_JOINT})")
    train_style.add_argument(
        "--max-shrink", type=_shrink_factor, default=5.0, help="most a too-big window is scaled down (>= 1)"
    )
    train_style.add_argument("--method", choices=TRAIN_METHODS, default="refine")
    train_style.add_argument(
        "--profile",
        choices=PROFILE_NAMES,
        default=None,
        help=f"loss profile the policy is trained for (default {STYLIZE_PROFILE}; the card records it)",
    )
    train_style.add_argument(
        "--minutes",
        type=float,
        default=None,
        help="wall-clock budget of the training, set-up included (the final scoring comes after it); default: the "
        "full recipe",
    )
    train_style.add_argument(
        "--steps",
        type=_positive_int,
        default=None,
        help="step budget: refinement steps (refine) or env steps (td3); with --minutes, whichever ends first",
    )
    train_style.add_argument(
        "--clone-episodes", type=_positive_int, default=None, help="refine: cloning episodes (default: planned)"
    )
    train_style.add_argument(
        "--dagger-rounds", type=_non_negative, default=None, help="refine: DAgger rounds (default: planned)"
    )
    train_style.add_argument("--resume", action="store_true", help="go on from the checkpoints in --out")
    train_style.add_argument("--force", action="store_true", help="replace the run already in --out")
    train_style.add_argument("--rate-hz", type=float, default=None, help="a CSV demo's rate when it has no t column")
    train_style.add_argument("--seed", type=int, default=0)
    train_style.add_argument("--out", required=True, help="output folder")
    train_style.add_argument("--no-held-out", action="store_true", help="skip the held-out evaluation at the end")
    train_style.add_argument(
        "--td3-config",
        default=None,
        help="method td3: a YAML file of TD3 settings (or a zoo config: its NPST3-Point-v0 entry) replacing the "
        "default's (NPST3-Point-v0's entry of hyperparams/td3.yml: the CPU profile with the reward critic)",
    )
    train_style.set_defaults(handler=_train_style)

    benchmark = commands.add_parser(
        "benchmark-transfer",
        help="the ground-truth transfer benchmark on acted emotions (BVH files named <set>_<action>_<style>_<NNN>)",
        description="Transfer acted emotions between the actions of a BVH dataset laid out like the Bandai-Namco "
        "Research Motion dataset 1 (the same actions acted normal, angry, happy, sad) and judge the results against "
        "the truth with kinematic classifiers trained on the real clips (docs/results.md, 'Ground truth'). Writes "
        "cases.csv, summary.csv, confusion CSVs and transfer_confusion.png to --out.",
    )
    benchmark.add_argument("--data", required=True, help="folder of <set>_<action>_<style>_<NNN>.bvh[.gz] files")
    benchmark.add_argument("--out", default="npst3_out/transfer", help="output folder (default: npst3_out/transfer)")
    benchmark.add_argument(
        "--profiles", nargs="*", choices=PROFILE_NAMES, default=list(PROFILE_NAMES), help="optimiser profiles"
    )
    benchmark.add_argument(
        "--families",
        nargs="*",
        choices=("synthetic", "paper"),
        default=["synthetic", "paper"],
        help="bundled policy families to run (default both; none: --families with no value)",
    )
    benchmark.add_argument(
        "--policy",
        action="append",
        default=[],
        metavar="NAME:LABEL=SOURCE",
        help="another policy for one label (e.g. mine:happy=runs/happy), repeatable; the same NAME groups labels",
    )
    benchmark.add_argument(
        "--splits", nargs="+", choices=("tune", "held-out", "mixed"), default=["tune", "held-out"], help="case splits"
    )
    benchmark.add_argument(
        "--iterations", type=_positive_int, default=OPTIMIZE_ITERATIONS, help="optimiser iterations per case"
    )
    benchmark.add_argument("--docs", default=None, help="also write the section of DOCS/results.md and its figure")
    benchmark.add_argument("--force", action="store_true", help="overwrite the results already in --out")
    benchmark.set_defaults(handler=_benchmark_transfer)

    styles = commands.add_parser("styles", help="list the bundled styles and policies")
    styles.set_defaults(handler=_styles)

    train = commands.add_parser("train-encoder", help="train the motion autoencoder (see --help of it)", add_help=False)
    train.add_argument("rest", nargs=argparse.REMAINDER)
    train.set_defaults(handler=_train_encoder)
    return parser


def _torch_threads(threads: int) -> None:
    """Give torch ``threads`` intra-op threads without importing it (4-6 s): torch reads ``OMP_NUM_THREADS`` when
    it is first imported (it caps the count at the cores), so a command that stops on an argument error before it
    needs torch never pays for the import. A torch already imported (in-process callers) is set directly."""
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(threads)
    else:
        os.environ["OMP_NUM_THREADS"] = str(threads)


def main(argv: Sequence[str] | None = None) -> int:
    given = list(sys.argv[1:] if argv is None else argv)
    if given[:1] == ["train-encoder"]:  # its own parser takes every argument, --help included
        return _train_encoder(argparse.Namespace(rest=given[1:]))
    parser = build_parser()
    args = parser.parse_args(given)
    if args.command in TORCH_COMMANDS:
        _torch_threads(args.threads)
    try:
        return int(args.handler(args))
    except BrokenPipeError:  # the reader went away (`npst3-gym styles | head -1`): stop quietly, as Unix tools do
        sys.stdout = open(os.devnull, "w")  # the interpreter's exit flush must not fail again
        return 0
    except (ValueError, OSError, EOFError) as error:  # bad input, or a file that cannot be read or written
        message = str(error).strip().splitlines()[0] if str(error).strip() else type(error).__name__
        print(f"npst3-gym {args.command}: error: {message}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    raise SystemExit(main())
