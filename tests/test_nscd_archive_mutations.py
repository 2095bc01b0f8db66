"""Damaged ``nscd`` frame archives are refused with a FormatError naming the file (issue 17).

Each archive is written at test time from the committed synthetic table and then damaged.
"""

import pathlib

import numpy as np
import pytest
from granfabric.adapters import nscd

from granfabric.errors import FormatError
from granfabric.io import read

CSV2D = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "synthetic" / "contacts_2d.csv"


@pytest.fixture
def archive(tmp_path):
    p = tmp_path / "frame_00000001.npz"
    nscd.write_frame(read(str(CSV2D)), p)
    return p


def _entries(p):
    with np.load(p, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


def test_intact_archive_reads_back(archive):
    fr = read(str(archive), format="nscd")
    np.testing.assert_array_equal(fr.contacts.force, read(str(CSV2D)).contacts.force)


@pytest.mark.parametrize("cut", [0.3, 0.9])
def test_cut_archive(archive, cut):
    raw = archive.read_bytes()
    archive.write_bytes(raw[: int(len(raw) * cut)])
    with pytest.raises(FormatError, match=r"frame_00000001\.npz: not a NumPy \.npz archive"):
        read(str(archive), format="nscd")


def test_missing_entry(archive):
    d = _entries(archive)
    del d["c_force"]
    np.savez(archive, **d)
    with pytest.raises(
        FormatError, match=r"frame_00000001\.npz: corrupt or incomplete frame archive \(KeyError: .*c_force"
    ):
        read(str(archive), format="nscd")


@pytest.mark.parametrize(
    ("key", "value", "message"),
    [
        ("c_branch", np.zeros(3), r"frame_00000001\.npz(, column '\w+')?: "),
        ("dim", np.array("x"), r"frame_00000001\.npz: corrupt or incomplete frame archive \(ValueError"),
        ("metadata", np.array("5"), r"frame_00000001\.npz, column 'metadata': 'metadata' is not a JSON object"),
        ("metadata", np.array("{"), r"frame_00000001\.npz: corrupt or incomplete frame archive \(JSONDecodeError"),
    ],
)
def test_wrong_entry(archive, key, value, message):
    d = _entries(archive)
    d[key] = value
    np.savez(archive, **d)
    with pytest.raises(FormatError, match=message):
        read(str(archive), format="nscd")
