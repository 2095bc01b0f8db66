"""The data model: validation, derived quantities, empty sets, tables."""

import numpy as np
import pytest

from granfabric import Cell, ContactDataError, ContactSet, Frame, MissingFieldError, Particles


def two_contacts(**kw):
    args = {
        "id1": [1, 2],
        "id2": [2, 3],
        "branch": [[1.0, 0.0], [0.0, 2.0]],
        "normal": [[1.0, 0.0], [0.0, 1.0]],
        "force": [[3.0, 1.0], [2.0, 0.5]],
        "volume": 4.0,
    }
    args.update(kw)
    return ContactSet(**args)


def test_derived_quantities_by_hand():
    cs = two_contacts()
    assert cs.dim == 2 and len(cs) == 2
    np.testing.assert_array_equal(cs.f_n, [3.0, 0.5])
    # t = (-n_y, n_x): contact 0 t = (0, 1) -> f.t = 1; contact 1 t = (-1, 0) -> f.t = -2
    np.testing.assert_array_equal(cs.f_t, [1.0, -2.0])
    np.testing.assert_array_equal(cs.tangential_force, [[0.0, 1.0], [2.0, 0.0]])
    np.testing.assert_array_equal(cs.branch_length, [1.0, 2.0])


def test_arrays_are_read_only_and_copied():
    b = np.array([[1.0, 0.0]])
    cs = ContactSet([0], [1], b, b.copy(), [[1.0, 0.0]])
    b[0, 0] = 5.0
    assert cs.branch[0, 0] == 1.0
    with pytest.raises(ValueError):
        cs.branch[0, 0] = 2.0
    with pytest.raises(ValueError):
        cs.f_n[0] = 2.0


def test_3d_tangential_magnitude():
    cs = ContactSet([0], [1], [[0, 0, 2.0]], [[0, 0, 1.0]], [[3.0, 4.0, 5.0]])
    assert cs.f_n[0] == 5.0 and cs.f_t[0] == 5.0


@pytest.mark.parametrize(
    "kw, match",
    [
        ({"branch": [[1.0, 0.0]]}, r"normal: expected shape \(1, 2\), got \(2, 2\) \(N = 1, d = 2 from branch\)"),
        ({"normal": [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]}, r"normal: expected shape \(2, 2\), got \(2, 3\)"),
        ({"force": [[1.0, np.nan], [1.0, 0.0]]}, r"force: non-finite value .* at contact 0"),
        ({"branch": [[1.0, 0.0], [np.inf, 0.0]]}, r"branch: non-finite .* at contact 1"),
        ({"normal": [[1.0, 0.0], [0.0, 0.0]]}, r"zero-length normal at contact 1"),
        ({"branch": [[1.0, 0.0], [0.0, 0.0]]}, r"zero-length branch vector at contact 1"),
        ({"normal": [[1.0, 0.0], [0.0, 1.1]]}, r"not a unit vector at contact 1"),
        ({"normal": [[-1.0, 0.0], [0.0, 1.0]]}, r"points from particle 2 to particle 1 at contact 0"),
        ({"volume": 0.0}, r"volume must be finite and positive"),
        ({"volume": -1.0}, r"volume must be finite and positive"),
        ({"id1": [1.5, 2]}, r"id1: id 1.5 at contact 0 is not an integer"),
        ({"id2": [1]}, r"id2: expected shape \(2,\)"),
        ({"force": None}, r"give the contact forces"),
        ({"normal_force": [1.0, 2.0]}, r"give force or normal_force, not both"),
    ],
)
def test_bad_input_is_refused_with_a_precise_message(kw, match):
    with pytest.raises(ContactDataError, match=match):
        two_contacts(**kw)


def test_bad_dimension():
    with pytest.raises(ContactDataError, match="dimension d must be 2 or 3, got d = 4"):
        ContactSet([0], [1], [[1, 0, 0, 0]], [[1, 0, 0, 0]], [[1, 0, 0, 0]])


def test_error_carries_index_and_field():
    with pytest.raises(ContactDataError) as info:
        two_contacts(normal=[[1.0, 0.0], [0.0, 0.0]])
    assert info.value.index == 1 and info.value.field == "normal"


def test_normalize_rescales_on_request():
    cs = two_contacts(normal=[[2.0, 0.0], [0.0, 0.5]], normalize=True)
    np.testing.assert_allclose(np.linalg.norm(cs.normal, axis=1), 1.0)


def test_empty_sets_are_valid():
    for d in (2, 3):
        e = ContactSet.empty(d, volume=1.0)
        assert len(e) == 0 and e.dim == d
        assert e.f_n.shape == (0,) and e.f_t.shape == (0,)
    e = ContactSet([], [], np.zeros((0, 3)), np.zeros((0, 3)), np.zeros((0, 3)))
    assert e.dim == 3
    with pytest.raises(ContactDataError, match="pass dim=2 or dim=3"):
        ContactSet([], [], [], [], [])


def test_normal_force_only_sets_refuse_tangential_quantities():
    cs = ContactSet([1], [2], [[1.0, 0.0]], [[1.0, 0.0]], normal_force=[2.0])
    assert cs.f_n[0] == 2.0
    with pytest.raises(MissingFieldError, match="missing field 'force': the tangential force needs it"):
        _ = cs.f_t


def test_dataframe_round_trip_exact():
    cs = two_contacts(contact_point=[[0.5, 0.0], [0.0, 1.0]])
    df = cs.to_dataframe()
    assert list(df.columns) == ["id1", "id2", "lx", "ly", "nx", "ny", "fx", "fy", "cx", "cy"]
    back = ContactSet.from_dataframe(df)
    for f in ("id1", "id2", "branch", "normal", "force", "contact_point"):
        np.testing.assert_array_equal(getattr(back, f), getattr(cs, f))
    assert back.volume == 4.0


def test_dataframe_missing_column_named():
    df = two_contacts().to_dataframe().drop(columns=["ny"])
    with pytest.raises(ContactDataError, match=r"missing column.*ny"):
        ContactSet.from_dataframe(df)


def test_subset_and_swap():
    cs = two_contacts()
    sub = cs.subset(np.array([False, True]))
    assert len(sub) == 1 and sub.id1[0] == 2
    sw = cs.swapped()
    np.testing.assert_array_equal(sw.id1, cs.id2)
    np.testing.assert_array_equal(sw.f_n, cs.f_n)


def test_particles_and_cell():
    p = Particles([5, 7], [[0, 0], [1, 1]], radius=[0.5, 0.5])
    np.testing.assert_array_equal(p.index_of([7, 5]), [1, 0])
    with pytest.raises(ContactDataError, match="unknown particle id 9"):
        p.index_of([9])
    with pytest.raises(ContactDataError, match="particle id 5 appears more than once"):
        Particles([5, 5], [[0, 0], [1, 1]])
    with pytest.raises(ContactDataError, match="non-positive radius"):
        Particles([1], [[0, 0]], radius=[0.0])
    c = Cell([[2.0, 0.0], [0.5, 1.0]])
    assert c.volume == 2.0
    np.testing.assert_allclose(c.minimum_image(np.array([[1.9, 0.0], [0.4, 0.9]])), [[-0.1, 0.0], [-0.1, -0.1]])
    f = Frame(two_contacts(volume=None), cell=c, metadata={"mu_s": 0.5})
    assert f.volume == 2.0 and f.metadata["mu_s"] == 0.5
    with pytest.raises(TypeError):
        f.metadata["x"] = 1


def test_pickle_round_trip_keeps_immutability():
    import pickle

    cs = two_contacts()
    _ = cs.f_n  # a cached quantity travels too
    f = Frame(cs, particles=Particles([1, 2, 3], [[0, 0], [1, 0], [1, 2]]), metadata={"mu_s": 0.5})
    g = pickle.loads(pickle.dumps(f))
    np.testing.assert_array_equal(g.contacts.force, cs.force)
    assert g.metadata["mu_s"] == 0.5
    with pytest.raises(ValueError):
        g.contacts.branch[0, 0] = 1.0
    with pytest.raises(ValueError):
        g.contacts.f_n[0] = 1.0
    with pytest.raises(TypeError):
        g.metadata["mu_s"] = 1.0
