"""Seal actor cards: set each card's ``card_sha256`` (npst3_gym.sb3.style_policy.card_checksum) after a deliberate edit.

Usage: ``python -m tools.seal_cards npst3_gym/data/policies/*.json npst3_gym/data/policies/td3/*.json``.
load_policy refuses a card whose checksum does not match, so an accidental edit is caught; run this only for
an edit you mean (it rewrites the card with the same content and the new checksum).
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from npst3_gym.sb3.style_policy import write_card


def main(paths: list[str]) -> int:
    for name in paths:
        path = Path(name)
        card = json.loads(path.read_text())
        if not isinstance(card, dict):
            raise SystemExit(f"{path}: not a JSON object")
        write_card(path, card)
        print(f"sealed {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main(sys.argv[1:]))
