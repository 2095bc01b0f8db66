"""NSCD frame files through the common entry point granfabric.io.read / iter_frames."""

import numpy as np
import pytest

from granfabric import FormatError, Frame, Particles
from granfabric.io import detect_format, iter_frames, read
from granfabric.nscd.frames import write_frame
from granfabric.testing import harmonic_contacts_2d


def test_read_back_through_the_format_table(tmp_path):
    cs = harmonic_contacts_2d(0.2, 0.3, 0.1, n=40, volume=9.0)
    ids = np.arange(80)
    parts = Particles(ids, np.random.default_rng(0).uniform(0, 3, (80, 2)), radius=np.full(80, 0.1))
    for step in (10, 20):
        write_frame(Frame(cs, particles=parts, step=step, metadata={"mu_s": 0.5}), tmp_path / f"frame_{step:08d}.npz")
    assert detect_format(tmp_path) == "nscd"
    assert detect_format(tmp_path / "frame_00000010.npz") == "nscd"
    fr = read(tmp_path, step=20)
    assert fr.step == 20 and fr.metadata["mu_s"] == 0.5
    np.testing.assert_array_equal(fr.contacts.force, cs.force)
    assert [f.step for f in iter_frames(tmp_path)] == [10, 20]
    with pytest.raises(FormatError, match="no frame at step 30"):
        read(tmp_path, step=30)
    (tmp_path / "empty").mkdir()
    with pytest.raises(FormatError, match="cannot tell the format"):
        read(tmp_path / "empty")
