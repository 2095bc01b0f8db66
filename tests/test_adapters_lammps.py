"""LAMMPS reader on files the real simulator wrote (reference_data/lammps), and on broken copies."""

import gzip
import json
import pathlib

import numpy as np
import pytest
from granfabric.adapters import _table, lammps
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from granfabric import FormatError
from granfabric.fabric import fabric_tensor
from granfabric.io import detect_format, iter_frames, read
from granfabric.stress import love_weber_stress

DATA = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"
CASES = ["shear3d_triclinic", "biax2d"]
COMP = ("xx", "yy", "zz", "xy", "xz", "yz")
IJ = {"xx": (0, 0), "yy": (1, 1), "zz": (2, 2), "xy": (0, 1), "xz": (0, 2), "yz": (1, 2)}


def files(case, tag):
    return DATA / f"{case}.atoms_{tag}.dump.gz", DATA / f"{case}.contacts_{tag}.dump.gz"


def expected(case):
    return json.loads((DATA / f"{case}.expected.json").read_text())


def rel_stress_error(sigma, P, dim):
    """Max difference to compute pressure NULL virial, branch index first, relative to the pressure."""
    diffs = [sigma[IJ[k]] - P[k] for k in COMP if max(IJ[k]) < dim]
    return max(abs(d) for d in diffs) / abs(P["scalar"])


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("tag, tol", [("full", 1e-12), ("6digit", 2e-6)])
def test_stress_equals_lammps_virial_pressure(case, tag, tol):
    exp = expected(case)
    fr = read(*files(case, tag)[:1], contacts=files(case, tag)[1])
    assert fr.dim == exp["dimension"] and fr.step == exp["step"]
    assert fr.volume == pytest.approx(exp["volume"], rel=1e-12)
    assert rel_stress_error(love_weber_stress(fr.contacts), exp["pressure_virial"], fr.dim) < tol


@pytest.mark.parametrize("case", CASES)
def test_fabric_equals_lammps_compute_fabric(case):
    """Compute fabric contact = 15/2 (F - I/3) in 3D (with 2D frames LAMMPS still uses 3D factors)."""
    exp = expected(case)
    fr = read(files(case, "full")[0], contacts=files(case, "full")[1])
    F = np.zeros((3, 3))
    F[: fr.dim, : fr.dim] = fabric_tensor(fr.contacts)
    A = 7.5 * (F - np.eye(3) / 3)
    ours = np.array([A[IJ[k]] for k in COMP])
    np.testing.assert_allclose(ours, exp["fabric"]["contact"], atol=1e-12)


def test_coordination_number_matches_contact_atom():
    exp = expected("shear3d_triclinic")
    fr = read(files("shear3d_triclinic", "full")[0], contacts=files("shear3d_triclinic", "full")[1])
    assert 2 * len(fr.contacts) == exp["contact_atom_sum"]


def test_multi_frame_iteration_matches_pressure_log():
    rows = np.loadtxt(DATA / "shear3d_triclinic.frames_pressure.txt", comments="#")
    frames = list(
        iter_frames(
            DATA / "shear3d_triclinic.atoms_frames.dump.gz", contacts=DATA / "shear3d_triclinic.contacts_frames.dump.gz"
        )
    )
    assert [f.step for f in frames] == [int(r[0]) for r in rows]
    for fr, r in zip(frames, rows, strict=False):
        s = love_weber_stress(fr.contacts)
        P = dict(zip(COMP, r[1:7], strict=False))
        P["scalar"] = np.trace(s) / 3
        # these dumps have 6 significant digits and mid-run (half-step) damping forces
        assert rel_stress_error(s, P, 3) < 1e-4


def test_detection_and_2d_rule():
    a, c = files("biax2d", "full")
    assert detect_format(a) == "lammps-dump"
    fr = read(a, contacts=c)
    assert fr.dim == 2 and fr.metadata["dim_rule"] == "z constant"
    assert fr.volume == pytest.approx(expected("biax2d")["volume"])
    fr3 = read(a, contacts=c, dim=3)
    assert fr3.dim == 3


def test_triclinic_branch_vectors_cross_the_boundary():
    fr = read(*files("shear3d_triclinic", "full")[:1], contacts=files("shear3d_triclinic", "full")[1])
    # every branch vector is a contact distance (< 1.4 diameters), not a box length
    assert fr.contacts.branch_length.max() < 1.45
    p = fr.particles
    raw = p.position[p.index_of(fr.contacts.id2)] - p.position[p.index_of(fr.contacts.id1)]
    assert (np.linalg.norm(raw, axis=1) > 5).sum() > 50  # many contacts do cross the periodic boundary


# ------------------------------------------------------------------ bad input
@pytest.fixture(params=["pandas", "compiled"])
def parser(request, monkeypatch):
    """Run a test through pandas' parser, or through the compiled one.

    The compiled one with a tiny read buffer (rows split across reads) and
    three threads (pieces parsed at once, then placed).
    """
    if request.param == "compiled":
        monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0)
        monkeypatch.setattr(_table, "CHUNK", 256)
        monkeypatch.setattr(_table, "MIN_PIECE", 40)
        monkeypatch.setattr(lammps, "PARSE_THREADS", 3)
    else:
        monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 1 << 62)
    return request.param


def unpacked(tmp_path, case="shear3d_triclinic", tag="full"):
    out = []
    for src in files(case, tag):
        dst = tmp_path / src.name.replace(".gz", "")
        dst.write_bytes(gzip.decompress(src.read_bytes()))
        out.append(dst)
    return out


def edit_line(path, lineno, new):
    lines = path.read_text().splitlines(keepends=True)
    lines[lineno - 1] = new
    path.write_text("".join(lines))


def test_truncated_frame(tmp_path, parser):
    a, c = unpacked(tmp_path)
    lines = c.read_text().splitlines(keepends=True)
    c.write_text("".join(lines[:100]))
    with pytest.raises(FormatError, match=r"line 101: frame at timestep 162000 is truncated: 91 of 1996 rows"):
        read(a, contacts=c)


def test_bad_value_names_line_and_column(tmp_path, parser):
    a, c = unpacked(tmp_path)
    edit_line(c, 12, "3 12 118 0.96 289.4 -140.0 nan -29.8 -53.7 -13.6 62.9\n")
    with pytest.raises(FormatError, match=r"contacts_full.dump, line 12, column 'c_pl\[4\]': non-finite value 'nan'"):
        read(a, contacts=c)
    edit_line(c, 12, "3 12 118 0.96 289.4 -140.0 abc -29.8 -53.7 -13.6 62.9\n")
    with pytest.raises(FormatError, match=r"line 12, column 'c_pl\[4\]': non-numeric value 'abc'"):
        read(a, contacts=c)
    edit_line(c, 12, "3 12 118 0.96 289.4\n")
    with pytest.raises(FormatError, match=r"line 12: row has 5 values, the header names 11 columns"):
        read(a, contacts=c)


def test_unknown_atom_and_duplicate_contact(tmp_path, parser):
    a, c = unpacked(tmp_path)
    lines = c.read_text().splitlines(keepends=True)
    w = lines[10].split()
    edit_line(c, 11, " ".join([w[0], "99999", *w[2:]]) + "\n")
    with pytest.raises(FormatError, match=r"line 11, column 'c_pp\[1\]': contact names atom id 99999"):
        read(a, contacts=c)
    lines[11] = lines[10]
    c.write_text("".join(lines))
    with pytest.raises(FormatError, match=r"line 12: duplicated contact between atoms"):
        read(a, contacts=c)


def test_mismatched_timesteps_and_kinds(tmp_path, parser):
    a, c = unpacked(tmp_path)
    edit_line(c, 2, "162001\n")
    with pytest.raises(FormatError, match="timestep 162001 of the contact dump does not match timestep 162000"):
        read(a, contacts=c)
    with pytest.raises(FormatError, match="this is a dump local"):
        read(c)


def test_mapping_errors(tmp_path, parser):
    a, c = files("shear3d_triclinic", "full")
    with pytest.raises(FormatError, match="unknown mapping key"):
        read(a, contacts=c, bogus="x")
    with pytest.raises(FormatError, match=r"no column 'c_pl\[9\]' in this dump"):
        read(a, contacts=c, force_normal=("c_pl[9]", "c_pl[3]", "c_pl[4]"))
    with pytest.raises(FormatError, match="force_on must be"):
        read(a, contacts=c, force_on="atom")


def test_gzip_garbage_and_bad_header(tmp_path, parser):
    a, c = files("shear3d_triclinic", "full")
    raw = c.read_bytes()
    broken = tmp_path / "broken.dump.gz"
    broken.write_bytes(raw[: len(raw) // 2] + b"garbage" * 10)
    with pytest.raises(FormatError, match="corrupt or truncated compressed data"):
        read(a, contacts=broken)
    text = tmp_path / "hdr.dump"
    text.write_text("ITEM: TIMESTEP\n10\nITEM: NUMBER OF ATOMS\nfive\n")
    with pytest.raises(FormatError, match="line 4: cannot read the number of rows"):
        next(lammps.iter_dump(text))


# ---------------------------------------------------- mutation property test
def independent_parse(text):
    """A deliberately naive parser of one-frame dumps, sharing nothing with the adapter."""
    lines = text.splitlines()
    cols = lines[8].split()[2:]
    rows = [[float(v) for v in ln.split()] for ln in lines[9:]]
    return cols, np.array(rows)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(
    row=st.integers(0, 50),
    col=st.integers(0, 10),
    token=st.one_of(st.floats(allow_nan=True, allow_infinity=True).map(repr), st.text("0123456789.e-+x ", max_size=6)),
)
def test_mutated_real_dump_raises_or_matches_independent_parse(tmp_path, parser, row, col, token):
    src = gzip.decompress(files("shear3d_triclinic", "6digit")[1].read_bytes()).decode()
    lines = src.splitlines()
    keep = lines[:9] + lines[9:60]
    keep[2 + 1] = str(len(keep) - 9)  # NUMBER OF ENTRIES
    words = keep[9 + row].split()
    words[col] = token
    keep[9 + row] = " ".join(words)
    path = tmp_path / "mut.dump"
    path.write_text("\n".join(keep) + "\n")
    try:
        block = next(lammps.iter_dump(path))
    except FormatError:
        return
    cols, ref = independent_parse(path.read_text())
    assert block.columns == cols
    np.testing.assert_array_equal(block.data.to_numpy(), ref)


def test_atom_dump_alone_has_unknown_contacts():
    from granfabric import networks
    from granfabric.errors import MissingFieldError

    fr = read(files("biax2d", "full")[0])
    assert not fr.contacts_known and len(fr.particles) == 900
    with pytest.raises(MissingFieldError, match="without contact information"):
        networks.coordination(fr)


# --------------------------------------------------------- compiled parser
def float_tokens(rng):
    """Decimal strings that stress correct rounding.

    Halfway cases between doubles, 6 and 17 significant digits, shortest
    reprs of random doubles, subnormals, overflow, long mantissas.
    """
    from decimal import Decimal

    toks = []
    for k in range(11):  # integers exactly halfway between doubles (round half to even)
        for _ in range(20):
            m = (1 << 53) + 2 * int(rng.integers(0, 1 << 40)) + 1
            toks += [str(m << k), str((m << k) - 1), str((m << k) + 1)]
    for sh in range(1, 6):  # fractions exactly halfway, e.g. 2**52 + 0.5
        for _ in range(20):
            m = (1 << 53) + 2 * int(rng.integers(0, 1 << 40)) + 1
            toks.append(str(Decimal(m) / Decimal(1 << sh)))
    bits = rng.integers(0, 1 << 63, 3000, dtype=np.int64).view(np.float64)
    for x in bits[np.isfinite(bits)]:
        toks += [repr(float(x)), f"{x:.17g}", f"{x:.16e}", f"{x:.19g}"]
    for x in rng.normal(0, 100, 2000) * 10.0 ** rng.integers(-30, 30, 2000):
        toks += [f"{x:g}", f"{x:.17g}", f"{x:.15g}", f"{x:.6e}"]
    for _ in range(3000):
        digs = "".join(map(str, rng.integers(0, 10, int(rng.integers(1, 24)))))
        e = int(rng.integers(-345, 312))
        toks += [f"{digs}e{e}", f"-0.{digs}E+{abs(e)}", f"{digs[:1]}.{digs[1:]}e-{abs(e)}"]
    toks += [
        "0",
        "-0",
        "+0.0",
        "0e0",
        "000123.4500",
        "+1.5",
        ".5",
        "5.",
        "-.5e-3",
        "1E+05",
        "4.9e-324",
        "2.2250738585072011e-308",
        "2.2250738585072014e-308",
        "1.7976931348623157e308",
        "1.7976931348623159e308",
        "1e400",
        "-1e400",
        "1e-400",
        "9007199254740993",
        "123456789012345678901234",
        "0.000000000000000000000000000001",
        "1" + "0" * 30,
        "4503599627370496.5",
        "1e22",
        "1e23",
        # leading fraction zeros offsetting a huge exponent (a review found the exponent saturating early)
        "0." + "0" * 99999 + "1e1000000",
        "0." + "0" * 99999 + "1e99990",
    ]
    return toks


def test_compiled_parser_equals_python_float(tmp_path, monkeypatch):
    rng = np.random.default_rng(7)
    toks = float_tokens(rng)
    k = 7
    toks += ["1"] * (-len(toks) % k)
    rows = [" ".join(toks[i : i + k]) for i in range(0, len(toks), k)]
    path = tmp_path / "tokens.dump"
    path.write_text(
        f"ITEM: TIMESTEP\n0\nITEM: NUMBER OF ENTRIES\n{len(rows)}\nITEM: BOX BOUNDS pp pp pp\n0 1\n0 1\n0 1\n"
        f"ITEM: ENTRIES {' '.join(f'c{j}' for j in range(k))}\n" + "\n".join(rows) + "\n"
    )
    monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0)
    monkeypatch.setattr(_table, "reread", None)  # the rows must not take the fallback
    monkeypatch.setattr(_table, "check_finite", lambda *a: None)  # overflowing tokens are inf here
    block = next(lammps.iter_dump(path))
    got = block.data.to_numpy().ravel()
    ref = np.array([float(t) for t in toks])
    assert got.view(np.int64).tolist() == ref.view(np.int64).tolist()  # bit for bit, signed zeros too


def dump_text(frames, trailing=False, sep=" ", eol="\n", digits=6):
    """A multi-frame dump local of frames of the given sizes, and its frames' values."""
    rng = np.random.default_rng(len(frames))
    out, values = [], []
    for step, n in enumerate(frames):
        v = np.column_stack([np.arange(1, n + 1), rng.normal(0, 10, (n, 3)) * 10.0 ** rng.integers(-8, 8, (n, 3))])
        rows = [sep.join([f"{int(r[0])}", *(f"{x:.{digits}g}" for x in r[1:])]) + (" " if trailing else "") for r in v]
        out.append(
            eol.join(
                [
                    "ITEM: TIMESTEP",
                    str(step),
                    "ITEM: NUMBER OF ENTRIES",
                    str(n),
                    "ITEM: BOX BOUNDS pp pp pp",
                    "0 1",
                    "0 1",
                    "0 1",
                    "ITEM: ENTRIES i a b c",
                    *rows,
                ]
            )
            + eol
        )
        values.append(np.array([[float(x) for x in r.split()] for r in rows]).reshape(n, 4))
    return "".join(out), values


@pytest.mark.parametrize("chunk, threads", [(1 << 23, 1), (300, 1), (97, 3), (4096, 2)])
@pytest.mark.parametrize("gz", [False, True])
@pytest.mark.parametrize("style", ["plain", "trailing", "tabs-crlf", "17digits"])
def test_compiled_parser_across_buffers_threads_and_frame_sizes(tmp_path, monkeypatch, chunk, threads, gz, style):
    text, values = dump_text(
        [500, 3, 0, 1, 2000, 40],
        trailing=style == "trailing",
        sep="\t " if style == "tabs-crlf" else " ",
        eol="\r\n" if style == "tabs-crlf" else "\n",
        digits=17 if style == "17digits" else 6,
    )
    path = tmp_path / ("f.dump.gz" if gz else "f.dump")
    path.write_bytes(gzip.compress(text.encode()) if gz else text.encode())
    monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0)
    monkeypatch.setattr(_table, "CHUNK", chunk)
    monkeypatch.setattr(_table, "MIN_PIECE", 64)
    monkeypatch.setattr(lammps, "PARSE_THREADS", threads)
    monkeypatch.setattr(_table, "reread", None)  # no fallback
    blocks = list(lammps.iter_dump(path))
    assert [b.step for b in blocks] == list(range(6))
    lines = text.split("\n")
    for b, v in zip(blocks, values, strict=False):
        assert b.columns == ["i", "a", "b", "c"]
        np.testing.assert_array_equal(b.data.to_numpy(), v)
        assert lines[b.first_line - 2].startswith("ITEM: ENTRIES")


def test_compiled_parser_unterminated_last_line_and_truncation(tmp_path, monkeypatch):
    monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0)
    monkeypatch.setattr(_table, "CHUNK", 64)
    text, values = dump_text([30, 20])
    path = tmp_path / "f.dump"
    path.write_text(text.rstrip("\n"))
    np.testing.assert_array_equal(list(lammps.iter_dump(path))[1].data.to_numpy(), values[1])
    lines = text.splitlines()
    path.write_text("\n".join(lines[:-3]) + "\n")
    with pytest.raises(FormatError, match=rf"line {len(lines) - 2}: frame at timestep 1 is truncated: 17 of 20 rows"):
        list(lammps.iter_dump(path))


@pytest.mark.parametrize("gz", [False, True])
def test_compiled_parser_falls_back_on_rows_it_does_not_take(tmp_path, monkeypatch, gz):
    """'inf' and a comma are outside the compiled parser's grammar.

    The frame is read again and parsed by pandas, later frames too; the comma
    names its line, and so does the inf once the frame is checked for finite
    values (switched off for the first part).
    """
    monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0)
    check = _table.check_finite
    monkeypatch.setattr(_table, "check_finite", lambda *a: None)
    monkeypatch.setattr(_table, "CHUNK", 128)
    text, values = dump_text([30, 20, 25])
    lines = text.split("\n")
    lines[9 + 30 + 9 + 4] = "5 inf 1.5 -2"
    values[1][4] = [5, np.inf, 1.5, -2]
    raw = "\n".join(lines).encode()
    path = tmp_path / ("f.dump.gz" if gz else "f.dump")
    path.write_bytes(gzip.compress(raw) if gz else raw)
    blocks = list(lammps.iter_dump(path))
    for b, v in zip(blocks, values, strict=False):
        np.testing.assert_array_equal(b.data.to_numpy(), v)
    monkeypatch.setattr(_table, "check_finite", check)
    with pytest.raises(FormatError, match=r"line 53, column 'a': non-finite value inf"):
        list(lammps.iter_dump(path))
    lines[9 + 30 + 9 + 4] = "5 1,5 1.5 -2"
    path.write_text("\n".join(lines))
    with pytest.raises(FormatError, match=r"line 53, column 'a': non-numeric value '1,5'"):
        list(lammps.iter_dump(path))


def test_iterating_holds_two_frames_not_their_text(tmp_path, monkeypatch):
    """The frame's text is read into one reused buffer.

    While a frame is parsed, traced memory holds the caller's previous frame,
    the new frame's array and the buffer, no text copies.
    """
    import tracemalloc

    monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0)
    monkeypatch.setattr(_table, "CHUNK", 1 << 16)
    monkeypatch.setattr(lammps, "PARSE_THREADS", 1)
    text, values = dump_text([20000] * 4)
    path = tmp_path / "f.dump"
    path.write_text(text)
    parsed = values[0].nbytes
    assert len(text) / 4 > parsed  # the text of a frame is larger than its array
    next(lammps.iter_dump(path))  # compile outside the traced run
    tracemalloc.start()
    try:
        for blk in lammps.iter_dump(path):
            _ = blk.data
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 2 * parsed + 3 * (1 << 16) + 200_000


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("tag", ["full", "frames"])
def test_frames_are_the_same_through_both_parsers(case, tag, monkeypatch):
    """iter_frames keeps only the mapped contact columns on the compiled path: same frames."""
    a, c = files(case, tag)
    monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 1 << 62)
    ref = list(lammps.iter_frames(a, c))
    monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0)
    monkeypatch.setattr(_table, "CHUNK", 4096)
    monkeypatch.setattr(_table, "MIN_PIECE", 512)
    monkeypatch.setattr(lammps, "PARSE_THREADS", 2)
    got = list(lammps.iter_frames(a, c))
    assert len(got) == len(ref)
    for x, y in zip(ref, got, strict=False):
        assert x.step == y.step and x.dim == y.dim
        for k in ("id1", "id2", "branch", "normal", "force"):
            assert getattr(x.contacts, k).tobytes() == getattr(y.contacts, k).tobytes(), k
        for k in ("ids", "position", "radius", "velocity", "angular_velocity"):
            u, v = getattr(x.particles, k), getattr(y.particles, k)
            assert (u is None and v is None) or u.tobytes() == v.tobytes(), k


@pytest.mark.parametrize("parser_kind", ["pandas", "compiled"])
def test_force_mapping_one_triple(parser_kind, monkeypatch):
    a, c = files("shear3d_triclinic", "full")
    monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0 if parser_kind == "compiled" else 1 << 62)
    block = next(lammps.iter_dump(c))
    fn = np.column_stack([block.column(f"c_pl[{k}]") for k in (2, 3, 4)])
    mapping = {"id1": "c_pp[1]", "id2": "c_pp[2]", "force": ("c_pl[2]", "c_pl[3]", "c_pl[4]")}
    fr = read(a, contacts=c, mapping=mapping)
    np.testing.assert_array_equal(fr.contacts.force, -fn)


@pytest.mark.parametrize("compiled", [False, True])
@pytest.mark.parametrize(
    "token, what", [("inf", "non-finite"), ("-inf", "non-finite"), ("nan", "non-finite"), ("1_000", "non-numeric")]
)
def test_bad_token_is_named_by_line_and_column(tmp_path, monkeypatch, compiled, token, what):
    """Found in review: both parsers took 'inf'/'nan' into the raw block.

    And '1_000' (which float() takes) ended in an error naming only the frame.
    """
    rows = [f"{i + 1} 1 {0.1 * i:g} {0.2 * i:g} 0.5 0.25" for i in range(40)]
    rows[23] = f"24 1 {token} 4.6 0.5 0.25"
    path = tmp_path / "bad.dump"
    path.write_text(
        "ITEM: TIMESTEP\n0\nITEM: NUMBER OF ATOMS\n40\nITEM: BOX BOUNDS pp pp pp\n0 10\n0 10\n0 10\n"
        "ITEM: ATOMS id type x y z radius\n" + "\n".join(rows) + "\n"
    )
    if compiled:
        monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0)
    with pytest.raises(FormatError, match=what) as exc:
        next(lammps.iter_dump(path))
    assert exc.value.line == 10 + 23 and exc.value.column == "x"


def test_bad_dim_is_an_option_error():
    from granfabric.errors import OptionError

    a, c = files("biax2d", "full")
    with pytest.raises(OptionError, match=r"dim must be one of 2, 3; got 4"):
        read(a, contacts=c, dim=4)
    with pytest.raises(OptionError, match=r"dim must be one of 2, 3; got 1"):
        lammps.read_frame(a, dim=1)
