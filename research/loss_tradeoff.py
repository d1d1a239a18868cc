"""What each refinement training loss asks for, measured with the direct optimiser (research.studies.loss_tradeoff).

    .venv/bin/python -m research.loss_tradeoff

For every style and each (signed-velocity share, jerk weight) of ``research.studies.TRADEOFF_GRID``,
optimises the validation contents (seed 777, never the held-out set) under that training loss and
scores the motions on the faithful reward (gain over follow, relative to the faithful optimum) and
with the demo classifier. Writes ``docs/results_data/loss_tradeoff.csv``, which
``results_report.py`` shows; the refinement settings of the bundled policies were chosen from it.
About 10 minutes on two cores.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import torch

from npst3_gym.core.content import VALIDATION_SEED, training_contents
from npst3_gym.core.names import STYLES
from research.studies import loss_tradeoff

DEFAULT_OUT = Path(__file__).resolve().parents[1] / "docs" / "results_data" / "loss_tradeoff.csv"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--styles", nargs="+", choices=STYLES, default=list(STYLES))
    parser.add_argument("--contents", type=int, default=32, help="validation contents (seed 777)")
    parser.add_argument("--iterations", type=int, default=80, help="optimiser iterations per loss")
    parser.add_argument("--out", default=str(DEFAULT_OUT))
    args = parser.parse_args()
    torch.set_num_threads(1)
    table = loss_tradeoff(training_contents(args.contents, VALIDATION_SEED), args.styles, iterations=args.iterations)
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    table.to_csv(out, index=False)
    print(table.to_string(index=False, float_format=lambda x: f"{x:.3f}"))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
