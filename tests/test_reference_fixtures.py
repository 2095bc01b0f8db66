"""The simulator fixtures of reference_data/ against the simulators' own numbers.

Two kinds of test:

* always: the independent numpy check scripts shipped beside the fixtures
  (``reference_data/<simulator>/check_*.py``, which share no code with granfabric) recompute the
  Love-Weber stress from the committed full-precision files and must meet the simulator's own
  stress within 1e-6 relative;
* ``simulator``-marked, and only where the binary is installed: one case per simulator is
  regenerated from scratch into a temporary folder (``GF_FIXTURE_OUT``) and must reproduce the
  committed snapshot (the inputs are deterministic: fixed seeds, one thread).
"""

import contextlib
import gzip
import importlib.util
import io
import json
import math
import os
import pathlib
import shutil
import subprocess

import pytest

REF = pathlib.Path(__file__).resolve().parents[1] / "reference_data"

CHECKS = [
    ("lammps", "check_shear3d_triclinic"),
    ("lammps", "check_biax2d"),
    ("liggghts", "check_oedo3d_walls"),
    ("yade", "check_peri3d_shear"),
    ("yade", "check_walls3d_triax"),
]


def _load(folder, name):
    spec = importlib.util.spec_from_file_location(f"_gf_ref_{folder}_{name}", REF / folder / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.mark.parametrize(("folder", "name"), CHECKS)
def test_independent_check_meets_the_simulator_stress(folder, name):
    module = _load(folder, name)
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        status = module.main()
    result = [ln for ln in buf.getvalue().splitlines() if ln.startswith("RESULT")]
    assert status == 0, buf.getvalue()
    assert len(result) == 1
    assert float(result[0].rsplit("=", 1)[1]) < 1e-6


def _numbers_close(a, b, path="", rtol=1e-9):
    """Compare two JSON trees: same keys and strings, numbers within rtol of each other."""
    if isinstance(a, dict):
        assert isinstance(b, dict) and set(a) == set(b), (path, sorted(set(a) ^ set(b)))
        for k in a:
            _numbers_close(a[k], b[k], f"{path}.{k}", rtol)
    elif isinstance(a, list):
        assert isinstance(b, list) and len(a) == len(b), path
        for k, (x, y) in enumerate(zip(a, b, strict=False)):
            _numbers_close(x, y, f"{path}[{k}]", rtol)
    elif isinstance(a, (int, float)) and not isinstance(a, bool):
        assert isinstance(b, (int, float)), path
        assert math.isclose(a, b, rel_tol=rtol, abs_tol=1e-300) or (math.isnan(a) and math.isnan(b)), (path, a, b)
    else:
        assert a == b, (path, a, b)


def _gunzip(path):
    with gzip.open(path, "rb") as fh:
        return fh.read()


def _regenerate(folder, tmp_path, *cases):
    env = dict(os.environ, GF_FIXTURE_OUT=str(tmp_path))
    subprocess.run(
        ["sh", str(REF / folder / "generate.sh"), *cases],
        check=True,
        env=env,
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        timeout=900,
    )


def _compare(folder, tmp_path, case, data_files):
    new = json.loads((tmp_path / f"{case}.expected.json").read_text())
    old = json.loads((REF / folder / f"{case}.expected.json").read_text())
    _numbers_close(new, old)
    same = [name for name in data_files if _gunzip(tmp_path / name) == _gunzip(REF / folder / name)]
    return same


@pytest.mark.simulator
@pytest.mark.skipif(shutil.which("lmp") is None, reason="LAMMPS (lmp) is not installed")
def test_lammps_regenerates_shear3d_triclinic(tmp_path):
    _regenerate("lammps", tmp_path, "shear3d_triclinic")
    files = ["shear3d_triclinic.atoms_full.dump.gz", "shear3d_triclinic.contacts_full.dump.gz"]
    assert _compare("lammps", tmp_path, "shear3d_triclinic", files) == files  # byte-identical snapshot


@pytest.mark.simulator
@pytest.mark.skipif(shutil.which("liggghts") is None, reason="LIGGGHTS is not installed")
def test_liggghts_regenerates_oedo3d_walls(tmp_path):
    _regenerate("liggghts", tmp_path)
    files = ["oedo3d_walls.atoms_full.dump.gz", "oedo3d_walls.contacts_full.dump.gz", "oedo3d_walls.walls_full.dump.gz"]
    assert _compare("liggghts", tmp_path, "oedo3d_walls", files) == files  # byte-identical snapshot


@pytest.mark.simulator
@pytest.mark.skipif(shutil.which("yade") is None, reason="YADE is not installed")
def test_yade_regenerates_walls3d_triax(tmp_path):
    _regenerate("yade", tmp_path, "walls3d_triax")
    files = ["walls3d_triax.interactions.txt.gz", "walls3d_triax.bodies.txt.gz"]
    assert _compare("yade", tmp_path, "walls3d_triax", files) == files  # byte-identical snapshot
