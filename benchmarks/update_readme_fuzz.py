"""Regenerate the README's reliability table from the committed fuzzing runs.

Run:  python benchmarks/update_readme_fuzz.py

The text between the README's ``<!-- fuzz:begin ... -->`` and ``<!-- fuzz:end -->``
markers is rewritten from ``reference_data/fuzz/*.txt``, the whole outputs of
``benchmarks/fuzz_readers.py --output`` (``tests/fuzzing/report.py``);
tests/test_fuzz_readers.py checks that the README and the outputs agree.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "tests"))

from fuzzing import report

ROOT = Path(__file__).resolve().parent.parent


def main() -> int:
    changed = report.update_readme(ROOT)
    print(f"README.md {'updated' if changed else 'already up to date'} from {report.FUZZ_DIR}/*.txt")
    return 0


if __name__ == "__main__":
    sys.exit(main())
