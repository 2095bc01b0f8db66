"""Pentagons through the protocols and the CLI: compaction, biaxial test, frames on disk (issue 13)."""

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.errors import NSCDError, UsageError
from granfabric.nscd import PolygonDynamics, biaxial, compact


@pytest.fixture(scope="module")
def prep():
    return compact(40, 2, shape="pentagon", mu_s=0.4, distribution="seed3", rng=np.random.default_rng(2),
                   max_steps=1500, on_nonconvergence="ignore")  # fmt: skip


def test_compaction_of_pentagons(prep):
    sim = prep.sim
    assert isinstance(sim, PolygonDynamics) and sim.mu == 0.4
    assert (sim.shapes.n_vertices == 5).all()
    assert 0.6 < prep.solid_fraction < 0.9  # areas of the pentagons, not of their circumscribed disks
    assert prep.solid_fraction == pytest.approx(sim.area.sum() / np.prod(prep.box.lengths(sim)))
    # z counts pairs: an edge-edge pair is one contact
    pn = np.einsum("ij,ij->i", sim.P, sim.normal)
    pp = (pn > 0) & (sim.c2 >= 0)
    assert prep.coordination == pytest.approx(2 * np.unique(sim.group[pp]).size / 40)
    assert prep.coordination < 2 * pp.sum() / 40 or not (sim.n_points[pp] == 2).any()


def test_biaxial_of_pentagons_gives_typed_frames(prep, tmp_path):
    from granfabric.io import iter_frames
    from granfabric.nscd import write_frames

    frames = list(write_frames(biaxial(prep, max_steps=30, every=15, inertial=1e-2, on_nonconvergence="ignore"),
                               tmp_path))  # fmt: skip
    assert len(frames) == 2
    back = list(iter_frames(tmp_path))
    for fr, rd in zip(frames, back, strict=True):
        c, r = fr.contacts, rd.contacts
        assert fr.metadata["shape"] == "polygon" and fr.metadata["n_vertices"] == 5
        assert np.array_equal(r.contact_type, c.contact_type) and np.array_equal(r.contact_group, c.contact_group)
        assert np.array_equal(r.force, c.force)
        assert (c.contact_type == 1).any() and (c.contact_type == 0).any()


def test_polygon_shapes_are_2d_and_known():
    with pytest.raises(NSCDError, match="is a 2D shape"):
        compact(10, 3, shape="pentagon")
    with pytest.raises(NSCDError, match="shape must be one of"):
        compact(10, 2, shape="star")


def test_no_cohesion_for_polygons(prep):
    with pytest.raises(NSCDError, match="cohesion is not available for polygons"):
        biaxial(prep, cohesion=0.5)


def test_simulate_biaxial_shape_pentagon(tmp_path, cli):
    from granfabric.io import iter_frames

    out = tmp_path / "s1"
    r = cli("simulate", "biaxial", "--shape", "pentagon", "--n", 30, "--max-steps", 20, "--every", 10,
            "--inertial", 1e-2, "--size-distribution", "seed3", "--mu-s", 0.4, "-o", out)  # fmt: skip
    assert r.returncode == 0, r.stderr
    frames = list(iter_frames(out))
    assert len(frames) == 2 and frames[-1].metadata["shape"] == "polygon"
    assert frames[-1].contacts.contact_type is not None


@pytest.mark.parametrize(
    ("args", "match"),
    [
        (("triaxial", "--shape", "pentagon"), "for the walled biaxial test only"),
        (("biaxial", "--periodic", "--shape", "pentagon"), "for the walled biaxial test only"),
        (("biaxial", "--shape", "pentagon", "--cohesion", "0.5"), "for disks and spheres only"),
    ],
)
def test_simulate_shape_is_refused_where_it_is_not_built(tmp_path, args, match):
    import argparse

    from granfabric.cli import simulate

    p = argparse.ArgumentParser()
    simulate.add_arguments(p)
    ns = p.parse_args([*args, "-o", str(tmp_path / "x")])
    with pytest.raises(UsageError, match=match):
        simulate.run(ns)


def test_a_cohesive_polygon_preparation_is_refused():
    from granfabric.errors import NSCDError
    from granfabric.nscd.protocols import CompactionSettings

    with pytest.raises(NSCDError, match="cohesion is not available for pentagons"):
        CompactionSettings(shape="pentagon", cohesion=0.5)
