"""Write the bundled encoder weights (npst3_gym/data/encoder.pt) again as npst3_gym/data/encoder.safetensors.

    .venv/bin/python -m tools.export_encoder_safetensors            # the bundled file
    .venv/bin/python -m tools.export_encoder_safetensors my.pt      # my.safetensors beside it

The environments load the safetensors copy (no torch needed, and no code runs when it is read);
``tests/test_torch_free.py`` checks that the two bundled files hold the same weights.
``python -m npst3_gym.encoder.training ... --install`` runs the same export after installing new weights.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from npst3_gym.core.files import sha256
from npst3_gym.encoder.model import export_safetensors


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("source", nargs="?", help="a .pt weight file of ours (default: the bundled encoder.pt)")
    parser.add_argument("--out", help="the .safetensors file to write (default: the source's name with .safetensors)")
    args = parser.parse_args()
    written = export_safetensors(args.source, args.out)
    print(f"wrote {written} ({Path(written).stat().st_size} bytes, sha256 {sha256(written)})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
