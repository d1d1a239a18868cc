"""Write hyperparams/*.yml from the zoo config modules npst3_gym.sb3.hyperparams.* (the one source of the values).

Usage (from the project root):

    .venv/bin/python -m tools.hyperparams_yaml            # rewrite hyperparams/*.yml
    .venv/bin/python -m tools.hyperparams_yaml --check    # exit 1 if a file is not what the modules give

rl_zoo3 reads either form (``--conf-file hyperparams/td3.yml`` or ``--conf-file npst3_gym.sb3.hyperparams.td3``);
the YAML files exist for people who read or copy a config, and are generated, never edited by hand.
"""

from __future__ import annotations

import argparse
import importlib
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
FOLDER = ROOT / "hyperparams"
#: The zoo config modules written as YAML (npst3_gym.sb3.hyperparams.NAME -> hyperparams/NAME.yml).
MODULES: tuple[str, ...] = ("td3", "td3_cpu", "td3_loss_features", "td3_paper", "td3_reward_critic")


class _Plain(yaml.SafeDumper):
    """Safe YAML without anchors: each env's entry written out in full, as a reader expects."""

    def ignore_aliases(self, data: object) -> bool:
        return True


def render(name: str) -> str:
    """The text of hyperparams/NAME.yml: a header (the module's summary, the command) and its entries."""
    module = importlib.import_module(f"npst3_gym.sb3.hyperparams.{name}")
    summary = " ".join((module.__doc__ or "").split("\n\n")[0].split())
    header = [
        f"# Generated from the module npst3_gym.sb3.hyperparams.{name} by `python -m tools.hyperparams_yaml`:",
        "# do not edit; edit the module and run the tool (a test checks that this file is up to date).",
        f"# {summary}",
        "# python -m rl_zoo3.train --algo td3 --env NPST3-Point-v0 --gym-packages npst3_gym "
        f"--conf-file hyperparams/{name}.yml",
    ]
    body = yaml.dump(module.hyperparams, Dumper=_Plain, sort_keys=False, default_flow_style=None, width=120)
    return "\n".join(header) + "\n" + body


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--check", action="store_true", help="compare only; exit 1 if a file is out of date")
    args = parser.parse_args(argv)
    stale = []
    for name in MODULES:
        path, text = FOLDER / f"{name}.yml", render(name)
        if path.is_file() and path.read_text() == text:
            continue
        stale.append(path.name)
        if not args.check:
            path.write_text(text)
    if args.check and stale:
        print(f"out of date: {', '.join(stale)}; run: python -m tools.hyperparams_yaml")
        return 1
    print(
        f"{'checked' if args.check else 'wrote'} {len(MODULES)} files in {FOLDER}"
        + (f" ({len(stale)} rewritten)" if stale and not args.check else "")
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
