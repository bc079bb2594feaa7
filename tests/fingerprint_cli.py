"""The command line shared by the fingerprint tools (``tests/behaviour_hashes.py``,
``tests/training_fingerprints.py``): print the fingerprints of the current code and,
with ``--write``, record them as the reference the tests compare against."""

from __future__ import annotations

import argparse
import json
from collections.abc import Callable
from pathlib import Path
from typing import Any


def record_cli(doc: str, data: Path, compute: Callable[[], Any]) -> None:
    """Parse ``--write``, compute the fingerprints, print them and optionally record them."""
    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--write", action="store_true",
                    help=f"record the fingerprints of the current code into {data}")
    args = ap.parse_args()
    text = json.dumps(compute(), indent=1, sort_keys=True) + "\n"
    if args.write:
        data.write_text(text)
    print(text, end="")
