"""The format table (granfabric.io.FORMATS), option checking, and the shared text access of the adapters."""

import bz2
import dataclasses
import functools
import gzip
import importlib
import inspect
import lzma
import pathlib
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from granfabric import FormatError, Frame, Particles
from granfabric.errors import OptionError
from granfabric.io import FORMATS, FileFormat, detect_format, iter_frames, read
from granfabric.testing import harmonic_contacts_2d

REF = pathlib.Path(__file__).resolve().parents[1] / "reference_data"
LAMMPS = REF / "lammps"
YADE = REF / "yade"
CSV2D = REF / "synthetic" / "contacts_2d.csv"
ATOMS, CONTACTS = LAMMPS / "biax2d.atoms_full.dump.gz", LAMMPS / "biax2d.contacts_full.dump.gz"
# the fastest settings of each compressor (the files only need the magic bytes and a valid stream)
BZ2 = functools.partial(bz2.compress, compresslevel=1)
XZ = functools.partial(lzma.compress, preset=0)
GZ = functools.partial(gzip.compress, compresslevel=1)


def _params(fn):
    """Named keyword parameters after the path, and whether the function takes **kwargs."""
    ps = list(inspect.signature(fn).parameters.values())[1:]
    named = {p.name for p in ps if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY)}
    return named, any(p.kind == p.VAR_KEYWORD for p in ps)


# ------------------------------------------------------------------ the table
def test_every_format_is_a_frozen_record_keyed_by_its_name():
    for name, fmt in FORMATS.items():
        assert isinstance(fmt, FileFormat) and fmt.name == name
        assert fmt.description and "\n" not in fmt.description
        assert isinstance(fmt.options, tuple) and all(isinstance(o, str) for o in fmt.options)
        assert callable(fmt.function("reader"))
        assert (fmt.iterator is None) == (fmt.function("iterator") is None)
        assert (fmt.sniff is None) == (fmt.function("sniff") is None)
        with pytest.raises(dataclasses.FrozenInstanceError):
            fmt.name = "other"
    assert FORMATS["nscd"].module == "granfabric.adapters.nscd"
    assert FORMATS["yade-vtk"].module == FORMATS["yade-vtu"].module == "granfabric.adapters.yade_vtk"
    assert [f.name for f in FORMATS.values() if f.sniff] == ["csv", "lammps-dump", "yade", "nscd"]
    with pytest.raises(OptionError, match="which must be one of 'reader', 'iterator', 'sniff'; got 'writer'"):
        FORMATS["csv"].function("writer")


def test_declared_options_are_those_the_functions_take():
    for name, fmt in FORMATS.items():
        named, var = _params(fmt.function("reader"))
        assert named <= set(fmt.options), name
        assert var or named == set(fmt.options), name
        if fmt.iterator is not None:
            it_named, it_var = _params(fmt.function("iterator"))
            assert it_named == set(fmt.options) - {"step"}, name
            assert it_var == (fmt.extra_options is not None), name
    # the umbrella "yade" takes what any YADE file's reader takes, and checks it per file
    kinds = [f for n, f in FORMATS.items() if n.startswith("yade-")]
    assert set(FORMATS["yade"].options) == {o for f in kinds for o in f.options}
    assert FORMATS["lammps-dump"].extra_options is not None  # mapping keys, checked by the reader


# ---------------------------------------------------------- bad arguments
def test_an_option_the_format_does_not_take_is_refused_with_those_it_takes():
    with pytest.raises(
        OptionError, match=r"the 'csv' reader takes no option 'bogus'; options it takes: dim, volume, step"
    ):
        read(CSV2D, bogus=1)
    with pytest.raises(OptionError, match=r"takes no option 'contacts', 'walls'; options it takes: dim, volume, step"):
        read(CSV2D, "csv", contacts="x", walls="y")
    with pytest.raises(OptionError, match=r"the 'csv' reader takes no option 'bogus'") as exc:
        next(iter_frames(CSV2D, bogus=1))
    assert exc.value.option == "bogus" and exc.value.choices == ("dim", "volume", "step")
    with pytest.raises(
        OptionError, match=r"the 'liggghts-dump' frame iterator takes no option 'step'; options it takes: contacts"
    ):
        next(iter_frames(ATOMS, "liggghts-dump", step=3))
    # the umbrella YADE reader checks the options of the file it finds
    with pytest.raises(
        OptionError,
        match=r"the 'yade-vtk' reader takes no option 'first_id'; options it takes: spheres, cell, wall_positions",
    ):
        read(YADE / "peri3d_shear.vtk-spheres-00000000.vtk.gz", first_id=6)


def test_nscd_iterator_takes_no_options(tmp_path):
    cs = harmonic_contacts_2d(0.2, 0.3, 0.1, n=10, volume=9.0)
    from granfabric.adapters.nscd import write_frame

    write_frame(Frame(cs, step=1), tmp_path / "frame_00000001.npz")
    with pytest.raises(OptionError, match=r"the 'nscd' frame iterator takes no option 'step'; options it takes: none"):
        next(iter_frames(tmp_path, step=1))
    assert read(tmp_path, step=1).step == 1


def test_unknown_format_name_lists_the_known_formats():
    listed = ", ".join(repr(k) for k in sorted(FORMATS))
    with pytest.raises(OptionError, match=rf"format must be one of {listed}; got 'bogus'") as exc:
        read(CSV2D, "bogus")
    assert exc.value.option == "format" and "csv" in exc.value.choices
    with pytest.raises(OptionError, match=r"format must be one of 'csv', .*'yade-vtu'; got 'lammps'"):
        next(iter_frames(ATOMS, "lammps"))


def test_an_unreadable_path_names_the_file():
    with pytest.raises(FormatError, match=r"missing.dump: cannot read: No such file"):
        detect_format(REF / "missing.dump")


# ----------------------------------------------- compression told by magic
def _recompressed(src, dst, opener):
    dst.write_bytes(opener(gzip.decompress(src.read_bytes())))
    return dst


@pytest.mark.parametrize("opener", [BZ2, XZ, lambda b: b], ids=["bz2", "xz", "plain"])
def test_compressed_files_are_told_by_their_first_bytes_not_their_names(tmp_path, opener):
    ref = read(ATOMS, contacts=CONTACTS)
    a = _recompressed(ATOMS, tmp_path / "atoms.txt", opener)
    c = _recompressed(CONTACTS, tmp_path / "contacts.gz", opener)  # the name lies, the content decides
    assert detect_format(a) == "lammps-dump"
    fr = read(a, contacts=c)
    assert fr.contacts.force.tobytes() == ref.contacts.force.tobytes()
    assert fr.particles.position.tobytes() == ref.particles.position.tobytes()
    y = _recompressed(YADE / "peri3d_shear.interactions.txt.gz", tmp_path / "y.interactions", opener)
    b = _recompressed(YADE / "peri3d_shear.bodies.txt.gz", tmp_path / "y.bodies", opener)
    assert detect_format(y) == "yade"
    yref = read(YADE / "peri3d_shear.interactions.txt.gz", bodies=YADE / "peri3d_shear.bodies.txt.gz")
    assert read(y, bodies=b).contacts.force.tobytes() == yref.contacts.force.tobytes()
    v = _recompressed(YADE / "peri3d_shear.vtk-spheres-00000000.vtk.gz", tmp_path / "spheres.vtk", opener)
    assert detect_format(v) == "yade" and len(read(v).particles) == len(yref.particles)
    t = tmp_path / "contacts.dat"
    t.write_bytes(opener(CSV2D.read_bytes()))
    assert detect_format(t) == "csv"
    assert read(t).contacts.force.tobytes() == read(CSV2D).contacts.force.tobytes()


@pytest.mark.parametrize(("opener", "kind"), [(BZ2, "bz2"), (XZ, "xz"), (GZ, "gzip")], ids=["bz2", "xz", "gzip"])
def test_truncated_compressed_data_is_named(tmp_path, opener, kind):
    raw = opener(gzip.decompress(CONTACTS.read_bytes()))
    cut = tmp_path / "cut.dump"
    cut.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(FormatError, match=r"cut.dump, line \d+: corrupt or truncated compressed data"):
        read(ATOMS, contacts=cut)
    y = opener(gzip.decompress((YADE / "peri3d_shear.interactions.txt.gz").read_bytes()))
    ycut = tmp_path / "cut.interactions.txt"
    ycut.write_bytes(y[: len(y) // 2])
    with pytest.raises(FormatError, match=rf"cut.interactions.txt, line \d+: corrupt or truncated {kind} data"):
        read(ycut, "yade-interactions")
    c = tmp_path / "cut.csv"
    c.write_bytes(opener(CSV2D.read_bytes() * 20)[:-30])
    with pytest.raises(FormatError, match=r"cut.csv: corrupt or truncated compressed data"):
        read(c, "csv")


def test_text_helpers():
    from granfabric.adapters import _text

    plain = b"ITEM: TIMESTEP\n0\n"
    for data, kind in ((plain, None), (gzip.compress(plain), "gzip"), (lzma.compress(plain), "xz")):
        assert _text.compression_of(data) == kind
        assert _text.unpack_head(data) == plain
    assert _text.compression_of(bz2.compress(plain)) == "bz2"
    assert _text.unpack_head(bz2.compress(plain)[:20]) == b""  # bz2 needs its whole block
    assert _text.unpack_head(b"\x1f\x8b\x08\x00" + bytes(range(200))) == b""
    assert _text.read_head(REF) == b""  # a directory
    assert _text.read_head(ATOMS, 14) == b"ITEM: TIMESTEP"
    with pytest.raises(FormatError, match=r"x.txt, line 3, column 'fx': non-finite value 'inf'"):
        _text.finite_float("inf", "x.txt", 3, "fx")
    assert np.isnan(_text.finite_float("nan", "x.txt", 3, allow_nan=True))


# ------------------------------------------------------------ import cost
def _run(code):
    # cwd: not the repository root, whose granfabric/ folder would shadow the installed package
    out = subprocess.run(
        [sys.executable, "-c", textwrap.dedent(code)],
        capture_output=True,
        text=True,
        timeout=600,
        cwd=pathlib.Path(__file__).parent,
    )
    assert out.returncode == 0, out.stderr
    return out.stdout


def test_compiled_parser_and_pandas_are_imported_only_when_used():
    out = _run(
        f"""
        import sys
        import granfabric.io
        assert "granfabric._pandas" not in sys.modules
        from granfabric.adapters import lammps
        assert "granfabric.adapters._numparse" not in sys.modules
        fr = lammps.read_frame({str(ATOMS)!r}, contacts={str(CONTACTS)!r})
        assert "granfabric.adapters._numparse" not in sys.modules  # small frames: pandas
        lammps.NUMBA_MIN_VALUES = 0
        again = lammps.read_frame({str(ATOMS)!r}, contacts={str(CONTACTS)!r})
        assert "granfabric.adapters._numparse" in sys.modules and "numba" in sys.modules
        assert again.contacts.force.tobytes() == fr.contacts.force.tobytes()
        print("ok")
        """
    )
    assert out.strip() == "ok"


def test_readers_and_the_nscd_adapter_work_without_numba_and_without_the_solver():
    out = _run(
        f"""
        import sys
        sys.modules["numba"] = None  # import numba now fails
        import numpy as np
        from granfabric import Frame
        from granfabric.io import read
        from granfabric.adapters import lammps, nscd
        from granfabric.testing import harmonic_contacts_2d
        lammps.NUMBA_MIN_VALUES = 0  # would take the compiled parser: pandas instead
        fr = read({str(ATOMS)!r}, contacts={str(CONTACTS)!r})
        assert len(fr.contacts) > 1000
        cs = harmonic_contacts_2d(0.2, 0.3, 0.1, n=40, volume=9.0)
        import tempfile, pathlib
        with tempfile.TemporaryDirectory() as d:
            nscd.write_frame(Frame(cs, step=7), pathlib.Path(d) / "frame_00000007.npz")
            back = read(d)
        assert back.step == 7 and np.array_equal(back.contacts.force, cs.force)
        assert "granfabric.nscd" not in sys.modules and "granfabric.adapters._numparse" not in sys.modules
        print("ok")
        """
    )
    assert out.strip() == "ok"


def test_the_solver_re_exports_the_adapter(tmp_path):
    from granfabric.adapters import nscd as adapter

    from granfabric.nscd import frames

    for name in ("FORMAT", "VERSION", "read_frame", "read_frames", "sniff", "write_frame", "write_frames"):
        assert getattr(frames, name) is getattr(adapter, name)
    nscd = importlib.import_module("granfabric.nscd")
    assert nscd.write_frames is adapter.write_frames and nscd.read_frames is adapter.read_frames
    parts = Particles(np.arange(3), np.zeros((3, 2)) + np.arange(3)[:, None], radius=np.full(3, 0.1))
    cs = harmonic_contacts_2d(0.2, 0.3, 0.1, n=8, volume=4.0)
    written = list(adapter.write_frames([Frame(cs, particles=parts, step=s) for s in (3, 5)], tmp_path / "run"))
    assert [f.step for f in written] == [3, 5]
    assert [f.step for f in adapter.read_frames(tmp_path / "run")] == [3, 5]
    assert adapter.sniff(tmp_path / "run", b"") and detect_format(tmp_path / "run") == "nscd"
