"""Recompute the Love-Weber stress of the biax2d snapshot; see check_lammps.py."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_lammps import main as _main


def main():
    return _main("biax2d")


if __name__ == "__main__":
    sys.exit(main())
