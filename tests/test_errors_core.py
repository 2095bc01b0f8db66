"""Bad arguments to the core's public functions raise the documented exceptions.

Every exception is a :class:`granfabric.GranfabricError`; ``OptionError`` is
also a ``ValueError``, ``InputTypeError`` a ``TypeError`` and
``MissingColumnError`` a ``KeyError``, so generic handlers keep working.
"""

import numpy as np
import pandas as pd
import pytest

from granfabric import laws, series, states, stress
from granfabric.contacts import Frame, WallContacts
from granfabric.errors import (
    ContactDataError,
    GranfabricError,
    InputTypeError,
    InsufficientDataError,
    MissingColumnError,
    OptionError,
    check_choice,
)
from granfabric.fabric import anisotropies
from granfabric.testing import harmonic_contacts_2d, harmonic_contacts_3d


@pytest.fixture(scope="module")
def cs2():
    return harmonic_contacts_2d(0.3, 0.4, 0.1, n=200)


@pytest.fixture(scope="module")
def cs3():
    return harmonic_contacts_3d(0.2, 0.3, 0.1, n_azimuth=16)


def test_the_hierarchy():
    assert issubclass(OptionError, ValueError) and issubclass(OptionError, GranfabricError)
    assert issubclass(InputTypeError, TypeError) and issubclass(InputTypeError, GranfabricError)
    assert issubclass(MissingColumnError, KeyError) and issubclass(MissingColumnError, GranfabricError)


def test_check_choice_message_and_attributes():
    with pytest.raises(OptionError, match=r"^method must be one of 'exact', 'linear'; got 'bogus'$") as info:
        check_choice("method", "bogus", ("exact", "linear"))
    assert (info.value.option, info.value.value, info.value.choices) == ("method", "bogus", ("exact", "linear"))
    with pytest.raises(OptionError, match=r"got \[1\]"):  # unhashable values are refused too
        check_choice("method", [1], ("exact", "linear"))
    check_choice("method", "exact", ("exact", "linear"))


def test_missing_column_error_prints_its_message_unquoted():
    exc = MissingColumnError("critical state: no column 'x'", column="x")
    assert str(exc) == "critical state: no column 'x'" and exc.column == "x"


# ---------------------------------------------------------------- laws
def test_predicted_q_over_p_bad_law(cs2, cs3):
    an2, an3 = anisotropies(cs2), anisotropies(cs3)
    with pytest.raises(OptionError, match=r"^law must be one of 'first-order', 'exact', 'angles'; got 'bogus'$"):
        laws.predicted_q_over_p(an2, law="bogus")
    with pytest.raises(OptionError, match=r"include_branch needs law='first-order'"):
        laws.predicted_q_over_p(an2, law="exact", include_branch=True)
    with pytest.raises(OptionError, match=r"include_branch needs law='first-order'"):
        laws.predicted_q_over_p(an3, law="exact", include_branch=True)
    with pytest.raises(OptionError, match=r"law='angles' \(seed eq. qa\) is 2D only"):
        laws.predicted_q_over_p(an3, law="angles")


# ---------------------------------------------------------------- states
@pytest.mark.parametrize(
    "call, match",
    [
        (
            lambda: states.a_max(3.5, 3, 4, form="half"),
            r"form must be 'seed' \(eq. amax as printed\) or 'pointwise', got 'half'",
        ),
        (lambda: states.a_max(3.5, np.nan, 4), r"z_min and z_max must be finite"),
        (lambda: states.a_max(3.5, 0, 4), r"z_min must be positive, got 0"),
        (lambda: states.critical_point(4, 3), r"need z_min < z_max, got z_min=4, z_max=3"),
        (lambda: states.a_max([3.0, -1.0], 3, 4), r"z must be finite and positive"),
        (lambda: states.classify_states(3.5, 0.1, 3, 4, tol=-1), r"tol must be non-negative, got -1"),
        (lambda: states.classify_states(np.nan, 0.1, 3, 4), r"z and a must be finite"),
        (lambda: states.classify_states(-3.5, 0.1, 3, 4), r"z must be positive"),
        (
            lambda: states.fit_accessible_states([3.5], [0.1], method="bogus"),
            r"method must be one of 'least_squares', 'envelope'; got 'bogus'",
        ),
        (
            lambda: states.fit_accessible_states([3.5, 3.6], [0.1]),
            r"z and a must have the same length, got \(2,\) and \(1,\)",
        ),
        (
            lambda: states.fit_accessible_states([3.5, 3.6], [0.1, 0.2], mask=[True]),
            r"mask must have shape \(2,\), got \(1,\)",
        ),
        (lambda: states.fit_accessible_states([3.5, -3.6], [0.1, 0.2]), r"z must be finite and positive and a finite"),
        (
            lambda: states.fit_accessible_states([3.5], [0.1], z_min=3, z_max=4),
            r"nothing to fit: give at most one of z_min and z_max",
        ),
    ],
)
def test_states_bad_arguments(call, match):
    with pytest.raises(OptionError, match=match):
        call()


# ---------------------------------------------------------------- stress
def test_stress_bad_arguments(cs2):
    with pytest.raises(OptionError, match=r"volume must be finite and positive, got -1.0") as info:
        stress.love_weber_stress(cs2, volume=-1.0)
    assert info.value.option == "volume"
    with pytest.raises(OptionError, match=r"volume must be finite and positive, got inf"):
        stress.stress_split(cs2, volume=float("inf"))
    with pytest.raises(OptionError, match=r"sigma must be a 2x2 or 3x3 tensor, got shape \(4, 4\)"):
        stress.invariants(np.eye(4))
    with pytest.raises(
        OptionError, match=r"states: expected \(K, d, d\) tensors or \(K, 2\) principal pairs, got shape \(3,\)"
    ):
        stress.mohr_coulomb_fit([1.0, 2.0, 3.0])
    wc = WallContacts([0], [0], [[0.0, 0.0, 1.0]], [[0.0, 0.0, 1.0]], branch=[[0.0, 0.0, 0.5]])
    with pytest.raises(ContactDataError, match=r"wall contacts are 3D, contacts 2D") as info:
        stress.love_weber_stress(cs2, wall_contacts=wc)
    assert info.value.field == "wall_contacts"


def test_tangent_is_2d_only(cs3):
    with pytest.raises(InsufficientDataError, match=r"tangent: the fixed tangent t = \(-n_y, n_x\) exists in 2D only"):
        _ = cs3.tangent


# ---------------------------------------------------------------- series
def test_series_bad_arguments(cs2):
    frame = Frame(cs2, step=0)
    with pytest.raises(OptionError, match=r"^errors must be one of 'raise', 'nan'; got 'ignore'$"):
        series.frame_row(frame, errors="ignore")
    with pytest.raises(OptionError, match=r"processes must be a positive integer, got 0"):
        series.analyze_series([frame], processes=0, progress=False)
    with pytest.raises(OptionError, match=r"give either processes= or client=, not both"):
        series.analyze_series([frame], processes=2, client=object(), progress=False)
    with pytest.raises(InputTypeError, match=r"analyze_series: expected Frame objects, got ContactSet") as info:
        series.analyze_series([cs2], progress=False)
    assert info.value.option == "frames"


def test_critical_state_bad_arguments():
    df = pd.DataFrame({"q_over_p": np.full(20, 0.3), "z": np.full(20, 3.5)})
    with pytest.raises(OptionError, match=r"tol must be positive, got 0"):
        series.critical_state(df, tol=0)
    with pytest.raises(MissingColumnError, match=r"^critical state: no column 'nope'; available: q_over_p, z$") as info:
        series.critical_state(df, columns=["q_over_p", "nope"])
    assert info.value.column == "nope"


# ---------------------------------------------------------------- testing
def test_synthetic_sets_bad_arguments():
    with pytest.raises(OptionError, match=r"need 0 <= a < 1 and \|a_n\| < 1 for positive densities and forces"):
        harmonic_contacts_2d(1.2, 0.0, 0.0)
    with pytest.raises(OptionError, match=r"need -1/2 < a, a_n < 1 for positive densities and forces"):
        harmonic_contacts_3d(0.2, 1.5, 0.0)
