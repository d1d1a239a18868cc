"""Search for the ``fidelity`` loss profile on the ground-truth transfer benchmark's *tune* split.

Each candidate (a profile with weights/options overridden) is optimised on every tune case (forward and
reverse) and judged (:mod:`npst3_gym.evaluation.transfer`); rows are appended to
``research/logs/transfer_profiles.csv`` as each candidate finishes, and a rerun skips the candidates done
(resumes after a kill). ``--split held-out`` scores the chosen profiles on the held-out split instead.

    python -m research.transfer_profiles --data ../shared/data/human_motion/bandai_namco_bvh/dataset-1
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import pandas as pd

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
}

LOG = Path(__file__).resolve().parent / "logs" / "transfer_profiles.csv"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--data", required=True, help="folder of <set>_<action>_<style>_<NNN>.bvh[.gz] files")
    parser.add_argument("--split", default="tune", choices=transfer.SPLITS)
    parser.add_argument("--only", nargs="*", help="candidate names to run (default: all)")
    parser.add_argument("--iterations", type=int, default=60)
    parser.add_argument("--log", type=Path, default=LOG)
    args = parser.parse_args(argv)

    import torch

    torch.set_num_threads(1)
    data = transfer.load_transfer_data(args.data)
    done = set()
    if args.log.exists():
        previous = pd.read_csv(args.log)
        done = set(zip(previous["candidate"], previous["split"], strict=True))
    args.log.parent.mkdir(parents=True, exist_ok=True)
    for name in args.only or list(CANDIDATES):
        if (name, args.split) in done:
            continue
        profile, weights, options = CANDIDATES[name]
        started = time.perf_counter()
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
