"""analyze_series: per-contact-type columns on the solver's polygon frames (issue 13)."""

from __future__ import annotations

import dataclasses
import math
import pathlib
import sys

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric import shapes as gshapes
from granfabric.contacts import Frame
from granfabric.errors import MissingFieldError
from granfabric.series import TYPE_STATISTICS, analyze_series, type_columns

ROOT = pathlib.Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def pile_frames():
    sys.path.insert(0, str(ROOT / "tests"))
    from test_nscd_polygons import _pile

    from granfabric.nscd import frame_from_state
    from granfabric.nscd.walls import Box

    sim = _pile(n=36, mu=0.4)
    sim.run(300, on_nonconvergence="ignore")  # settled enough to have contacts of both types
    frames = []
    for _ in range(3):
        sim.run(50, on_nonconvergence="ignore")
        frames.append(frame_from_state(sim, box=Box.standard(2)))
    return frames


def test_type_columns_are_by_type_over_merged_contacts(pile_frames):
    fr = pile_frames[-1]
    c = fr.contacts
    assert all(len(f.contacts) for f in pile_frames)
    assert (c.contact_type == 1).any() and (c.contact_type == 0).any()
    tc = type_columns(fr)
    st = gshapes.by_type(c, count="contacts")
    assert list(tc) == [f"type_{n}_{s}" for n in ("simple", "double") for s in TYPE_STATISTICS]
    merged = gshapes.merge_groups(c)
    strong = merged.f_n >= merged.f_n.mean()
    for k, name in enumerate(("simple", "double")):
        code = k
        assert tc[f"type_{name}_n_contacts"] == int((merged.contact_type == code).sum())
        assert tc[f"type_{name}_share_of_strong"] == pytest.approx(
            (strong & (merged.contact_type == code)).sum() / strong.sum(), rel=1e-12
        )
        assert tc[f"type_{name}_p_share"] == st.p_share[k]
    assert sum(tc[f"type_{n}_p_share"] for n in ("simple", "double")) == pytest.approx(1.0)
    assert sum(tc[f"type_{n}_q_share"] for n in ("simple", "double")) == pytest.approx(1.0)
    with pytest.raises(MissingFieldError, match="contact_type"):
        type_columns(dataclasses.replace(c, contact_type=None, contact_group=None))


def test_analyze_series_gives_per_type_columns_and_fakes_no_type(pile_frames):
    df = analyze_series(pile_frames, mu_s=0.4, errors="nan", progress=False)
    cols = [c for c in df.columns if c.startswith("type_")]
    assert cols == [f"type_{n}_{s}" for n in ("simple", "double") for s in TYPE_STATISTICS]
    assert "type_triple_fraction" not in df  # absent from every frame: no column
    for k, fr in enumerate(pile_frames):
        tc = type_columns(fr)
        for col in cols:
            assert df[col].iloc[k] == pytest.approx(tc.get(col, 0.0), rel=1e-12)
    assert np.allclose(df["type_simple_fraction"] + df["type_double_fraction"], 1.0)
    assert list(df.columns[-1:]) == ["notes"]
    # a type present in one frame only: the others have 0 of it, not NaN and not a made-up share
    only = [dataclasses.replace(fr, contacts=_without_doubles(fr.contacts)) for fr in pile_frames[:2]]
    df = analyze_series([*only, pile_frames[2]], mu_s=0.4, errors="nan", progress=False)
    assert (df["type_double_n_contacts"].iloc[:2] == 0).all() and (
        df["type_double_share_of_strong"].iloc[:2] == 0
    ).all()
    assert df["type_double_n_contacts"].iloc[2] > 0
    assert (df["type_simple_fraction"].iloc[:2] == 1).all()


def test_frames_without_types_have_no_type_columns(pile_frames):
    fr = pile_frames[-1]
    plain = Frame(
        contacts=dataclasses.replace(fr.contacts, contact_type=None, contact_group=None),
        particles=fr.particles,
        walls=fr.walls,
        wall_contacts=fr.wall_contacts,
        step=fr.step,
        time=fr.time,
        metadata=fr.metadata,
    )
    df = analyze_series([plain], mu_s=0.4, errors="nan", progress=False)
    assert not [c for c in df.columns if c.startswith("type_")]
    assert math.isfinite(df["q_over_p"].iloc[0])


def _without_doubles(c):
    keep = c.contact_type == 0
    return c.subset(keep)
