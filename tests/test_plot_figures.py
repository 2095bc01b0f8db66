"""The seed's figures render headless (Agg) and show what they claim (content, not pixels)."""

import pathlib
import time

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest

from granfabric import (
    ContactSet,
    Frame,
    GranfabricError,
    MissingFieldError,
    Particles,
    plot,
)
from granfabric.errors import InputTypeError, OptionError
from granfabric.io import iter_frames, read
from granfabric.networks import force_pdf, xi_curve
from granfabric.series import analyze_series
from granfabric.states import fit_accessible_states
from granfabric.testing import harmonic_contacts_2d, harmonic_contacts_3d

LAMMPS = pathlib.Path(__file__).resolve().parents[1] / "reference_data" / "lammps"


@pytest.fixture(autouse=True)
def _close_figures():
    yield
    plt.close("all")


@pytest.fixture(scope="module")
def biax():
    return read(LAMMPS / "biax2d.atoms_full.dump.gz", contacts=LAMMPS / "biax2d.contacts_full.dump.gz")


@pytest.fixture(scope="module")
def biax_series():
    frames = iter_frames(LAMMPS / "biax2d.atoms_frames.dump.gz", contacts=LAMMPS / "biax2d.contacts_frames.dump.gz")
    return analyze_series(frames, progress=False)


def _labels(ax):
    leg = ax.get_legend()
    return [t.get_text() for t in leg.get_texts()] if leg is not None else []


def test_force_network_one_segment_per_contact(biax, tmp_path):
    ax = plot.force_network(biax)
    lcs = {c.get_label(): c for c in ax.collections}
    c = biax.contacts
    weak = c.f_n < c.f_n.mean()
    assert len(lcs["weak"].get_segments()) == weak.sum()
    assert len(lcs["strong"].get_segments()) == (~weak).sum()
    assert len(lcs["weak"].get_segments()) + len(lcs["strong"].get_segments()) == len(c)
    # widths proportional to f_n, the largest at max_width; two grey levels
    w = np.concatenate([lcs["weak"].get_linewidths(), lcs["strong"].get_linewidths()])
    assert w.max() == pytest.approx(3.0)
    assert lcs["weak"].get_colors()[0][0] > lcs["strong"].get_colors()[0][0]
    # segments start at particle 1's centre and follow the branch vector
    seg = lcs["strong"].get_segments()[0]
    i = np.flatnonzero(~weak)[0]
    np.testing.assert_allclose(seg[1] - seg[0], c.branch[i])
    # one circle per particle
    assert len(lcs["particles"].get_offsets()) == len(biax.particles)
    assert ax.get_xlabel() == "$x$" and ax.get_aspect() == 1.0
    ax.figure.savefig(tmp_path / "net.png")
    assert (tmp_path / "net.png").stat().st_size > 5000


def test_force_network_fast_on_1e4_contacts(tmp_path):
    rng = np.random.default_rng(0)
    n = 10_000
    cs = harmonic_contacts_2d(0.3, 0.4, 0.1, n=n, rng=rng)
    pos = rng.uniform(0, 100, (2 * n, 2))
    frame = Frame(cs, particles=Particles(np.arange(2 * n), pos, radius=np.full(2 * n, 0.5)))
    t = time.perf_counter()
    ax = plot.force_network(frame)
    ax.figure.savefig(tmp_path / "big.png", dpi=60)
    elapsed = time.perf_counter() - t
    assert sum(len(c.get_segments()) for c in ax.collections if c.get_label() in ("weak", "strong")) == n
    assert elapsed < 20  # generous: a per-contact plot() call would take minutes (measured ~0.5 s)


def test_force_network_needs_positions_and_2d():
    cs = harmonic_contacts_2d(0.3, 0.4, 0.1, n=50)
    with pytest.raises(MissingFieldError, match="particles"):
        plot.force_network(cs)
    with pytest.raises(ValueError, match="2D"):
        plot.force_network(harmonic_contacts_3d(0.2, 0.1, 0.0))
    # contact points are enough
    cp = ContactSet(cs.id1, cs.id2, cs.branch, cs.normal, cs.force, contact_point=cs.branch * 3, volume=1.0)
    ax = plot.force_network(cp)
    assert sum(len(c.get_segments()) for c in ax.collections) == 50


def test_xi_figure_lines_and_labels(biax):
    curve = xi_curve(biax.contacts)
    ax = plot.xi_figure(curve)
    assert _labels(ax) == [r"$q(\xi)/p$", r"$a(\xi)$", r"$a_n(\xi)$", r"$a_t(\xi)$"]
    assert "xi" in ax.get_xlabel()
    q = ax.lines[0]
    np.testing.assert_allclose(q.get_ydata()[-1], curve.q_total_over_p)
    # without tangential forces: no a_t line
    c = biax.contacts
    only_fn = ContactSet(c.id1, c.id2, c.branch, c.normal, normal_force=c.f_n, volume=c.volume)
    assert len(_labels(plot.xi_figure(only_fn))) == 3


def test_accessible_states_envelope_and_trajectories(biax_series):
    df = biax_series
    ax = plot.accessible_states(
        3.0, 4.0, [df, (np.array([3.1, 3.3, 3.5]), np.array([0.0, 0.1, 0.2]))], labels=["LAMMPS biax2d", "made up"]
    )
    labels = _labels(ax)
    assert r"$a_{max}(z)$" in labels and "LAMMPS biax2d" in labels and "made up" in labels
    env = next(ln for ln in ax.lines if ln.get_label() == r"$a_{max}(z)$")
    assert env.get_ydata().max() == pytest.approx(2 / 7, rel=1e-4)  # seed: z_c = 3.5, a_c = 2/7
    assert any("3.5" in t for t in labels)
    assert ax.get_xlabel().endswith("$z$") and ax.get_ylabel().endswith("$a$")
    traj = next(ln for ln in ax.lines if ln.get_label() == "LAMMPS biax2d")
    np.testing.assert_allclose(traj.get_xdata(), df["z"])
    # a fit result works as the first argument
    fit = fit_accessible_states([3.2, 3.5, 3.8], [0.1, 0.2, 0.1], z_min=3.0)
    ax2 = plot.accessible_states(fit)
    assert _labels(ax2)[0] == "accessible states"
    with pytest.raises(ValueError, match="labels"):
        plot.accessible_states(3.0, 4.0, [df], labels=["a", "b"])


def test_series_figure_panels_window_and_bands(biax_series):
    from granfabric.series import CriticalState

    df = biax_series.copy()
    cs = CriticalState(2, len(df), float(df["strain_q"].iloc[2]), len(df) - 2, ("q_over_p",), 0.02, {}, {})
    df["q_over_p_lo"], df["q_over_p_hi"] = df["q_over_p"] - 0.01, df["q_over_p"] + 0.01
    fig = plot.series_figure(df, critical=cs)
    axes = fig.axes
    assert len(axes) == 4
    assert axes[-1].get_xlabel() == r"cumulative shear strain $\varepsilon_q$"
    assert [ln.get_label() for ln in axes[0].lines] == [
        r"$q/p$ measured",
        r"$q/p$ predicted (first order)",
        r"$q/p$ predicted (exact)",
    ]
    assert [ln.get_label() for ln in axes[1].lines] == ["$a$", "$a_n$", "$a_t$"]
    np.testing.assert_allclose(axes[0].lines[0].get_xdata(), df["strain_q"])
    # the critical window is shaded on each panel, from the window's first strain
    for ax in axes:
        spans = list(ax.patches)
        assert len(spans) == 1
        x0 = spans[0].get_x() if hasattr(spans[0], "get_x") else spans[0].get_xy()[0][0]
        assert x0 == pytest.approx(df["strain_q"].iloc[2])
    assert len(axes[0].collections) == 1  # the q/p band


def test_force_pdf_figure_fits(biax, tmp_path):
    fig = plot.force_pdf_figure(biax, bins=30)
    lin, log = fig.axes
    assert log.get_xscale() == "log" and log.get_yscale() == "log" and lin.get_yscale() == "linear"
    ref = force_pdf(biax.contacts, scale="linear", bins=30)
    data = lin.lines[0]
    np.testing.assert_allclose(data.get_ydata(), ref.density[ref.counts > 0])
    labels = " ".join(_labels(lin) + _labels(log))
    assert f"{ref.strong_decay:.3g}" in labels and f"{ref.weak_exponent:.3g}" in labels
    assert lin.get_xlabel() == r"$f_n/\langle f_n\rangle$"
    fig.savefig(tmp_path / "pdf.svg")


def test_direction_density_lambert_equal_area():
    rng = np.random.default_rng(1)
    a = 0.4
    cs = harmonic_contacts_3d(a, 0.2, 0.05, n=40_000, rng=rng)
    ax = plot.direction_density(cs, axis="z", rings=5, sectors=8, colorbar=False)
    vals = np.asarray(ax.collections[0].get_array()).reshape(5, 8)
    assert vals.mean() == pytest.approx(1.0)  # equal-area cells: the mean of 4 pi P is 1
    # ring k holds cos(Theta) in [1 - (k+1)/5, 1 - k/5] (rho^2 = 2(1 - cos)); its exact mean of
    # 4 pi P = 1 + a(3 cos^2 - 1) over that band of solid angle (uniform in cos Theta):
    hi = 1 - np.arange(5) / 5
    lo = hi - 0.2
    expected = 1 + a * ((hi**3 - lo**3) / (hi - lo) - 1)
    np.testing.assert_allclose(vals.mean(axis=1), expected, atol=0.05)
    iso = plot.direction_density(harmonic_contacts_3d(0.0, 0.0, 0.0, n=20_000, rng=rng), colorbar=True)
    v = np.asarray(iso.collections[0].get_array())
    assert abs(v.mean() - 1) < 1e-12 and v.std() < 0.3
    with pytest.raises(ValueError, match="3D"):
        plot.direction_density(harmonic_contacts_2d(0.1, 0.1, 0.1))


def test_rose_on_a_plane_3d():
    rng = np.random.default_rng(2)
    cs = harmonic_contacts_3d(0.4, 0.3, 0.1, n=30_000, rng=rng)
    ax = plot.rose(cs, kind="P", bins=12, plane="xz")
    assert len(ax.patches) == 24 and len(ax.lines) == 1
    heights = np.array([p.get_height() for p in ax.patches[:12]])
    # P is largest along z (theta = pi/2 in the xz plane) and smallest along x
    assert np.argmax(heights) in (5, 6) and heights[[0, 11]].mean() < heights[[5, 6]].mean()
    curve = ax.lines[0].get_ydata()
    assert np.sum(curve[:721]) * (np.pi / 720) == pytest.approx(1.0, rel=1e-2)
    ax = plot.rose(cs, kind="fn", bins=12)  # default: the major-minor stress plane
    assert "stress plane" in ax.get_title()
    plot.rose(cs, kind="ft", bins=12, plane=[0, 1, 0])
    with pytest.raises(ValueError, match="plane"):
        plot.rose(cs, plane="xx")


def _trajectory_table_without_a():
    import pandas as pd

    return pd.DataFrame({"z": [3.2, 3.4]})


@pytest.mark.parametrize(
    "call, error, match",
    [
        (lambda c2, c3: plot.rose(c2, kind="bogus"), OptionError, r"kind must be one of 'P', 'fn', 'ft'; got 'bogus'"),
        (lambda c2, c3: plot.rose(c3, kind="f_n"), OptionError, r"kind must be one of 'P', 'fn', 'ft'; got 'f_n'"),
        (lambda c2, c3: plot.rose(c3, plane="xx"), OptionError, r"plane must be two of 'xyz' \(e\.g\. 'xz'\)"),
        (lambda c2, c3: plot.rose(c3, plane=[0, 0, 0]), OptionError, r"plane must be a non-zero 3-vector"),
        (
            lambda c2, c3: plot.force_network(np.zeros((3, 2))),
            InputTypeError,
            r"force_network: expected a ContactSet or a Frame, got ndarray",
        ),
        (lambda c2, c3: plot.force_network(c3), OptionError, r"force_network draws 2D frames; for 3D use"),
        (lambda c2, c3: plot.accessible_states(3.0), OptionError, r"give z_max \(or an AccessibleStatesFit"),
        (
            lambda c2, c3: plot.accessible_states(3.0, 4.0, _trajectory_table_without_a()),
            OptionError,
            r"a trajectory table needs columns 'z' and 'a'",
        ),
        (
            lambda c2, c3: plot.accessible_states(3.0, 4.0, ([3.1, 3.2], [0.1])),
            OptionError,
            r"a trajectory is \(z, a\) of equal 1D lengths, got shapes \(2,\) and \(1,\)",
        ),
        (
            lambda c2, c3: plot.accessible_states(3.0, 4.0, [([3.1], [0.1])], labels=["a", "b"]),
            OptionError,
            r"2 labels for 1 trajectories",
        ),
        (
            lambda c2, c3: plot.direction_density(c3, axis="w"),
            OptionError,
            r"axis must be 'x', 'y', 'z', 'major' or a vector, got 'w'",
        ),
        (lambda c2, c3: plot.direction_density(c3, axis=[0, 0, 0]), OptionError, r"axis must be a non-zero 3-vector"),
        (
            lambda c2, c3: plot.direction_density(c2),
            OptionError,
            r"direction_density is for 3D contacts; in 2D use rose",
        ),
        (lambda c2, c3: plot.direction_density(c3, rings=0), OptionError, r"rings and sectors must be positive"),
        (
            lambda c2, c3: plot.force_pdf_figure("contacts.csv"),
            InputTypeError,
            r"force_pdf_figure: expected a ContactSet or a Frame, got str",
        ),
    ],
)
def test_bad_arguments_raise_the_documented_errors(call, error, match):
    c2, c3 = harmonic_contacts_2d(0.3, 0.2, 0.1, n=200), harmonic_contacts_3d(0.3, 0.2, 0.1, n=400)
    with pytest.raises(error, match=match) as info:
        call(c2, c3)
    assert isinstance(info.value, GranfabricError)
    assert isinstance(info.value, ValueError if error is OptionError else TypeError)
