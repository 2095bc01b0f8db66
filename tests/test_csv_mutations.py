"""Regression tests of issue 17 for the neutral CSV reader and writer, and the stress's overflow check.

Every case mutates the committed synthetic table (reference_data/synthetic) at test time.
"""

import pathlib
import re

import numpy as np
import pytest

from granfabric.errors import FormatError, InsufficientDataError
from granfabric.io import read, read_contacts_csv, write_contacts_csv
from granfabric.stress import love_weber_stress

CSV2D = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "synthetic" / "contacts_2d.csv"


def _write(tmp_path, lines, name):
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    return str(p)


def _index(lines, prefix):
    return next(k for k, ln in enumerate(lines) if ln.startswith(prefix))


def test_dev_zero_fails_fast():
    if not pathlib.Path("/dev/zero").exists():
        pytest.skip("no /dev/zero")
    with pytest.raises(FormatError, match=r"/dev/zero, line 1: line longer than 1048576 bytes"):
        read("/dev/zero", format="csv")


def test_long_data_line(tmp_path):
    lines = CSV2D.read_text().splitlines()
    k = _index(lines, "id1") + 3
    lines[k] = lines[k] + " " * (1 << 20)
    with pytest.raises(FormatError, match=rf"long\.csv, line {k + 1}: line longer than"):
        read(_write(tmp_path, lines, "long.csv"))


def _csv_lines():
    return CSV2D.read_text().splitlines()


@pytest.mark.parametrize("value", ["1e-320", "0", "-4", "inf", "nan", "1_0"])
def test_csv_volume_must_be_a_normal_positive_float(tmp_path, value):
    lines = _csv_lines()
    k = _index(lines, "# volume:")
    lines[k] = f"# volume: {value}"
    msg = "non-finite value" if value in ("inf", "nan") else "non-numeric" if value == "1_0" else "is not a normal"
    with pytest.raises(FormatError, match=rf"bad\.csv, line {k + 1}(, column 'volume')?: .*{msg}"):
        read(_write(tmp_path, lines, "bad.csv"))


def test_csv_huge_forces_raise_instead_of_infinite_stress(tmp_path):
    lines = _csv_lines()
    head = _index(lines, "id1")
    cols = lines[head].split(",")
    for k in range(head + 1, head + 4):
        words = lines[k].split(",")
        words[cols.index("fx")] = "1.7e308"
        lines[k] = ",".join(words)
    # the reading rule (io.check_force_range): refused when read, whatever the order of the stress sum
    with pytest.raises(FormatError, match=r"big\.csv: the Love-Weber sum of max\|l\| max\|f\| .* exceeds 1e\+300"):
        read(_write(tmp_path, lines, "big.csv"))
    fr = read_contacts_csv(_write(tmp_path, lines, "big.csv"))  # the table reader alone takes the numbers
    with pytest.raises(InsufficientDataError, match=r"the Love-Weber stress overflows"):
        love_weber_stress(fr.contacts)


def test_stress_overflow_from_a_tiny_volume():
    fr = read(str(CSV2D))
    with pytest.raises(InsufficientDataError, match=r"overflows .* volume 1e-320"):
        love_weber_stress(fr.contacts, volume=1e-320)


def test_csv_row_count(tmp_path):
    fixture = CSV2D.read_text().splitlines()
    assert fixture[2] == "# rows: 2000"  # written by make_synthetic.py through write_contacts_csv
    fr = read(_write(tmp_path, fixture[:2] + fixture[3:], "old.csv"))  # a table without it: read as before
    np.testing.assert_array_equal(fr.contacts.force, read(str(CSV2D)).contacts.force)
    out = tmp_path / "rt.csv"
    write_contacts_csv(fr.contacts, out, metadata=fr.metadata)
    lines = out.read_text().splitlines()
    assert lines[2] == f"# rows: {len(fr.contacts)}"
    back = read(str(out))
    np.testing.assert_array_equal(back.contacts.force, fr.contacts.force)
    write_contacts_csv(back.contacts, tmp_path / "again.csv", metadata=back.metadata)
    assert (tmp_path / "again.csv").read_text().count("# rows:") == 1
    n = len(lines)
    with pytest.raises(FormatError, match=rf"cut\.csv, line {n - 2}: the header says '# rows: 2000' but .* 1997 rows"):
        read(_write(tmp_path, lines[:-3], "cut.csv"))
    with pytest.raises(FormatError, match=rf"more\.csv, line {n + 1}: the header says '# rows: 2000'"):
        read(_write(tmp_path, [*lines, lines[-1]], "more.csv"))
    lines[2] = "# rows: \u0662"
    with pytest.raises(FormatError, match=r"line 3: rows must be a row count"):
        read(_write(tmp_path, lines, "bad.csv"))


@pytest.mark.parametrize("value", ["\u0662", "2.0", "x"])
def test_csv_dim_line(tmp_path, value):
    lines = _csv_lines()
    k = _index(lines, "# dim:")
    lines[k] = f"# dim: {value}"
    with pytest.raises(FormatError, match=rf"bad\.csv, line {k + 1}: dim must be 2 or 3, got {re.escape(repr(value))}"):
        read(_write(tmp_path, lines, "bad.csv"))
