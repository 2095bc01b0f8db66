"""``granfabric series``: every frame of a multi-frame file -> one table (``granfabric analyze --series``)."""

from __future__ import annotations

import argparse

from . import analyze

__all__ = ["EPILOG", "SUMMARY", "add_arguments", "run"]

SUMMARY = "every frame of a multi-frame file -> one table (same as analyze --series)"

EPILOG = """examples:
  granfabric series run/ --critical-state            # frames written by granfabric simulate
  granfabric series reference_data/lammps/biax2d.atoms_frames.dump.gz \\
      --contacts reference_data/lammps/biax2d.contacts_frames.dump.gz --json > series.json   # from a checkout
"""


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``granfabric analyze``, with ``--series`` always on."""
    analyze.add_arguments(p)
    p.set_defaults(series=True)
    for action in p._actions:
        if action.dest == "series":
            action.help = "(default: always on in granfabric series)"


def run(args: argparse.Namespace) -> int:
    """Print the table of every frame (see :func:`granfabric.cli.analyze.run`); returns 0."""
    return analyze.run(args)
