"""Regression tests for the defects of issue 17 in the LAMMPS and LIGGGHTS readers.

Every case mutates a real committed fixture (reference_data/lammps,
reference_data/liggghts) at test time and checks the documented error (type,
message, file, line) or the right answer.
"""

import bz2
import gzip
import io
import lzma
import os
import pathlib
import time

import numpy as np
import pytest
from granfabric.adapters import _numparse, _table, _text, lammps, liggghts
from granfabric.adapters.lammps import box_flags, iter_dump

from granfabric import FormatError
from granfabric.io import iter_frames, read
from granfabric.stress import love_weber_stress

ROOT = pathlib.Path(__file__).resolve().parents[1] / "reference_data"
LAMMPS = ROOT / "lammps"
LIGGGHTS = ROOT / "liggghts" / "oedo3d_walls"


@pytest.fixture(params=["pandas", "compiled"])
def parser(request, monkeypatch):
    """Run a test through pandas' parser, or through the compiled one (tiny buffer, three threads)."""
    if request.param == "compiled":
        monkeypatch.setattr(lammps, "NUMBA_MIN_VALUES", 0)
        monkeypatch.setattr(_table, "CHUNK", 256)
        monkeypatch.setattr(_table, "MIN_PIECE", 40)
        monkeypatch.setattr(lammps, "PARSE_THREADS", 3)
    return request.param


def lines_of(path):
    return gzip.decompress(path.read_bytes()).decode().splitlines(keepends=True)


def write(tmp_path, name, lines):
    p = tmp_path / name
    p.write_text("".join(lines)) if isinstance(lines[0], str) else p.write_bytes(b"".join(lines))
    return p


def biax(tmp_path, atoms=None, contacts=None):
    """Plain copies of the 2D biaxial fixture, with the given lines replaced ({index: text})."""
    out = []
    for kind, edits in (("atoms", atoms), ("contacts", contacts)):
        ls = lines_of(LAMMPS / f"biax2d.{kind}_full.dump.gz")
        for i, text in (edits or {}).items():
            ls[i] = text
        out.append(write(tmp_path, f"biax2d.{kind}.dump", ls))
    return out


def read_biax(a, c):
    return read(a, format="lammps-dump", contacts=c)


# ---------------------------------------------------------------- header counts
def test_count_smaller_than_rows_is_refused_by_read_as_by_iter_frames(tmp_path, parser):
    a, c = biax(tmp_path, contacts={3: "1748\n"})
    msg = r"biax2d.contacts.dump, line 1758: more rows than the 1748 of the header \(line 4\)"
    with pytest.raises(FormatError, match=msg):
        read_biax(a, c)
    with pytest.raises(FormatError, match=msg):
        list(iter_frames(a, format="lammps-dump", contacts=c))
    a, c = biax(tmp_path, atoms={3: "899\n"})
    with pytest.raises(FormatError, match=r"biax2d.atoms.dump, line 909: more rows than the 899"):
        read_biax(a, c)
    a, c = biax(tmp_path, contacts={3: "0\n"})
    with pytest.raises(FormatError, match=r"line 10: more rows than the 0 of the header"):
        read_biax(a, c)


def test_count_larger_than_rows_is_refused(tmp_path, parser):
    a, c = biax(tmp_path, contacts={3: "1752\n"})
    with pytest.raises(FormatError, match=r"line 1761: frame at timestep 162000 is truncated: 1751 of 1752 rows"):
        read_biax(a, c)


@pytest.mark.parametrize("count", ["1_751", "-0", "+900", " 900", "9e2", "٩٠٠", "900.0", ""])
def test_counts_that_are_not_integers_of_the_format(tmp_path, count):
    a, _ = biax(tmp_path, atoms={3: count + "\n"})
    with pytest.raises(FormatError, match=r"atoms.dump, line 4: cannot read the number of rows"):
        read(a, format="lammps-dump")


@pytest.mark.parametrize("step", ["+162000", "-1", "162_000", "1.62e5"])
def test_timesteps_that_are_not_integers_of_the_format(tmp_path, step):
    a, _ = biax(tmp_path, atoms={1: step + "\n"})
    with pytest.raises(FormatError, match=r"atoms.dump, line 2: cannot read the timestep"):
        read(a, format="lammps-dump")


@pytest.mark.parametrize("count", [10**15, 10**30])
@pytest.mark.parametrize("compress", [False, True], ids=["plain", "gzip"])
def test_huge_count_is_a_format_error_not_a_memory_error(tmp_path, parser, count, compress):
    ls = lines_of(LAMMPS / "biax2d.atoms_full.dump.gz")
    ls[3] = f"{count}\n"
    p = tmp_path / "huge.dump"
    data = "".join(ls).encode()
    p.write_bytes(gzip.compress(data, 1) if compress else data)
    with pytest.raises(
        FormatError, match=rf"huge.dump, line 910: frame at timestep 162000 is truncated: 900 of {count}"
    ):
        read(p, format="lammps-dump")


def test_liggghts_wall_count_is_checked(tmp_path):
    walls = lines_of(pathlib.Path(f"{LIGGGHTS}.walls_full.dump.gz"))
    walls[3] = "97\n"
    w = write(tmp_path, "walls.dump", walls)
    with pytest.raises(FormatError, match=r"walls.dump, line 107: more rows than the 97 of the header"):
        read(
            f"{LIGGGHTS}.atoms_full.dump.gz",
            "liggghts-dump",
            contacts=f"{LIGGGHTS}.contacts_full.dump.gz",
            walls=w,
        )


# ---------------------------------------------------------------- header text
@pytest.mark.parametrize(
    ("index", "text", "line", "expected"),
    [
        (2, "ITEM: NUMBER OF ATOM\n", 3, "ITEM: NUMBER OF ATOMS or ITEM: NUMBER OF ENTRIES"),
        (2, "ITEM: NUMBER OF ATOMS\xec\n", 3, "ITEM: NUMBER OF ATOMS or ITEM: NUMBER OF ENTRIES"),
        (0, "ITEM: TIMESTEPS\n", 1, "ITEM: TIMESTEP"),
    ],
)
def test_header_items_are_whole_lines(tmp_path, index, text, line, expected):
    a, _ = biax(tmp_path, atoms={index: text})
    with pytest.raises(FormatError, match=rf"atoms.dump, line {line}: unexpected line .*\(expected {expected}\)"):
        read(a, format="lammps-dump")


def test_non_ascii_bytes_in_header_lines(tmp_path, parser):
    for index, line in ((4, 5), (8, 9)):
        ls = [x.encode() for x in lines_of(LAMMPS / "biax2d.atoms_full.dump.gz")]
        ls[index] = ls[index].replace(b"pp\n" if index == 4 else b"radius", b"p\xe9\n" if index == 4 else b"rad\xe9us")
        p = write(tmp_path, "bad.dump", ls)
        with pytest.raises(FormatError, match=rf"bad.dump, line {line}: non-ASCII byte b'\\xe9' in a header line"):
            read(p, format="lammps-dump")


@pytest.mark.parametrize("kind", ["atoms", "contacts"])
def test_item_line_without_column_names(tmp_path, parser, kind):
    edit = {8: "ITEM: ATOMS\n"} if kind == "atoms" else {8: "ITEM: ENTRIES \n"}
    a, c = biax(tmp_path, **{kind: edit})
    with pytest.raises(FormatError, match=rf"{kind}.dump, line 9: ITEM: (ATOMS|ENTRIES) without column names"):
        read_biax(a, c)


# ---------------------------------------------------------------- periodic flags and box
@pytest.mark.parametrize(
    "header", ["pp 0p pp", "pp pp", "pp pp pp pp", "xy xz yz pp pp", "pf pp pp", "PP pp pp", "", "pp pp p"]
)
def test_periodic_flags_other_than_lammps_writes(tmp_path, header):
    a, _ = biax(tmp_path, atoms={4: f"ITEM: BOX BOUNDS {header}\n"})
    with pytest.raises(FormatError, match=r"atoms.dump, line 5: box header .* is not \[xy xz yz\] and three boundary"):
        read(a, format="lammps-dump")


def test_boundary_flags_lammps_writes():
    assert box_flags("pp pp pp") == (True, True, True)
    assert box_flags("xy xz yz pp fs mm") == (True, False, False)
    assert all(box_flags(f"{f} {f} {f}") == (False,) * 3 for f in ("ff", "fs", "fm", "ss", "sm", "mm", "sf", "mf"))


def test_triclinic_flags_from_the_fixture():
    (blk,) = list(iter_dump(LAMMPS / "shear3d_triclinic.atoms_full.dump.gz"))
    assert blk.cell().periodic == (True, True, True) and blk.box_line == 6


@pytest.mark.parametrize(
    ("index", "text", "match"),
    [
        (5, "3.51 3.51\n", r"line 6: box edge along x has length 0"),
        (6, "39.4875 -4.3875\n", r"line 7: box edge along y has length -43.87"),
        (7, "0.5 -0.5\n", r"line 8: box edge along z has length -1"),
        (5, "3.51 inf\n", r"line 6: non-finite value 'inf'"),
        (5, "nan 31.59\n", r"line 6: non-finite value 'nan'"),
        (6, "-4.3875 1e400\n", r"line 7: non-finite value '1e400'"),
        (5, "3.51 3_1.59\n", r"line 6: non-numeric value '3_1.59'"),
        (5, "3.51 ٣١.٥٩\n", r"line 6: non-numeric value"),
        (5, "0x1p1 31.59\n", r"line 6: non-numeric value '0x1p1'"),
        (5, "3.51\n", r"line 6: box line has 1 numbers"),
    ],
)
def test_bad_box_lines_name_the_line(tmp_path, index, text, match):
    a, _ = biax(tmp_path, atoms={index: text})
    with pytest.raises(FormatError, match=rf"atoms.dump, {match}"):
        read(a, format="lammps-dump")


@pytest.mark.parametrize(
    ("index", "text", "match"),
    [
        # xhi_bound 1.0 with xy = 2.09: xhi = 1.0 - 2.09 < xlo
        (5, "0 1.0 2.09\n", r"line 6: box edge along x has length -1.09 .* after the tilt factors"),
        (6, "5 5 0\n", r"line 7: box edge along y has length 0"),
        (7, "0 10.45 inf\n", r"line 8: non-finite value 'inf'"),
    ],
)
def test_bad_triclinic_box_lines(tmp_path, index, text, match):
    ls = lines_of(LAMMPS / "shear3d_triclinic.atoms_full.dump.gz")
    ls[index] = text
    p = write(tmp_path, "tri.dump", ls)
    with pytest.raises(FormatError, match=rf"tri.dump, {match}"):
        read(p, format="lammps-dump")


def test_swapped_box_lines_put_atoms_outside_the_box(tmp_path):
    """Swapping the x and y box lines of the 2D dump gave sigma = [-164, 1782] instead of [50, 50]."""
    ls = lines_of(LAMMPS / "biax2d.atoms_full.dump.gz")
    a, c = biax(tmp_path, atoms={5: ls[6], 6: ls[5]}, contacts={5: ls[6], 6: ls[5]})
    with pytest.raises(FormatError, match=r"atoms.dump, line \d+: atom \d+ lies outside the box along [xy]"):
        read_biax(a, c)


def test_contact_box_must_be_the_atom_box(tmp_path):
    a, c = biax(tmp_path, contacts={6: "-4.3874999999999993e+00 3\n"})
    with pytest.raises(FormatError, match=r"contacts.dump, line 7: box line differs from the atom dump's \(.*line 7\)"):
        read_biax(a, c)
    a, c = biax(tmp_path, contacts={4: "ITEM: BOX BOUNDS pp pp ff\n"})
    with pytest.raises(FormatError, match=r"contacts.dump, line 5: box header 'pp pp ff' differs"):
        read_biax(a, c)
    w = walls_copy(tmp_path, lambda ls: ls.__setitem__(7, "0 0.07\n"))
    with pytest.raises(FormatError, match=r"walls.dump, line 8: box line differs"):
        read_walls(w)


def test_non_periodic_axis_box_too_small(tmp_path):
    """LIGGGHTS' z axis is ff: a z box line that leaves the atoms out is refused."""
    ls = lines_of(pathlib.Path(f"{LIGGGHTS}.atoms_full.dump.gz"))
    ls[7] = "0 0.01\n"
    p = write(tmp_path, "atoms.dump", ls)
    with pytest.raises(
        FormatError, match=r"atoms.dump, line \d+: atom \d+ lies outside the box along the non-periodic"
    ):
        read(p, "liggghts-dump")


# ---------------------------------------------------------------- numbers in rows
@pytest.mark.parametrize("token", ["1_0", "١", "0x10", "nan", "inf", "1e400"])
def test_lenient_numbers_in_rows_are_refused(tmp_path, parser, token):
    ls = lines_of(LAMMPS / "biax2d.atoms_full.dump.gz")
    words = ls[20].split(" ")
    words[5] = token  # radius
    a, _ = biax(tmp_path, atoms={20: " ".join(words)})
    with pytest.raises(FormatError, match=r"atoms.dump, line 21(, column 'xs')?: non-(numeric|finite) value"):
        read(a, format="lammps-dump")


# ---------------------------------------------------------------- locations
def test_duplicate_atom_id_names_the_line(tmp_path, parser):
    ls = lines_of(LAMMPS / "biax2d.atoms_full.dump.gz")
    dup = ls[9].split(" ", 1)[0]
    words = ls[30].split(" ")
    words[0] = dup
    a, _ = biax(tmp_path, atoms={30: " ".join(words)})
    with pytest.raises(FormatError, match=rf"atoms.dump, line 31, column 'id': ids: particle id {dup} appears more"):
        read(a, format="lammps-dump")


def test_timestep_mismatch_names_the_line(tmp_path):
    a, c = biax(tmp_path, contacts={1: "162001\n"})
    with pytest.raises(FormatError, match=r"contacts.dump, line 2: timestep 162001 of the contact dump does not match"):
        read_biax(a, c)
    with pytest.raises(FormatError, match=r"contacts.dump, line 2: timestep 162001 does not match"):
        read(f"{LIGGGHTS}.atoms_full.dump.gz", "liggghts-dump", contacts=c)


def test_duplicated_contact_names_the_second_row(tmp_path, parser):
    ls = lines_of(LAMMPS / "biax2d.contacts_full.dump.gz")
    a, c = biax(tmp_path, contacts={40: ls[12]})
    with pytest.raises(FormatError, match=r"contacts.dump, line 41: duplicated contact between atoms"):
        read_biax(a, c)


# ---------------------------------------------------------------- LIGGGHTS
def liggghts_contacts(tmp_path, edit):
    ls = lines_of(pathlib.Path(f"{LIGGGHTS}.contacts_full.dump.gz"))
    edit(ls)
    return write(tmp_path, "contacts.dump", ls)


def read_liggghts(c):
    return read(f"{LIGGGHTS}.atoms_full.dump.gz", "liggghts-dump", contacts=c)


def test_liggghts_duplicated_contact_rows(tmp_path):
    c = liggghts_contacts(tmp_path, lambda ls: ls.__setitem__(50, ls[20]))
    with pytest.raises(FormatError, match=r"contacts.dump, line 51: duplicated contact between atoms"):
        read_liggghts(c)


def _set(ls, i, col, value):
    words = ls[i].split(" ")
    words[col] = value
    ls[i] = " ".join(words)


def test_liggghts_pos_disagreeing_with_the_atom_dump(tmp_path):
    c = liggghts_contacts(tmp_path, lambda ls: _set(ls, 30, 1, "0.0123"))  # y of particle 1
    with pytest.raises(FormatError, match=r"contacts.dump, line 31, column 'c_pgl\[1\]': pos of particle 1 is"):
        read_liggghts(c)


def test_liggghts_delta_disagreeing_with_the_atom_dump(tmp_path):
    layout = liggghts.column_layout(liggghts.PAIR_KEYWORDS, 22)
    col = layout["delta"].start
    c = liggghts_contacts(tmp_path, lambda ls: _set(ls, 30, col, "0.0005"))
    with pytest.raises(FormatError, match=rf"line 31, column 'c_pgl\[{col + 1}\]': delta 0.0005 is not r1 \+ r2"):
        read_liggghts(c)


def walls_copy(tmp_path, edit):
    ls = lines_of(pathlib.Path(f"{LIGGGHTS}.walls_full.dump.gz"))
    edit(ls)
    return write(tmp_path, "walls.dump", ls)


def read_walls(w):
    return read(
        f"{LIGGGHTS}.atoms_full.dump.gz", "liggghts-dump", contacts=f"{LIGGGHTS}.contacts_full.dump.gz", walls=w
    )


def test_liggghts_wall_rows_checked(tmp_path):
    w = walls_copy(tmp_path, lambda ls: ls.__setitem__(60, ls[15]))
    with pytest.raises(FormatError, match=r"walls.dump, line 61: duplicated wall contact of atom \d+ with mesh"):
        read_walls(w)
    w = walls_copy(tmp_path, lambda ls: _set(ls, 20, 4, "0.0111"))  # y of the particle centre
    with pytest.raises(FormatError, match=r"walls.dump, line 21, column 'c_wgl\[4\]': pos of the particle is"):
        read_walls(w)


def test_liggghts_fixtures_are_consistent():
    for tag in ("full", "6digit"):
        fr = read(f"{LIGGGHTS}.atoms_{tag}.dump.gz", "liggghts-dump", contacts=f"{LIGGGHTS}.contacts_{tag}.dump.gz")
        assert len(fr.contacts) > 0


# ---------------------------------------------------------------- compressed streams cut inside a frame
@pytest.mark.parametrize(
    "compress",
    [gzip.compress, lambda b: bz2.compress(b, compresslevel=1), lzma.compress],
    ids=["gzip", "bz2 (100 kB blocks)", "xz"],
)
def test_cut_stream_yields_every_complete_frame(tmp_path, compress):
    raw = gzip.decompress((LAMMPS / "shear3d_triclinic.atoms_frames.dump.gz").read_bytes())
    starts = [i for i in range(len(raw)) if raw.startswith(b"ITEM: TIMESTEP", i)]
    assert len(starts) == 4
    whole = compress(raw)
    # the shortest prefix of the compressed stream that holds all of frame 3 and some of frame 4
    cut = next(
        k for k in range(len(whole) // 2, len(whole), 64) if len(_decompress_prefix(whole[:k])) > starts[3] + 1000
    )
    assert len(_decompress_prefix(whole[:cut])) < len(raw)
    p = tmp_path / "cut.dump"
    p.write_bytes(whole[:cut])
    got = []
    with pytest.raises(
        FormatError, match=r"cut.dump, line \d+: corrupt or truncated compressed data in the frame at ti"
    ):
        got.extend(fr.step for fr in iter_frames(p, format="lammps-dump"))
    full = [fr.step for fr in iter_frames(LAMMPS / "shear3d_triclinic.atoms_frames.dump.gz")]
    assert got == full[:3]


def _decompress_prefix(data):
    """What a prefix of a compressed stream decompresses to (independent of the readers)."""
    out = bytearray()
    kind = _text.compression_of(data)
    fh = gzip.GzipFile(fileobj=io.BytesIO(data)) if kind == "gzip" else _text._OPENERS[kind](io.BytesIO(data))
    try:
        while True:
            b = fh.read1(1 << 16)
            if not b:
                break
            out += b
    except _text.DECOMPRESSION_ERRORS:
        pass
    return bytes(out)


def test_cut_contact_stream_after_complete_frames(tmp_path):
    a = LAMMPS / "shear3d_triclinic.atoms_frames.dump.gz"
    raw = gzip.decompress((LAMMPS / "shear3d_triclinic.contacts_frames.dump.gz").read_bytes())
    whole = gzip.compress(raw)
    p = tmp_path / "c.dump.gz"
    p.write_bytes(whole[: int(len(whole) * 0.9)])
    got = []
    with pytest.raises(FormatError, match=r"c.dump.gz, line \d+: corrupt or truncated compressed data in the frame"):
        got.extend(fr.step for fr in iter_frames(a, contacts=p))
    assert len(got) == 3


def test_corrupt_crc_of_a_one_frame_file_is_refused(tmp_path):
    """A gzip member whose CRC fails is corrupt somewhere: its one frame is not returned."""
    z = bytearray((LAMMPS / "biax2d.atoms_full.dump.gz").read_bytes())
    z[-8] ^= 0xFF  # the CRC-32 of the gzip trailer
    p = tmp_path / "crc.dump.gz"
    p.write_bytes(bytes(z))
    with pytest.raises(FormatError, match=r"crc.dump.gz, line 910: corrupt or truncated compressed data after the fr"):
        read(p, format="lammps-dump")


# ---------------------------------------------------------------- resource limits
@pytest.mark.skipif(not os.path.exists("/dev/zero"), reason="no /dev/zero")
def test_dev_zero_fails_fast():
    t = time.perf_counter()
    with pytest.raises(FormatError, match=r"/dev/zero, line 1: line longer than 1048576 bytes"):
        read("/dev/zero", format="lammps-dump")
    with pytest.raises(FormatError, match=r"/dev/zero, line 1: line longer than 1048576 bytes"):
        _text.read_lines("/dev/zero")
    assert time.perf_counter() - t < 30


def test_long_line_in_rows(tmp_path, parser):
    ls = lines_of(LAMMPS / "biax2d.atoms_full.dump.gz")
    a, _ = biax(tmp_path, atoms={500: ls[500].rstrip("\n") + " " * (_text.MAX_LINE_BYTES + 10) + "\n"})
    with pytest.raises(FormatError, match=r"atoms.dump, line 501: line longer than 1048576 bytes"):
        read(a, format="lammps-dump")


def test_long_line_in_read_lines(tmp_path):
    p = tmp_path / "t.txt"
    p.write_bytes(b"a\nb\n" + b"x" * (_text.MAX_LINE_BYTES + 1) + b"\nc\n")
    with pytest.raises(FormatError, match=r"t.txt, line 3: line longer than"):
        _text.read_lines(p)
    assert _text.read_lines(write(tmp_path, "ok.txt", ["a\n", "b"])) == ["a", "b"]


def test_strict_numbers():
    assert _text.strict_float(b" -1.5e+03\n", "f", 1) == -1500.0
    assert _text.strict_float(".5", "f", 1) == 0.5
    assert np.isnan(_text.strict_float("nan", "f", 1, allow_nan=True))
    for bad in ("1_000", "١", "infinity", "0x1", "1e", "--1", ""):
        with pytest.raises(FormatError, match=r"f, line 1: non-(numeric|finite) value"):
            _text.strict_float(bad, "f", 1)
    assert _text.strict_int(b"162000\r\n", "f", 2, "timestep") == 162000
    with pytest.raises(FormatError, match=r"f, line 2: cannot read the timestep from b'\+5'"):
        _text.strict_int(b"+5\n", "f", 2, "timestep")


# ---------------------------------------------------------------- numba cache
def test_compiled_parser_cache_is_not_in_the_package(monkeypatch, tmp_path):
    from granfabric import _numba  # where the cache directory is chosen (the parser and the solver's kernels)

    monkeypatch.setattr(_numba.numba.config, "CACHE_DIR", "")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert _numparse.cache_dir() == str(tmp_path / "granfabric" / "numba")
    monkeypatch.setattr(_numba.numba.config, "CACHE_DIR", str(tmp_path / "mine"))
    assert _numparse.cache_dir() == str(tmp_path / "mine")
    monkeypatch.setattr(_numba, "_writable", lambda path: False)
    assert _numparse.cache_dir() is None
    package = pathlib.Path(_numparse.__file__).resolve().parent
    where = getattr(getattr(_numparse.parse_lines, "_cache", None), "_cache_path", None)
    if where is not None:
        assert package not in pathlib.Path(where).resolve().parents and pathlib.Path(where).resolve() != package


# ---------------------------------------------------------------- right answers kept
def test_fixtures_still_read_the_same(parser):
    a, c = LAMMPS / "biax2d.atoms_full.dump.gz", LAMMPS / "biax2d.contacts_full.dump.gz"
    fr = read(a, contacts=c)
    assert len(fr.contacts) == 1751 and fr.dim == 2
    assert np.isfinite(love_weber_stress(fr.contacts)).all()
