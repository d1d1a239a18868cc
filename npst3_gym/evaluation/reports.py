"""Generated documentation: Markdown tables, sections replaced in place, the train-style budget curve."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from npst3_gym.core.files import PathLike

#: The heading of the train-style budget section of docs/results.md.
BUDGET_HEADING = "## Gain against the train-style budget"


def write_markdown_section(path: PathLike, heading: str, section: str, *, title: str = "") -> None:
    """Replace the ``## `` section that starts with ``heading`` in the Markdown file ``path`` by ``section``
    (which starts with that heading), or append it; a missing file starts with ``title``."""
    file = Path(path)
    text = file.read_text() if file.is_file() else title
    if heading in text:
        before, rest = text.split(heading, 1)
        after = rest.split("\n## ", 1)
        text = before + section + ("\n## " + after[1] if len(after) > 1 else "")
    else:
        text = text.rstrip("\n") + "\n\n" + section
    file.write_text(text)


def sections_starting_with(path: PathLike, prefix: str) -> str:
    """The ``## `` sections of the Markdown file ``path`` whose heading starts with ``prefix`` (each up to the
    next ``## ``), joined; "" when there are none or no file. A generated report keeps with it the sections
    other scripts write (e.g. the TD3 study's)."""
    file = Path(path)
    if not file.is_file():
        return ""
    parts = ("\n" + file.read_text()).split("\n## ")
    kept = ["## " + part.rstrip("\n") + "\n" for part in parts[1:] if ("## " + part).startswith(prefix)]
    return "\n".join(kept)


def markdown_table(frame: Any, formats: dict[str, str] | None = None) -> str:
    """A pandas frame as a Markdown table; floats with ``formats[column]`` (default ``.3f``), NaN blank."""
    import pandas as pd

    formats = formats or {}
    header = "| " + " | ".join(str(c) for c in frame.columns) + " |"
    rule = "| " + " | ".join("---:" if pd.api.types.is_numeric_dtype(frame[c]) else "---" for c in frame.columns) + " |"
    lines = [header, rule]
    for _, row in frame.iterrows():
        cells = []
        for column in frame.columns:
            value = row[column]
            if isinstance(value, (float, np.floating)):
                cells.append(format(value, formats.get(column, ".3f")) if np.isfinite(value) else "")
            else:
                cells.append(str(value))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def budget_section(docs: PathLike) -> str:
    """The budget section of results.md from ``docs/results_data/budget_curve.csv`` (research/budget_curve.py),
    with its figure written to ``docs/figures/budget_curve.png``."""
    import pandas as pd

    folder = Path(docs)
    data = folder / "results_data" / "budget_curve.csv"
    if not data.is_file():
        return f"{BUDGET_HEADING}\n\nNot measured yet: run research/budget_curve.py.\n"
    table = pd.read_csv(data)
    _budget_figure(table, folder / "figures" / "budget_curve.png")
    table["budget_minutes"] = [f"{float(m):g}" if m != "full" else m for m in table["budget_minutes"].astype(str)]
    lines = [
        BUDGET_HEADING,
        "",
        "`npst3-gym train-style --demo STYLE --minutes N` (method refine; `full`: no budget, the whole recipe) on",
        "this 2-core machine, two runs at a time, each policy then measured on the held-out contents (kinematic",
        "body); written by `.venv/bin/python -m research.budget_curve STYLE:MINUTES ...`",
        "(`docs/results_data/budget_curve.csv`). `best_at` is the validation check the kept actor comes from;",
        "`recognised`: on the validation contents, by the style's family classifier.",
        "",
        markdown_table(table.sort_values(["style", "wall_clock_min"]), {"recognised": ".0%"}),
        "",
        "![budget](figures/budget_curve.png)",
        "",
    ]
    return "\n".join(lines)


def _budget_figure(table: Any, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    figure, axes = plt.subplots(figsize=(6, 3.5))
    for style, group in table.groupby("style"):
        group = group.sort_values("wall_clock_min")
        axes.plot(group["wall_clock_min"], group["held_out_gain"], marker="o", label=style)
    axes.axhline(0.0, color="grey", lw=0.8, ls="--")
    axes.set_xscale("log")
    axes.set_xticks([3, 10, 30, 60], ["3", "10", "30", "60"])
    axes.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
    axes.set_xlabel("train-style wall-clock (min, log scale)")
    axes.set_ylabel("held-out gain")
    axes.legend(fontsize=8)
    path.parent.mkdir(parents=True, exist_ok=True)
    figure.tight_layout()
    figure.savefig(path, dpi=100)
    plt.close(figure)
