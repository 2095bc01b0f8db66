"""Recompute the Love-Weber stress, fabric and coordination of the peri3d_shear snapshot; see check_yade.py."""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from check_yade import main as _main


def main():
    return _main("peri3d_shear")


if __name__ == "__main__":
    sys.exit(main())
