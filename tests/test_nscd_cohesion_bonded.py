"""The per-contact ``bonded`` column of frames under the breakable cohesive law (issue 14)."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("numba")

from granfabric.contacts import ContactSet, Frame
from granfabric.errors import ContactDataError, MissingFieldError, OptionError
from granfabric.nscd import ContactDynamics, bonded, frame_from_state, read_frames, write_frame
from granfabric.nscd.walls import Wall


def _pair(breakable=True):
    return ContactDynamics(
        [[0.0, 0.0], [1.0, 0.0]], [0.5, 0.5], dt=1e-2, cohesion=1.0, cohesion_range=1e-3,
        cohesion_breakable=breakable, lock_rotation=True, tol=1e-10, max_iter=1000,
    )  # fmt: skip


def test_a_bond_is_bonded_until_it_breaks_and_a_remade_contact_is_not(tmp_path):
    sim = _pair()
    sim.run(2)
    # unloaded, the bond is not a force-carrying contact of the frame, but it is one of the solver's bonds
    fr = frame_from_state(sim)
    assert len(fr.contacts) == 0 and bonded(fr).size == 0 and fr.metadata["n_bonds"] == 1
    # a pull the adhesion holds: the contact is tensile and bonded
    sim.v[1, 0] += 0.2 * sim.dt * 1.0 / sim.m[0]
    sim.run(1)
    fr = frame_from_state(sim)
    assert len(fr.contacts) == 1 and fr.contacts.f_n[0] < 0
    assert bonded(fr).tolist() == [True] and fr.metadata["n_bonds"] == 1
    # separated beyond the range: the bond breaks for good
    sim.v[:] = 0.0
    sim.v[1, 0] = 5.0
    sim.run(5)
    assert frame_from_state(sim).metadata["n_bonds"] == 0
    # pushed back into contact: a compressive contact without a bond
    sim.v[:] = 0.0
    sim.v[1, 0] = -5.0
    for _ in range(20):  # until the impact step
        sim.step()
        fr = frame_from_state(sim)
        if len(fr.contacts):
            break
    assert len(fr.contacts) == 1 and fr.contacts.f_n[0] > 0
    assert bonded(fr).tolist() == [False] and fr.metadata["n_bonds"] == 0 and fr.metadata["n_cohesive"] == 0
    # the column survives the frame file
    (back,) = read_frames(write_frame(fr, tmp_path / "frame_00000001.npz").parent)
    assert bonded(back).tolist() == [False]


def test_wall_contacts_have_their_own_column():
    floor = Wall("floor", [0.0, 0.0], [0.0, 1.0])
    sim = ContactDynamics(
        [[0.0, 0.5], [0.0, 1.5]], [0.5, 0.5], dt=1e-2, walls=[floor], cohesion=1.0, wall_cohesion=0.5,
        cohesion_range=1e-3, cohesion_breakable=True, gravity=[0.0, -1.0], lock_rotation=True, tol=1e-10,
    )  # fmt: skip
    sim.run(3)
    fr = frame_from_state(sim)
    assert fr.contacts.f_n[0] > 0 and bonded(fr).tolist() == [True]  # the stack: compressive and bonded
    assert bonded(fr, walls=True).tolist() == [True] and fr.metadata["n_bonds"] == 2
    # without wall cohesion a wall contact carries no bond
    sim2 = ContactDynamics(
        [[0.0, 0.5]], [0.5], dt=1e-2, walls=[floor], cohesion=1.0, cohesion_range=1e-3, cohesion_breakable=True,
        gravity=[0.0, -1.0], lock_rotation=True, tol=1e-10,
    )  # fmt: skip
    sim2.run(3)
    fr2 = frame_from_state(sim2)
    assert len(fr2.contacts) == 0 and bonded(fr2).size == 0 and bonded(fr2, walls=True).tolist() == [False]


def test_the_column_is_only_written_for_the_breakable_law():
    sim = _pair(breakable=False)
    sim.run(2)
    fr = frame_from_state(sim)
    assert "bonded" not in fr.metadata and "wall_bonded" not in fr.metadata
    with pytest.raises(MissingFieldError, match=r"missing field 'bonded'.*cohesion_breakable=True"):
        bonded(fr)
    with pytest.raises(OptionError, match="walls must be True or False, got 'yes'"):
        bonded(fr, walls="yes")
    bad = Frame(
        contacts=ContactSet(id1=[0], id2=[1], branch=[[1.0, 0.0]], normal=[[1.0, 0.0]], force=[[1.0, 0.0]], dim=2),
        metadata={"bonded": [True, False]},
    )
    with pytest.raises(ContactDataError, match="'bonded' has 2 values for 1 contacts"):
        bonded(bad)


def test_bonded_frames_of_a_run_agree_with_the_solver():
    """Every tensile contact is bonded, and the frame's bonded contacts are among the solver's bonds."""
    rng = np.random.default_rng(3)
    x = np.array([[i * 1.0, 0.0] for i in range(6)]) + rng.normal(0, 1e-4, (6, 2)) * [1, 0]
    sim = ContactDynamics(
        x, np.full(6, 0.5), dt=1e-2, cohesion=1.0, cohesion_range=1e-3, cohesion_breakable=True,
        lock_rotation=True, tol=1e-10, max_iter=2000,
    )  # fmt: skip
    sim.run(2)
    sim.v[-1, 0] = 0.5  # pulls the chain: some bonds hold in tension
    sim.v[0, 0] = -0.5
    for _ in range(4):
        sim.step()
        fr = frame_from_state(sim)
        b = bonded(fr)
        fn = fr.contacts.f_n
        assert b.shape == (len(fr.contacts),) and np.all(b[fn < 0])
        assert int(b.sum()) <= fr.metadata["n_bonds"]
