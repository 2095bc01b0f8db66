"""Figures render headless and show what they claim."""

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

from granfabric import ContactSet, MissingFieldError
from granfabric.fabric import fourier_fit
from granfabric.plot import fourier_fit_figure, rose
from granfabric.testing import harmonic_contacts_2d


def test_fourier_fit_figure(tmp_path):
    cs = harmonic_contacts_2d(0.3, 0.4, 0.1, n=3000)
    fit = fourier_fit(cs, bins=24)
    fig = fourier_fit_figure(fit)
    axes = fig.axes
    assert len(axes) == 6
    # top row: bin markers (24 points) and the fitted curve
    assert len(axes[0].lines[0].get_xdata()) == 24
    assert "0.3" in axes[0].get_title()
    fig.savefig(tmp_path / "fit.png")
    assert (tmp_path / "fit.png").stat().st_size > 1000


def test_rose_bars_and_fit():
    cs = harmonic_contacts_2d(0.3, 0.4, 0.1, n=3000)
    ax = rose(cs, kind="fn", bins=18)
    assert len(ax.patches) == 36  # each bin at theta and theta + pi
    assert len(ax.lines) == 1
    only_fn = ContactSet(cs.id1, cs.id2, cs.branch, cs.normal, normal_force=cs.f_n, volume=1.0)
    with pytest.raises(MissingFieldError, match="force"):
        rose(only_fn, kind="ft")
    fig = fourier_fit_figure(fourier_fit(only_fn))
    assert len(fig.axes) == 4  # no <f_t> panel without tangential forces
    np.testing.assert_allclose(ax.lines[0].get_ydata().max(), 1.4, rtol=1e-2)
