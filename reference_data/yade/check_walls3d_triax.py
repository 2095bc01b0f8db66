"""Recompute the Love-Weber stress, fabric and coordination of the walls3d_triax snapshot; see check_yade.py."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_yade import main as _main


def main():
    return _main("walls3d_triax")


if __name__ == "__main__":
    sys.exit(main())
