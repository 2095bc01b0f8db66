"""Figures (matplotlib).  Every function returns its Figure or Axes and never calls ``show()``.

Style: restrained, colour-blind-safe (Okabe-Ito palette), symbols as in the
seed paper.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from .contacts import ContactSet, Frame
from .errors import InputTypeError, InsufficientDataError, MissingFieldError, OptionError, check_choice
from .fabric import FourierFit, fourier_fit

if TYPE_CHECKING:
    import pandas as pd
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike

    from .contacts import Particles
    from .networks import XiCurve
    from .series import CriticalState
    from .states import AccessibleStatesFit

__all__ = [
    "NETWORK_GREYS",
    "PALETTE",
    "STRAIN_LABELS",
    "accessible_states",
    "direction_density",
    "force_network",
    "force_pdf_figure",
    "fourier_fit_figure",
    "rose",
    "series_figure",
    "strain_axis",
    "xi_figure",
]

#: Okabe-Ito colour-blind-safe palette.
PALETTE = {
    "black": "#000000",
    "orange": "#E69F00",
    "sky": "#56B4E9",
    "green": "#009E73",
    "yellow": "#F0E442",
    "blue": "#0072B2",
    "vermillion": "#D55E00",
    "purple": "#CC79A7",
}

_LABELS = {
    "P": (r"$P(\theta)$", "density"),
    "fn": (r"$\langle f_n\rangle(\theta)$", "force"),
    "ft": (r"$\langle f_t\rangle(\theta)$", "force"),
}


def _plt():
    import matplotlib.pyplot as plt

    return plt


_KINDS = ("P", "fn", "ft")


def _series(fit: FourierFit, kind: str):
    check_choice("kind", kind, _KINDS)
    if kind == "P":
        return fit.density, np.ones_like(fit.valid), fit.P
    if kind == "fn":
        return fit.fn_mean, fit.valid, fit.fn
    if fit.ft_mean is None:
        fit.ft(0.0)  # raises MissingFieldError naming the field
    return fit.ft_mean, fit.valid, fit.ft


def fourier_fit_figure(fit: FourierFit, *, fig: Figure | None = None) -> Figure:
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


def rose(
    contacts: ContactSet,
    *,
    kind: str = "P",
    bins: int = 36,
    ax: Axes | None = None,
    fit: bool = True,
    plane: str | ArrayLike | None = None,
    band: float = 15.0,
) -> Axes:
    """Polar rose diagram of P(theta), <f_n>(theta) or <f_t>(theta).

    2D: bars are the binned data over [0, 2 pi) (each contact counted at
    theta and theta + pi, since contacts have no polarity); the fitted
    harmonic form of :func:`granfabric.fabric.fourier_fit` (seed eq. Pff) is
    drawn over them.

    3D: the same on a plane, from the contacts whose normals lie within
    ``band`` degrees of it (theta measured in the plane); the curve is the
    3D harmonic form of :func:`granfabric.fabric.anisotropies` about the
    major principal stress direction ``m``, evaluated on the plane:
    ``P ~ 1 + a (3 cos^2 Theta - 1)`` (normalised over [0, pi) like the
    bars), ``<f_n> = <f> (1 + a_n (3 cos^2 Theta - 1))``,
    ``<f_t> = -<f> a_t sin 2 Theta`` along ``e_Theta``, with
    ``cos Theta = n . m``.

    Parameters
    ----------
    contacts : ContactSet
    kind : {"P", "fn", "ft"}
    bins : int
        Bins over [0, pi).
    ax : polar matplotlib Axes, optional
    fit : bool
        Draw the harmonic form.
    plane : str or array_like (3,), optional
        3D only: two axis letters (``"xz"``: theta from x towards z) or the
        plane's normal vector; default the plane of the major and minor
        principal stress directions.
    band : float
        3D only: half-width (degrees) of the band of normals around the plane.

    Returns
    -------
    matplotlib.axes.Axes (polar)

    Raises
    ------
    OptionError
        An unknown ``kind``; in 3D a bad ``plane``.
    MissingFieldError
        ``kind="ft"`` without tangential forces.
    """
    check_choice("kind", kind, _KINDS)
    plt = _plt()
    if contacts.dim == 3:
        if ax is None:
            _, ax = plt.subplots(subplot_kw={"projection": "polar"}, figsize=(4, 4))
        return _rose_3d(contacts, kind, bins, ax, fit, plane, band)
    ff = fourier_fit(contacts, bins=bins)
    y, valid, fn = _series(ff, kind)
    if ax is None:
        _, ax = plt.subplots(subplot_kw={"projection": "polar"}, figsize=(4, 4))
    width = np.pi / bins
    centres = np.concatenate([ff.bin_centres, ff.bin_centres + np.pi])
    values = np.concatenate([np.where(valid, y, 0.0)] * 2)
    # a polar axis cannot show negative radii: <f_t> is drawn as |<f_t>|, its sign by colour
    colours = np.where(values >= 0, PALETTE["sky"], PALETTE["orange"])
    ax.bar(
        centres, np.abs(values), width=width, bottom=0, color=colours, edgecolor="white", linewidth=0.5, label="bins"
    )
    if fit:
        th = np.linspace(0, 2 * np.pi, 721)
        name, amp = {"P": ("a", ff.a), "fn": ("a_n", ff.a_n), "ft": ("a_t", ff.a_t)}[kind]
        ax.plot(
            th,
            np.abs(fn(np.mod(th, np.pi))),
            color=PALETTE["vermillion"],
            lw=1.5,
            label=rf"harmonic fit, ${name}$ = {amp:.3g}",
        )
    ax.set_title(_LABELS[kind][0] + (" (|value|; orange < 0)" if kind == "ft" else ""), fontsize=10)
    _rose_axes(ax, centres, np.abs(values))
    return ax


def _rose_axes(ax, centres: np.ndarray, radii: np.ndarray) -> None:
    """Radial ticks of a rose that do not overlap, and the legend of its curves below the disc.

    At most three radial tick labels (no label at the centre, where they
    crowd), in a small font, placed along the direction with the shortest
    bars so that they sit on white; the legend (bins, fitted curve) goes
    under the polar disc, outside it.
    """
    from matplotlib.ticker import MaxNLocator

    ax.yaxis.set_major_locator(MaxNLocator(nbins=3, prune="lower"))
    ax.tick_params(axis="y", labelsize=6)
    ax.tick_params(axis="x", labelsize=7)
    if radii.size:
        ax.set_rlabel_position(float(np.degrees(centres[int(np.argmin(radii))])))
    handles, labels = ax.get_legend_handles_labels()
    if handles:
        ax.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2, frameon=False, fontsize=7)


# --------------------------------------------------------------------------
# helpers
# --------------------------------------------------------------------------
def _frame_parts(obj, what: str, particles=None):
    """(contacts, particles, cell) from a Frame or a ContactSet (+ particles)."""
    if isinstance(obj, Frame):
        return obj.contacts, particles if particles is not None else obj.particles, obj.cell
    if isinstance(obj, ContactSet):
        return obj, particles, None
    raise InputTypeError(f"{what}: expected a ContactSet or a Frame, got {type(obj).__name__}", option="contacts")


def _contacts_of(obj, what: str) -> ContactSet:
    """The contact set of a Frame (which must carry contacts) or a ContactSet."""
    from .networks.threshold import contacts_of

    return contacts_of(obj, what)


def _new_ax(ax, figsize=(4.5, 4.0), **kw):
    if ax is not None:
        return ax
    _, ax = _plt().subplots(figsize=figsize, layout="constrained", **kw)
    return ax


#: Grey levels of the weak and the strong network (seed Fig. forces).
NETWORK_GREYS = ("0.68", "0.0")


# --------------------------------------------------------------------------
# force network (seed Fig. forces)
# --------------------------------------------------------------------------
def force_network(
    frame: Frame | ContactSet,
    *,
    particles: Particles | None = None,
    xi: float = 1.0,
    mean_over: str = "all",
    max_width: float = 3.0,
    circles: bool = True,
    greys: tuple[str, str] = NETWORK_GREYS,
    ax: Axes | None = None,
) -> Axes:
    r"""Weak and strong normal forces as segments between particle centres (2D).

    Each contact is a segment from the centre of particle 1 to the centre of
    particle 1 plus the branch vector ``l`` (so contacts across a periodic
    boundary stick out of the cell rather than spanning it).  Line width is
    proportional to ``|f_n|`` (``max_width`` points for the largest force).
    Contacts of the weak network :math:`\mathcal S(\xi)`,
    :math:`f_n < \xi\langle f_n\rangle`, are drawn in the light grey level,
    the strong ones in the dark level (seed section 6, Fig. forces).
    Particles are drawn as circles when their radii are known.

    One :class:`~matplotlib.collections.LineCollection` per network and one
    :class:`~matplotlib.collections.EllipseCollection` for the particles:
    no per-contact plot call (about 0.1 s for 10^4 contacts, rendering
    included).

    Parameters
    ----------
    frame : Frame or ContactSet
        2D.  Particle centres come from ``frame.particles`` (or
        ``particles=``); without them, segments are centred on the contact
        points (``contact_point``) when known.
    particles : Particles, optional
    xi : float
        Weak/strong threshold in units of ``<f_n>``.
    mean_over : {"all", "force-bearing"}
        See :func:`granfabric.networks.mean_normal_force`.
    max_width : float
        Line width (points) of the largest ``|f_n|``.
    circles : bool
        Draw the particles (needs radii).
    greys : (str, str)
        Matplotlib grey levels of the weak and the strong network.
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
        ``ax.collections`` holds the weak and the strong LineCollection
        (``get_label()`` ``"weak"``/``"strong"``) and, with radii, the
        particles (label ``"particles"``).

    Raises
    ------
    OptionError
        For 3D data.
    InputTypeError
        ``frame`` is neither a Frame nor a ContactSet.
    MissingFieldError
        Neither particle centres nor contact points known.
    """
    from matplotlib.collections import EllipseCollection, LineCollection
    from matplotlib.lines import Line2D

    from .networks import mean_normal_force

    c, parts, cell = _frame_parts(frame, "force_network", particles)
    if c.dim != 2:
        raise OptionError(
            "force_network draws 2D frames; for 3D use direction_density() or rose(..., plane=...)",
            option="frame",
            value=c.dim,
        )
    fn = c.f_n
    if parts is not None:
        start = parts.position[parts.index_of(c.id1)]
        end = start + c.branch
    elif c.contact_point is not None:
        start = c.contact_point - 0.5 * c.branch
        end = c.contact_point + 0.5 * c.branch
    else:
        raise MissingFieldError(
            "particles", "the force network", "give a Frame with particles, particles=, or contact points"
        )
    segs = np.stack([start, end], axis=1)
    ax = _new_ax(ax, figsize=(5.0, 5.0))
    weak = fn < float(xi) * mean_normal_force(c, mean_over=mean_over) if len(c) else np.zeros(0, bool)
    top = float(np.abs(fn).max()) if len(c) else 1.0
    widths = max_width * np.abs(fn) / (top if top > 0 else 1.0)
    if circles and parts is not None and parts.radius is not None:
        d = 2 * parts.radius
        circ = EllipseCollection(
            d,
            d,
            np.zeros_like(d),
            units="xy",
            offsets=parts.position,
            offset_transform=ax.transData,
            facecolors="none",
            edgecolors="0.82",
            linewidths=0.4,
            label="particles",
        )
        ax.add_collection(circ, autolim=False)
    for name, mask, grey, z in (("weak", weak, greys[0], 2), ("strong", ~weak, greys[1], 3)):
        lc = LineCollection(segs[mask], linewidths=widths[mask], colors=grey, capstyle="round", zorder=z, label=name)
        ax.add_collection(lc, autolim=False)
    pts = [segs.reshape(-1, 2)] if len(c) else []
    if parts is not None:
        r = parts.radius if parts.radius is not None else np.zeros(len(parts))
        pts += [parts.position - r[:, None], parts.position + r[:, None]]
    if cell is not None:
        corners = cell.origin + np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], float) @ cell.matrix
        ax.plot(corners[:, 0], corners[:, 1], color=PALETTE["blue"], lw=0.8, ls="--", label="cell")
        pts.append(corners)
    if pts:
        allp = np.concatenate(pts)
        lo, hi = allp.min(axis=0), allp.max(axis=0)
        pad = 0.02 * float(np.max(hi - lo)) if allp.size else 1.0
        ax.set_xlim(lo[0] - pad, hi[0] + pad)
        ax.set_ylim(lo[1] - pad, hi[1] + pad)
    ax.set_aspect("equal")
    ax.set_xlabel(r"$x$")
    ax.set_ylabel(r"$y$")
    handles = [
        Line2D([], [], color=greys[0], lw=2, label=rf"weak: $f_n < {xi:g}\langle f_n\rangle$ ({int(weak.sum())})"),
        Line2D([], [], color=greys[1], lw=2, label=f"strong ({int((~weak).sum())})"),
    ]
    # outside the sample, to its right (constrained layout makes room for it)
    ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.02, 1.0), borderaxespad=0, fontsize=7, frameon=False)
    ax.set_title(r"normal forces, width $\propto f_n$", fontsize=9)
    return ax


# --------------------------------------------------------------------------
# xi curve (seed Fig. qxi)
# --------------------------------------------------------------------------
def xi_figure(
    curve: XiCurve | ContactSet | Frame, *, ax: Axes | None = None, xi_max: float | None = None, **xi_curve_options: Any
) -> Axes:
    r"""Partial deviator :math:`q(\xi)/p` and anisotropies :math:`a(\xi), a_n(\xi), a_t(\xi)` against :math:`\xi`.

    The seed's partial-stress figure (section 6, Fig. qxi): for the contacts
    with :math:`f_n < \xi\langle f_n\rangle`, the deviator they carry
    (nearly zero up to :math:`\xi = 1`: the weak network carries no shear)
    and their fabric and force anisotropies, signed along the major
    principal stress direction (negative: privileged direction
    perpendicular to it).  A dotted line marks the weak/strong split
    :math:`\xi = 1`.

    Parameters
    ----------
    curve : XiCurve, ContactSet or Frame
        A :class:`~granfabric.networks.XiCurve`, or contacts for
        :func:`granfabric.networks.xi_curve` (``**xi_curve_options`` passed on).
    ax : matplotlib Axes, optional
    xi_max : float, optional
        Right end of the abscissa (default: the largest finite threshold).

    Returns
    -------
    matplotlib.axes.Axes
        Lines labelled ``q(xi)/p``, ``a``, ``a_n`` and (with tangential
        forces) ``a_t`` in the legend.
    """
    from .networks import XiCurve, xi_curve

    if not isinstance(curve, XiCurve):
        curve = xi_curve(curve, **xi_curve_options)
    ax = _new_ax(ax)
    x = np.asarray(curve.xi, float)
    order = np.argsort(x)
    fin = order[np.isfinite(x[order])]
    xs = x[fin]
    series = [
        (r"$q(\xi)/p$", curve.q_over_p, PALETTE["black"], "-"),
        (r"$a(\xi)$", curve.a, PALETTE["blue"], "--"),
        (r"$a_n(\xi)$", curve.a_n, PALETTE["vermillion"], "-."),
        (r"$a_t(\xi)$", curve.a_t, PALETTE["green"], ":"),
    ]
    for label, y, colour, ls in series:
        if y is None:
            continue
        yy = np.asarray(y, float)[fin]
        ok = np.asarray(curve.defined, bool)[fin] if label != r"$q(\xi)/p$" else np.ones(xs.size, bool)
        ax.plot(xs[ok], yy[ok], ls, color=colour, lw=1.5, label=label)
    ax.axhline(0.0, color="0.6", lw=0.8, zorder=0)
    ax.axvline(1.0, color="0.4", lw=0.8, ls=":", zorder=0)
    ax.set_xlim(0, xi_max if xi_max is not None else (float(xs.max()) if xs.size else 1.0))
    ax.set_xlabel(r"$\xi = f_n/\langle f_n\rangle$ threshold")
    ax.set_ylabel(r"$q(\xi)/p$, anisotropies")
    ax.legend(frameon=False, fontsize=8)
    return ax


# --------------------------------------------------------------------------
# accessible states (seed Figs. amax and az)
# --------------------------------------------------------------------------
def _trajectories(trajectories):
    if trajectories is None:
        return []
    if hasattr(trajectories, "columns") or (
        isinstance(trajectories, tuple) and len(trajectories) == 2 and np.ndim(trajectories[0]) == 1
    ):
        trajectories = [trajectories]
    out = []
    for t in trajectories:
        if hasattr(t, "columns"):
            if "z" not in t or "a" not in t:
                raise OptionError("a trajectory table needs columns 'z' and 'a'", option="trajectories")
            z, a = t["z"].to_numpy(float), t["a"].to_numpy(float)
        else:
            z, a = (np.asarray(v, float) for v in t)
        if z.shape != a.shape or z.ndim != 1:
            raise OptionError(
                f"a trajectory is (z, a) of equal 1D lengths, got shapes {z.shape} and {a.shape}", option="trajectories"
            )
        ok = np.isfinite(z) & np.isfinite(a)
        out.append((z[ok], a[ok]))
    return out


def accessible_states(
    z_min: float | AccessibleStatesFit,
    z_max: float | None = None,
    trajectories: Any = None,
    *,
    labels: list[str] | None = None,
    form: str = "seed",
    ax: Axes | None = None,
) -> Axes:
    r"""Domain of accessible geometrical states :math:`a \le a_{max}(z)` with measured trajectories.

    Draws seed eq. amax, :math:`a_{max}(z) = k\min\{1 - z_{min}/z,\ z_{max}/z - 1\}`
    (:func:`granfabric.states.a_max`), shades the accessible domain, marks the
    two isotropic limit states :math:`(z_{min}, 0)` and :math:`(z_{max}, 0)`
    and the critical point :math:`(z_c, a_c)` (seed eq. ac), and draws each
    measured trajectory :math:`(z(t), a(t))` with an open marker at its start
    and a filled one at its end (seed Figs. amax and az).

    Parameters
    ----------
    z_min : float or AccessibleStatesFit
        Loosest isotropic coordination, or a fit from
        :func:`granfabric.states.fit_accessible_states` (then ``z_max`` and
        ``form`` come from it).
    z_max : float
    trajectories : (z, a) pair, DataFrame with columns ``z`` and ``a``, or a list of these
    labels : list of str, optional
        One per trajectory.
    form : {"seed", "pointwise"}
    ax : matplotlib Axes, optional

    Returns
    -------
    matplotlib.axes.Axes
        The envelope is the line labelled ``a_max(z)``; trajectories follow.

    Raises
    ------
    OptionError
        No ``z_max``; a trajectory that is not a ``(z, a)`` pair of equal
        1D lengths or a table with columns ``z`` and ``a``; as many
        ``labels`` as trajectories not given.
    """
    from .states import AccessibleStatesFit, a_max, critical_point

    if isinstance(z_min, AccessibleStatesFit):
        fit = z_min
        z_min, z_max, form = fit.z_min, fit.z_max, fit.form
    if z_max is None:
        raise OptionError("give z_max (or an AccessibleStatesFit as the first argument)", option="z_max")
    ax = _new_ax(ax)
    zc, ac = critical_point(z_min, z_max, form=form)
    z = np.linspace(z_min, z_max, 401)
    am = a_max(z, z_min, z_max, form=form)
    ax.fill_between(z, 0, am, color=PALETTE["sky"], alpha=0.25, lw=0, label="accessible states")
    ax.plot(z, am, "-", color=PALETTE["blue"], lw=1.5, label=r"$a_{max}(z)$")
    ax.plot([z_min, z_max], [0, 0], "s", color=PALETTE["blue"], ms=6, label="isotropic limit states")
    ax.plot([zc], [ac], "*", color=PALETTE["vermillion"], ms=11, label=rf"critical $(z_c, a_c)$ = ({zc:.3g}, {ac:.3g})")
    trajs = _trajectories(trajectories)
    if labels is not None and len(labels) != len(trajs):
        raise OptionError(f"{len(labels)} labels for {len(trajs)} trajectories", option="labels", value=labels)
    colours = [PALETTE[k] for k in ("black", "orange", "green", "purple", "vermillion", "sky")]
    zs, as_ = [z_min, z_max], [0.0, ac]
    for k, (tz, ta) in enumerate(trajs):
        col = colours[k % len(colours)]
        lab = labels[k] if labels is not None else f"trajectory {k + 1}"
        ax.plot(tz, ta, "-", color=col, lw=1.2, label=lab)
        if tz.size:
            ax.plot(tz[:1], ta[:1], "o", mfc="white", mec=col, ms=5)
            ax.plot(tz[-1:], ta[-1:], "o", color=col, ms=5)
            zs += [float(tz.min()), float(tz.max())]
            as_ += [float(ta.min()), float(ta.max())]
    span = max(zs) - min(zs)
    ax.set_xlim(min(zs) - 0.05 * span, max(zs) + 0.05 * span)
    ax.set_ylim(min(0.0, min(as_)) - 0.02, max(as_) * 1.15 + 0.01)
    ax.set_xlabel(r"coordination number $z$")
    ax.set_ylabel(r"fabric anisotropy $a$")
    ax.legend(frameon=False, fontsize=7)
    return ax


# --------------------------------------------------------------------------
# time series (seed Figs. qp, ae, ane_ate, qpp)
# --------------------------------------------------------------------------
def _band(ax, x, df, col, colour):
    lo, hi = f"{col}_lo", f"{col}_hi"
    if lo in df and hi in df:
        ax.fill_between(x, df[lo].to_numpy(float), df[hi].to_numpy(float), color=colour, alpha=0.2, lw=0)


#: Axis label of each strain column of a series (``strain_test`` by the key in ``df.attrs['strain_test']``).
STRAIN_LABELS = {
    "strain_q": r"cumulative shear strain $\varepsilon_q$",
    "strain_v": r"cumulative volumetric strain $\varepsilon_v$",
    "axial_strain": r"axial strain $\varepsilon_a$ of the test (from the prepared state)",
    "shear_strain_test": r"shear strain $\gamma$ of the test (from the prepared state)",
    "strain_test": "strain of the test (from the prepared state)",
}


def strain_axis(df: pd.DataFrame, strain: str | None = None) -> tuple[np.ndarray, str]:
    r"""The abscissa of a series figure and its label.

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`granfabric.series.analyze_series`.
    strain : str, optional
        A column.  Default: ``strain_test`` (the test's own strain from the
        prepared state, :func:`granfabric.series.frame_row`) when every row
        has it, else ``strain_q`` (cumulative shear strain from the first
        frame).  A column without a value in every row gives the frame number.

    Returns
    -------
    (ndarray, str)
        The values and the axis label, which names the strain:
        :data:`STRAIN_LABELS` (``strain_test`` as axial or shear strain by
        ``df.attrs['strain_test']``), the column name for other columns, or
        ``"frame"``.
    """
    if strain is None:
        strain = "strain_test" if "strain_test" in df and df["strain_test"].notna().all() else "strain_q"
    if strain in df and df[strain].notna().all():
        key = df.attrs.get("strain_test", "strain_test") if strain == "strain_test" else strain
        return df[strain].to_numpy(float), STRAIN_LABELS.get(key, STRAIN_LABELS.get(strain, strain))
    return np.arange(len(df), dtype=float), "frame"


def series_figure(
    df: pd.DataFrame,
    *,
    critical: CriticalState | None = None,
    strain: str | None = None,
    fig: Figure | None = None,
) -> Figure:
    r"""Evolution with the strain: the test's own strain when the series has it, else :math:`\varepsilon_q`.

    Four panels sharing the abscissa (seed Figs. qp, ae, ane_ate, qpp):
    :math:`q/p` measured and predicted from the anisotropies (seed eq. qcp /
    qcp3D, and the exact form); :math:`a`, :math:`a_n`, :math:`a_t`; the
    coordination number :math:`z`; the solid fraction :math:`\rho`.  The
    critical-state window of :func:`granfabric.series.critical_state` is
    shaded when given.  Columns ``<name>_lo`` / ``<name>_hi`` (e.g. from
    :func:`granfabric.uncertainty.bootstrap_series`) are drawn as bands.

    Parameters
    ----------
    df : pandas.DataFrame
        From :func:`granfabric.series.analyze_series`.
    critical : CriticalState, optional
    strain : str, optional
        Abscissa column (:func:`strain_axis`): by default ``strain_test``
        when every row has it (frames of the bundled solver), else
        ``strain_q``; the frame number when the column has no values.  The
        axis label says which strain.
    fig : matplotlib Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
        ``fig.axes`` are the four panels, top to bottom.
    """
    plt = _plt()
    if len(df) == 0:
        raise InsufficientDataError("series figure: the table has no rows")
    x, xlabel = strain_axis(df, strain)
    if fig is None:
        fig = plt.figure(figsize=(5.0, 8.0), layout="constrained")
    axes = fig.subplots(4, 1, sharex=True, squeeze=True)
    mk = {"ms": 3, "lw": 1.2}
    panels = [
        (
            axes[0],
            [
                ("q_over_p", r"$q/p$ measured", "black", "-o"),
                ("q_over_p_predicted", r"$q/p$ predicted (first order)", "vermillion", "--s"),
                ("q_over_p_exact", r"$q/p$ predicted (exact)", "orange", ":^"),
            ],
            r"$q/p$",
        ),
        (
            axes[1],
            [("a", r"$a$", "blue", "-o"), ("a_n", r"$a_n$", "vermillion", "--s"), ("a_t", r"$a_t$", "green", ":^")],
            "anisotropies",
        ),
        (axes[2], [("z", r"$z$", "black", "-o"), ("z_nonrattler", r"$z^*$ (no rattlers)", "purple", "--s")], r"$z$"),
        (axes[3], [("solid_fraction", r"$\rho$", "black", "-o")], r"solid fraction $\rho$"),
    ]
    for ax, cols, ylabel in panels:
        drawn = 0
        for col, label, colour, style in cols:
            if col in df and df[col].notna().any():
                _band(ax, x, df, col, PALETTE[colour])
                ax.plot(x, df[col].to_numpy(float), style, color=PALETTE[colour], label=label, **mk)
                drawn += 1
        if not drawn:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center", color="0.5")
        elif len(cols) > 1:
            ax.legend(frameon=False, fontsize=7, ncol=drawn if ax is not axes[0] else 1)
        ax.set_ylabel(ylabel)
        if critical is not None:
            stop = min(critical.stop, len(x)) - 1
            ax.axvspan(
                x[critical.start], x[stop], color="0.85", zorder=0, label="critical state" if ax is axes[0] else None
            )
    axes[-1].set_xlabel(xlabel)
    if critical is not None:
        axes[0].legend(frameon=False, fontsize=7)
    return fig


# --------------------------------------------------------------------------
# force PDFs
# --------------------------------------------------------------------------
def force_pdf_figure(
    contacts: ContactSet | Frame, *, bins: int = 40, mean_over: str = "all", fig: Figure | None = None
) -> Figure:
    r"""Probability density of :math:`f_n/\langle f_n\rangle` on linear and logarithmic axes, with the fits.

    Left: linear bins and axes, the weak part's uniform density on
    :math:`(0, 1)` and the exponential tail
    :math:`P(x) = P(x \ge 1)\,\beta e^{-\beta(x-1)}` above the mean.  Right:
    logarithmic bins on log-log axes with the power law
    :math:`P(x) = P(0 < x < 1)(\alpha + 1) x^\alpha` of the weak forces and
    the same exponential tail (seed section 6).  The fitted ``alpha`` and
    ``beta`` (maximum likelihood, :func:`granfabric.networks.force_pdf`) are
    in the legends.

    Parameters
    ----------
    contacts : ContactSet or Frame
    bins : int
    mean_over : {"all", "force-bearing"}
    fig : matplotlib Figure, optional

    Returns
    -------
    matplotlib.figure.Figure
        Two axes: linear, then logarithmic.
    """
    from .networks import force_pdf

    c = _contacts_of(contacts, "force_pdf_figure")
    plt = _plt()
    lin = force_pdf(c, scale="linear", bins=bins, mean_over=mean_over)
    log = force_pdf(c, scale="log", bins=bins, mean_over=mean_over)
    x = c.f_n / lin.norm
    N = x.size
    p_strong = float(np.sum(x >= 1)) / N
    p_weak_pos = float(np.sum((x > 0) & (x < 1))) / N
    if fig is None:
        fig = plt.figure(figsize=(8.0, 3.6), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2, squeeze=True)
    beta, alpha = lin.strong_decay, lin.weak_exponent
    xt = np.linspace(1.0, max(float(x.max()), 1.0), 200)
    for ax, pdf, style in ((ax1, lin, "o"), (ax2, log, "o")):
        ok = pdf.counts > 0
        ax.plot(pdf.centres[ok], pdf.density[ok], style, ms=3.5, color=PALETTE["blue"], label="data")
        if beta is not None:
            ax.plot(
                xt,
                p_strong * beta * np.exp(-beta * (xt - 1)),
                "-",
                color=PALETTE["vermillion"],
                label=rf"strong: $e^{{-\beta x}}$, $\beta$ = {beta:.3g}",
            )
        ax.axvline(1.0, color="0.6", lw=0.8, ls=":")
        ax.set_xlabel(r"$f_n/\langle f_n\rangle$")
    ax1.plot(
        [0, 1],
        [lin.weak_uniform_density] * 2,
        "--",
        color=PALETTE["green"],
        label=_weak_label(lin.weak_uniform_density, alpha),
    )
    ax1.set_ylabel(r"$P(f_n)$ (pdf)")
    ax1.set_title("linear", fontsize=9)
    ok = log.counts > 0
    if alpha is not None and ok.any():
        # the fit is drawn over the data's range only: from the lowest populated bin to the mean
        lo = float(log.edges[:-1][ok][0])
        if lo < 1.0:
            xw = np.geomspace(lo, 1.0, 100)
            ax2.plot(
                xw,
                p_weak_pos * (alpha + 1) * xw**alpha,
                "--",
                color=PALETTE["green"],
                label=rf"weak: $x^{{\alpha}}$, $\alpha$ = {alpha:.3g}",
            )
    ax2.set_xscale("log")
    ax2.set_yscale("log")
    if ok.any():  # the axes hold the data; a fit running beyond them is clipped, not the data squeezed
        d = log.density[ok]
        ax2.set_ylim(float(d.min()) / 3, float(d.max()) * 3)
        ax2.set_xlim(float(log.edges[:-1][ok][0]) / 1.5, float(log.edges[1:][ok][-1]) * 1.5)
    ax2.set_title("logarithmic", fontsize=9)
    frac = lin.moments["fraction_below_mean"]
    leg = ax1.legend(frameon=False, fontsize=7, loc="upper right", title=f"{100 * frac:.0f}% below the mean")
    leg.get_title().set_fontsize(7)
    ax2.legend(frameon=False, fontsize=7, loc="lower left")
    return fig


def _weak_label(density: float, alpha: float | None) -> str:
    """Legend of the linear panel's weak-force level, naming the power law of the log panel.

    The linear panel draws the mean density of the weak forces on (0, 1), the
    log panel the fitted power law ``x^alpha``: uniform is ``alpha = 0``, so the
    label says how far the fit is from it instead of calling it uniform.
    """
    if alpha is None:
        return f"weak: mean density {density:.3g}"
    shape = "nearly uniform" if abs(alpha) < 0.2 else "not uniform"
    return rf"weak: mean {density:.3g} ({shape}: $\alpha$ = {alpha:.3g})"


# --------------------------------------------------------------------------
# 3D directions
# --------------------------------------------------------------------------
def _axis_vector(axis, contacts, option: str = "axis"):
    """Unit vector of ``"x"``, ``"y"``, ``"z"``, ``"major"`` (principal stress direction) or a 3-vector."""
    if isinstance(axis, str):
        if axis in ("x", "y", "z"):
            v = np.zeros(3)
            v["xyz".index(axis)] = 1.0
            return v
        if axis == "major":
            from .fabric import reference_direction

            return reference_direction(contacts)
        raise OptionError(
            f"{option} must be 'x', 'y', 'z', 'major' or a vector, got {axis!r}",
            option=option,
            value=axis,
            choices=("x", "y", "z", "major"),
        )
    try:
        v = np.asarray(axis, float)
    except (TypeError, ValueError):
        v = np.zeros(0)
    if v.shape != (3,) or not np.linalg.norm(v) > 0:
        raise OptionError(f"{option} must be a non-zero 3-vector, got {axis!r}", option=option, value=axis)
    return v / np.linalg.norm(v)


def _frame_about(u):
    """Orthonormal (e1, e2, u) with u the third axis."""
    t = np.array([1.0, 0, 0]) if abs(u[0]) < 0.9 else np.array([0, 1.0, 0])
    e1 = t - (t @ u) * u
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(u, e1), u


def direction_density(
    contacts: ContactSet | Frame,
    *,
    axis: str | ArrayLike = "z",
    rings: int | None = None,
    sectors: int | None = None,
    ax: Axes | None = None,
    colorbar: bool = True,
    cmap: str = "cividis",
) -> Axes:
    r"""3D contact-direction density :math:`4\pi P(\boldsymbol n)` in a Lambert equal-area projection.

    Normals are folded onto the hemisphere around ``axis`` (contacts have no
    polarity: :math:`\boldsymbol n` and :math:`-\boldsymbol n` are the same
    direction) and projected with the Lambert azimuthal equal-area map
    :math:`\rho = \sqrt{2(1-\cos\Theta)}`, :math:`\rho\in[0,\sqrt2]`, where
    :math:`\Theta` is the angle to ``axis``.  The map preserves solid angle,
    so equal-area cells (``rings`` rings uniform in :math:`\rho^2`, ``sectors``
    sectors) hold equal solid angles and the plotted value
    ``counts x rings x sectors / N`` is :math:`4\pi P(\boldsymbol n)`: 1 for an
    isotropic packing, :math:`1 + a(3\cos^2\Theta - 1)` for the 3D harmonic
    form about ``axis`` (2D analogue: seed eq. Pff).

    Parameters
    ----------
    contacts : ContactSet or Frame
        3D.
    axis : {"x", "y", "z", "major"} or array_like (3,)
        View axis (centre of the disk); ``"major"``: the major principal
        stress direction.
    rings, sectors : int, optional
        Equal-area cells; by default about 30 contacts per cell
        (``sectors = 4 rings``, at least 3 rings).
    ax : matplotlib Axes, optional
    colorbar : bool
    cmap : str

    Returns
    -------
    matplotlib.axes.Axes
        ``ax.collections[0]`` is the mesh; its array holds the (rings x
        sectors) values of :math:`4\pi P`.

    Raises
    ------
    OptionError
        2D contacts, non-positive ``rings`` or ``sectors``, a bad ``axis``.
    InsufficientDataError
        No contacts.
    """
    c = _contacts_of(contacts, "direction_density")
    if c.dim != 3:
        raise OptionError("direction_density is for 3D contacts; in 2D use rose()", option="contacts", value=c.dim)
    if len(c) == 0:
        raise InsufficientDataError("direction density undefined: the contact set is empty")
    if rings is None:
        rings = max(3, round(float(np.sqrt(min(max(len(c) / 30, 36), 2400) / 4))))
    if sectors is None:
        sectors = 4 * rings
    if int(rings) < 1 or int(sectors) < 1:
        raise OptionError(f"rings and sectors must be positive, got {rings!r} and {sectors!r}", option="rings")
    rings, sectors = int(rings), int(sectors)
    u = _axis_vector(axis, c)
    e1, e2, e3 = _frame_about(u)
    n = c.normal @ np.column_stack([e1, e2, e3])
    n = np.where(n[:, 2:3] < 0, -n, n)  # fold onto the upper hemisphere
    rho2 = np.clip(2 * (1 - n[:, 2]), 0, 2)
    phi = np.mod(np.arctan2(n[:, 1], n[:, 0]), 2 * np.pi)
    ir = np.minimum((rho2 / 2 * rings).astype(np.int64), rings - 1)
    ip = np.minimum((phi / (2 * np.pi) * sectors).astype(np.int64), sectors - 1)
    counts = np.bincount(ir * sectors + ip, minlength=rings * sectors).reshape(rings, sectors)
    value = counts * (rings * sectors) / len(c)
    r_edges = np.sqrt(np.linspace(0, 2, rings + 1))
    p_edges = np.linspace(0, 2 * np.pi, sectors + 1)
    R, P = np.meshgrid(r_edges, p_edges, indexing="ij")
    ax = _new_ax(ax, figsize=(4.6, 4.0))
    mesh = ax.pcolormesh(R * np.cos(P), R * np.sin(P), value, cmap=cmap, shading="flat")
    t = np.linspace(0, 2 * np.pi, 361)
    ax.plot(np.sqrt(2) * np.cos(t), np.sqrt(2) * np.sin(t), color="0.3", lw=0.8)
    ax.set_aspect("equal")
    ax.set_axis_off()
    lab = axis if isinstance(axis, str) else "(" + ", ".join(f"{v:.2g}" for v in u) + ")"
    ax.set_title(rf"$4\pi P(\mathbf{{n}})$, Lambert equal-area, centre = {lab}", fontsize=9)
    if colorbar:
        ax.figure.colorbar(mesh, ax=ax, shrink=0.8, label=r"$4\pi P(\mathbf{n})$")
    return ax


def _plane_basis(plane, contacts):
    if plane is None:
        from .stress import principal

        mom = contacts.moments
        s = mom.lf if mom.lf is not None else mom.l_fn_n
        _, v = principal(s)
        return v[:, 0], v[:, 2], "major-minor stress plane"
    if isinstance(plane, str):
        if len(plane) != 2 or not set(plane) <= set("xyz") or plane[0] == plane[1]:
            raise OptionError(
                f"plane must be two of 'xyz' (e.g. 'xz') or a normal vector, got {plane!r}", option="plane", value=plane
            )
        e = np.eye(3)
        return e["xyz".index(plane[0])], e["xyz".index(plane[1])], f"{plane} plane"
    e1, e2, _ = _frame_about(_axis_vector(plane, contacts, "plane"))
    return e1, e2, "plane normal to (" + ", ".join(f"{v:.2g}" for v in np.asarray(plane, float)) + ")"


def _rose_3d(c, kind, bins, ax, fit, plane, band):
    from .fabric import anisotropies

    e1, e2, name = _plane_basis(plane, c)
    n = c.normal
    x, y = n @ e1, n @ e2
    out_of_plane = np.abs(n @ np.cross(e1, e2))
    inb = out_of_plane <= np.sin(np.radians(band))
    if inb.sum() < 2:
        raise InsufficientDataError(f"rose on the {name}: fewer than 2 contacts within {band:g} deg of the plane")
    theta = np.mod(np.arctan2(y[inb], x[inb]), np.pi)
    idx = np.minimum((theta * bins / np.pi).astype(np.int64), bins - 1)
    counts = np.bincount(idx, minlength=bins)
    width = np.pi / bins
    centres = (np.arange(bins) + 0.5) * width
    an = anisotropies(c)
    m = an.direction
    f0 = an.mean_normal_force
    th = np.linspace(0, np.pi, 721)
    nt = np.outer(np.cos(th), e1) + np.outer(np.sin(th), e2)
    cosT = nt @ m
    if kind == "P":
        values = counts / (inb.sum() * width)
        g = 1 + an.a * (3 * cosT**2 - 1)
        curve = g / (np.sum(g) * (th[1] - th[0]))  # normalised over [0, pi) like the bars
    else:  # "fn" or "ft", checked by rose()
        safe = np.maximum(counts, 1)
        if kind == "fn":
            val = c.f_n[inb]
            curve = f0 * (1 + an.a_n * (3 * cosT**2 - 1))
        else:
            f = c.require_force("the <f_t> rose")[inb]
            nb = n[inb]
            cb = nb @ m
            sin_b = np.sqrt(np.clip(1 - cb**2, 1e-300, None))
            e_th = (cb[:, None] * nb - m) / sin_b[:, None]
            val = np.einsum("ij,ij->i", f, e_th)
            curve = -f0 * an.require_a_t() * 2 * cosT * np.sqrt(np.clip(1 - cosT**2, 0, None))
        values = np.where(counts > 0, np.bincount(idx, weights=val, minlength=bins) / safe, 0.0)
    ax.bar(
        np.concatenate([centres, centres + np.pi]),
        np.concatenate([values, values]),
        width=width,
        bottom=0,
        color=PALETTE["sky"],
        edgecolor="white",
        linewidth=0.5,
        label="bins",
    )
    if fit:
        pname, amp = {"P": ("a", an.a), "fn": ("a_n", an.a_n), "ft": ("a_t", an.a_t)}[kind]
        ax.plot(
            np.concatenate([th, th + np.pi]),
            np.concatenate([curve, curve]),
            color=PALETTE["vermillion"],
            lw=1.5,
            label=rf"3D harmonic form, ${pname}$ = {amp:.3g}",
        )
    ax.set_title(f"{_LABELS[kind][0]} on the {name}\n({int(inb.sum())} contacts within {band:g} deg)", fontsize=9)
    _rose_axes(ax, np.concatenate([centres, centres + np.pi]), np.abs(np.concatenate([values, values])))
    return ax
