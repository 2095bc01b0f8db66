"""Run experiments of the registry and write their report (``granfabric reproduce``)."""

from __future__ import annotations

import concurrent.futures as cf
import multiprocessing
import os
import platform
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from .._version import __version__
from ..errors import OptionError, check_choice
from .claims import ClaimResult, not_run
from .experiments import EXPERIMENTS, SCALES, Experiment
from .report import write_report
from .runs import RunSpec, execute_run, load_run

__all__ = ["list_experiments", "run"]


def list_experiments(scale: str | None = None) -> str:
    """The registry as text: each experiment, its claims, its size and its expected time at each scale."""
    lines = []
    for e in EXPERIMENTS.values():
        lines.append(f"{e.id}: {e.title} (seed section {e.section})")
        reason = e.unavailable() if e.unavailable else None
        for s in SCALES if scale is None else (scale,):
            runs = e.runs(s)
            size = ", ".join(sorted({f"{r.n} {_particles(r)}" for r in runs})) or "-"
            how = "estimated lower bound" if s == "paper" else "measured"
            lines.append(f"  {s:>5}: {len(runs)} run(s) of {size}; ~{_duration(e.seconds[s])} of simulation ({how})")
        if reason:
            lines.append(f"  not run: {reason}")
        for c in e.claims:
            lines.append(f"    - {c.id}: {c.statement}")
    return "\n".join(lines)


def _particles(r: RunSpec) -> str:
    """What a run's particles are, in the plural (the registry listing)."""
    if r.shape != "disk":
        return f"{r.shape}s"
    return "disks" if r.dim == 2 else "spheres"


def _duration(seconds: float) -> str:
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} min"
    return f"{seconds / 3600:.0f} h"


def _run_in_worker(spec: RunSpec, run_dir: str) -> str:
    """Worker entry point: execute one run (its files are the result)."""
    execute_run(spec, Path(run_dir), progress=False, log=lambda m: print(m, flush=True))
    return spec.key


def run(
    experiments: Sequence[str] | None = None,
    *,
    scale: str = "smoke",
    output: str | os.PathLike,
    jobs: int = 1,
    resume: bool = False,
    progress: bool = True,
    log: Callable[[str], Any] = print,
) -> dict[str, Any]:
    """Run experiments and write ``report.md``, ``report.json`` and the figures into ``output``.

    Parameters
    ----------
    experiments : sequence of str, optional
        Experiment ids (all of the registry when omitted).
    scale : {"smoke", "small", "paper"}
    output : path
        The report's directory; each run's frames, series and result go to
        ``output/runs/<experiment>/<run>/``.
    jobs : int
        Runs executed at once (processes).
    resume : bool
        Skip the runs whose ``result.json`` holds the same spec.
    progress : bool
        A progress bar per run (with ``jobs=1``).
    log : callable
        Where the progress lines go.

    Returns
    -------
    dict
        The content of ``report.json``.

    Raises
    ------
    OptionError
        An unknown scale or experiment id, or ``jobs < 1``.
    """
    import pandas as pd

    check_choice("scale", scale, SCALES)
    ids = list(EXPERIMENTS) if not experiments else list(experiments)
    for eid in ids:
        check_choice("experiment", eid, tuple(EXPERIMENTS))
    if int(jobs) < 1:
        raise OptionError(f"jobs must be at least 1, got {jobs!r}", option="jobs", value=jobs)
    out = Path(output)
    out.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    load_start = _load()
    selected = [EXPERIMENTS[i] for i in ids]
    pending: list[tuple[RunSpec, Path]] = []
    skipped = 0
    for e in selected:
        reason = e.unavailable() if e.unavailable else None
        runs = [] if reason else e.runs(scale)
        log(
            f"{e.id}: {len(runs)} run(s), ~{_duration(e.seconds[scale])} of simulation "
            f"({'estimated lower bound' if scale == 'paper' else 'measured'}; divide by --jobs on an idle machine)"
            + (f" - not run: {reason}" if reason else "")
        )
        for spec in runs:
            d = out / "runs" / spec.key
            if resume and load_run(d, spec) is not None:
                skipped += 1
                continue
            pending.append((spec, d))
    if skipped:
        log(f"resume: {skipped} run(s) already done, {len(pending)} to run")
    failures: dict[str, str] = {}
    if int(jobs) == 1 or len(pending) <= 1:
        for spec, d in pending:
            try:
                execute_run(spec, d, progress=progress, log=log)
            except Exception as exc:
                failures[spec.key] = f"{type(exc).__name__}: {exc}"
                log(f"[{spec.key}] FAILED: {failures[spec.key]}")
    else:
        ctx = multiprocessing.get_context("spawn")
        with cf.ProcessPoolExecutor(max_workers=int(jobs), mp_context=ctx) as pool:
            futs = {pool.submit(_run_in_worker, spec, str(d)): spec for spec, d in pending}
            for fut in cf.as_completed(futs):
                spec = futs[fut]
                try:
                    fut.result()
                except Exception as exc:
                    failures[spec.key] = f"{type(exc).__name__}: {exc}"
                    log(f"[{spec.key}] FAILED: {failures[spec.key]}")
    report_exps = []
    figures: list[tuple[str, Callable]] = []
    for e in selected:
        report_exps.append(_evaluate(e, scale, out, failures, figures, pd))
    report = {
        "scale": scale,
        "granfabric_version": __version__,
        "experiments": report_exps,
        "machine": {
            "cpus": os.cpu_count(),
            "platform": platform.platform(terse=True),
            "python": platform.python_version(),
            "load_average_start": load_start,
            "load_average_end": _load(),
        },
        "seconds_total": time.perf_counter() - t_start,
        "seconds_simulated": sum(e["seconds"] for e in report_exps),
        "jobs": int(jobs),
        "failed_runs": failures,
    }
    write_report(report, out, figures)
    return report


def _load() -> list[float] | None:
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return None


def _evaluate(e: Experiment, scale: str, out: Path, failures: dict, figures: list, pd) -> dict[str, Any]:
    reason = e.unavailable() if e.unavailable else None
    params = dict(e.parameters[scale])
    entry: dict[str, Any] = {"id": e.id, "title": e.title, "section": e.section, "params": params}
    claims: list[ClaimResult]
    runs_info = []
    seconds = 0.0
    if reason:
        claims = [not_run(c, reason) for c in e.claims]
    else:
        results = {}
        missing = []
        for spec in e.runs(scale):
            d = out / "runs" / spec.key
            res = load_run(d, spec)
            if res is None:
                missing.append(failures.get(spec.key, f"run {spec.key} has no result"))
                continue
            results[spec.name] = (res, pd.read_csv(d / "series.csv"))
            seconds += float(res["seconds_preparation"]) + float(res["seconds_shear"])
            runs_info.append(_run_summary(spec, res))
        if missing:
            why = "runs failed or missing: " + "; ".join(missing)
            claims = [not_run(c, why) for c in e.claims]
        else:
            claims, figs = e.evaluate(params, results)
            figures.extend(figs)
            entry["figures"] = [name for name, _ in figs]
            done = {c.id for c in claims}
            claims += [not_run(c, "not evaluated") for c in e.claims if c.id not in done]
    entry["seconds"] = seconds
    entry["runs"] = runs_info
    entry["claims"] = [c.to_dict() for c in claims]
    return entry


def _run_summary(spec: RunSpec, res: dict[str, Any]) -> dict[str, Any]:
    c = res["critical"]
    return {
        "name": spec.name,
        "n": spec.n,
        "dim": spec.dim,
        "route": spec.route,
        "mu_s": spec.mu_s,
        "compaction_mu": spec.compaction_mu,
        "size_ratio": spec.size_ratio,
        "distribution": spec.distribution,
        "shape": spec.shape,
        "inertial": spec.inertial,
        "strain": spec.strain,
        "static": res["static"],
        "solid_fraction_0": res["solid_fraction_0"],
        "z0_bulk": res["z0"].get("z_bulk"),
        "critical_window_found": res["critical_window_found"],
        "q_over_p_c": c.get("q_over_p"),
        "z_bulk_c": c.get("z_bulk"),
        "solid_fraction_c": c.get("solid_fraction"),
        "solver_capped_share": res.get("solver_capped_share"),
        "seconds": float(res["seconds_preparation"]) + float(res["seconds_shear"]),
    }
