"""A 3-D animation of a run: base, arms, payload and its path, as an animated GIF or one PNG.

The scene (world frame, m, equal scale on all axes, fixed limits over the whole run):

- the base as the uniform box with its mass and principal inertia (a flat plate under the
  arm mounts for a fixed base), oriented by the base pose;
- each arm as a thick polyline from its mount through its link-frame origins (joint
  markers) to its end-effector (square marker);
- the payload as its equivalent box at its pose, the path of its COM so far, and the
  reference path (dashed) where the run has one.

States are rebuilt from the trajectory rows; rows with non-finite values (a fault) are
never drawn. The GIF is written through matplotlib's :class:`PillowWriter`, atomically.
"""

from __future__ import annotations

from itertools import compress
from numbers import Integral, Real
from pathlib import Path

import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch
from mpl_toolkits.mplot3d.art3d import Poly3DCollection
from PIL import Image

import coopdyn as cd
from coopdyn.io import atomic_write
from coopdyn.state import is_number
from coopdyn.viz import _geometry as geo
from coopdyn.viz._common import (
    ARM_COLOURS, BASE_COLOUR, FAULT_COLOUR, INTERRUPT_COLOUR, PATH_COLOUR, PAYLOAD_COLOUR,
    REFERENCE_COLOUR, check_trajectory, reference_rows, run_mode, run_status_line, style,
    wrap_text,
)

__all__ = ["animate", "render_frame"]

FIGSIZE = (8.0, 6.0)            # inches; × dpi → pixels
VIEW = (30.0, -55.0)            # elevation, azimuth (deg): front-right, above the arms
TRACE_POINTS = 600              # samples of the payload path drawn
LIMIT_POINTS = 40               # sampled states that fix the axis limits over the run
ZOOM = 1.08                     # 3-D box zoom inside the axes
FOCAL_LENGTH = 0.4              # perspective strength (1 = mplot3d's default, 90° view)
MAX_FPS = 100                   # asked for; a GIF shows at most GIF_MAX_FPS (gif_delay)
GIF_MAX_FPS = 50
STATUS_LINES = 3                # a longer fault message is cut (the summary has it all)
ON_FACE = 0.1                   # within this fraction of a box's side, a point is on its face
PAYLOAD_ALPHA = 0.82            # the COM path and far grasp show through the payload
_EDGE = "#3a3f47"
_PAYLOAD_EDGE = "#7a5200"


# -- rows and states ----------------------------------------------------------------------
def finite_rows(trajectory) -> np.ndarray:
    """(T,) True where the state (and payload pose) of the row is finite."""
    T = len(trajectory)
    ok = np.ones(T, bool)
    for a in (trajectory.q, trajectory.base_position, trajectory.base_quaternion,
              trajectory.payload_pose):
        ok &= np.isfinite(a.reshape(T, -1)).all(axis=1)
    return ok


def sample_rows(t: np.ndarray, valid: np.ndarray, count: int) -> np.ndarray:
    """Indices of at most ``count`` valid rows, evenly spaced in time, first and last kept."""
    rows = np.flatnonzero(valid)
    if rows.size <= count:
        return rows
    targets = np.linspace(t[rows[0]], t[rows[-1]], count)
    picked = rows[np.clip(np.searchsorted(t[rows], targets), 0, rows.size - 1)]
    return np.unique(picked)


def row_state(system, trajectory, k: int) -> cd.State:
    """The :class:`coopdyn.State` of trajectory row ``k``."""
    twist = np.zeros(6) if system.fixed_base else trajectory.base_twist[k]
    return cd.State(base_position=trajectory.base_position[k],
                    base_quaternion=trajectory.base_quaternion[k], base_twist=twist,
                    q=trajectory.q[k], qd=np.nan_to_num(trajectory.qd[k]))


# -- the scene ----------------------------------------------------------------------------
def _count(n: int, noun: str) -> str:
    """'1 arm', '2 arms'."""
    return f"{n} {noun}" + ("" if n == 1 else "s")


def _eye(view) -> np.ndarray:
    """Unit vector from the scene toward the camera, world frame, for (elevation, azimuth)."""
    el, az = np.radians(view)
    return np.array([np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)])


class _Scene:
    """The figure of a run at frames ``rows``; :meth:`show` renders one frame.

    The static part (axes, panes, titles, legend) is drawn once and kept as a background.
    Each frame restores it and paints the moving parts itself, far to near (painter's
    algorithm over box faces, arm segments and joint markers, with back faces culled):
    mplot3d's own ordering is per artist and puts a held payload in front of the arm that
    holds it from the near side.
    """

    def __init__(self, system, trajectory, rows: np.ndarray, *, view=VIEW, dpi: float = 100):
        self.system, self.trajectory, self.rows = system, trajectory, rows
        self.eye = _eye(view)
        valid = finite_rows(trajectory)
        self.frames = self._skeletons(rows)
        self.reach = reach = geo.arm_reach(system, row_state(system, trajectory, rows[0]))
        self.base = geo.base_solid(system, reach)
        self.payload = geo.payload_solid(system, reach)
        self.trace_rows = sample_rows(trajectory.t, valid, TRACE_POINTS)
        self.trace = trajectory.payload_pose[self.trace_rows, :3, 3]
        has_ref = reference_rows(trajectory)
        self.reference = (trajectory.payload_reference[
            sample_rows(trajectory.t, has_ref, TRACE_POINTS), :3, 3]
            if system.has_payload and has_ref.any() else None)
        self.fig = Figure(figsize=FIGSIZE, dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self.ax = self.fig.add_axes((0.0, 0.0, 1.0, 0.88), projection="3d")
        self._axes(view, self.frames + self._skeletons(
            sample_rows(trajectory.t, valid, LIMIT_POINTS)))
        self._titles()
        self._legend()
        self._artists()
        self.canvas.draw()                                   # the static background
        self.background = self.canvas.copy_from_bbox(self.fig.bbox)

    def _skeletons(self, rows) -> list:
        return [geo.skeleton(self.system, row_state(self.system, self.trajectory, k))
                for k in rows]

    def _all_points(self, frames) -> np.ndarray:
        """Every point the run puts on screen: the axis limits stay fixed over it."""
        pts = []
        for f in frames:
            pts += [*f.arms, self.base.corners(f.base_pose)]
            if self.payload is not None:
                pts.append(self.payload.corners(f.payload_pose))
        if self.system.has_payload:
            pts.append(self.trace)
        if self.reference is not None:
            pts.append(self.reference)
        return np.vstack(pts)

    def _axes(self, view, frames) -> None:
        ax = self.ax
        pts = self._all_points(frames)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        span = np.maximum(hi - lo, 0.3 * (hi - lo).max())
        centre = 0.5 * (lo + hi)
        lo, hi = centre - 0.53 * span, centre + 0.53 * span
        ax.set(xlim=(lo[0], hi[0]), ylim=(lo[1], hi[1]), zlim=(lo[2], hi[2]))
        ax.set_box_aspect(hi - lo, zoom=ZOOM)
        ax.set_proj_type("persp", focal_length=FOCAL_LENGTH)
        ax.view_init(elev=view[0], azim=view[1])
        for axis, name in zip((ax.xaxis, ax.yaxis, ax.zaxis), "xyz"):
            axis.set_label_text(f"{name} (m)")
            axis.labelpad = 1
            axis.set_pane_color((0.955, 0.962, 0.972, 1.0))
            axis.get_major_locator().set_params(nbins=5)
        ax.tick_params(labelsize=8, pad=0)

    def _titles(self) -> None:
        system, traj = self.system, self.trajectory
        counts = f"{_count(system.n_arms, 'arm')}, {_count(system.n_joints, 'joint')}"
        self.headings = [       # the legend keeps to their right
            self.fig.text(0.03, 0.955, system.name, fontsize=14, weight="bold", va="center"),
            self.fig.text(0.03, 0.91, f"{run_mode(system, traj)} · {counts}", fontsize=10.5,
                          color="#555555", va="center")]
        colour = INTERRUPT_COLOUR if traj.status == "interrupted" else FAULT_COLOUR
        status = wrap_text(run_status_line(traj), 0.94 * 72 * FIGSIZE[0], max_lines=STATUS_LINES,
                           size=9.5, weight="bold")
        self.status = self.fig.text(0.03, 0.825, status, fontsize=9.5, color=colour,
                                    weight="bold", va="top") if status else None
        self.clock = self.fig.text(0.03, 0.85, "", fontsize=12, family="DejaVu Sans Mono",
                                   weight="bold", animated=True)

    def _legend(self) -> None:
        handles = [Patch(facecolor=BASE_COLOUR, edgecolor=_EDGE,
                         label="base (fixed)" if self.system.fixed_base else "base")]
        handles += [Line2D([], [], color=ARM_COLOURS[j % len(ARM_COLOURS)], lw=4,
                           label=f"arm '{a}'") for j, a in enumerate(self.system.arm_names)]
        if self.payload is not None:
            handles += [Patch(facecolor=PAYLOAD_COLOUR, edgecolor=_PAYLOAD_EDGE, label="payload"),
                        Line2D([], [], color=PATH_COLOUR, lw=2, label="payload COM path")]
        if self.reference is not None:
            handles.append(Line2D([], [], color=REFERENCE_COLOUR, lw=1.2, ls=(0, (4, 3)),
                                  label="reference path"))
        # in the band above the 3-D axes, right of the titles, in as few rows as fit
        renderer = self.canvas.get_renderer()
        right = max(t.get_window_extent(renderer).x1 for t in self.headings)
        for ncol in sorted({min(len(handles), n) for n in (3, 2, 1)}, reverse=True):
            # matplotlib fills columns first; this order reads row by row
            ordered = [h for c in range(ncol) for h in handles[c::ncol]]
            box = self.fig.legend(handles=ordered, loc="upper right", ncol=ncol,
                                  bbox_to_anchor=(0.99, 0.99), fontsize=9, frameon=True,
                                  framealpha=0.9, edgecolor="#cccccc", columnspacing=1.2,
                                  handlelength=1.8, borderaxespad=0.0)
            extent = box.get_window_extent(renderer)
            if extent.x0 > right + 8 or ncol == 1:
                break
            box.remove()
        # the 3-D axes end below the legend and the status: they never cover a pane or an axis
        low = extent.y0 if self.status is None else min(
            extent.y0, self.status.get_window_extent(renderer).y0)
        top = (low - 6) / self.fig.bbox.height
        left, bottom, width, height = self.ax.get_position().bounds
        if top < bottom + height:
            self.ax.set_position((left, bottom, width, top - bottom))

    def _artists(self) -> None:
        """A pool of moving artists, all ``animated`` (left out of the background)."""
        ax = self.ax

        def faces(edge):
            return [ax.add_collection3d(Poly3DCollection(np.zeros((1, 4, 3)), edgecolor=edge,
                                                         linewidths=0.8, animated=True))
                    for _ in range(6)]

        def line(**kw):
            return ax.plot([], [], [], animated=True, **kw)[0]

        self.base_faces = faces(_EDGE)
        self.payload_faces = faces(_PAYLOAD_EDGE) if self.payload is not None else []
        self.trace_line = line(color=PATH_COLOUR, lw=2.0, solid_capstyle="round")
        self.reference_line = line(color=REFERENCE_COLOUR, lw=1.2, ls=(0, (4, 3)))
        if self.reference is not None:
            self.reference_line.set_data_3d(*self.reference.T)
        self.segments, self.markers = [], []
        for j, polyline in enumerate(self.frames[0].arms):
            c = ARM_COLOURS[j % len(ARM_COLOURS)]
            self.segments.append([line(color=c, lw=5.0, solid_capstyle="round")
                                  for _ in range(len(polyline) - 1)])
            self.markers.append(
                [line(ls="", marker="o", ms=5.0, mfc="white", mec=c, mew=1.6)
                 for _ in range(len(polyline) - 2)]
                + [line(ls="", marker="s", ms=6.5, mfc=c, mec="white", mew=1.0)])

    def _box(self, artists, solid, pose, colour, alpha=1.0) -> geo.FrontFaces:
        """Show the camera-facing faces of a box at ``pose``, shaded; hide the others."""
        verts = solid.faces(pose)
        front, normals, centres = geo.front_faces(verts, self.eye)
        for artist, v, c in zip(artists, verts[front], geo.shade(verts[front], colour, alpha)):
            artist.set_verts([v])
            artist.set_facecolor(c)
        return geo.FrontFaces(solid.corners(pose), normals[front], centres[front],
                              artists[:int(front.sum())], ON_FACE * float(solid.sides.min()))

    def _arms(self, frame) -> list:
        """Arm segments and joint and EE markers at ``frame``: [(points, artist, rank), ...]."""
        out = []
        for segments, markers, polyline in zip(self.segments, self.markers, frame.arms):
            # coincident link origins (common in DH) make no segment and one marker
            step = np.linalg.norm(np.diff(polyline, axis=0), axis=1) > 1e-6 * self.reach
            for artist, ends in zip(compress(segments, step),
                                    np.stack([polyline[:-1], polyline[1:]], axis=1)[step]):
                artist.set_data_3d(*ends.T)
                out.append((ends, artist, 1))
            step[-1] = True                                  # the EE marker always shows
            for artist, p in zip(compress(markers, step), polyline[1:][step]):
                artist.set_data_3d(*p[:, None])
                out.append((p[None], artist, 2))
        return out

    def show(self, i: int) -> None:
        """Render frame ``i`` (row ``rows[i]``) onto the canvas."""
        f, k = self.frames[i], self.rows[i]
        boxes = [self._box(self.base_faces, self.base, f.base_pose, BASE_COLOUR)]
        items = self._arms(f)
        if self.payload is not None:
            boxes.append(self._box(self.payload_faces, self.payload, f.payload_pose,
                                   PAYLOAD_COLOUR, alpha=PAYLOAD_ALPHA))
            path = np.vstack([self.trace[self.trace_rows <= k], f.payload_pose[:3, 3]])
            self.trace_line.set_data_3d(*path.T)
            items.append((path, self.trace_line, 0))
            if self.reference is not None:
                items.append((self.reference, self.reference_line, 0))
        self.clock.set_text(f"t = {self.trajectory.t[k]:6.2f} s")
        self.canvas.restore_region(self.background)
        for artist in geo.paint_order(boxes, items, self.eye):
            if isinstance(artist, Poly3DCollection):
                artist.do_3d_projection()
            self.ax.draw_artist(artist)
        self.fig.draw_artist(self.clock)

    def image(self) -> Image.Image:
        """The canvas as an RGB image (a copy)."""
        return Image.fromarray(np.asarray(self.canvas.buffer_rgba())[..., :3].copy())


def _scene(system, trajectory, rows, **kw) -> _Scene:
    if rows.size == 0:
        raise ValueError("the trajectory has no row with a finite state to draw")
    with style():
        return _Scene(system, trajectory, rows, **kw)


def _check_options(dpi, view) -> None:
    """Raise ValueError unless ``dpi`` is a number > 0 and ``view`` two angles (deg)."""
    _check_number("dpi", dpi)
    if np.shape(view) != (2,) or not all(isinstance(a, Real) and np.isfinite(a) for a in view):
        raise ValueError(f"view must be (elevation, azimuth) in deg, got {view!r}")


def _check_number(name: str, value, high: float = np.inf, kind=Real) -> None:
    """Raise ValueError unless ``value`` is a finite ``kind`` (not a bool), 0 < value ≤ ``high``."""
    if not (is_number(value) and isinstance(value, kind) and np.isfinite(value)
            and 0 < value <= high):
        bound = f"in (0, {high:g}]" if np.isfinite(high) else "> 0"
        raise ValueError(f"{name} must be a {'whole ' * (kind is Integral)}number {bound}, "
                         f"got {value!r}")


# -- output -------------------------------------------------------------------------------
class _GifWriter(PillowWriter):
    """matplotlib's PillowWriter, fed with the scene's blitted frames (:meth:`grab_frame`
    takes the canvas as drawn instead of redrawing the whole figure) and finished
    atomically, with one palette shared by all frames (no colour flicker, small file)."""

    def __init__(self, scene: _Scene, *, fps: int):
        super().__init__(fps=fps)
        self.scene = scene

    def grab_frame(self, **savefig_kwargs):
        self._frames.append(self.scene.image())

    def finish(self):
        palette = _palette(self._frames)
        frames = [_indexed(f, palette) for f in self._frames]
        with atomic_write(self.outfile, "wb") as f:
            frames[0].save(f, format="GIF", save_all=True, append_images=frames[1:],
                           duration=gif_delay(self.fps), loop=0)


def gif_delay(fps: float) -> int:
    """The frame delay (ms) a GIF can show nearest ``1/fps``: whole hundredths of a second,
    at least two (browsers slow shorter delays to 100 ms). So a GIF runs at ``100/k`` fps:
    50, 33.3, 25, 20, … (before, 60 fps was written as 10 ms and played at 100 fps)."""
    return 10 * max(round(100 / fps), 100 // GIF_MAX_FPS)


def _palette(frames) -> Image.Image:
    """A 256-colour palette: 254 from a mosaic of up to 8 frames spread over the run, plus
    exact white and black (median cut alone would grey the white background)."""
    picks = [frames[i] for i in np.unique(np.linspace(0, len(frames) - 1, 8).astype(int))]
    w, h = picks[0].size
    mosaic = Image.new("RGB", (w, h * len(picks)))
    for n, im in enumerate(picks):
        mosaic.paste(im, (0, n * h))
    colours = mosaic.quantize(254, method=Image.Quantize.MEDIANCUT).getpalette()[:254 * 3]
    palette = Image.new("P", (1, 1))
    palette.putpalette([255, 255, 255, 0, 0, 0] + colours + [0] * (254 * 3 - len(colours)))
    return palette


def _indexed(frame: Image.Image, palette: Image.Image) -> Image.Image:
    """``frame`` (RGB) in ``palette`` without dithering; pure white stays exact (Pillow's
    cached nearest-colour lookup may pick a near-white entry for it)."""
    index = np.array(frame.quantize(palette=palette, dither=Image.Dither.NONE))
    rgb = np.asarray(frame)
    index[(rgb[..., 0] & rgb[..., 1] & rgb[..., 2]) == 255] = 0
    out = Image.frombytes("P", frame.size, index.tobytes())
    out.putpalette(palette.getpalette())
    return out


def animate(system, trajectory, path: str | Path, *, fps: int = 20, max_frames: int = 120,
            dpi: int = 100, view=VIEW) -> Path:
    """Write an animated GIF of the run to ``path``, atomically; returns the path.

    At most ``max_frames`` frames, evenly spaced in time over the rows with a finite state;
    ``fps`` frames per second, as near as a GIF can (:func:`gif_delay`: 50, 33.3, 25, 20, …);
    ``FIGSIZE × dpi`` pixels (800 × 600 by default);
    ``view`` = (elevation, azimuth) in deg. ValueError for an empty trajectory or a bad option.
    """
    check_trajectory(system, trajectory)
    _check_options(dpi, view)
    _check_number("fps", fps, MAX_FPS)
    _check_number("max_frames", max_frames, kind=Integral)
    path = Path(path)
    rows = sample_rows(trajectory.t, finite_rows(trajectory), int(max_frames))
    scene = _scene(system, trajectory, rows, view=view, dpi=dpi)
    writer = _GifWriter(scene, fps=fps)     # atomic_write makes the folder, as for the PNGs
    with style():
        writer.setup(scene.fig, path, dpi=dpi)
        for i in range(len(rows)):
            scene.show(i)
            writer.grab_frame()
        writer.finish()        # not in a finally: a failed run leaves no partial file
    return path


def render_frame(system, trajectory, index: int, path: str | Path, *, dpi: int = 150,
                 view=VIEW) -> Path:
    """Write the scene at trajectory row ``index`` (negative counts from the end) as a PNG.

    A row with a non-finite state (a fault) falls back to the last finite row before it.
    ``FIGSIZE × dpi`` pixels (1200 × 900 by default); ``view`` = (elevation, azimuth) in deg,
    as for :func:`animate`. Returns the path.
    """
    check_trajectory(system, trajectory)
    _check_options(dpi, view)
    T = len(trajectory)
    if isinstance(index, (bool, np.bool_)) or not isinstance(index, Integral):
        raise TypeError(f"index must be a whole number (a row), got {index!r}")
    if not -T <= index < T:
        raise IndexError(f"row {index} out of range for a trajectory of {T} rows")
    valid = np.flatnonzero(finite_rows(trajectory)[: index % T + 1])
    if valid.size == 0:
        raise ValueError(f"no row with a finite state at or before row {index}")
    scene = _scene(system, trajectory, valid[-1:], view=view, dpi=dpi)
    with style():
        scene.show(0)
    with atomic_write(path, "wb") as f:
        scene.image().save(f, format="PNG")
    return Path(path)
