"""Shared look and helpers of the viz layer: style, colours, figures, decimation, faults.

Everything renders off-screen on Agg canvases: figures are plain
:class:`matplotlib.figure.Figure` objects (no pyplot state, nothing to close), so the viz
layer never needs a display, never sets the backend and never touches a user's pyplot
figures; its look starts from matplotlib's defaults, whatever style the user set.
"""

from __future__ import annotations

import re
from contextlib import contextmanager
from pathlib import Path

import matplotlib.style
import numpy as np
from cycler import cycler
from matplotlib.backends.backend_agg import RendererAgg
from matplotlib.figure import Figure
from matplotlib.font_manager import FontProperties

from coopdyn.io import atomic_write
from coopdyn.model.system import System
from coopdyn.simulation.trajectory import Trajectory

# -- colours: one scheme everywhere ---------------------------------------------------------
XYZ_COLOURS = ("#d62728", "#2ca02c", "#1f77b4")      # x, y, z components: red, green, blue
ARM_COLOURS = ("#1f77b4", "#9467bd", "#17becf", "#8c564b", "#e377c2", "#7f7f7f")
JOINT_COLOURS = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2",
                 "#7f7f7f", "#bcbd22", "#17becf")
NORM_COLOUR = "#222222"
NORM_BAND_COLOUR = "#c4c4c4"      # a vector's norm drawn behind its components
BASE_COLOUR = "#aab4c3"
PAYLOAD_COLOUR = "#e0a526"
PATH_COLOUR = "#b5650d"
REFERENCE_COLOUR = "#333333"
FAULT_COLOUR = "#c0102a"
LIMIT_COLOUR = "#555555"
INTERRUPT_COLOUR = "#e07b00"
MISSING_COLOUR = "#ebebeb"        # time spans where a plot has no data (e.g. no reference)

FIGSIZE = (16.0, 10.0)      # inches at DPI → 1600 × 1000 px
DPI = 100
MAX_POINTS = 3000           # samples per plotted line after decimation
ENVELOPE_POINTS = 600       # samples of a peak envelope (log-scale error plots)

STYLE = {
    "font.family": "DejaVu Sans",
    "font.size": 11.5,
    "axes.titlesize": 12.5,
    "axes.titleweight": "bold",
    "axes.titlelocation": "left",
    "axes.labelsize": 11.5,
    "axes.prop_cycle": cycler(color=JOINT_COLOURS),
    "axes.grid": True,
    "axes.axisbelow": True,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "axes.xmargin": 0.01,
    "axes.formatter.useoffset": False,
    "axes.formatter.limits": (-4, 5),
    "grid.color": "#d0d0d0",
    "grid.linewidth": 0.7,
    "lines.linewidth": 1.6,
    "legend.fontsize": 10,
    "legend.framealpha": 0.92,
    "legend.edgecolor": "#cccccc",
    "xtick.labelsize": 10.5,
    "ytick.labelsize": 10.5,
    "figure.titlesize": 15,
    "figure.titleweight": "bold",
    "figure.facecolor": "white",
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "savefig.facecolor": "white",
}

TIME_LABEL = "time t (s)"


@contextmanager
def style():
    """The viz rc settings on matplotlib's defaults (not on the user's style: a dark one made
    every label invisible), for both building and saving a figure."""
    with matplotlib.style.context(["default", STYLE]):
        yield


# -- figures ------------------------------------------------------------------------------
def new_figure(nrows: int, ncols: int, *, figsize=FIGSIZE, sharex: bool = True):
    """A constrained-layout figure and its (nrows, ncols) axes array (time shared per column)."""
    fig = Figure(figsize=figsize, dpi=DPI, layout="constrained")
    axes = fig.subplots(nrows, ncols, squeeze=False, sharex="col" if sharex else False)
    fig.get_layout_engine().set(h_pad=0.08, w_pad=0.1, hspace=0.04, wspace=0.04)
    return fig, axes


def finish_figure(fig, axes, system, trajectory, title: str) -> Figure:
    """Title (plus the fault message, in red, if the run ended badly), fault line, time labels.

    The time label and tick labels go on the lowest panel of each column that has axes: a
    column whose bottom panel is only a notice labels the panel above it instead.
    """
    status = wrap_text(run_status_line(trajectory), 0.96 * 72 * fig.get_figwidth(),
                       size=STYLE["figure.titlesize"], weight=STYLE["figure.titleweight"])
    text = f"{system.name} — {title}" + (f"\n{status}" if status else "")
    fig.suptitle(text, color=_end_colour(trajectory) if status else "black")
    t_end = end_time(trajectory)
    for ax in np.ravel(axes):
        if t_end is not None and ax.get_visible() and ax.axison:
            ax.axvline(t_end, color=_end_colour(trajectory), lw=1.8, zorder=5)
    for column in np.atleast_2d(axes).T:
        shown = [ax for ax in column if ax.get_visible() and ax.axison]
        if shown:
            shown[-1].set_xlabel(TIME_LABEL)
            shown[-1].xaxis.set_tick_params(which="both", labelbottom=True)
    return fig


def wrap_text(text: str, width: float, *, max_lines: int | None = None, **font) -> str:
    """``text`` broken at spaces into lines at most ``width`` points wide in ``font``
    (:class:`~matplotlib.font_manager.FontProperties` options); a long word, and an
    equation such as 't = 0.2', stays whole. Past ``max_lines`` lines the text is cut and
    ends in '…'."""
    renderer, prop = RendererAgg(1, 1, 72), FontProperties(**font)

    def fits(line):
        return renderer.get_text_width_height_descent(line, prop, ismath=False)[0] <= width

    lines: list[str] = []
    for word in re.split(r"(?<!=) (?!=)", text):
        if lines and fits(f"{lines[-1]} {word}"):
            lines[-1] += f" {word}"
        else:
            lines.append(word)
    if max_lines is not None and len(lines) > max_lines:
        words = lines[max_lines - 1].split(" ")
        while len(words) > 1 and not fits(" ".join(words) + " …"):
            words.pop()
        lines = lines[:max_lines - 1] + [" ".join(words) + " …"]
    return "\n".join(lines)


def save_png(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a PNG atomically; returns ``path``."""
    with style(), atomic_write(path, "wb") as f:
        fig.savefig(f, format="png", dpi=DPI)
    return Path(path)


NOTICE_STYLE = dict(ha="center", va="center", fontsize=13, color="#666666", style="italic")


def notice(ax, text: str) -> None:
    """Blank ``ax`` and write ``text`` in its middle (a panel with nothing to show)."""
    ax.set_axis_off()
    ax.text(0.5, 0.5, text, transform=ax.transAxes, wrap=True, **NOTICE_STYLE)


def remark(ax, text: str, y: float = 0.62) -> None:
    """Write ``text`` centred on ``ax`` at height ``y`` (axes fraction), on a pale box: a
    note on what the panel shows."""
    ax.text(0.5, y, text, transform=ax.transAxes, zorder=6,
            bbox=dict(facecolor="white", alpha=0.8, edgecolor="none"), **NOTICE_STYLE)


def not_applicable(system, trajectory, title: str, text: str) -> Figure:
    """A one-panel figure that says why the plot does not apply to this system."""
    with style():
        fig, axes = new_figure(1, 1, figsize=(FIGSIZE[0], FIGSIZE[1] / 2))
        notice(axes[0, 0], text)
        fig.suptitle(f"{system.name} — {title}")
    return fig


# -- the run --------------------------------------------------------------------------------
def check_trajectory(system, trajectory) -> None:
    """TypeError for arguments that are not a :class:`~coopdyn.System` and a
    :class:`~coopdyn.Trajectory`; ValueError unless ``trajectory`` has rows and fits
    ``system``'s sizes."""
    for name, value, kind in (("system", system, System), ("trajectory", trajectory, Trajectory)):
        if not isinstance(value, kind):
            raise TypeError(f"{name} must be a coopdyn.{kind.__name__}, got {type(value).__name__}")
    if len(trajectory) == 0:
        raise ValueError("the trajectory has no rows")
    n, m = system.n_joints, system.n_arms
    if trajectory.q.shape[1:] != (n,) or trajectory.ee_wrenches.shape[1:] != (m, 6):
        raise ValueError(f"trajectory has q {trajectory.q.shape[1:]} and ee_wrenches "
                         f"{trajectory.ee_wrenches.shape[1:]} per row, but {system.name!r} has "
                         f"{n} joints and {m} arms")


def run_mode(system, trajectory) -> str:
    """``"fixed base"``, ``"free-flying"`` (a base wrench acts) or ``"free-floating"``."""
    if system.fixed_base:
        return "fixed base"
    if np.any(np.nan_to_num(trajectory.base_wrench) != 0.0):
        return "free-flying"
    return "free-floating"


def reference_rows(trajectory) -> np.ndarray:
    """(T,) True where the run has a finite payload reference pose."""
    ref = trajectory.payload_reference
    return np.isfinite(ref.reshape(len(trajectory), -1)).all(axis=1)


def _interrupted(trajectory) -> bool:
    return trajectory.status == "interrupted"


def _end_colour(trajectory) -> str:
    return INTERRUPT_COLOUR if _interrupted(trajectory) else FAULT_COLOUR


def end_time(trajectory) -> float | None:
    """Time (s) of the fault or interruption, None for a run that ended ``"ok"``.

    The first row with a non-finite state or derived value, else the last row.
    """
    if trajectory.ok or len(trajectory) == 0:
        return None
    fields = (trajectory.q, trajectory.qd, trajectory.base_position, trajectory.base_twist,
              trajectory.qdd, trajectory.tau, trajectory.momentum)
    bad = np.zeros(len(trajectory), bool)
    for a in fields:
        bad |= ~np.isfinite(a.reshape(len(trajectory), -1)).all(axis=1)
    rows = np.flatnonzero(bad)
    return float(trajectory.t[rows[0]] if rows.size else trajectory.t[-1])


def run_status_line(trajectory) -> str:
    """'' for an ``ok`` run, else one line: status, where the trajectory ends, message."""
    if trajectory.ok:
        return ""
    t_end = end_time(trajectory)
    what = "interrupted" if _interrupted(trajectory) else f"FAULT '{trajectory.status}'"
    when = f": the trajectory ends at t = {t_end:.3f} s" if t_end is not None else ""
    message = f" — {trajectory.message}" if trajectory.message else ""
    return f"{what}{when}{message}"


# -- data ---------------------------------------------------------------------------------
def decimate(t: np.ndarray, values: np.ndarray, max_points: int = MAX_POINTS, *,
             peaks_only: bool = False):
    """Decimate a time series to at most ``max_points`` rows, keeping its extremes.

    t : (T,) s. values : (T, ...) any trailing shape. Rows are grouped into equal buckets.
    By default each bucket keeps the minimum and the maximum of every column, in time
    order, at the bucket's first and last instants: the envelope and every peak survive (a
    plain stride would drop them). With ``peaks_only`` each bucket keeps only its maximum,
    at its middle instant: the upper envelope, right for error norms on a log scale. A
    bucket whose values are all NaN gives NaN. Returns ``(t_d, values_d)``.
    """
    t = np.asarray(t, float)
    values = np.asarray(values, dtype=float)
    n = len(t)
    if n <= max_points:
        return t, values
    tail = values.shape[1:]
    flat = values.reshape(n, -1)
    per_bucket = 1 if peaks_only else 2
    size = -(-n // max(1, max_points // per_bucket))
    n_buckets = -(-n // size)
    index = np.minimum(np.arange(n_buckets * size), n - 1).reshape(n_buckets, size)
    block = flat[index]                                                # (B, size, k)
    nan = np.isnan(block)
    hi = np.argmax(np.where(nan, -np.inf, block), axis=1)              # (B, k)
    rows, cols = np.arange(n_buckets)[:, None], np.arange(flat.shape[1])[None, :]
    if peaks_only:
        return t[index[:, size // 2]], block[rows, hi, cols].reshape((n_buckets,) + tail)
    lo = np.argmin(np.where(nan, np.inf, block), axis=1)
    out = np.stack([block[rows, np.minimum(lo, hi), cols],
                    block[rows, np.maximum(lo, hi), cols]], axis=1)     # (B, 2, k)
    t_out = np.stack([t[index[:, 0]], t[index[:, -1]]], axis=1).ravel()
    return t_out, out.reshape((2 * n_buckets,) + tail)


def length_unit(values, *, rate: bool = False) -> tuple[float, str]:
    """(factor, unit) to show lengths (m) readably: mm below 0.5 m, else m; '/s' for rates."""
    finite = np.abs(np.asarray(values, float))
    finite = finite[np.isfinite(finite)]
    big = finite.size and finite.max() >= 0.5
    factor, unit = (1.0, "m") if big else (1e3, "mm")
    return factor, unit + ("/s" if rate else "")


def plot_series(ax, t, values, *, labels=None, colours=None, peaks_only: bool = False,
                **line_kw):
    """Plot the columns of ``values`` (T, k) or (T,) against ``t``, decimated; returns lines."""
    max_points = ENVELOPE_POINTS if peaks_only else MAX_POINTS
    td, vd = decimate(t, values, max_points, peaks_only=peaks_only)
    vd = vd.reshape(len(td), -1)
    if len(td) < 3:
        line_kw.setdefault("marker", "o")
    lines = []
    for c in range(vd.shape[1]):
        kw = dict(line_kw)
        if labels is not None:
            kw["label"] = labels[c]
        if colours is not None:
            kw["color"] = colours[c % len(colours)]
        lines += ax.plot(td, vd[:, c], **kw)
    return lines


def plot_log(ax, t, values, *, labels=None, colours=None, **line_kw):
    """Plot non-negative error-like values on a log y-axis, as their peak envelope.

    Non-positive values are gaps. A quantity that is exactly zero throughout is drawn on
    a linear axis and says so; one that spans less than a decade stays linear too (a log
    axis would add nothing but odd tick labels).
    """
    v = np.asarray(values, float)
    positive = v[np.isfinite(v) & (v > 0.0)]
    if positive.size == 0:
        lines = plot_series(ax, t, np.nan_to_num(v), labels=labels, colours=colours, **line_kw)
        remark(ax, "identically zero")
        return lines
    low, high = np.percentile(positive, [2.0, 100.0])
    if high < 10.0 * low:
        return plot_series(ax, t, v, labels=labels, colours=colours, **line_kw)
    ax.set_yscale("log")
    return plot_series(ax, t, np.where(v > 0.0, v, np.nan), labels=labels, colours=colours,
                       peaks_only=True, **line_kw)


def legend(ax, *, inside: bool = False, handles=None, labels=None, **kw):
    """A legend for ``ax`` if it has labelled artists: above its top-right corner, in one
    row beside the left-aligned title (so it never hides data), or ``inside`` it.
    ``handles`` and ``labels`` (both or neither) replace the axes' own, e.g. to reorder."""
    if handles is None:
        handles, labels = ax.get_legend_handles_labels()
    if not handles:
        return
    if inside:
        ax.legend(handles, labels, **{"loc": "best", **kw})
    else:
        ax.legend(handles, labels, **{"loc": "lower right", "bbox_to_anchor": (1.0, 1.0),
                                      "ncol": len(handles), "frameon": False,
                                      "borderaxespad": 0.1, "handlelength": 1.6,
                                      "columnspacing": 1.2, **kw})
