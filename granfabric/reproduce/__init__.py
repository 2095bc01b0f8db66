"""granfabric.reproduce: every claim of the seed as a named experiment, run at a chosen scale.

``granfabric reproduce [EXPERIMENT ...] --scale {smoke,small,paper} -o DIR``
(or :func:`run`) runs experiments of the registry
(:data:`~granfabric.reproduce.experiments.EXPERIMENTS`) with the bundled
solver and writes ``DIR/report.md``, ``DIR/report.json``, the figures and
each run's frames and series (``DIR/runs/<experiment>/<run>/``; a rerun
with ``resume=True`` skips the runs already done).

Each claim's status (``reproduced``, ``off``, ``not_run``) is computed from
its measurement, the seed's value and the tolerance fixed in the registry
(:mod:`~granfabric.reproduce.claims`), never written by hand.  Needs the
solver's dependencies (numba) and matplotlib for the figures.
"""

from .claims import CLAIM_KINDS, STATUSES, ClaimResult, ClaimSpec, claim_status, evaluate_claim, not_run
from .experiments import (
    DENSE_COMPACTION_MU,
    EXPERIMENTS,
    LOOSE_COMPACTION_MU,
    SCALES,
    WEAK_FABRIC_MARGIN,
    Experiment,
    experiment,
)
from .report import claims_table, format_measured, write_report
from .runner import list_experiments, run
from .runs import BULK_MARGIN, NEAR_GAP, SHAPE_COLUMNS, SLIDING_TOL, RunSpec, execute_run, frame_extras, load_run

__all__ = [
    "BULK_MARGIN",
    "CLAIM_KINDS",
    "DENSE_COMPACTION_MU",
    "EXPERIMENTS",
    "LOOSE_COMPACTION_MU",
    "NEAR_GAP",
    "SCALES",
    "SHAPE_COLUMNS",
    "SLIDING_TOL",
    "STATUSES",
    "WEAK_FABRIC_MARGIN",
    "ClaimResult",
    "ClaimSpec",
    "Experiment",
    "RunSpec",
    "claim_status",
    "claims_table",
    "evaluate_claim",
    "execute_run",
    "experiment",
    "format_measured",
    "frame_extras",
    "list_experiments",
    "load_run",
    "not_run",
    "run",
    "write_report",
]
