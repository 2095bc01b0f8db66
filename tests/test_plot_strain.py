"""Series figures use the test's own strain when the series has it (issue 16, item 7), and say which."""

import pathlib

import numpy as np
import pytest

from granfabric import Frame, plot
from granfabric.io import read
from granfabric.series import analyze_series

ROOT = pathlib.Path(__file__).resolve().parents[1]
SYN = ROOT / "reference_data" / "synthetic"


def _frames(key):
    c = read(SYN / "contacts_2d.csv").contacts
    return [Frame(c, step=k, metadata={key: 0.0032 * (k + 1)}) for k in range(4)]


@pytest.mark.parametrize(
    "key, label",
    [
        ("axial_strain", r"axial strain $\varepsilon_a$ of the test (from the prepared state)"),
        ("shear_strain_test", r"shear strain $\gamma$ of the test (from the prepared state)"),
    ],
)
def test_series_figure_uses_strain_test(key, label):
    df = analyze_series(_frames(key), progress=False)
    assert df.attrs["strain_test"] == key
    fig = plot.series_figure(df)
    assert fig.axes[-1].get_xlabel() == label
    np.testing.assert_allclose(fig.axes[0].lines[0].get_xdata(), 0.0032 * np.arange(1, 5))
    # the first frame is one output interval into the test: not 0, unlike strain_q
    assert fig.axes[0].lines[0].get_xdata()[0] == pytest.approx(0.0032)
    dq = df.copy()
    dq["strain_q"] = [0.0, 0.1, 0.2, 0.3]  # these frames have no geometry to measure strain_q from
    fig_q = plot.series_figure(dq, strain="strain_q")
    assert fig_q.axes[-1].get_xlabel() == r"cumulative shear strain $\varepsilon_q$"


def test_mixed_or_missing_strain_test():
    mixed = analyze_series(_frames("axial_strain")[:2] + _frames("shear_strain_test")[2:], progress=False)
    assert "strain_test" not in mixed.attrs
    x, label = plot.strain_axis(mixed)
    assert label == "strain of the test (from the prepared state)"
    c = read(SYN / "contacts_2d.csv").contacts
    plain = analyze_series([Frame(c, step=k) for k in range(3)], progress=False)
    assert plain["strain_test"].isna().all() and "strain_test" not in plain.attrs
    plain["strain_q"] = [0.0, 0.1, 0.2]
    x, label = plot.strain_axis(plain)
    assert label == r"cumulative shear strain $\varepsilon_q$" and list(x) == [0.0, 0.1, 0.2]
    x, label = plot.strain_axis(plain, "strain_test")  # asked for but empty: the frame number
    assert label == "frame" and list(x) == [0.0, 1.0, 2.0]


def test_cli_plot_series_of_a_run(tmp_path, capsys):
    from granfabric.adapters.nscd import write_frames

    from granfabric.cli import main

    run = tmp_path / "run"
    list(write_frames(_frames("axial_strain"), run))
    out = tmp_path / "series.svg"
    assert main(["plot", "series", str(run), "-o", str(out)]) == 0
    assert "axial strain" in out.read_text()
