"""Figures (matplotlib).  Every function returns its Figure or Axes and never calls ``show()``.

Style: restrained, colour-blind-safe (Okabe-Ito palette), symbols as in the
seed paper.
"""

from __future__ import annotations

import numpy as np

from .contacts import ContactSet
from .fabric import FourierFit, fourier_fit

__all__ = ["PALETTE", "fourier_fit_figure", "rose"]

#: Okabe-Ito colour-blind-safe palette.
PALETTE = {
    "black": "#000000", "orange": "#E69F00", "sky": "#56B4E9", "green": "#009E73",
    "yellow": "#F0E442", "blue": "#0072B2", "vermillion": "#D55E00", "purple": "#CC79A7",
}

_LABELS = {
    "P": (r"$P(\theta)$", "density"),
    "fn": (r"$\langle f_n\rangle(\theta)$", "force"),
    "ft": (r"$\langle f_t\rangle(\theta)$", "force"),
}


def _plt():
    import matplotlib.pyplot as plt

    return plt


def _series(fit: FourierFit, kind: str):
    if kind == "P":
        return fit.density, np.ones_like(fit.valid), fit.P
    if kind == "fn":
        return fit.fn_mean, fit.valid, fit.fn
    if kind == "ft":
        if fit.ft_mean is None:
            fit.ft(0.0)  # raises MissingFieldError naming the field
        return fit.ft_mean, fit.valid, fit.ft
    raise ValueError(f"kind must be 'P', 'fn' or 'ft', got {kind!r}")


def fourier_fit_figure(fit: FourierFit, *, fig=None):
    """Goodness of fit of :func:`granfabric.fabric.fourier_fit`.

    For each of P(theta), <f_n>(theta) and <f_t>(theta) (when known): the
    bin values and the fitted harmonic form (top), and the residuals (bottom),
    with R^2 and the fitted anisotropy in the title.

    Returns
    -------
    matplotlib.figure.Figure
    """
    plt = _plt()
    kinds = ["P", "fn"] + (["ft"] if fit.ft_mean is not None else [])
    if fig is None:
        fig = plt.figure(figsize=(3.6 * len(kinds), 4.8), layout="constrained")
    axes = fig.subplots(2, len(kinds), sharex=True, gridspec_kw={"height_ratios": [3, 1]}, squeeze=False)
    th = np.linspace(0, np.pi, 361)
    params = {"P": ("a", fit.a), "fn": ("a_n", fit.a_n), "ft": ("a_t", fit.a_t)}
    for k, kind in enumerate(kinds):
        y, valid, fn = _series(fit, kind)
        ok = valid.astype(bool)
        top, bottom = axes[0, k], axes[1, k]
        top.plot(fit.bin_centres[ok], y[ok], "o", ms=3, color=PALETTE["blue"], label="bins")
        top.plot(th, fn(th), "-", color=PALETTE["vermillion"], label=f"order-{fit.order} fit")
        name, amp = params[kind]
        top.set_title(f"{_LABELS[kind][0]}: ${name}$ = {amp:.3g}, $R^2$ = {fit.r2[kind]:.3f}", fontsize=9)
        top.set_ylabel(_LABELS[kind][1])
        bottom.axhline(0, color="0.6", lw=0.8)
        bottom.plot(fit.bin_centres[ok], y[ok] - fn(fit.bin_centres[ok]), "o", ms=3, color=PALETTE["blue"])
        bottom.set_xlabel(r"$\theta$ (rad)")
        bottom.set_ylabel("residual")
        bottom.set_xlim(0, np.pi)
    axes[0, 0].legend(frameon=False, fontsize=8)
    return fig


def rose(contacts: ContactSet, *, kind: str = "P", bins: int = 36, ax=None, fit: bool = True):
    """Polar rose diagram of P(theta), <f_n>(theta) or <f_t>(theta) (2D).

    Bars are the binned data over [0, 2 pi) (each contact counted at theta
    and theta + pi, since contacts have no polarity); the fitted harmonic form
    of :func:`granfabric.fabric.fourier_fit` is drawn over them.

    Returns
    -------
    matplotlib.axes.Axes (polar)
    """
    plt = _plt()
    ff = fourier_fit(contacts, bins=bins)
    y, valid, fn = _series(ff, kind)
    if ax is None:
        _, ax = plt.subplots(subplot_kw={"projection": "polar"}, figsize=(4, 4))
    width = np.pi / bins
    centres = np.concatenate([ff.bin_centres, ff.bin_centres + np.pi])
    values = np.concatenate([np.where(valid, y, 0.0)] * 2)
    ax.bar(centres, values, width=width, bottom=0, color=PALETTE["sky"], edgecolor="white", linewidth=0.5)
    if fit:
        th = np.linspace(0, 2 * np.pi, 721)
        ax.plot(th, fn(np.mod(th, np.pi)), color=PALETTE["vermillion"], lw=1.5)
    ax.set_title(_LABELS[kind][0], fontsize=10)
    return ax
