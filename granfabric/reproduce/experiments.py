"""The registry of reproduction experiments: the seed's claims, the runs that measure them, and their scales.

Each :class:`Experiment` names the claims it measures (:class:`ClaimSpec`,
fixed here before anything is run), the runs it needs at each scale
(:class:`~granfabric.reproduce.runs.RunSpec`) and the function that turns
the runs' results into :class:`ClaimResult` values and figures.

Scales: ``smoke`` checks the whole chain in a few minutes (tiny samples at
high inertial numbers: its numbers are not expected to reproduce the seed),
``small`` runs hundreds of particles in about an hour on 2 cores, ``paper``
the seed's sizes (5,000 disks; 10,000 spheres) at inertial numbers down to
2.5e-4, however long that takes.

Preparation (all 2D experiments): polydisperse disks, radii uniform in
``[r, 2r]`` unless the experiment varies it, compacted isotropically at
``p = 1`` by frictionless walls.  The dense route compacts with particle
friction ``DENSE_COMPACTION_MU``, the loose route with
``LOOSE_COMPACTION_MU`` (looser than the critical state; friction is
``mu_s`` when shearing).  Coordination convention of the ``z`` claims:
``z_bulk`` of :func:`granfabric.reproduce.runs.frame_extras` (force-bearing
contacts, rattlers removed with wall contacts protecting, averaged over the
particles at least two mean diameters from the walls); the report gives the
others beside it.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping
from typing import Any

import numpy as np

from ..errors import GranfabricError
from .claims import ClaimResult, ClaimSpec, evaluate_claim, not_run
from .runs import BULK_MARGIN, NEAR_GAP, SLIDING_TOL, RunSpec

__all__ = [
    "DENSE_COMPACTION_MU",
    "EXPERIMENTS",
    "LOOSE_COMPACTION_MU",
    "SCALES",
    "WEAK_FABRIC_MARGIN",
    "Experiment",
    "experiment",
]

#: The scales of ``granfabric reproduce``.
SCALES = ("smoke", "small", "paper")
#: Particle friction while compacting the dense samples (tunes z_0 to the seed's 3.7 from the frictionless ~4).
DENSE_COMPACTION_MU = 0.05
#: Particle friction while compacting the loose samples (looser than the critical state).
LOOSE_COMPACTION_MU = 1.0

Results = Mapping[str, tuple[dict[str, Any], Any]]  # run name -> (result, series)


@dataclasses.dataclass(frozen=True)
class Experiment:
    """One experiment of the registry.

    Attributes
    ----------
    id, title, section : str
        Identifier, a one-line title and the seed's section.
    claims : tuple of ClaimSpec
    parameters : mapping
        Per scale, the experiment's parameters (the report's ``params``).
    seconds : mapping
        Per scale, the simulation time summed over the experiment's runs: measured for ``smoke`` (one run of
        this session, load 3-6) and ``small`` (the committed report, load 1-14, see
        ``reference_data/reproduce/README.md``); for ``paper`` extrapolated from ``small`` as linear in the number
        of particles, in the number of steps (strain / I) and in the number of runs: a lower bound, since the
        Gauss-Seidel sweeps per step grow with the sample.
    make_runs : callable
        ``make_runs(params) -> list of RunSpec``.
    evaluate : callable
        ``evaluate(params, results) -> (list of ClaimResult, figures)`` where
        figures is a list of ``(file name, draw(fig))`` pairs.
    unavailable : callable or None
        Returns the reason why the experiment cannot run here (a missing
        solver feature), or None.
    """

    id: str
    title: str
    section: str
    claims: tuple[ClaimSpec, ...]
    parameters: Mapping[str, Mapping[str, Any]]
    seconds: Mapping[str, float]
    make_runs: Callable[[Mapping[str, Any]], list[RunSpec]]
    evaluate: Callable[[Mapping[str, Any], Results], tuple[list[ClaimResult], list]]
    unavailable: Callable[[], str | None] | None = None

    def runs(self, scale: str) -> list[RunSpec]:
        """The runs of this experiment at ``scale``."""
        return self.make_runs(self.parameters[scale])

    def claim(self, cid: str) -> ClaimSpec:
        """The claim spec with id ``cid``."""
        return next(c for c in self.claims if c.id == cid)


def _every(strain: float, inertial: float, dt: float, frames: int) -> int:
    """Steps between frames for about ``frames`` frames over the test (strain rate I/<d>, step dt)."""
    return max(1, round(strain / (inertial * dt) / frames))


def _tag(x: float) -> str:
    return f"{x:g}".replace(".", "p").replace("-", "m")


def _crit(res: dict[str, Any], col: str) -> float:
    v = res["critical"].get(col)
    return math.nan if v is None else float(v)


def _running_max(y: np.ndarray, k: int = 3) -> float:
    """Largest running mean over ``k`` consecutive points (ignores NaN)."""
    y = y[np.isfinite(y)]
    if y.size < k:
        return float(np.max(y)) if y.size else math.nan
    return float(np.max(np.convolve(y, np.ones(k) / k, mode="valid")))


def _windows_note(dres: dict[str, Any], lres: dict[str, Any], inertial: float) -> str:
    """Which averaging window each route's critical values come from, and the inertial number."""
    w = {
        r: ("critical window" if x["critical_window_found"] else "last 30% of the frames (no stationary window)")
        for r, x in (("dense", dres), ("loose", lres))
    }
    return f"Windows: dense {w['dense']}, loose {w['loose']}; I = {inertial:g}."


def _half_law_difference(res: dict[str, Any]) -> float:
    """``|q/p - 1/2(a + a_n + a_t)| / (q/p)`` over a run's critical window (seed eq. qcp)."""
    qp = _crit(res, "q_over_p")
    return abs(qp - 0.5 * (_crit(res, "a") + _crit(res, "a_n") + _crit(res, "a_t"))) / qp


def _mu_c(qp: float) -> float:
    """2D critical-state friction coefficient ``tan(phi_c)`` (:func:`granfabric.stress.friction_angle`); NaN for NaN."""
    from ..stress import friction_angle

    return math.tan(friction_angle(qp, dim=2)) if math.isfinite(qp) else math.nan


# ----------------------------------------------------------------- biaxial_2d
_BIAXIAL_CLAIMS = (
    ClaimSpec(
        "qp_law_2d",
        "qcp",
        "3",
        "q/p = 1/2 (a + a_n + a_t) in the critical state",
        "difference",
        tolerance=0.05,
        measure="Relative difference |q/p - 1/2(a + a_n + a_t)| / (q/p) over the critical window, the mean of the "
        "dense and loose runs at the lowest inertial number (anisotropies along the major principal stress "
        "direction, exact inversion).",
    ),
    ClaimSpec(
        "z_c",
        "fig:az",
        "5",
        "z tends to z_c ~ 3.35 in the critical state, from both initial states",
        "value",
        seed=3.35,
        tolerance=0.1,
        measure=f"z_bulk over the critical window: force-bearing contacts, rattlers (fewer than 2 contacts) removed "
        f"repeatedly with wall contacts protecting, averaged over the particles at least {BULK_MARGIN:g} mean "
        "diameters from the walls; mean of the dense and loose runs at the lowest inertial number.",
    ),
    ClaimSpec(
        "a_c",
        "fig:az",
        "5",
        "a_c ~ 0.24 in the critical state",
        "value",
        seed=0.24,
        tolerance=0.03,
        measure="Fabric anisotropy a (second-order Fourier, exact inversion) over the critical window, mean of the "
        "dense and loose runs.",
    ),
    ClaimSpec(
        "same_critical_state",
        "fig:az",
        "5",
        "Dense and loose samples reach the same critical state",
        "qualitative",
        measure="Critical q/p, z_bulk and solid fraction of the dense and loose runs at the lowest inertial number.",
        test="|q/p_dense - q/p_loose| <= 10% of their mean, |z_dense - z_loose| <= 0.1 and |phi_dense - "
        "phi_loose| <= 0.01",
    ),
    ClaimSpec(
        "z0_dense",
        "fig:az",
        "5",
        "The dense initial state has z_0 = 3.7",
        "value",
        seed=3.7,
        tolerance=0.1,
        measure=f"z_bulk of the isotropic dense sample (compaction friction {DENSE_COMPACTION_MU:g}).",
    ),
    ClaimSpec(
        "z0_loose",
        "fig:az",
        "5",
        "The loose initial state has z_0 = 3.1",
        "value",
        seed=3.1,
        tolerance=0.1,
        measure=f"z_bulk of the isotropic loose sample (compaction friction {LOOSE_COMPACTION_MU:g}).",
    ),
    ClaimSpec(
        "accessible_states_path",
        "amax",
        "5",
        "The dense path reaches and follows the limit a_max(z); the loose path stays inside the domain",
        "qualitative",
        measure="z_min is the envelope of both paths, min z(1 - a/2); z_max is fitted by least squares to the dense "
        "path once a exceeds half its critical value (granfabric.states.fit_accessible_states, seed form of "
        "eq. amax); z = z_bulk per frame.",
        test="RMS of a - a_max(z) on the fitted part of the dense path <= 0.03, and at least 90% of the loose path's "
        "frames before its critical window have a <= a_max(z) + 0.02",
    ),
    ClaimSpec(
        "weak_fraction",
        None,
        "6",
        "More than 58% of the contacts carry forces below the mean force",
        "value",
        seed=0.58,
        tolerance=0.03,
        measure="Fraction of contacts with f_n < <f_n> (mean over all contacts) over the critical window, mean of "
        "the dense and loose runs.",
    ),
    ClaimSpec(
        "weak_p_share",
        None,
        "6",
        "The weak contacts contribute about 29% of p",
        "value",
        seed=0.29,
        tolerance=0.03,
        measure="Share of p carried by the weak network (partial Love-Weber stress) over the critical window.",
    ),
    ClaimSpec(
        "q_xi1_over_q",
        "fig:qxi",
        "6",
        "q(xi = 1) ~ 0: the weak network carries almost no deviator",
        "value",
        seed=0.0,
        tolerance=0.1,
        seed_text="~ 0",
        measure="Partial deviator of the weak network over the total, q(xi = 1)/q, over the critical window.",
    ),
    ClaimSpec(
        "weak_forces_uniform",
        None,
        "6",
        "The weak forces have a nearly uniform distribution",
        "value",
        seed=0.0,
        tolerance=0.3,
        seed_text="0 (uniform)",
        measure="Maximum-likelihood exponent alpha of P(f) ~ f^alpha for f = f_n/<f_n> < 1 "
        "(granfabric.networks.force_pdf), over the critical window; 0 is uniform.",
    ),
    ClaimSpec(
        "sliding_fraction",
        None,
        "3",
        "In quasistatic shear about 10% of the contacts slide",
        "value",
        seed=0.10,
        tolerance=0.03,
        seed_text="~ 0.10",
        measure=f"Fraction of contacts with |f_t| >= (1 - {SLIDING_TOL:g}) mu_s f_n over the critical window, mean "
        "of the dense and loose runs at the lowest inertial number.",
    ),
    ClaimSpec(
        "sliding_in_weak",
        None,
        "3",
        "The sliding contacts belong essentially to the weak network",
        "value",
        seed=1.0,
        tolerance=0.1,
        seed_text="~ 1",
        measure="Share of the sliding contacts with f_n < <f_n>, over the critical window.",
    ),
    ClaimSpec(
        "sliding_direction",
        None,
        "3",
        "Sliding contacts are oriented on average along the minor principal stress direction",
        "value",
        seed=0.0,
        tolerance=20.0,
        seed_text="0 deg",
        measure="Angle (degrees) between the major principal direction of the sliding contacts' fabric tensor and "
        "the minor principal stress direction, over the critical window.",
    ),
    ClaimSpec(
        "qt_over_q",
        None,
        "3",
        "The friction forces' share of the deviator, q_t/q, is below 10%",
        "value",
        seed=0.05,
        tolerance=0.05,
        seed_text="< 0.10",
        measure="q_t/q of the Love-Weber stress split into its normal and tangential parts, over the critical "
        "window; the seed's bound 'below 10%' is the interval [0, 0.10], i.e. 0.05 +- 0.05.",
    ),
)


def _biaxial_runs(p: Mapping[str, Any]) -> list[RunSpec]:
    out = []
    for inertial in p["inertials"]:
        for route, cmu in (("dense", DENSE_COMPACTION_MU), ("loose", LOOSE_COMPACTION_MU)):
            out.append(
                RunSpec(
                    "biaxial_2d",
                    f"{route}_I{_tag(inertial)}",
                    dim=2,
                    n=p["n"],
                    route=route,
                    mu_s=p["mu_s"],
                    compaction_mu=cmu,
                    inertial=inertial,
                    strain=p["strain"],
                    every=_every(p["strain"], inertial, 0.04, p["frames"]),
                    max_iter=p.get("max_iter", 1000),
                )
            )
    return out


def _sensitivity(results: Results, p: Mapping[str, Any], col: str) -> dict[str, Any]:
    """Critical values of ``col`` at each inertial number (route mean), slope per decade, and extrapolation."""
    Is = sorted(p["inertials"])
    vals = []
    for inertial in Is:
        v = [_crit(results[f"{r}_I{_tag(inertial)}"][0], col) for r in ("dense", "loose")]
        vals.append(float(np.nanmean(v)))
    out: dict[str, Any] = {"inertial": Is, "value": vals}
    if len(Is) >= 2 and all(np.isfinite(vals)):
        slope = float(np.polyfit(np.log10(Is), vals, 1)[0])
        out["slope_per_decade"] = slope
        out["extrapolated_to_I_2.5e-4"] = vals[0] + slope * (math.log10(2.5e-4) - math.log10(Is[0]))
    return out


def _evaluate_biaxial(p: Mapping[str, Any], results: Results):
    from ..states import a_max, fit_accessible_states

    spec = {c.id: c for c in _BIAXIAL_CLAIMS}
    i0 = min(p["inertials"])
    dres, dser = results[f"dense_I{_tag(i0)}"]
    lres, lser = results[f"loose_I{_tag(i0)}"]
    both = (dres, lres)

    def mean2(col: str) -> float:
        return float(np.mean([_crit(r, col) for r in both]))

    def per_route(col: str) -> dict[str, float]:
        return {"dense": _crit(dres, col), "loose": _crit(lres, col)}

    wnote = _windows_note(dres, lres, i0)
    out: list[ClaimResult] = []
    rel = [_half_law_difference(r) for r in both]
    out.append(
        evaluate_claim(
            spec["qp_law_2d"],
            float(np.mean(rel)),
            note=wnote,
            details={"dense": rel[0], "loose": rel[1], "q_over_p": per_route("q_over_p")},
        )
    )
    zs = {conv: per_route(conv) for conv in ("z_bulk", "z_nonrattler", "z_walls", "z_gap")}
    sens_z = _sensitivity(results, p, "z_bulk")
    out.append(
        evaluate_claim(
            spec["z_c"],
            mean2("z_bulk"),
            note=wnote + " Other conventions in details: z_nonrattler (wall contacts ignored, all particles), "
            f"z_walls (wall contacts counted), z_gap (pairs closer than (1 + {NEAR_GAP:g})(r_i + r_j)).",
            details={"conventions": zs, "inertial_sensitivity": sens_z},
        )
    )
    out.append(evaluate_claim(spec["a_c"], mean2("a"), note=wnote, details=per_route("a")))
    same = {
        "q_over_p": per_route("q_over_p"),
        "z_bulk": per_route("z_bulk"),
        "solid_fraction": per_route("solid_fraction"),
    }

    def same_test(m: dict) -> bool:
        q, z, phi = (list(m[k].values()) for k in ("q_over_p", "z_bulk", "solid_fraction"))
        return bool(
            abs(q[0] - q[1]) <= 0.1 * abs(np.mean(q)) and abs(z[0] - z[1]) <= 0.1 and abs(phi[0] - phi[1]) <= 0.01
        )

    out.append(evaluate_claim(spec["same_critical_state"], same, test=same_test, note=wnote))
    for route, r in (("dense", dres), ("loose", lres)):
        z0 = r["z0"]
        out.append(
            evaluate_claim(
                spec[f"z0_{route}"],
                float(z0["z_bulk"]),
                note=f"Solid fraction {r['solid_fraction_0']:.4f}, static: {r['static']}.",
                details={"conventions": z0, "solid_fraction_0": r["solid_fraction_0"]},
            )
        )
    # accessible states
    zd, ad = dser["z_bulk"].to_numpy(float), np.abs(dser["a"].to_numpy(float))
    zl, al = lser["z_bulk"].to_numpy(float), np.abs(lser["a"].to_numpy(float))
    okd, okl = np.isfinite(zd) & np.isfinite(ad), np.isfinite(zl) & np.isfinite(al)
    path: dict[str, Any] = {}
    try:
        z_min = float(np.min(np.concatenate([zd[okd] * (1 - ad[okd] / 2), zl[okl] * (1 - al[okl] / 2)])))
        mask = okd & (ad >= 0.5 * _crit(dres, "a"))
        fit = fit_accessible_states(zd[okd], ad[okd], z_min=z_min, mask=mask[okd])
        lw = okl & (np.arange(zl.size) < lres["window_start"])
        inside = float(np.mean(al[lw] <= a_max(zl[lw], fit.z_min, fit.z_max) + 0.02)) if lw.any() else math.nan
        path = {
            "z_min": fit.z_min,
            "z_max": fit.z_max,
            "model_z_c": fit.z_c,
            "model_a_c": fit.a_c,
            "dense_rms": fit.rms,
            "dense_points": fit.n_points,
            "loose_inside_share": inside,
            "loose_z0": float(zl[okl][0]) if okl.any() else math.nan,
        }
        out.append(
            evaluate_claim(
                spec["accessible_states_path"],
                path,
                test=lambda m: m["dense_rms"] <= 0.03 and m["loose_inside_share"] >= 0.9,
                note=f"Fitted z_min = {fit.z_min:.3f}, z_max = {fit.z_max:.3f} (model z_c {fit.z_c:.3f}, "
                f"a_c {fit.a_c:.3f}).",
            )
        )
    except GranfabricError as exc:  # a fit the paths cannot support is reported on the claim
        out.append(not_run(spec["accessible_states_path"], f"the fit of the accessible states failed: {exc}"))
    out.append(evaluate_claim(spec["weak_fraction"], mean2("weak_fraction"), note=wnote))
    out.append(evaluate_claim(spec["weak_p_share"], mean2("weak_p_share"), note=wnote))
    qx = [_crit(r, "q_weak_over_p") / _crit(r, "q_over_p") for r in both]
    out.append(evaluate_claim(spec["q_xi1_over_q"], float(np.mean(qx)), note=wnote))
    out.append(evaluate_claim(spec["weak_forces_uniform"], mean2("weak_exponent"), note=wnote))
    sens_s = _sensitivity(results, p, "sliding_fraction_tol")
    out.append(
        evaluate_claim(
            spec["sliding_fraction"],
            mean2("sliding_fraction_tol"),
            note=wnote,
            details={"per_route": per_route("sliding_fraction_tol"), "inertial_sensitivity": sens_s},
        )
    )
    out.append(evaluate_claim(spec["sliding_in_weak"], mean2("sliding_weak_share"), note=wnote))
    out.append(
        evaluate_claim(
            spec["sliding_direction"],
            mean2("sliding_angle_minor"),
            note=wnote + f" Anisotropy of the sliding contacts' normals: {mean2('sliding_fabric_anisotropy'):.3f}.",
        )
    )
    out.append(evaluate_claim(spec["qt_over_q"], mean2("q_t_over_q"), note=wnote))
    figures = [
        ("biaxial_2d_qp.png", lambda fig: _draw_qp(fig, results, p)),
        ("biaxial_2d_states.png", lambda fig: _draw_states(fig, dser, lser, path)),
    ]
    return out, figures


def _draw_qp(fig, results: Results, p: Mapping[str, Any]) -> None:
    ax = fig.add_subplot(111)
    i0 = min(p["inertials"])
    for route, color in (("dense", "C0"), ("loose", "C1")):
        _, s = results[f"{route}_I{_tag(i0)}"]
        x = s["strain_q"].to_numpy(float)
        ax.plot(x, s["q_over_p"], color=color, label=f"{route}: q/p")
        ax.plot(x, 0.5 * (s["a"] + s["a_n"] + s["a_t"]), color=color, ls="--", label=f"{route}: (a + a_n + a_t)/2")
    ax.set_xlabel("cumulative shear strain")
    ax.set_ylabel("q/p")
    ax.set_title(f"biaxial 2D, I = {i0:g}")
    ax.legend(fontsize=8)


def _draw_states(fig, dser, lser, path: Mapping[str, Any]) -> None:
    from ..states import a_max

    ax = fig.add_subplot(111)
    for s, route, color in ((dser, "dense", "C0"), (lser, "loose", "C1")):
        ax.plot(s["z_bulk"], np.abs(s["a"]), ".-", color=color, ms=3, label=route)
    if path:
        z = np.linspace(path["z_min"], path["z_max"], 200)
        ax.plot(z, a_max(z, path["z_min"], path["z_max"]), "k-", lw=1, label="a_max(z), fitted z_min, z_max")
    ax.set_xlabel("z (bulk, non-rattler)")
    ax.set_ylabel("a")
    ax.legend(fontsize=8)


# --------------------------------------------------------------- triaxial_3d
_TRIAXIAL_CLAIMS = (
    ClaimSpec(
        "qp_law_3d",
        "qcp3D",
        "3",
        "q/p = 2/5 (a + a_n + a_t) in 3D",
        "difference",
        tolerance=0.05,
        measure="Relative difference |2/5(a + a_n + a_t) - q/p| / (q/p) with q/p on the axisymmetric deviator "
        "(sigma_1 - (sigma_2 + sigma_3)/2, which the anisotropies along the major direction describe), over the "
        "critical window of a dense triaxial test; the same against the seed's q = (sigma_1 - sigma_3)/3 is in "
        "details.",
    ),
)


def _triaxial_runs(p: Mapping[str, Any]) -> list[RunSpec]:
    return [
        RunSpec(
            "triaxial_3d",
            "dense",
            dim=3,
            n=p["n"],
            route="dense",
            mu_s=p["mu_s"],
            compaction_mu=0.0,
            inertial=p["inertial"],
            strain=p["strain"],
            every=_every(p["strain"], p["inertial"], 0.04, p["frames"]),
            max_iter=p.get("max_iter", 1000),
            max_compaction_steps=p.get("max_compaction_steps", 20000),
            solver="hybrid",  # issue 15: fewer shear steps at the cap than NLGS (42% -> 25% on 500 spheres)
        )
    ]


def _evaluate_triaxial(p: Mapping[str, Any], results: Results):
    res, _ = results["dense"]
    pred = 0.4 * (_crit(res, "a") + _crit(res, "a_n") + _crit(res, "a_t"))
    qax, qs = _crit(res, "q_over_p_axisymmetric"), _crit(res, "q_over_p")
    w = "critical window" if res["critical_window_found"] else "last 30% of the frames (no stationary window)"
    c = evaluate_claim(
        _TRIAXIAL_CLAIMS[0],
        abs(pred - qax) / qax,
        note=f"Window: {w}; share of capped solver steps {res['solver_capped_share']:.2f}.",
        details={
            "two_fifths_sum": pred,
            "q_over_p_axisymmetric": qax,
            "q_over_p_seed_q": qs,
            "rel_diff_seed_q": abs(pred - qs) / qs,
            "q_over_p_exact": _crit(res, "q_over_p_exact"),
        },
    )
    return [c], []


# ---------------------------------------------------------- friction_sweep_2d
_FRICTION_CLAIMS = (
    ClaimSpec(
        "mu_c_vs_mu_s",
        "fig:mus_muc",
        "3",
        "mu_c = tan(phi_c) is above mu_s at small mu_s, crosses it near 0.5 and reaches a plateau beyond; mu_c > 0 at "
        "mu_s = 0",
        "qualitative",
        measure="mu_c = tan(asin(q/p)) over the critical window of dense biaxial tests at each mu_s (compacted "
        "without friction).",
        test="mu_c(0) > 0.05; mu_c > mu_s at the smallest mu_s > 0; mu_c < mu_s at the largest mu_s; the crossing "
        "(linear interpolation of mu_c - mu_s) within 0.5 +- 0.2; and over mu_s >= 0.5 the spread of mu_c "
        "(max - min) <= 20% of its mean",
    ),
)


def _friction_runs(p: Mapping[str, Any]) -> list[RunSpec]:
    return [
        RunSpec(
            "friction_sweep_2d",
            f"mu{_tag(mu)}",
            dim=2,
            n=p["n"],
            route="dense",
            mu_s=mu,
            compaction_mu=0.0,
            inertial=p["inertial"],
            strain=p["strain"],
            every=_every(p["strain"], p["inertial"], 0.04, p["frames"]),
        )
        for mu in p["mu_s"]
    ]


def _crossing(mus: np.ndarray, diff: np.ndarray) -> float:
    """First mu_s where mu_c - mu_s changes sign from positive to negative (linear interpolation), NaN if none."""
    for k in range(len(mus) - 1):
        if diff[k] > 0 >= diff[k + 1]:
            return float(mus[k] + (mus[k + 1] - mus[k]) * diff[k] / (diff[k] - diff[k + 1]))
    return math.nan


def _friction_test(m: Mapping[str, Any]) -> bool:
    mus, muc = np.asarray(m["mu_s"]), np.asarray(m["mu_c"])
    if mus.size < 3 or mus[0] != 0:
        return False
    pos = mus > 0
    hi = muc[mus >= 0.5]
    return bool(
        muc[0] > 0.05
        and muc[pos][0] > mus[pos][0]
        and muc[-1] < mus[-1]
        and abs(m["crossing"] - 0.5) <= 0.2
        and hi.size >= 2
        and (hi.max() - hi.min()) <= 0.2 * hi.mean()
    )


def _evaluate_friction(p: Mapping[str, Any], results: Results):
    mus = np.array(sorted(p["mu_s"]), float)
    qp = np.array([_crit(results[f"mu{_tag(mu)}"][0], "q_over_p") for mu in mus])
    muc = np.array([_mu_c(x) for x in qp])
    m = {
        "mu_s": mus.tolist(),
        "mu_c": muc.tolist(),
        "crossing": _crossing(mus, muc - mus),
        "a_c": [_crit(results[f"mu{_tag(mu)}"][0], "a") for mu in mus],
        "z_c": [_crit(results[f"mu{_tag(mu)}"][0], "z_bulk") for mu in mus],
    }
    c = evaluate_claim(
        _FRICTION_CLAIMS[0],
        m,
        test=_friction_test,
        note=f"Crossing at mu_s = {m['crossing']:.2f}; mu_c(0) = {muc[0]:.3f}.",
    )
    return [c], [("friction_sweep_2d.png", lambda fig: _draw_friction(fig, m))]


def _draw_friction(fig, m: Mapping[str, Any]) -> None:
    ax = fig.add_subplot(111)
    ax.plot(m["mu_s"], m["mu_c"], "o-", label="mu_c = tan(phi_c)")
    ax.plot([0, max(m["mu_s"])], [0, max(m["mu_s"])], "k:", label="mu_c = mu_s")
    ax.set_xlabel("mu_s")
    ax.set_ylabel("mu_c")
    ax.legend(fontsize=8)


# ---------------------------------------------------------- polydispersity_2d
_POLY_CLAIMS = (
    ClaimSpec(
        "polydispersity_strength",
        "ac",
        "6",
        "A broader size span allows a higher z_max and so a higher shear strength",
        "qualitative",
        measure="Critical q/p and z_max = max z(1 + a/2) over each run's path (the envelope of eq. amax, z_bulk) "
        "of dense biaxial tests at several size spans r_max/r_min (radii distributed uniformly by volume).",
        test="q/p_c and z_max both larger at the broadest span than at the narrowest",
    ),
)


def _poly_runs(p: Mapping[str, Any]) -> list[RunSpec]:
    return [
        RunSpec(
            "polydispersity_2d",
            f"span{_tag(s)}",
            dim=2,
            n=p["n"],
            route="dense",
            mu_s=p["mu_s"],
            compaction_mu=DENSE_COMPACTION_MU,
            size_ratio=s,
            distribution="volume",
            inertial=p["inertial"],
            strain=p["strain"],
            every=_every(p["strain"], p["inertial"], 0.04, p["frames"]),
        )
        for s in p["spans"]
    ]


def _evaluate_poly(p: Mapping[str, Any], results: Results):
    spans = sorted(p["spans"])
    qp, zmax = [], []
    for s in spans:
        res, ser = results[f"span{_tag(s)}"]
        qp.append(_crit(res, "q_over_p"))
        z, a = ser["z_bulk"].to_numpy(float), np.abs(ser["a"].to_numpy(float))
        ok = np.isfinite(z) & np.isfinite(a)
        zmax.append(float(np.max(z[ok] * (1 + a[ok] / 2))) if ok.any() else math.nan)
    m = {"span": spans, "q_over_p_c": qp, "z_max": zmax}
    c = evaluate_claim(
        _POLY_CLAIMS[0], m, test=lambda m: m["q_over_p_c"][-1] > m["q_over_p_c"][0] and m["z_max"][-1] > m["z_max"][0]
    )
    return [c], []


# ------------------------------------------------------------ simple_shear_2d
_SHEAR_CLAIMS = (
    ClaimSpec(
        "dense_peak_loose_monotonic",
        "fig:qp",
        "1",
        "In 2D simple shear the dense sample's q/p peaks before softening to the critical state; the loose one "
        "rises monotonically",
        "qualitative",
        measure="Largest 3-frame running mean of q/p against the critical value, for the dense run and for the "
        "loose run before its critical window; simple shear in a bi-periodic cell at constant normal stress.",
        test="dense peak >= 1.05 x its critical q/p, and loose maximum <= 1.03 x its critical q/p",
    ),
    ClaimSpec(
        "qp_law_simple_shear",
        "qcp",
        "3",
        "q/p = 1/2 (a + a_n + a_t) in the critical state of simple shear",
        "difference",
        tolerance=0.05,
        measure="Relative difference |q/p - 1/2(a + a_n + a_t)| / (q/p) over the critical window, mean of the "
        "dense and loose simple-shear runs (no walls).",
    ),
    ClaimSpec(
        "z_c_simple_shear",
        "fig:az",
        "5",
        "z_c ~ 3.35 in the critical state, measured without walls",
        "value",
        seed=3.35,
        tolerance=0.1,
        measure="z* (force-bearing contacts, rattlers with fewer than 2 contacts removed repeatedly, every "
        "particle of the periodic cell) over the critical window, mean of the dense and loose runs; z_gap in details.",
    ),
    ClaimSpec(
        "sliding_fraction_simple_shear",
        None,
        "3",
        "About 10% of the contacts slide, measured without walls",
        "value",
        seed=0.10,
        tolerance=0.03,
        seed_text="~ 0.10",
        measure=f"Fraction of contacts with |f_t| >= (1 - {SLIDING_TOL:g}) mu_s f_n over the critical window of the "
        "simple-shear runs.",
    ),
)


def _shear_runs(p: Mapping[str, Any]) -> list[RunSpec]:
    return [
        RunSpec(
            "simple_shear_2d",
            route,
            dim=2,
            n=p["n"],
            route=route,
            mu_s=p["mu_s"],
            compaction_mu=cmu,
            inertial=p["inertial"],
            strain=p["strain"],
            every=_every(p["strain"], p["inertial"], 0.04, p["frames"]),
            test="simple_shear",
        )
        for route, cmu in (("dense", DENSE_COMPACTION_MU), ("loose", LOOSE_COMPACTION_MU))
    ]


def _evaluate_shear(p: Mapping[str, Any], results: Results):
    spec = {c.id: c for c in _SHEAR_CLAIMS}
    dres, dser = results["dense"]
    lres, lser = results["loose"]
    both = (dres, lres)
    wnote = _windows_note(dres, lres, p["inertial"])
    out: list[ClaimResult] = []
    dq = dser["q_over_p"].to_numpy(float)
    lq = lser["q_over_p"].to_numpy(float)[: max(lres["window_start"], 1)]
    mono = {
        "dense_peak": _running_max(dq),
        "dense_critical": _crit(dres, "q_over_p"),
        "loose_max_before_window": _running_max(lq),
        "loose_critical": _crit(lres, "q_over_p"),
    }
    out.append(
        evaluate_claim(
            spec["dense_peak_loose_monotonic"],
            mono,
            test=lambda m: (
                m["dense_peak"] >= 1.05 * m["dense_critical"]
                and m["loose_max_before_window"] <= 1.03 * m["loose_critical"]
            ),
            note=wnote,
        )
    )
    rel = [_half_law_difference(r) for r in both]
    out.append(evaluate_claim(spec["qp_law_simple_shear"], float(np.mean(rel)), note=wnote))
    z = {conv: {"dense": _crit(dres, conv), "loose": _crit(lres, conv)} for conv in ("z_bulk", "z_gap")}
    out.append(
        evaluate_claim(
            spec["z_c_simple_shear"],
            float(np.mean([_crit(r, "z_bulk") for r in both])),
            note=wnote + f" Pairs closer than (1 + {NEAR_GAP:g})(r_i + r_j): z_gap in details.",
            details={"conventions": z},
        )
    )
    out.append(
        evaluate_claim(
            spec["sliding_fraction_simple_shear"],
            float(np.mean([_crit(r, "sliding_fraction_tol") for r in both])),
            note=wnote,
        )
    )
    return out, [("simple_shear_2d_qp.png", lambda fig: _draw_shear(fig, dser, lser))]


def _draw_shear(fig, dser, lser) -> None:
    ax = fig.add_subplot(111)
    for s, route, color in ((dser, "dense", "C0"), (lser, "loose", "C1")):
        x = s["shear_strain_test"].to_numpy(float)
        ax.plot(x, s["q_over_p"], color=color, label=f"{route}: q/p")
        ax.plot(x, 0.5 * (s["a"] + s["a_n"] + s["a_t"]), color=color, ls="--", label=f"{route}: (a + a_n + a_t)/2")
    ax.set_xlabel("shear strain")
    ax.set_ylabel("q/p")
    ax.set_title("simple shear, periodic cell (Fig. qp)")
    ax.legend(fontsize=8)


# ---------------------------------------------------------------- adhesion_2d
_ADHESION_CLAIMS = (
    ClaimSpec(
        "adhesion_tensile_direction",
        None,
        "6",
        "Adhesion allows tensile forces mainly along the extension direction",
        "value",
        seed=0.0,
        tolerance=20.0,
        seed_text="0 deg",
        measure="Angle (degrees) between the major principal direction of the tensile contacts' fabric and the "
        "minor principal stress direction (the extension direction), over the critical window of the run with the "
        "strongest adhesion.",
    ),
    ClaimSpec(
        "adhesion_low_fabric",
        None,
        "6",
        "With adhesion the fabric anisotropy is low (partly inhibited) and the strength comes mainly from the "
        "force anisotropy",
        "qualitative",
        measure="a and a_n + a_t over the critical window of biaxial tests at several cohesion numbers eta = "
        "f_c/(sigma_3 <d>).",
        test="a at the largest eta below a at eta = 0, and a_n + a_t at the largest eta above a_n + a_t at eta = 0",
    ),
    ClaimSpec(
        "adhesion_cohesion_c",
        "tau",
        "1, 6",
        "Adhesion's contribution to strength shows mainly as the Coulomb cohesion c",
        "qualitative",
        measure="Mohr-Coulomb fits (granfabric.stress.mohr_coulomb_fit) of the critical states at three confining "
        "stresses sigma_3, with a fixed adhesion force f_c and without adhesion; the state at sigma_3 = s is the run "
        "at eta = f_c/(s <d>) and sigma_3 = 1 with its stresses times s (rigid particles, time step in units of "
        "<d> sqrt(rho/sigma_3): the same test), and enters the fit as the block means of its critical window, so "
        "that the standard errors come from the window's fluctuations.",
        test="c with adhesion exceeds c without by more than twice their combined standard error, and phi_c "
        "differs by less than 3 degrees",
    ),
)


def _adhesion_runs(p: Mapping[str, Any]) -> list[RunSpec]:
    base = {
        "dim": 2,
        "n": p["n"],
        "route": "dense",
        "mu_s": p["mu_s"],
        "compaction_mu": DENSE_COMPACTION_MU,
        "inertial": p["inertial"],
        "strain": p["strain"],
        "every": _every(p["strain"], p["inertial"], 0.04, p["frames"]),
    }
    # every run at sigma_3 = 1: the Mohr-Coulomb states at sigma_3 = s are the runs at eta = f_c / s, scaled
    fcs = (p["fc"], *p.get("fc_more", ()))
    etas = sorted({*p["etas"], *(f / s3 for f in fcs for s3 in p["pressures"])})
    return [RunSpec("adhesion_2d", f"eta{_tag(eta)}_s1", cohesion=eta, pressure=1.0, **base) for eta in etas]


#: Block means per critical window in the adhesion experiment's Mohr-Coulomb fits.
_MC_BLOCKS = 5


def _mc_states(res: dict[str, Any], series, scale: float) -> np.ndarray:
    """The (sigma_1, sigma_3) block means of a run's critical window (Love-Weber p +- q), times ``scale``."""
    start = int(res["window_start"])
    p_, q_ = (series[c].to_numpy(float)[start:] for c in ("p", "q"))
    ok = np.isfinite(p_) & np.isfinite(q_)
    p_, q_ = p_[ok], q_[ok]
    k = max(1, min(_MC_BLOCKS, p_.size))
    return np.array([[pb.mean() + qb.mean(), pb.mean() - qb.mean()] for pb, qb in
                     zip(np.array_split(p_, k), np.array_split(q_, k), strict=True)]) * scale  # fmt: skip


def _evaluate_adhesion(p: Mapping[str, Any], results: Results):
    from ..stress import mohr_coulomb_fit

    spec = {c.id: c for c in _ADHESION_CLAIMS}
    etas = sorted(p["etas"])
    row = {eta: results[f"eta{_tag(eta)}_s1"][0] for eta in etas}
    out: list[ClaimResult] = []
    strongest = row[etas[-1]]
    out.append(
        evaluate_claim(
            spec["adhesion_tensile_direction"],
            _crit(strongest, "tensile_angle_minor"),
            note=f"eta = {etas[-1]:g}; tensile share of contacts {_crit(strongest, 'tensile_fraction'):.3f}.",
            details={f"eta={eta:g}": _crit(r, "tensile_angle_minor") for eta, r in row.items()},
        )
    )
    fab = {
        "eta": etas,
        "a": [_crit(row[e], "a") for e in etas],
        "a_n_plus_a_t": [_crit(row[e], "a_n") + _crit(row[e], "a_t") for e in etas],
        "q_over_p": [_crit(row[e], "q_over_p") for e in etas],
    }
    out.append(
        evaluate_claim(
            spec["adhesion_low_fabric"],
            fab,
            test=lambda m: m["a"][-1] < m["a"][0] and m["a_n_plus_a_t"][-1] > m["a_n_plus_a_t"][0],
        )
    )

    def mc(f):
        # the state at sigma_3 = s: the run at eta = f/s, its stresses times s
        fit = mohr_coulomb_fit(
            np.concatenate([_mc_states(*results[f"eta{_tag(f / s3)}_s1"], s3) for s3 in p["pressures"]])
        )
        return {
            "c": fit.c,
            "c_stderr": fit.c_stderr,
            "phi_deg": math.degrees(fit.phi),
            "phi_stderr_deg": math.degrees(fit.phi_stderr),
            "n_states": fit.n_states,
        }

    fits = {"without": mc(0.0), "with": mc(p["fc"])}
    more = {f"f_c={f:g}": mc(f) for f in p.get("fc_more", ())}
    w, wo = fits["with"], fits["without"]
    scaling = "; ".join(
        f"f_c = {f:g}: c = {r['c']:.3g} +- {r['c_stderr']:.2g}, c <d>/f_c = {r['c'] / f:.2f} +- {r['c_stderr'] / f:.2f}"
        for f, r in ((p["fc"], w), *((float(k[4:]), v) for k, v in more.items()))
    )
    m = {
        "f_c": p["fc"],
        "pressures": list(p["pressures"]),
        **{f"{k}_{lab}": v for lab in fits for k, v in fits[lab].items()},
    }
    out.append(
        evaluate_claim(
            spec["adhesion_cohesion_c"],
            m,
            test=lambda m: (
                (w["c"] - wo["c"]) > 2 * math.hypot(w["c_stderr"], wo["c_stderr"])
                and abs(w["phi_deg"] - wo["phi_deg"]) < 3
            ),
            note=f"c = {w['c']:.3g} +- {w['c_stderr']:.2g} with f_c = {p['fc']:g}, {wo['c']:.3g} +- "
            f"{wo['c_stderr']:.2g} without; c <d>/f_c = {(w['c'] - wo['c']) / p['fc']:.2f}; {_MC_BLOCKS} block "
            "means per state; the states at sigma_3 = 2 and 4 are runs at f_c/sigma_3 scaled (without adhesion "
            f"all three are the one eta = 0 run, so c = 0 up to its blocks' scatter). Scaling with f_c: {scaling}.",
            details=more,
        )
    )
    return out, []


# --------------------------------------------------------- pentagons_vs_disks
#: Margin of the weak-fabric test: the pentagons' a_c must lie this far below the disks'.
WEAK_FABRIC_MARGIN = 0.05

_SHAPE_CLAIMS = (
    ClaimSpec(
        "pentagons_vs_disks_a",
        None,
        "6",
        "The fabric anisotropy of pentagons is weak, while the disks' reaches ~0.3",
        "qualitative",
        measure="Fabric anisotropy of the contact normals a_c (normal frame, edge-edge pairs merged into one contact "
        "at the centre of pressure as Azema et al. count them; granfabric.shapes.shape_statistics) over each run's "
        "stationary window (the critical window of q/p, z* and a, or the last 30% of the frames), for a pentagon "
        "sample (S1-like) and a disk sample (S2-like) of the seed's three sizes, mu = 0.4, frictionless walls; the "
        "branch-frame a_b (fabric of the branch directions) in details.",
        test=f"a_c(pentagons) <= a_c(disks) - {WEAK_FABRIC_MARGIN:g} (normal frame), and a_c(disks) within 0.3 +- 0.1",
    ),
    ClaimSpec(
        "pentagons_vs_disks_force_anisotropy",
        None,
        "6",
        "a_n and a_t of the pentagons are above the disks'",
        "qualitative",
        measure="Normal- and tangential-force anisotropies a_n and a_t in the normal frame (forces along and across "
        "the contact normals, pairs merged) over each run's stationary window; branch-frame a_ln, a_lt in details.",
        test="a_n(pentagons) > a_n(disks) and a_t(pentagons) > a_t(disks), normal frame",
    ),
    ClaimSpec(
        "pentagons_vs_disks_qp",
        None,
        "6",
        "q/p of the pentagons is higher than the disks'",
        "qualitative",
        measure="q/p of the Love-Weber stress (frame-independent) over each run's stationary window.",
        test="q/p(pentagons) > q/p(disks)",
    ),
    ClaimSpec(
        "edge_contacts_strong",
        None,
        "6",
        "Edge-to-edge contacts carry most strong force chains, vertex-to-edge contacts are mostly weak",
        "qualitative",
        measure="Share of the strong network (f_n >= <f_n>, contacts merged) that is edge-edge (double) contacts in "
        "the pentagon run, over its stationary window; the enrichment (that share over the edge-edge share of all "
        "contacts) in the note.",
        test="edge-edge share of the strong network > 0.5",
    ),
)


def _shape_runs(p: Mapping[str, Any]) -> list[RunSpec]:
    return [
        RunSpec(
            "pentagons_vs_disks",
            shape,
            dim=2,
            n=p[f"n_{shape}"],
            route="loose",
            mu_s=p["mu_s"],
            distribution="seed3",
            inertial=p["inertial"],
            strain=p["strain"],
            every=_every(p["strain"], p["inertial"], p["dt"], p["frames"]),
            dt=p["dt"],
            dt_compact=p["dt"],
            shape=shape,
        )
        for shape in ("pentagon", "disk")
    ]


def _weak_fabric_test(m: Mapping[str, Any]) -> bool:
    return bool(m["a_c_pentagons"] <= m["a_c_disks"] - WEAK_FABRIC_MARGIN and abs(m["a_c_disks"] - 0.3) <= 0.1)


def _evaluate_shape(p: Mapping[str, Any], results: Results):
    spec = {c.id: c for c in _SHAPE_CLAIMS}
    pres, pser = results["pentagon"]
    dres, dser = results["disk"]

    def both(col: str) -> dict[str, float]:
        return {f"{col}_pentagons": _crit(pres, col), f"{col}_disks": _crit(dres, col)}

    w = {
        k: ("critical window" if r["critical_window_found"] else "last 30% of the frames (no stationary window)")
        + f" from axial strain {_window_strain(r, s):.3f}"
        for k, r, s in (("pentagons", pres, pser), ("disks", dres, dser))
    }
    wnote = f"Windows: pentagons {w['pentagons']}, disks {w['disks']}; I = {p['inertial']:g}."
    out: list[ClaimResult] = []
    fab = {"a_c_pentagons": _crit(pres, "a_c_normal"), "a_c_disks": _crit(dres, "a_c_normal")}
    out.append(
        evaluate_claim(
            spec["pentagons_vs_disks_a"],
            fab,
            test=_weak_fabric_test,
            note=wnote,
            details={**both("a_b_branch"), **both("a")},
        )
    )
    forces = {
        "a_n_pentagons": _crit(pres, "a_n_normal"),
        "a_n_disks": _crit(dres, "a_n_normal"),
        "a_t_pentagons": _crit(pres, "a_t_normal"),
        "a_t_disks": _crit(dres, "a_t_normal"),
    }
    out.append(
        evaluate_claim(
            spec["pentagons_vs_disks_force_anisotropy"],
            forces,
            test=lambda m: m["a_n_pentagons"] > m["a_n_disks"] and m["a_t_pentagons"] > m["a_t_disks"],
            note=wnote,
            details={**both("a_ln_branch"), **both("a_lt_branch"), **both("a_l_normal")},
        )
    )
    qp = both("q_over_p")
    out.append(
        evaluate_claim(
            spec["pentagons_vs_disks_qp"],
            qp,
            test=lambda m: m["q_over_p_pentagons"] > m["q_over_p_disks"],
            note=wnote,
            details={
                **both("first_order_normal"),
                **both("first_order_branch"),
                **both("solid_fraction"),
                "solid_fraction_0_pentagons": pres["solid_fraction_0"],
                "solid_fraction_0_disks": dres["solid_fraction_0"],
            },
        )
    )
    strong, share = _crit(pres, "edge_edge_share_of_strong"), _crit(pres, "edge_edge_fraction")
    enrich = strong / share if share > 0 else math.nan
    out.append(
        evaluate_claim(
            spec["edge_contacts_strong"],
            {"edge_edge_share_of_strong": strong, "edge_edge_fraction": share},
            test=lambda m: m["edge_edge_share_of_strong"] > 0.5,
            note=wnote
            + f" Enrichment (share of strong / share of all contacts): {enrich:.2f}"
            + (" (over-represented in the strong network)" if enrich > 1 else "")
            + ".",
            details={"enrichment": enrich},
        )
    )
    return out, [("pentagons_vs_disks.png", lambda fig: _draw_shape(fig, pser, dser))]


def _window_strain(res: dict[str, Any], series) -> float:
    """Axial strain at the start of a run's averaging window."""
    if "axial_strain" not in series:
        return math.nan
    return float(series["axial_strain"].iloc[int(res["window_start"])])


def _draw_shape(fig, pser, dser) -> None:
    ax1, ax2 = fig.subplots(1, 2)
    for s, shape, ls in ((pser, "pentagons", "-"), (dser, "disks", "--")):
        e = s["axial_strain"].to_numpy(float)
        ax1.plot(e, s["q_over_p"], ls, color="k", label=f"q/p {shape}")
        for col, lab, color in (("a_c_normal", "a_c", "C0"), ("a_n_normal", "a_n", "C1"), ("a_t_normal", "a_t", "C2")):
            ax2.plot(e, s[col], ls, color=color, label=f"{lab} {shape}")
    ax1.plot(pser["axial_strain"], pser["edge_edge_share_of_strong"], "-", color="C3", label="edge-edge / strong")
    for ax, title in ((ax1, "q/p; pentagons' edge-edge share"), (ax2, "anisotropies (normal frame)")):
        ax.set_xlabel("axial strain")
        ax.set_title(title, fontsize=8)
        ax.legend(fontsize=6)


#: The registry of ``granfabric reproduce``: every experiment by its id (runs, scales, claims, evaluation).
EXPERIMENTS: dict[str, Experiment] = {
    e.id: e
    for e in (
        Experiment(
            "biaxial_2d",
            "Biaxial tests of dense and loose disk packings at two inertial numbers",
            "1, 3, 5, 6",
            _BIAXIAL_CLAIMS,
            {
                "smoke": {"n": 100, "mu_s": 0.5, "strain": 0.15, "inertials": (1e-2, 4e-2), "frames": 25},
                "small": {"n": 500, "mu_s": 0.5, "strain": 0.4, "inertials": (1e-3, 4e-3), "frames": 80},
                "paper": {"n": 5000, "mu_s": 0.5, "strain": 0.5, "inertials": (2.5e-4, 1e-3), "frames": 100},
            },
            {"smoke": 36, "small": 5107, "paper": 255240},
            _biaxial_runs,
            _evaluate_biaxial,
        ),
        Experiment(
            "triaxial_3d",
            'Triaxial test of a dense sphere packing (solver="hybrid")',
            "3",
            _TRIAXIAL_CLAIMS,
            {
                "smoke": {"n": 60, "mu_s": 0.5, "strain": 0.05, "inertial": 1e-2, "frames": 10},
                "small": {"n": 300, "mu_s": 0.5, "strain": 0.2, "inertial": 2e-3, "frames": 50},
                "paper": {"n": 10000, "mu_s": 0.5, "strain": 0.3, "inertial": 2.5e-4, "frames": 100},
            },
            {"smoke": 4, "small": 207, "paper": 82859},  # hybrid solver, measured at load 1.5-2.6 (session 7)
            _triaxial_runs,
            _evaluate_triaxial,
        ),
        Experiment(
            "friction_sweep_2d",
            "Critical-state friction against particle friction (Fig. mus_muc)",
            "3",
            _FRICTION_CLAIMS,
            {
                "smoke": {"n": 80, "mu_s": (0.0, 0.3, 1.0), "strain": 0.12, "inertial": 1e-2, "frames": 20},
                "small": {
                    "n": 400,
                    "mu_s": (0.0, 0.1, 0.2, 0.3, 0.5, 0.7, 1.0),
                    "strain": 0.3,
                    "inertial": 2e-3,
                    "frames": 60,
                },
                "paper": {
                    "n": 5000,
                    "mu_s": (0.0, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6, 0.8, 1.0),
                    "strain": 0.5,
                    "inertial": 2.5e-4,
                    "frames": 100,
                },
            },
            {"smoke": 27, "small": 2394, "paper": 513000},
            _friction_runs,
            _evaluate_friction,
        ),
        Experiment(
            "polydispersity_2d",
            "Shear strength and z_max against the size span",
            "6",
            _POLY_CLAIMS,
            {
                "smoke": {"n": 80, "mu_s": 0.5, "spans": (1.5, 4.0), "strain": 0.12, "inertial": 1e-2, "frames": 20},
                "small": {
                    "n": 400,
                    "mu_s": 0.5,
                    "spans": (1.5, 3.0, 6.0),
                    "strain": 0.3,
                    "inertial": 2e-3,
                    "frames": 60,
                },
                "paper": {
                    "n": 5000,
                    "mu_s": 0.5,
                    "spans": (1.5, 3.0, 6.0, 10.0),
                    "strain": 0.5,
                    "inertial": 2.5e-4,
                    "frames": 100,
                },
            },
            {"smoke": 9, "small": 437, "paper": 97200},
            _poly_runs,
            _evaluate_poly,
        ),
        Experiment(
            "pentagons_vs_disks",
            "Pentagons (S1) against disks (S2): fabric, force anisotropies, q/p and edge-edge contacts",
            "6",
            _SHAPE_CLAIMS,
            {
                "smoke": {
                    "n_pentagon": 80,
                    "n_disk": 80,
                    "mu_s": 0.4,
                    "strain": 0.04,
                    "inertial": 1e-2,
                    "dt": 0.02,
                    "frames": 8,
                },
                "small": {
                    "n_pentagon": 400,
                    "n_disk": 400,
                    "mu_s": 0.4,
                    "strain": 0.2,
                    "inertial": 4e-3,
                    "dt": 0.02,
                    "frames": 40,
                },
                "paper": {
                    "n_pentagon": 14400,
                    "n_disk": 10000,
                    "mu_s": 0.4,
                    "strain": 0.3,
                    "inertial": 1e-3,
                    "dt": 0.02,
                    "frames": 100,
                },
            },
            # smoke 14 s (8.5 + 5.7, --jobs 2, load 2.5-3.2; 104 s with --jobs 1 at load 9, 10 s of CPU in all) and
            # small 2,554 s (1,472 + 1,082, --jobs 2, load 7-10: 218 s of CPU) measured in session 7; paper
            # extrapolated from small (x 36 pentagons and x 25 disks, x 6 steps)
            {"smoke": 14, "small": 2554, "paper": 480252},
            _shape_runs,
            _evaluate_shape,
        ),
        Experiment(
            "adhesion_2d",
            "Adhesion: tensile forces, fabric and the Coulomb cohesion",
            "6",
            _ADHESION_CLAIMS,
            {
                "smoke": {
                    "n": 80,
                    "mu_s": 0.5,
                    "etas": (0.0, 1.0),
                    "fc": 1.0,
                    "pressures": (1.0, 2.0, 4.0),
                    "strain": 0.08,
                    "inertial": 1e-2,
                    "frames": 10,
                },
                "small": {
                    "n": 400,
                    "mu_s": 0.5,
                    "etas": (0.0, 0.25, 0.5, 1.0),
                    "fc": 1.0,
                    "fc_more": (0.5,),
                    "pressures": (1.0, 2.0, 4.0),
                    "strain": 0.2,
                    "inertial": 4e-3,
                    "frames": 40,
                },
                "paper": {
                    "n": 5000,
                    "mu_s": 0.5,
                    "etas": (0.0, 0.125, 0.25, 0.5, 1.0),
                    "fc": 1.0,
                    "fc_more": (0.5,),
                    "pressures": (1.0, 2.0, 4.0),
                    "strain": 0.4,
                    "inertial": 1e-3,
                    "frames": 100,
                },
            },
            # the eta grid of session 6: smoke 104 s and small 4,269 s measured at load 13-18 (the earlier 7-run
            # design took 16 s and 310 s at load 1-6); paper extrapolated from small (x 12.5 particles, x 8 steps)
            {"smoke": 104, "small": 4269, "paper": 426900},
            _adhesion_runs,
            _evaluate_adhesion,
        ),
        Experiment(
            "simple_shear_2d",
            "Simple shear of dense and loose disk packings in a periodic cell (Fig. qp)",
            "1, 3, 5",
            _SHEAR_CLAIMS,
            {
                "smoke": {"n": 80, "mu_s": 0.5, "strain": 0.2, "inertial": 2e-2, "frames": 20},
                "small": {"n": 500, "mu_s": 0.5, "strain": 1.0, "inertial": 4e-3, "frames": 80},
                "paper": {"n": 5000, "mu_s": 0.5, "strain": 2.0, "inertial": 2.5e-4, "frames": 150},
            },
            {"smoke": 21, "small": 1329, "paper": 425160},
            _shear_runs,
            _evaluate_shear,
        ),
    )
}


def experiment(eid: str) -> Experiment:
    """The experiment with id ``eid``.

    Raises
    ------
    OptionError
        An unknown id (the message lists the known ones).
    """
    from ..errors import check_choice

    check_choice("experiment", eid, tuple(EXPERIMENTS))
    return EXPERIMENTS[eid]
