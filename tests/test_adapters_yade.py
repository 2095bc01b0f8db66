"""YADE reader on files YADE 2023.02a wrote (reference_data/yade; conventions in its README)."""

import gzip
import json
import pathlib

import numpy as np
import pytest
from granfabric.adapters import yade

from granfabric import FormatError
from granfabric.contacts import Cell
from granfabric.errors import MissingFieldError
from granfabric.fabric import fabric_tensor
from granfabric.io import detect_format, read
from granfabric.networks import coordination
from granfabric.stress import love_weber_stress

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "yade"
CASES = ("peri3d_shear", "walls3d_triax")


def exp(case):
    return json.loads((DATA / f"{case}.expected.json").read_text())


def f(case, what):
    return str(DATA / f"{case}.{what}")


def rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.abs(a - b).max() / np.abs(b).max())


def yade_stress(case):
    """GetStress with the volume of the comparison (cell volume, or the box between the walls)."""
    e = exp(case)
    return np.array(e["getStress"] if case == "peri3d_shear" else e["getStress_box_volume"])


def full(case, **kw):
    if case == "walls3d_triax":
        kw.setdefault("volume", "walls")
    return read(f(case, "interactions.txt.gz"), bodies=f(case, "bodies.txt.gz"), **kw)


# ------------------------------------------------------------ full precision
def test_periodic_stress_fabric_coordination_equal_yade():
    e = exp("peri3d_shear")
    fr = full("peri3d_shear")
    assert fr.step == e["iter"] and len(fr.contacts) == e["ninteractions_real"] and fr.wall_contacts is None
    assert np.allclose(fr.cell.matrix, np.array(e["hSize"]).T, rtol=0, atol=0)  # rows = columns of hSize
    assert fr.volume == pytest.approx(e["volume"], rel=1e-15)
    sigma = love_weber_stress(fr.contacts)
    G = yade_stress("peri3d_shear")
    assert rel(sigma, -G.T) < 1e-12
    assert rel(sigma, -G) > 1e-5  # the index order is visible in the sheared sample
    assert rel(fabric_tensor(fr.contacts), e["fabricTensor"][0]) < 1e-12
    assert coordination(fr).z_geometric == pytest.approx(e["avgNumInteractions"], rel=1e-15)


def test_periodic_branch_vectors_use_cell_dist():
    fr = full("peri3d_shear")
    cs = fr.contacts
    radius = dict(zip(fr.particles.ids.tolist(), fr.particles.radius.tolist(), strict=False))
    r12 = np.array([radius[a] + radius[b] for a, b in zip(cs.id1.tolist(), cs.id2.tolist(), strict=False)])
    # overlapping (|l| < r1 + r2) by a few per cent at most; without cellDist 241 would be off by ~17 mm
    assert (cs.branch_length < r12).all() and (cs.branch_length > 0.95 * r12).all()
    assert (np.abs(cs.branch) < 0.5 * fr.cell.matrix.diagonal().min()).all()
    assert np.abs(cs.branch / cs.branch_length[:, None] - cs.normal).max() < 1e-4


def test_walls_yade_view_equals_getstress_fabric_avgnuminteractions():
    e = exp("walls3d_triax")
    fr = full("walls3d_triax", walls_as_bodies=True)
    assert len(fr.contacts) == e["ninteractions_real"] and len(fr.particles) == e["nbodies"]
    assert fr.volume == pytest.approx(e["box_volume"], rel=1e-14)
    assert rel(love_weber_stress(fr.contacts), -yade_stress("walls3d_triax").T) < 1e-12
    aabb = float(np.prod(e["aabbDim"]))
    assert rel(love_weber_stress(fr.contacts, volume=aabb), -np.array(e["getStress_default_volume"]).T) < 1e-12
    assert rel(fabric_tensor(fr.contacts), e["fabricTensor"][0]) < 1e-12
    assert coordination(fr).z_geometric == pytest.approx(e["avgNumInteractions"], rel=1e-15)


def test_walls_apart_wall_contacts_and_walls():
    e = exp("walls3d_triax")
    fr = full("walls3d_triax")
    assert len(fr.contacts) == e["ninteractions_real_sphere_sphere"]
    wc = fr.wall_contacts
    assert len(wc) == e["ninteractions_real"] - e["ninteractions_real_sphere_sphere"]
    assert set(np.unique(wc.wall).tolist()) == set(e["wall_ids"])
    # walls: face centres, inward normals, force by the spheres on each wall = YADE's force on the wall body
    assert np.array_equal(fr.walls.point, np.array(e["wall_pos"]))
    bodies = yade.read_bodies(f("walls3d_triax", "bodies.txt.gz")).metadata["walls"]
    assert rel(fr.walls.force, [bodies[i][2] for i in e["wall_ids"]]) < 1e-12
    centre = fr.walls.point.mean(axis=0)
    assert (np.einsum("ij,ij->i", fr.walls.normal, centre - fr.walls.point) > 0).all()
    # the spheres push every wall outwards: the force on the wall is along -normal of the wall
    walln = dict(zip(e["wall_ids"], fr.walls.normal, strict=False))
    assert all(np.dot(wc.force[k], walln[w]) < 0 for k, w in enumerate(wc.wall.tolist()))
    # YADE's choice (branch to the wall's State.pos) reproduces getStress exactly ...
    yv = full("walls3d_triax", wall_branch="wall_position")
    sig_y = love_weber_stress(yv.contacts, wall_contacts=yv.wall_contacts)
    assert rel(sig_y, -yade_stress("walls3d_triax").T) < 1e-12
    # ... the contact-point branch gives the stress of the volume between the walls (README: 0.1-0.4 %)
    sig = love_weber_stress(fr.contacts, wall_contacts=wc)
    assert np.allclose(np.diag(sig), [100284, 181825, 100199], rtol=1e-5)
    assert np.allclose(np.diag(sig), np.diag(sig_y), rtol=5e-3)
    # the wall layer matters: the sphere-sphere part alone is 12 % short
    assert love_weber_stress(fr.contacts)[1, 1] < 0.9 * sig[1, 1]


def test_aperiodic_volume_is_the_callers():
    fr = read(f("walls3d_triax", "interactions.txt.gz"))
    assert fr.contacts.volume is None and fr.particles is None
    with pytest.raises(MissingFieldError, match="volume"):
        love_weber_stress(fr.contacts)
    assert read(f("walls3d_triax", "interactions.txt.gz"), volume=2.0).volume == 2.0
    with pytest.raises(FormatError, match="periodic cell's volume"):
        read(f("peri3d_shear", "interactions.txt.gz"), volume=1.0)
    with pytest.raises(FormatError, match="periodic scene"):
        read(f("peri3d_shear", "interactions.txt.gz"), volume="walls")


# --------------------------------------------------------- YADE's exporters
@pytest.mark.parametrize("case", CASES)
def test_export_text_and_textext(case):
    ref = yade.read_bodies(f(case, "bodies.txt.gz")).particles
    first = 6 if case == "walls3d_triax" else 0
    for what, kw in (("export_text.txt.gz", {"first_id": first}), ("export_textExt.txt.gz", {})):
        fr = read(f(case, what), **kw)
        p = fr.particles
        assert np.array_equal(p.ids, ref.ids)
        assert rel(p.position, ref.position) < 5e-6 and rel(p.radius, ref.radius) < 5e-6  # 6 digits, unwrapped
        with pytest.raises(MissingFieldError, match="force"):
            love_weber_stress(fr.contacts, volume=1.0)
    assert rel(read(f(case, "export_textExt.txt.gz")).particles.velocity, ref.velocity) < 5e-6


@pytest.mark.parametrize("case", CASES)
def test_vtk_interactions_match_yade_to_six_digits(case):
    e = exp(case)
    kw = {}
    if case == "peri3d_shear":
        kw["cell"] = f(case, "vtk-periCell-00000001.vtk.gz")
    else:
        kw.update(
            wall_positions=dict(zip(e["wall_ids"], e["wall_pos"], strict=False)),
            volume=e["box_volume"],
            wall_branch="wall_position",
        )
    fr = read(f(case, "vtk-intrs-00000000.vtk.gz"), spheres=f(case, "vtk-spheres-00000000.vtk.gz"), **kw)
    ref = full(case)
    # ids found by position are those of the full table (same order in both files)
    assert np.array_equal(fr.contacts.id1, ref.contacts.id1) and np.array_equal(fr.contacts.id2, ref.contacts.id2)
    sigma = love_weber_stress(fr.contacts, wall_contacts=fr.wall_contacts)
    assert rel(sigma, -yade_stress(case).T) < 3e-6  # 6 significant digits (and the cell volume from them)
    if case == "walls3d_triax":
        allc = full(case, walls_as_bodies=True)
        assert np.array_equal(fr.wall_contacts.particle, ref.wall_contacts.particle)
        assert len(fr.contacts) + len(fr.wall_contacts) == len(allc.contacts)
    else:
        assert fr.volume == pytest.approx(e["volume"], rel=3e-6)
        # n = l/|l| from 6-digit points: fabric to the one-step lag and the precision
        assert rel(fabric_tensor(fr.contacts), e["fabricTensor"][0]) < 1e-4
        assert coordination(fr).z_geometric == pytest.approx(e["avgNumInteractions"], rel=1e-15)


def test_vtk_needs_ids_cell_and_contact_points():
    with pytest.raises(MissingFieldError, match=r"id1, id2.*spheres="):
        read(f("peri3d_shear", "vtk-intrs-00000000.vtk.gz"))
    with pytest.raises(FormatError, match=r"matches no sphere.*pass cell="):
        read(f("peri3d_shear", "vtk-intrs-00000000.vtk.gz"), spheres=f("peri3d_shear", "vtk-spheres-00000000.vtk.gz"))
    with pytest.raises(FormatError, match="wall_positions="):
        read(f("walls3d_triax", "vtk-intrs-00000000.vtk.gz"), spheres=f("walls3d_triax", "vtk-spheres-00000000.vtk.gz"))
    e = exp("walls3d_triax")
    fr = read(
        f("walls3d_triax", "vtk-intrs-00000000.vtk.gz"),
        spheres=f("walls3d_triax", "vtk-spheres-00000000.vtk.gz"),
        wall_positions=dict(zip(e["wall_ids"], e["wall_pos"], strict=False)),
        volume=e["box_volume"],
    )
    with pytest.raises(MissingFieldError, match="branch"):
        love_weber_stress(fr.contacts, wall_contacts=fr.wall_contacts)


@pytest.mark.parametrize("case", CASES)
def test_vtk_spheres_and_vtu_are_wrapped(case):
    ref = yade.read_bodies(f(case, "bodies.txt.gz")).particles
    x = ref.position
    if case == "peri3d_shear":
        cell = yade.read_interactions(f(case, "interactions.txt.gz")).cell
        s = x @ np.linalg.inv(cell.matrix)
        x = (s - np.floor(s)) @ cell.matrix
    vtk = read(f(case, "vtk-spheres-00000000.vtk.gz")).particles
    assert np.array_equal(vtk.ids, ref.ids) and np.abs(vtk.position - x).max() < 5e-6 * np.abs(x).max()
    pytest.importorskip("meshio")
    vtu_path = next(DATA.glob(f"{case}.vtkrec-spheres.*.vtu.gz"))
    assert detect_format(vtu_path) == "yade" and yade.kind_of(vtu_path) == "yade-vtu"
    vtu = read(vtu_path).particles
    assert np.array_equal(vtu.ids, ref.ids) and np.array_equal(vtu.radius, ref.radius)
    assert np.abs(vtu.position - x).max() < 1e-7 * np.abs(x).max()  # Float32 points


def test_periodic_cell_vtk():
    c = yade.read_periodic_cell(f("peri3d_shear", "vtk-periCell-00000001.vtk.gz"))
    assert rel(c.matrix, np.array(exp("peri3d_shear")["hSize"]).T) < 5e-6


def test_detection():
    for name, kind in (
        ("interactions.txt.gz", "yade-interactions"),
        ("bodies.txt.gz", "yade-interactions"),
        ("export_text.txt.gz", "yade-text"),
        ("export_textExt.txt.gz", "yade-text"),
        ("vtk-spheres-00000000.vtk.gz", "yade-vtk"),
    ):
        assert detect_format(f("peri3d_shear", name)) == "yade"
        assert yade.kind_of(f("peri3d_shear", name)) == kind
    fr = read(f("peri3d_shear", "interactions.txt.gz"), "yade-interactions")
    assert len(fr.contacts) == 1343
    b = read(f("peri3d_shear", "bodies.txt.gz"))
    assert len(b.particles) == 600 and len(b.contacts) == 0


# ---------------------------------------------------------------- bad input
def _lines(case, what):
    return gzip.decompress(pathlib.Path(f(case, what)).read_bytes()).decode().splitlines()


def _write(tmp_path, lines, name="bad.interactions.txt"):
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n")
    return str(p)


def _first_row(lines):
    return next(k for k, ln in enumerate(lines) if not ln.startswith("#"))


def test_truncated_file(tmp_path):
    lines = _lines("peri3d_shear", "interactions.txt.gz")
    k = _first_row(lines) + 10
    cut = lines[: k + 1]
    cut[-1] = " ".join(cut[-1].split()[:12])
    p = _write(tmp_path, cut)
    with pytest.raises(FormatError, match=rf"bad.interactions.txt, line {k + 1}, column 'ny': truncated line") as ei:
        read(p)
    assert ei.value.line == k + 1 and ei.value.path == p
    raw = gzip.decompress(pathlib.Path(f("peri3d_shear", "interactions.txt.gz")).read_bytes())
    gz = tmp_path / "cut.interactions.txt.gz"
    gz.write_bytes(gzip.compress(raw)[:-2000])
    with pytest.raises(FormatError, match=r"cut.interactions.txt.gz, line \d+: corrupt or truncated gzip"):
        read(str(gz), "yade-interactions")


def test_missing_column(tmp_path):
    lines = _lines("peri3d_shear", "interactions.txt.gz")
    k = next(i for i, ln in enumerate(lines) if ln.startswith("# columns:"))
    lines[k] = lines[k].replace(" fsx fsy fsz", "")
    with pytest.raises(FormatError, match=rf"line {k + 1}: wrong columns; missing fsx fsy fsz"):
        read(_write(tmp_path, lines))


def test_unknown_body_id(tmp_path):
    lines = _lines("peri3d_shear", "interactions.txt.gz")
    k = _first_row(lines) + 3
    row = lines[k].split()
    row[1] = "9999"
    lines[k] = " ".join(row)
    with pytest.raises(FormatError, match=rf"line {k + 1}, column 'id2': unknown body id 9999: not in the bodies"):
        read(_write(tmp_path, lines), bodies=f("peri3d_shear", "bodies.txt.gz"))
    row[1] = "3.5"
    lines[k] = " ".join(row)
    with pytest.raises(FormatError, match=rf"line {k + 1}, column 'id2': 3.5 is not an integer"):
        read(_write(tmp_path, lines))


def test_nan_and_non_numeric(tmp_path):
    lines = _lines("walls3d_triax", "interactions.txt.gz")
    k = _first_row(lines) + 20
    row = lines[k].split()
    row[14] = "nan"
    lines[k] = " ".join(row)
    with pytest.raises(FormatError, match=rf"line {k + 1}, column 'fnx': non-finite value 'nan'"):
        read(_write(tmp_path, lines))
    row[14] = "1.0x"
    lines[k] = " ".join(row)
    with pytest.raises(FormatError, match=rf"line {k + 1}, column 'fnx': non-numeric value '1.0x'"):
        read(_write(tmp_path, lines))


def test_gzip_garbage(tmp_path):
    p = tmp_path / "garbage.interactions.txt.gz"
    p.write_bytes(b"\x1f\x8b\x08\x00" + bytes(range(200)))
    with pytest.raises(FormatError, match=r"garbage.interactions.txt.gz, line 1: corrupt or truncated gzip"):
        yade.read_interactions(str(p))
    for reader in (yade.read_text, yade.read_vtk, yade.read_bodies):
        with pytest.raises(FormatError, match="line 1: corrupt"):
            reader(str(p))


def test_duplicate_wrong_step_and_other_errors(tmp_path):
    lines = _lines("peri3d_shear", "interactions.txt.gz")
    k = _first_row(lines)
    dup = [*lines, lines[k]]
    with pytest.raises(FormatError, match=rf"line {len(dup)}, column 'id1': interaction \d+-\d+ appears twice"):
        read(_write(tmp_path, dup))
    other = [ln.replace("# iter: 95282", "# iter: 5") for ln in lines]
    with pytest.raises(FormatError, match="bodies file is of iteration 95282, the interactions of 5"):
        read(_write(tmp_path, other), bodies=f("peri3d_shear", "bodies.txt.gz"))
    vol = [ln if not ln.startswith("# volume:") else "# volume: 1.0" for ln in lines]
    with pytest.raises(FormatError, match=r"disagrees with \|det hSize\|"):
        read(_write(tmp_path, vol))
    with pytest.raises(FormatError, match="export_bodies table; pass the interactions file first"):
        yade.read_interactions(f("peri3d_shear", "bodies.txt.gz"))
    t = _lines("peri3d_shear", "export_text.txt.gz")
    t[5] = t[5] + "\t1.0"
    with pytest.raises(FormatError, match=r"line 6: too many values: 5"):
        yade.read_text(_write(tmp_path, t, "bad.txt"))
    v = _lines("peri3d_shear", "vtk-spheres-00000000.vtk.gz")
    with pytest.raises(FormatError, match=r"file ends inside radius"):
        yade.read_vtk(_write(tmp_path, v[:700], "bad.vtk"))
    v[10] = "0.001 abc 0.002"
    with pytest.raises(FormatError, match=r"bad.vtk, line 11, column 'POINTS': non-numeric value 'abc'"):
        yade.read_vtk(_write(tmp_path, v, "bad.vtk"))
    assert isinstance(yade.read_periodic_cell(f("peri3d_shear", "vtk-periCell-00000001.vtk.gz")), Cell)


def test_vtu_without_meshio_names_the_extra(monkeypatch):
    import builtins

    real = builtins.__import__

    def no_meshio(name, *a, **k):
        if name == "meshio":
            raise ImportError("no meshio")
        return real(name, *a, **k)

    monkeypatch.setattr(builtins, "__import__", no_meshio)
    with pytest.raises(ImportError, match=r"granfabric\[vtk\]"):
        yade.read_vtu(next(DATA.glob("peri3d_shear.vtkrec-spheres.*.vtu.gz")))


# ---------------------------------------------------- mutation property test
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402


def independent_parse(text):
    """A naive parse of a yade_export table sharing nothing with the adapter: l, f per row."""
    rows = [ln.split() for ln in text.splitlines() if ln and not ln.startswith("#")]
    h = [[float(v) for v in ln.split(":")[1].split()] for ln in text.splitlines() if ln.startswith("# hSize row")]
    a = np.array([[float(v) for v in r] for r in rows])
    return a[:, 5:8] + a[:, 8:11] @ np.array(h).T - a[:, 2:5], a[:, 14:17] + a[:, 17:20]


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    row=st.integers(0, 40),
    col=st.integers(0, 25),
    token=st.one_of(
        st.floats(allow_nan=True, allow_infinity=True).map(repr),
        st.integers(-3, 700).map(str),
        st.text("0123456789.e-+x ", max_size=6),
    ),
)
def test_mutated_real_table_raises_or_matches_independent_parse(tmp_path, row, col, token):
    lines = _lines("peri3d_shear", "interactions.txt.gz")
    k0 = _first_row(lines)
    keep = lines[: k0 + 41]
    words = keep[k0 + row].split()
    words[col] = token
    keep[k0 + row] = " ".join(words)
    path = _write(tmp_path, keep, "mut.interactions.txt")
    try:
        fr = yade.read_interactions(path)
    except FormatError:
        return
    branch, force = independent_parse(pathlib.Path(path).read_text())
    np.testing.assert_array_equal(fr.contacts.branch, branch)
    np.testing.assert_array_equal(fr.contacts.force, force)


def test_sphere_only_files_refuse_contact_quantities():
    """A file without interactions gives 'contacts unknown', not a coordination number of zero."""
    from granfabric import networks
    from granfabric.errors import MissingFieldError
    from granfabric.io import read

    fr = read(DATA / "peri3d_shear.export_text.txt.gz")
    assert not fr.contacts_known and len(fr.particles) == 600
    with pytest.raises(MissingFieldError, match="'contacts': coordination needs it"):
        networks.coordination(fr)


def test_bad_options_are_option_errors():
    from granfabric.errors import OptionError

    inter, bodies = f("walls3d_triax", "interactions.txt.gz"), f("walls3d_triax", "bodies.txt.gz")
    with pytest.raises(OptionError, match=r"wall_branch must be one of 'contact_point', 'wall_position'; got 'x'"):
        read(inter, bodies=bodies, wall_branch="x")
    with pytest.raises(OptionError, match=r"volume must be a number or 'walls'; got 'box'"):
        yade.read_interactions(inter, bodies, volume="box")
    vtk = f("walls3d_triax", "vtk-intrs-00000000.vtk.gz")
    with pytest.raises(
        OptionError, match=r"wall_branch must be one of None, 'wall_position' \(no contact points in VTK\); got 'cont"
    ):
        yade.read_vtk(vtk, spheres=f("walls3d_triax", "vtk-spheres-00000000.vtk.gz"), wall_branch="contact_point")
