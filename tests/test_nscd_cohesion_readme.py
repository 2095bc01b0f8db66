"""The README's Adhesion measurement is generated from the committed output of benchmarks/cohesion_study.py."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
REL = "reference_data/nscd/cohesion_grid_2000"

_spec = importlib.util.spec_from_file_location("cohesion_study", ROOT / "benchmarks" / "cohesion_study.py")
S = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(S)


def _committed():
    data = json.loads((ROOT / f"{REL}.json").read_text())
    scaling = json.loads((ROOT / "reference_data/nscd/cohesion_scaling.json").read_text())
    return data, scaling


def test_the_readme_block_equals_the_committed_output():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    data, scaling = _committed()
    i = readme.index(S.README_BEGIN)
    j = readme.index(S.README_END) + len(S.README_END)
    assert readme[i:j] == S.readme_section(data, scaling, REL), (
        "README.md's Adhesion block is stale: run python benchmarks/cohesion_study.py readme --name cohesion_grid_2000"
    )
    for fig in ("mohr_coulomb", "eta"):
        assert (ROOT / f"{REL}_{fig}.png").stat().st_size > 1000


def test_the_committed_fits_follow_from_the_committed_block_states():
    """Each Mohr-Coulomb row is the fit of its runs' block means times their stress factors (no hand edits)."""
    import numpy as np

    from granfabric.stress import mohr_coulomb_fit

    data, _ = _committed()
    assert data["mohr_coulomb"]
    for f in data["mohr_coulomb"]:
        pts = np.concatenate(
            [np.asarray(data["runs"][c]["blocks"]) * k for c, k in zip(f["cases"], f["stress_scale"], strict=True)]
        )
        fit = mohr_coulomb_fit(pts)
        assert fit.n_states == f["n_states"] == sum(f["blocks_per_state"])
        assert np.isclose(fit.c, f["c"], rtol=1e-12, atol=1e-15)
        assert np.isclose(fit.c_stderr, f["c_stderr"], rtol=1e-12)
        assert np.isclose(np.degrees(fit.phi), f["phi_deg"], rtol=1e-12)
        assert f["c_resolved"] == bool(abs(fit.c) > 2 * fit.c_stderr)
        # each state at sigma3 = s is a run at eta = f_c / (s <d>), sheared at sigma3 = s / k
        for s3, c, k in zip(f["sigma3"], f["cases"], f["stress_scale"], strict=True):
            run = data["runs"][c]
            assert np.isclose(run["eta"], f["f_c"] / f["d_mean"] / s3) and np.isclose(run["sigma3"] * k, s3)
