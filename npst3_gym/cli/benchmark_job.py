"""The ``npst3-gym benchmark-transfer`` job: run :mod:`npst3_gym.evaluation.transfer`, print and write its results."""

from __future__ import annotations

import sys
import time
from collections.abc import Mapping, Sequence
from pathlib import Path

#: Files of an earlier run that the job would replace.
_OUTPUTS = ("cases.csv", "summary.csv", "transfer_confusion.png")


def run_benchmark_job(
    *,
    data: Path,
    out: Path,
    profiles: Sequence[str],
    families: Sequence[str],
    policies: Mapping[str, Mapping[str, str]],
    splits: Sequence[str],
    iterations: int,
    docs: Path | None,
    force: bool,
    command: str,
) -> None:
    """Read the clips, run every method, write the report to ``out`` (and the section of ``docs/results.md``)."""
    from npst3_gym.evaluation import transfer
    from npst3_gym.evaluation.reports import write_markdown_section

    existing = [name for name in _OUTPUTS if (out / name).exists()]
    if existing and not force:
        raise FileExistsError(f"{out} already holds {', '.join(existing)}; choose another --out or pass --force")
    if docs is not None and not docs.is_dir():
        raise ValueError(f"--docs {docs}: not a folder (give the docs/ folder that holds results.md)")
    started = time.perf_counter()
    dataset = transfer.load_transfer_data(data)
    methods = transfer.benchmark_methods(
        dataset, profiles=profiles, families=families, policies=policies, iterations=iterations
    )
    cases = sum(len(transfer.transfer_cases(dataset.actions, d, splits=splits)) for d in transfer.DIRECTIONS)
    print(
        f"npst3-gym benchmark-transfer: {len(dataset.actions)} actions, {cases} cases, {len(methods)} methods; "
        "the optimiser takes about a minute per profile on a quiet 2-core machine (paper: a few)",
        file=sys.stderr,
        flush=True,
    )
    table = transfer.run_benchmark(
        dataset, methods, splits=splits, progress=lambda line: print(f"  {line}", file=sys.stderr, flush=True)
    )
    figure = docs / "figures" / "transfer_confusion.png" if docs is not None else None
    written = transfer.write_report(table, dataset, out, figure=figure)
    if docs is not None:
        section = transfer.markdown_section(table, dataset, command=command, figure="figures/transfer_confusion.png")
        write_markdown_section(docs / "results.md", transfer.RESULTS_HEADING, section, title="# Results\n")
        written.append(docs / "results.md")
    summary = transfer.summarise(table)
    print(summary.to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    print(f"wrote {len(written)} files to {out} in {time.perf_counter() - started:.0f} s")
