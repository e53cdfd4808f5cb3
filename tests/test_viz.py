"""The viz layer: every plot and the animation render, for the systems and runs it must handle.

Trajectories come from tests/viz_helpers.py (kinematically exact, no simulator). Images are
checked for what a broken renderer gets wrong: a valid file, a sensible size, real content
(not one colour), more than one distinct GIF frame. Kept short: few rows, few frames.
"""

import dataclasses
import os
import subprocess
import sys

import numpy as np
import pytest
from matplotlib.figure import Figure
from PIL import Image

from coopdyn.viz import animate, render_frame, save_plots
import coopdyn as cd
from coopdyn.viz import _geometry as geo
from coopdyn.viz import animation, plots
from coopdyn.viz._common import decimate, run_status_line
from tests.viz_helpers import servicer, servicer_fixed_base, small_free_arms, synthetic_trajectory

ALL_PLOTS = {"joints.png", "base.png", "payload_tracking.png", "momentum_closure.png",
             "forces.png", "torques.png"}


@pytest.fixture(scope="module")
def run():
    return synthetic_trajectory(duration=0.6, dt=0.01)


@pytest.fixture(scope="module")
def faulted():
    return synthetic_trajectory(duration=0.6, dt=0.01, status="nan", fault_rows=3,
                                message="NaN in qdd at t = 0.58 s", with_reference=False)


def assert_image(path, *, min_width=800, fmt="PNG"):
    """A readable image of ``fmt``, at least ``min_width`` px wide, not a single colour."""
    with Image.open(path) as im:
        assert im.format == fmt
        assert im.width >= min_width and im.height >= 0.4 * min_width
        grey = np.asarray(im.convert("L"), float)
    assert grey.std() > 5.0, f"{path.name} looks blank"


def no_temporaries(directory):
    assert not list(directory.glob(".*.tmp")), "atomic write left a temporary file"


def test_save_plots_writes_every_png(run, tmp_path):
    system, traj = run
    paths = save_plots(system, traj, tmp_path / "plots")
    assert {p.name for p in paths} == ALL_PLOTS
    for p in paths:
        assert_image(p, min_width=1200)
    no_temporaries(tmp_path / "plots")


def test_figures_are_figures_of_the_documented_size(run):
    system, traj = run
    fig = plots.torques_figure(system, traj)
    assert isinstance(fig, Figure)
    assert tuple(fig.get_size_inches() * fig.dpi) == (1600.0, 1000.0)


def test_animation_has_distinct_frames(run, tmp_path):
    system, traj = run
    path = animate(system, traj, tmp_path / "run.gif", max_frames=6, dpi=60)
    with Image.open(path) as im:
        assert im.format == "GIF" and im.n_frames == 6
        assert (im.width, im.height) == (480, 360)
        frames = []
        for i in (0, im.n_frames - 1):
            im.seek(i)
            frames.append(np.asarray(im.convert("RGB"), float))
    assert np.abs(frames[0] - frames[1]).mean() > 0.05, "first and last frames are identical"
    assert frames[0].std() > 5.0
    no_temporaries(tmp_path)


def test_animation_never_exceeds_max_frames(run, tmp_path):
    system, traj = run
    path = animate(system, traj, tmp_path / "run.gif", max_frames=3, dpi=40)
    with Image.open(path) as im:
        assert im.n_frames == 3


def test_render_frame(run, tmp_path):
    system, traj = run
    path = render_frame(system, traj, len(traj) // 2, tmp_path / "frame.png")
    assert_image(path, min_width=1200)
    with pytest.raises(IndexError):
        render_frame(system, traj, len(traj), tmp_path / "bad.png")


def test_no_payload_skips_payload_plots(tmp_path):
    system, traj = synthetic_trajectory(small_free_arms(), duration=0.5, dt=0.01)
    assert not system.has_payload
    names = {p.name for p in save_plots(system, traj, tmp_path)}
    assert names == ALL_PLOTS - {"payload_tracking.png", "forces.png"}
    for name in names:
        assert_image(tmp_path / name)
    assert isinstance(plots.payload_tracking_figure(system, traj), Figure)  # a notice
    animate(system, traj, tmp_path / "run.gif", max_frames=3, dpi=40)
    assert_image(render_frame(system, traj, -1, tmp_path / "frame.png"))


def test_fixed_base_skips_base_plot(tmp_path):
    system, traj = synthetic_trajectory(servicer_fixed_base(), duration=0.5, dt=0.01)
    assert system.fixed_base
    names = {p.name for p in save_plots(system, traj, tmp_path)}
    assert names == ALL_PLOTS - {"base.png"}
    assert isinstance(plots.base_figure(system, traj), Figure)                  # a notice
    animate(system, traj, tmp_path / "run.gif", max_frames=3, dpi=40)
    assert_image(render_frame(system, traj, -1, tmp_path / "frame.png"))


def test_faulted_run_plots_and_animates(faulted, tmp_path):
    system, traj = faulted
    assert not traj.ok and np.isnan(traj.q[-1]).all()
    paths = save_plots(system, traj, tmp_path)
    assert {p.name for p in paths} == ALL_PLOTS
    for p in paths:
        assert_image(p)
    title = plots.joints_figure(system, traj)._suptitle.get_text()
    assert "nan" in title and traj.message in title
    path = animate(system, traj, tmp_path / "run.gif", max_frames=4, dpi=40)
    with Image.open(path) as im:
        assert im.n_frames == 4
    assert_image(render_frame(system, traj, -1, tmp_path / "frame.png"))   # last finite row


def test_single_row_trajectory(tmp_path):
    system, traj = synthetic_trajectory(duration=0.0, dt=0.01)
    assert len(traj) == 1
    assert {p.name for p in save_plots(system, traj, tmp_path)} == ALL_PLOTS
    animate(system, traj, tmp_path / "run.gif", dpi=40)
    with Image.open(tmp_path / "run.gif") as im:
        assert im.n_frames == 1
    assert_image(render_frame(system, traj, 0, tmp_path / "frame.png"))


def test_trajectory_of_another_system_is_rejected(run, tmp_path):
    _, traj = run
    with pytest.raises(ValueError, match="joints"):
        save_plots(small_free_arms(), traj, tmp_path)


def test_empty_trajectory_is_rejected_clearly(run, tmp_path):
    system, traj = run
    empty = traj.slice(slice(0, 0))
    for draw in (lambda: save_plots(system, empty, tmp_path),
                 lambda: animate(system, empty, tmp_path / "run.gif"),
                 lambda: render_frame(system, empty, 0, tmp_path / "frame.png")):
        with pytest.raises(ValueError, match="the trajectory has no rows"):
            draw()


@pytest.mark.parametrize("option", [dict(fps=0), dict(fps=-5), dict(fps=float("nan")),
                                    dict(fps=1000), dict(fps=True), dict(max_frames=0),
                                    dict(max_frames=2.5), dict(max_frames=True),
                                    dict(dpi=0), dict(dpi=-100), dict(view=(30.0,)),
                                    dict(view=(30.0, float("inf")))])
def test_animation_options_are_checked_before_rendering(run, tmp_path, monkeypatch, option):
    system, traj = run

    def no_scene(*args, **kw):
        raise AssertionError("rendered before checking the options")

    monkeypatch.setattr(animation, "_scene", no_scene)
    name = next(iter(option))
    with pytest.raises(ValueError, match=name):
        animate(system, traj, tmp_path / "run.gif", **option)
    if name in ("dpi", "view"):
        with pytest.raises(ValueError, match=name):
            render_frame(system, traj, 0, tmp_path / "frame.png", **option)
    assert not list(tmp_path.iterdir())


def test_arguments_that_are_not_a_system_and_a_trajectory_are_named(run, tmp_path):
    system, traj = run
    with pytest.raises(TypeError, match="system must be a coopdyn.System, got Trajectory"):
        save_plots(traj, system, tmp_path)
    with pytest.raises(TypeError, match="trajectory must be a coopdyn.Trajectory, got dict"):
        animate(system, {"t": [0.0]}, tmp_path / "run.gif")
    with pytest.raises(TypeError, match="index must be a whole number"):
        render_frame(system, traj, 2.0, tmp_path / "frame.png")


def test_a_gif_is_timed_as_a_gif_can_show(run, tmp_path):
    """Whole hundredths of a second, at least two (before: 60 fps was written as 10 ms,
    which plays at 100 fps, or at 10 fps in browsers that slow short delays)."""
    system, traj = run
    for fps, delay in ((60, 20), (30, 30), (20, 50), (7, 140)):
        gif = animate(system, traj, tmp_path / f"run{fps}.gif", fps=fps, max_frames=2, dpi=20)
        with Image.open(gif) as image:
            assert image.info["duration"] == delay == animation.gif_delay(fps), fps


def test_the_users_matplotlib_style_and_backend_are_left_alone(run, tmp_path):
    """Before: a dark style made every label white on white, and importing coopdyn.viz set
    the Agg backend over the user's (MPLBACKEND, Jupyter's inline one)."""
    import matplotlib.style
    system, traj = run
    plain = save_plots(system, traj, tmp_path / "plain")
    with matplotlib.style.context("dark_background"):
        dark = save_plots(system, traj, tmp_path / "dark")
    for a, b in zip(sorted(plain), sorted(dark)):
        assert np.array_equal(np.asarray(Image.open(a)), np.asarray(Image.open(b))), a.name
    code = "import coopdyn.viz, matplotlib; print(matplotlib.get_backend())"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         env={**os.environ, "MPLBACKEND": "svg"}).stdout.strip()
    assert out == "svg"


def test_viz_never_imports_pyplot():
    code = "import coopdyn.viz, sys; print('matplotlib.pyplot' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.strip()
    assert out == "False"


# -- what the pictures say ----------------------------------------------------------------
def _panel(fig, title: str):
    (ax,) = [ax for ax in fig.axes if ax.get_title("left") == title]
    return ax


def _texts(ax) -> str:
    return " | ".join(t.get_text() for t in ax.texts)


def _with_noise(traj, rows_cols, size: float):
    """``traj`` with rounding-size noise added to internal_wrenches[:, :, rows_cols]."""
    internal = traj.internal_wrenches.copy()
    noise = np.random.default_rng(0).standard_normal(internal[:, :, rows_cols].shape)
    internal[:, :, rows_cols] += size * noise
    return dataclasses.replace(traj, internal_wrenches=internal)


@pytest.fixture(scope="module")
def single_arm():
    system, traj = synthetic_trajectory(cd.examples.load("single_arm_servicer"), duration=0.4,
                                        dt=0.01)
    return system, _with_noise(traj, slice(None), 1e-19)     # the noise a solver leaves


def test_single_arm_forces_show_no_internal_wrench(single_arm):
    system, traj = single_arm
    assert system.n_arms == 1
    fig = plots.forces_figure(system, traj)
    for title, note in (("internal (squeeze) force", "one arm: no internal force"),
                        ("internal moment", "one arm: no internal moment")):
        ax = _panel(fig, title)
        assert note in _texts(ax)
        assert not ax.lines and not ax.axison               # a note, not the 1e-19 noise
    for title in ("EE force on the payload", "EE moment on the payload"):
        ax = _panel(fig, title)                              # the time axis moves up here
        assert ax.lines and "t (s)" in ax.get_xlabel()
        assert all(label.get_visible() for label in ax.get_xticklabels())


def test_rounding_level_internal_wrench_is_a_note(run):
    system, traj = run
    squeezed = _with_noise(traj, slice(0, 3), 1e-14)         # real squeeze, noise moment
    fig = plots.forces_figure(system, squeezed)
    moment = _panel(fig, "internal moment")
    assert "rounding level only" in _texts(moment) and not moment.lines
    force = _panel(fig, "internal (squeeze) force")          # 10-20 N: drawn
    assert len([line for line in force.lines if line.get_label().startswith("arm")]) == 2
    quiet = dataclasses.replace(traj, internal_wrenches=np.zeros_like(traj.internal_wrenches))
    fig = plots.forces_figure(system, _with_noise(quiet, slice(3, 6), 1e-13))
    force = _panel(fig, "internal (squeeze) force")
    assert "internal force: rounding level only" in _texts(force) and not force.lines


def test_every_column_has_a_time_axis(single_arm):
    system, traj = single_arm
    for make in (plots.momentum_closure_figure, plots.forces_figure, plots.base_figure):
        fig = make(system, traj)
        grid = np.array(fig.axes[:4]).reshape(2, 2)
        for column in grid.T:
            lowest = [ax for ax in column if ax.axison][-1]
            assert "t (s)" in lowest.get_xlabel(), make.__name__


def test_norm_is_drawn_behind_its_components(run):
    system, traj = run
    ax = _panel(plots.base_figure(system, traj), "base attitude change")
    lines = {line.get_label(): line for line in ax.lines}
    assert lines["|θ|"].get_zorder() < lines["θ$_y$"].get_zorder()
    assert lines["|θ|"].get_linewidth() > lines["θ$_y$"].get_linewidth()


def test_position_and_momentum_symbols_differ(run):
    system, traj = run
    base = plots.base_figure(system, traj)
    momentum = plots.momentum_closure_figure(system, traj)
    position_label = _panel(base, "base position drift").get_ylabel()
    momentum_label = momentum.axes[0].get_ylabel()
    assert "p(" not in position_label and "r$_b$" in position_label
    assert "momentum" in momentum_label and "p(t)" in momentum_label
    assert "(mm" in position_label or "(m," in position_label
    assert "(N·s" in momentum_label


@pytest.mark.parametrize("model", ["dual_arm_servicer", "three_arm_servicer", "fixed_dual_arm"])
def test_animation_legend_clears_the_axes_and_titles(model):
    system, traj = synthetic_trajectory(cd.examples.load(model), duration=0.1, dt=0.05)
    scene = animation._scene(system, traj, np.array([0]), dpi=100)
    renderer = scene.canvas.get_renderer()
    (box,) = scene.fig.legends
    legend_box = box.get_window_extent(renderer)
    assert legend_box.y0 >= scene.ax.get_window_extent(renderer).y1
    for heading in scene.headings:
        assert legend_box.x0 > heading.get_window_extent(renderer).x1


# -- what fits where -----------------------------------------------------------------------
LONG_FAULT = ("the integration diverged at t = 0.239 s (free-floating momentum drift 4.07e+08 "
              "N·s; joint rates up to 323 rad/s or m/s; arm 'left' Jacobian σ_min/σ_max "
              "1.0e-01): the step is too coarse for this motion, or the controller's gains are "
              "too high for its period of 0.005 s, so the trajectory ends at the last accurate "
              "state; the run went on to t = 0.239 s: the closure could not be restored after "
              "the step from t = 0.239 s")


def _inside(box, outer) -> bool:
    return (box.x0 >= outer.x0 and box.x1 <= outer.x1 and box.y0 >= outer.y0
            and box.y1 <= outer.y1)


def _extent(artist):
    return artist.get_window_extent()


@pytest.mark.parametrize("model", ["dual_arm_servicer", "three_arm_servicer"])
def test_a_long_fault_message_fits_the_pictures(model):
    system, traj = synthetic_trajectory(cd.examples.load(model), duration=0.1, dt=0.05)
    traj = dataclasses.replace(traj, status="diverged", message=LONG_FAULT)
    status = run_status_line(traj)                                  # one time, said clearly
    assert status.startswith(f"FAULT 'diverged': the trajectory ends at t = {traj.t[-1]:.3f} s")
    fig = plots.momentum_closure_figure(system, traj)
    fig.draw_without_rendering()
    title = fig._suptitle
    assert _inside(_extent(title), fig.bbox)
    assert " ".join(title.get_text().split()) == " ".join(f"{system.name} — momentum and "
                                                          f"closure {status}".split())
    for ax in fig.axes:
        assert _extent(title).y0 >= _extent(ax).y1 - 1.0            # above every panel
    scene = animation._scene(system, traj, np.array([0]), dpi=100)
    box = _extent(scene.status)
    assert _inside(box, scene.fig.bbox)
    assert box.y0 >= _extent(scene.ax).y1                           # never over the scene
    assert not box.overlaps(_extent(scene.fig.legends[0]))
    assert scene.status.get_text().endswith("…")                    # cut, not clipped


@pytest.mark.parametrize("base", ["free-flying", "fixed base"])
def test_momentum_note_clears_the_legend(run, base):
    system, traj = run
    if base == "fixed base":
        system, traj = synthetic_trajectory(servicer_fixed_base(), duration=0.2, dt=0.02)
    else:
        wrench = np.zeros_like(traj.base_wrench)
        wrench[:, 3] = 1.0
        traj = dataclasses.replace(traj, base_wrench=wrench)
    fig = plots.momentum_closure_figure(system, traj)
    fig.draw_without_rendering()
    for ax in fig.axes[:2]:
        assert f"(not conserved: {base})" in ax.get_title("left")
        assert not _extent(ax._left_title).overlaps(_extent(ax.get_legend()))


def test_kinetic_energy_names_its_bodies_and_flags_rounding(tmp_path):
    system, traj = synthetic_trajectory(small_free_arms(), duration=0.4, dt=0.01)
    level = 0.0203555
    noise = 1e-17 * np.random.default_rng(1).standard_normal(len(traj))
    fig = plots.momentum_closure_figure(
        system, dataclasses.replace(traj, kinetic_energy=level + noise))
    ax = _panel(fig, "energy")              # a synthetic run: no work or potential recorded
    assert ax.get_ylabel().startswith("kinetic T (base + arms)")
    assert "kinetic energy change: rounding level only" in _texts(ax)
    low, high = ax.get_ylim()
    assert low <= 0.0 and high >= 2.0 * level                       # flat, not 1e-17 of noise
    drift = _panel(fig, "linear momentum drift")                     # free floating at 1e-16
    assert "rounding level only" in _texts(drift)
    assert "× the momentum" not in _texts(drift)   # a zero momentum: the bound is in N·s
    moving = plots.momentum_closure_figure(*synthetic_trajectory(duration=0.4, dt=0.01))
    assert "rounding" not in _texts(_panel(moving, "energy"))
    assert "payload" in _panel(moving, "energy").get_ylabel()


def test_every_arm_of_three_stays_visible_in_the_forces():
    system, traj = synthetic_trajectory(cd.examples.load("three_arm_servicer"), duration=0.2,
                                        dt=0.02)
    ax = _panel(plots.forces_figure(system, traj), "EE force on the payload")
    arms = [line for line in ax.lines if line.get_label().startswith("arm")]
    assert len(arms) == 3
    styles = {(line.get_linestyle(), line._unscaled_dash_pattern) for line in arms}
    assert len(styles) == 3, "two arms share a line style"
    widths = [line.get_linewidth() for line in arms]
    assert widths == sorted(widths, reverse=True)                   # widest drawn first
    assert min(widths) >= 0.6 * max(widths)


def test_payload_tracking_keeps_the_time_range_without_a_reference(run):
    system, traj = run
    reference = traj.payload_reference.copy()
    reference[:20] = np.nan
    fig = plots.payload_tracking_figure(
        system, dataclasses.replace(traj, payload_reference=reference))
    assert "payload tracking" in fig._suptitle.get_text()
    for ax in fig.axes:
        low, high = ax.get_xlim()
        assert low <= traj.t[0] and high >= traj.t[-1]
        assert "no reference" in ax.get_legend_handles_labels()[1]


# -- helpers --------------------------------------------------------------------------------
def test_decimate_keeps_peaks_and_nan():
    t = np.linspace(0.0, 1.0, 10_001)
    y = np.sin(2 * np.pi * t)
    y[1234] = 50.0                       # a one-sample spike that a stride would miss
    y[7000:7100] = np.nan
    td, yd = decimate(t, np.column_stack([y, -y]), 1000)
    assert len(td) <= 1000 and np.all(np.diff(td) >= 0)
    assert np.nanmax(yd[:, 0]) == 50.0 and np.nanmin(yd[:, 1]) == -50.0
    assert np.isnan(yd).any()
    tp, yp = decimate(t, np.abs(y), 500, peaks_only=True)
    assert len(tp) <= 500 and np.nanmax(yp) == 50.0
    short_t, short_y = decimate(t[:10], y[:10], 1000)
    assert np.array_equal(short_y, y[:10])


def test_equivalent_box_of_the_example_payload():
    # the model file describes the payload as "a 0.4 x 0.6 x 0.4 m module"; for a uniform
    # box I_xx = m (b² + c²) / 12, so its inertia gives those sides back
    payload = servicer().description.payload
    box = geo.equivalent_box(payload.mass, payload.inertia.matrix, np.zeros(3),
                             min_side=0.01, max_side=10.0)
    np.testing.assert_allclose(box.sides, [0.4, 0.6, 0.4], rtol=1e-3)
    np.testing.assert_allclose(box.axes, np.eye(3), atol=1e-12)


def test_equivalent_box_follows_rotated_principal_axes_and_clips():
    c, s = np.cos(0.3), np.sin(0.3)
    R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    mass, sides = 12.0, np.array([1.0, 2.0, 3.0])
    inertia = mass / 12 * np.diag([sides[1] ** 2 + sides[2] ** 2, sides[0] ** 2 + sides[2] ** 2,
                             sides[0] ** 2 + sides[1] ** 2])
    box = geo.equivalent_box(mass, R @ inertia @ R.T, np.zeros(3), min_side=0.0, max_side=10.0)
    np.testing.assert_allclose(box.sides, sides, rtol=1e-9)
    np.testing.assert_allclose(np.abs(box.axes.T @ R), np.eye(3), atol=1e-9)
    assert np.linalg.det(box.axes) > 0
    clipped = geo.equivalent_box(mass, inertia, np.zeros(3), min_side=1.5, max_side=2.5)
    np.testing.assert_allclose(clipped.sides, [1.5, 2.0, 2.5])


def test_paint_order_puts_hidden_items_behind_the_box():
    eye = np.array([1.0, 0.0, 0.0])                       # camera on +x
    solid = geo.Solid(np.zeros(3), np.eye(3), np.ones(3))
    faces = solid.faces(np.eye(4))
    front, normals, centres = geo.front_faces(faces, eye)
    assert front.sum() == 1                               # only the +x face
    box = geo.FrontFaces(solid.corners(np.eye(4)), normals[front], centres[front], ["box"], 0.0)
    near = (np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0]]), "near", 1)
    far = (np.array([[-1.0, 0.0, 0.0], [-2.0, 0.0, 0.0]]), "far", 1)
    assert geo.paint_order([box], [near, far], eye) == ["far", "box", "near"]
