"""Recompute the Love-Weber stress of the shear3d_triclinic snapshot; see check_lammps.py."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_lammps import main as _main


def main():
    return _main("shear3d_triclinic")


if __name__ == "__main__":
    sys.exit(main())
