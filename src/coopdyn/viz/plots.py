"""PNG plots of a run: joints, base, payload tracking, momentum and closure, forces, torques.

Each ``*_figure(system, trajectory)`` returns a :class:`matplotlib.figure.Figure`
(1600 × 1000 px, constrained layout); :func:`save_plots` writes them all as PNG files,
atomically. Time series are min–max decimated to a few thousand points, so a 10 s run at
1 ms (10 001 rows) plots in about the time of a short one.

Conventions (DESIGN.md): twists ``[ω; v]``, wrenches ``[n; f]``, quaternions
``[x, y, z, w]``, SI units; plots show mm, deg and deg/s where those read better, and every
axis label states its unit and frame.

Runs that do not apply: :func:`save_plots` **skips** ``base.png`` for a fixed base and
``payload_tracking.png`` and ``forces.png`` without a payload (the figure functions return a
one-panel "not applicable" figure in those cases). A run whose ``status`` is not ``"ok"``
gets a red title with the status and message, and a vertical red line at the fault time
(orange for ``"interrupted"``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from scipy.spatial.transform import Rotation

from coopdyn.model import PRISMATIC
from coopdyn.viz._common import (
    ARM_COLOURS, FAULT_COLOUR, JOINT_COLOURS, LIMIT_COLOUR, MISSING_COLOUR, NORM_BAND_COLOUR,
    NORM_COLOUR, XYZ_COLOURS, check_trajectory, finish_figure, legend, length_unit, new_figure,
    not_applicable, notice, plot_log, plot_series, reference_rows, remark, run_mode, save_png,
    style,
)

__all__ = ["base_figure", "forces_figure", "joints_figure", "momentum_closure_figure",
           "payload_tracking_figure", "save_plots", "torques_figure"]

_XYZ = ("x", "y", "z")
ARM_DASHES = ("-", (0, (5, 2)), (0, (1, 1.6)), (0, (7, 2, 1, 2)), (0, (3, 2)),
              (0, (7, 2, 1, 2, 1, 2)))   # per arm: equal arms' curves all stay visible
ROUNDING = 1e-9     # a quantity under this fraction of its scale (≥ 1) is rounding
ZOOM_UTILISATION = 25.0   # % of the effort limit: a lower peak zooms the utilisation panel
_DEG = 180.0 / np.pi
# quantity → ((factor, unit) for revolute joints, (factor, unit) for prismatic joints)
_JOINT_UNITS = {
    "position": ((_DEG, "deg"), (1e3, "mm")),
    "rate": ((_DEG, "deg/s"), (1e3, "mm/s")),
    "effort": ((1.0, "N·m"), (1.0, "N")),
}


# -- small vector helpers ----------------------------------------------------------------
def _norm(v) -> np.ndarray:
    return np.linalg.norm(v, axis=-1)


def _rotation_vectors(R: np.ndarray) -> np.ndarray:
    """(T, 3, 3) rotations → (T, 3) rotation vectors in deg; non-finite rows give NaN."""
    out = np.full((R.shape[0], 3), np.nan)
    ok = np.isfinite(R).reshape(R.shape[0], -1).all(axis=1)
    if ok.any():
        out[ok] = np.degrees(Rotation.from_matrix(R[ok]).as_rotvec())
    return out


def _quaternion_matrices(quat: np.ndarray) -> np.ndarray:
    """(T, 4) ``[x, y, z, w]`` → (T, 3, 3) rotation matrices (NaN rows stay NaN)."""
    R = np.full((quat.shape[0], 3, 3), np.nan)
    ok = np.isfinite(quat).all(axis=1)
    if ok.any():
        R[ok] = Rotation.from_quat(quat[ok]).as_matrix()
    return R


def _relative_attitude(R: np.ndarray) -> np.ndarray:
    """(T, 3) deg: rotation vector of ``R(0)ᵀ R(t)``, in the initial body axes."""
    return _rotation_vectors(np.einsum("ji,tjk->tik", R[0], R))


def _xyz_panel(ax, t, values, *, scale=1.0, symbol: str, norm_label: str | None = None):
    """x, y, z components (T, 3) in red, green, blue, and optionally their norm as a wide
    light grey band behind them (a component that carries the whole norm stays visible)."""
    v = np.asarray(values) * scale
    if norm_label:
        plot_series(ax, t, _norm(v), labels=[norm_label], colours=[NORM_BAND_COLOUR],
                    lw=5.0, solid_capstyle="butt", zorder=1.5)
    plot_series(ax, t, v, labels=[f"{symbol}$_{c}$" for c in _XYZ], colours=XYZ_COLOURS)
    _legend_norm_last(ax)


def _legend_norm_last(ax) -> None:
    """The panel's legend with the components first and the norm (drawn first) last."""
    handles, labels = ax.get_legend_handles_labels()
    if labels and labels[0].startswith("|"):
        handles, labels = handles[1:] + handles[:1], labels[1:] + labels[:1]
    legend(ax, handles=handles, labels=labels)


def _stats(values, unit: str) -> str:
    v = np.asarray(values)
    v = v[np.isfinite(v)]
    if v.size == 0:
        return "no data"
    return f"max {v.max():.3g} {unit}, RMS {np.sqrt(np.mean(v ** 2)):.3g} {unit}"


def _peak(values) -> float | None:
    """Largest finite |value|, None without a finite value."""
    v = np.abs(np.asarray(values, float))
    v = v[np.isfinite(v)]
    return float(v.max()) if v.size else None


def _rounding_note(what: str, values, unit: str, scale: float = 1.0, of: str = "") -> str:
    """'' unless ``values`` peak at most ``ROUNDING`` × ``scale`` (the size of ``of``, at
    least 1; without ``of``, 1 ``unit``): then floating-point rounding, not a signal, and a
    note that says so (relative to ``of`` where it exceeds 1 ``unit``, else in ``unit``)."""
    peak = _peak(values)
    if peak is None or peak > ROUNDING * max(1.0, scale):
        return ""
    if peak == 0.0:
        return f"{what}: zero throughout"
    relative = of and scale > 1.0        # below 1 unit the bound is absolute, whatever of is
    bound = f"$10^{{{int(round(np.log10(ROUNDING)))}}}$" + (f" × {of}" if relative else f" {unit}")
    return f"{what}: rounding level only\n(max {peak:.1e} {unit}, under {bound})"


def _rounding_remark(ax, note: str) -> None:
    """``note`` (if any) in headroom added above the curves of ``ax``, a third of its height."""
    if not note:
        return
    lo, hi = ax.get_ylim()
    log = ax.get_yscale() == "log"
    ax.set_ylim(lo, hi * (hi / lo) ** 0.5 if log else hi + 0.5 * (hi - lo))
    remark(ax, note, y=0.84)


# -- joints -------------------------------------------------------------------------------
def _prismatic(system) -> np.ndarray:
    return np.asarray(system.model.bodies["joint_type"]) == PRISMATIC


def _arm_joints(system, j: int):
    """Slice, indices within the arm and prismatic mask of arm ``j``'s joints."""
    s = system.joint_slice(j)
    return s, np.arange(s.stop - s.start), _prismatic(system)[s]


def _joint_panel(ax, t, values, system, j: int, quantity: str, word: str):
    """Arm ``j``'s joints (T, n_j); revolute on the left axis, prismatic (dashed) on a twin.

    Returns ``[(axis, mask, factor, unit), ...]`` per joint kind present.
    """
    _, idx, prismatic = _arm_joints(system, j)
    groups = []
    for mask, (factor, unit), ls in ((~prismatic, _JOINT_UNITS[quantity][0], "-"),
                                     (prismatic, _JOINT_UNITS[quantity][1], "--")):
        if not mask.any():
            continue
        target = ax if not groups else _twin(ax)
        plot_series(target, t, values[:, mask] * factor, ls=ls,
                    colours=[JOINT_COLOURS[i % len(JOINT_COLOURS)] for i in idx[mask]])
        kind = "prismatic " if ls == "--" and groups else ""
        target.set_ylabel(f"{kind}{word} ({unit})")
        groups.append((target, mask, factor, unit))
    return groups


def _twin(ax):
    twin = ax.twinx()
    twin.grid(False)
    twin.spines["right"].set_visible(True)
    return twin


def _joint_legend(fig, system) -> None:
    """One figure legend below the panels: one entry per joint position in an arm."""
    names: dict[int, list[str]] = {}
    dashed: dict[int, bool] = {}
    prismatic = _prismatic(system)
    for j in range(system.n_arms):
        s, idx, _ = _arm_joints(system, j)
        for i, full in zip(idx, system.joint_names[s]):
            short = full.split("/", 1)[-1]
            if short not in names.setdefault(i, []):
                names[i].append(short)
            dashed[i] = dashed.get(i, True) and bool(prismatic[s.start + i])
    handles = [Line2D([], [], color=JOINT_COLOURS[i % len(JOINT_COLOURS)], lw=2.2,
                      ls="--" if dashed[i] else "-", label=" / ".join(names[i]))
               for i in sorted(names)]
    fig.legend(handles=handles, loc="outside lower center", ncol=min(len(handles), 10),
               frameon=False, fontsize=11)


def joints_figure(system, trajectory) -> Figure:
    """Joint positions (top, deg or mm) and rates (bottom, deg/s or mm/s), one column per arm."""
    check_trajectory(system, trajectory)
    t = trajectory.t
    with style():
        fig, axes = new_figure(2, system.n_arms)
        for j, arm in enumerate(system.arm_names):
            s = system.joint_slice(j)
            _joint_panel(axes[0, j], t, trajectory.q[:, s], system, j, "position", "position")
            _joint_panel(axes[1, j], t, trajectory.qd[:, s], system, j, "rate", "rate")
            axes[0, j].set_title(f"arm '{arm}' — joint positions q")
            axes[1, j].set_title(f"arm '{arm}' — joint rates q̇")
        _joint_legend(fig, system)
        return finish_figure(fig, axes, system, trajectory, "joint motion")


# -- base ---------------------------------------------------------------------------------
def base_figure(system, trajectory) -> Figure:
    """Base position drift ``r_b(t) − r_b(0)`` (world), attitude change (rotation vector of
    ``R(0)ᵀR(t)``, deg, initial base axes) and base twist ``[ω; v]`` (base frame)."""
    check_trajectory(system, trajectory)
    if system.fixed_base:
        return not_applicable(system, trajectory, "base motion",
                              "fixed base: the base does not move")
    t = trajectory.t
    drift = trajectory.base_position - trajectory.base_position[0]
    attitude = _relative_attitude(_quaternion_matrices(trajectory.base_quaternion))
    omega, v = trajectory.base_twist[:, :3], trajectory.base_twist[:, 3:]
    f_p, u_p = length_unit(drift)
    f_v, u_v = length_unit(v, rate=True)
    with style():
        fig, axes = new_figure(2, 2)
        _xyz_panel(axes[0, 0], t, drift, scale=f_p, symbol="Δr", norm_label="|Δr|")
        axes[0, 0].set(title="base position drift",
                       ylabel=f"Δr = r$_b$(t) − r$_b$(0) ({u_p}, world, base origin)")
        _xyz_panel(axes[0, 1], t, attitude, symbol="θ", norm_label="|θ|")
        axes[0, 1].set(title="base attitude change",
                       ylabel="θ = log(R(0)ᵀR(t)) (deg, initial base axes)")
        _xyz_panel(axes[1, 0], t, omega, scale=_DEG, symbol="ω")
        axes[1, 0].set(title="base angular velocity", ylabel="ω (deg/s, base frame)")
        _xyz_panel(axes[1, 1], t, v, scale=f_v, symbol="v")
        axes[1, 1].set(title="base linear velocity",
                       ylabel=f"v of base origin ({u_v}, base frame)")
        return finish_figure(fig, axes, system, trajectory, "base motion")


# -- payload ------------------------------------------------------------------------------
def payload_tracking_figure(system, trajectory) -> Figure:
    """Payload pose error against the reference (mm, deg, world; log-scale norms), or,
    without a reference, the payload motion itself."""
    check_trajectory(system, trajectory)
    if not system.has_payload:
        return not_applicable(system, trajectory, "payload tracking",
                              "no payload: the arms move independently")
    has_ref = reference_rows(trajectory)
    if not has_ref.any():
        return _payload_motion_figure(system, trajectory)
    t = trajectory.t
    pose, ref = trajectory.payload_pose, trajectory.payload_reference
    e_p = (pose[:, :3, 3] - ref[:, :3, 3]) * 1e3                         # mm, world
    e_r = _rotation_vectors(np.einsum("tij,tkj->tik", pose[:, :3, :3], ref[:, :3, :3]))
    with style():
        fig, axes = new_figure(2, 2)
        _shade_missing(axes, t, ~has_ref, "no reference")
        _xyz_panel(axes[0, 0], t, e_p, symbol="e")
        axes[0, 0].set(title="payload position error",
                       ylabel="e = r − r$_{ref}$ (mm, world, COM)")
        _xyz_panel(axes[0, 1], t, e_r, symbol="θ")
        axes[0, 1].set(title="payload attitude error",
                       ylabel="θ = log(R R$_{ref}^T$) (deg, world)")
        for ax, err, unit, what, symbol in (
                (axes[1, 0], _norm(e_p), "mm", "position", "|e|"),
                (axes[1, 1], _norm(e_r), "deg", "attitude", "|θ|")):
            plot_log(ax, t, err, labels=[_stats(err, unit)], colours=[NORM_COLOUR])
            ax.set(title=f"{what} error norm", ylabel=f"{symbol} ({unit})")
            legend(ax)
        return finish_figure(fig, axes, system, trajectory, "payload tracking")


def _shade_missing(axes, t, missing, label: str) -> None:
    """Shade, on every panel, the time spans where the curves are missing (rows ``missing``
    and the gaps to their neighbours), and name them in the legend."""
    edges = np.flatnonzero(np.diff(np.r_[0, missing.astype(int), 0])).reshape(-1, 2)
    for ax in np.ravel(axes):
        for n, (a, b) in enumerate(edges):
            ax.axvspan(t[max(a - 1, 0)], t[min(b, len(t) - 1)], color=MISSING_COLOUR, lw=0,
                       zorder=0, label=label if n == 0 else None)


def _payload_motion_figure(system, trajectory) -> Figure:
    """Payload COM position, attitude change and twist (no reference in the run)."""
    t = trajectory.t
    pose, twist = trajectory.payload_pose, trajectory.payload_twist
    position = pose[:, :3, 3]
    f_v, u_v = length_unit(twist[:, 3:], rate=True)
    with style():
        fig, axes = new_figure(2, 2)
        _xyz_panel(axes[0, 0], t, position, symbol="r")
        axes[0, 0].set(title="payload COM position", ylabel="r (m, world, COM)")
        _xyz_panel(axes[0, 1], t, _relative_attitude(pose[:, :3, :3]), symbol="θ",
                   norm_label="|θ|")
        axes[0, 1].set(title="payload attitude change",
                       ylabel="θ = log(R(0)ᵀR(t)) (deg, initial payload axes)")
        _xyz_panel(axes[1, 0], t, twist[:, :3], scale=_DEG, symbol="ω")
        axes[1, 0].set(title="payload angular velocity", ylabel="ω (deg/s, world)")
        _xyz_panel(axes[1, 1], t, twist[:, 3:], scale=f_v, symbol="v")
        axes[1, 1].set(title="payload COM velocity", ylabel=f"v ({u_v}, world)")
        return finish_figure(fig, axes, system, trajectory,
                             "payload motion (no reference pose in this run)")


# -- momentum and closure -----------------------------------------------------------------
def _momentum_note(system, trajectory) -> str:
    """'' when the total momentum should be conserved, else why it is not."""
    mode = run_mode(system, trajectory)
    if mode != "free-floating":
        return f"not conserved: {mode}"
    if np.any(np.asarray(system.model.gravity) != 0.0):
        return "not conserved: gravity"
    return ""


def momentum_closure_figure(system, trajectory) -> Figure:
    """Momentum drift ``|P(t) − P(0)|`` (log), closure error (log) and kinetic energy."""
    check_trajectory(system, trajectory)
    t = trajectory.t
    dP = trajectory.momentum - trajectory.momentum[0]
    note = _momentum_note(system, trajectory)
    word, second = ("change", f"\n({note})") if note else ("drift", "")
    with style():
        fig, axes = new_figure(2, 2)
        for ax, part, sym, unit, what in (
                (axes[0, 0], slice(3, 6), "p", "N·s", "linear momentum"),
                (axes[0, 1], slice(0, 3), "L", "N·m·s", "angular momentum")):
            drift = _norm(dP[:, part])
            plot_log(ax, t, drift, labels=[f"max {np.nanmax(drift, initial=0.0):.3g} {unit}"],
                     colours=[NORM_COLOUR])
            about = ", about the world origin" if sym == "L" else ""
            ax.set(title=f"{what} {word}{second}",      # the note below: clear of the legend
                   ylabel=f"{what}\n|{sym}(t) − {sym}(0)| ({unit}{about})")
            legend(ax)
            scale = _peak(_norm(trajectory.momentum[:, part])) or 0.0
            rounding = _rounding_note(f"{what} {word}", drift, unit, scale, "the momentum")
            _rounding_remark(ax, rounding if _peak(drift) else "")  # 0: "identically zero"
        _closure_panel(axes[1, 0], system, trajectory)
        _energy_panel(axes[1, 1], system, trajectory)
        return finish_figure(fig, axes, system, trajectory, "momentum and closure")


def _energy_panel(ax, system, trajectory) -> None:
    """Kinetic energy of the bodies the system has, with the work done on it and the change of
    its potential energy where they are known and not zero; the title gives the balance
    ``T + V − W`` the run kept (:meth:`~coopdyn.Trajectory.energy_balance_error`). A kinetic
    energy that changes only by rounding is drawn flat, on an axis from 0, and says so."""
    t, energy = trajectory.t, trajectory.kinetic_energy
    parts = ["base"] * (not system.fixed_base) + ["arms"] + ["payload"] * system.has_payload
    plot_series(ax, t, energy, colours=[NORM_COLOUR], labels=["T"])
    potential = trajectory.potential_energy - trajectory.potential_energy[:1]
    for values, label, colour, dash in ((trajectory.work, "W", XYZ_COLOURS[2], "--"),
                                        (potential, "V − V₀", XYZ_COLOURS[0], ":")):
        if np.all(np.isfinite(values)) and np.any(values != 0.0):
            plot_series(ax, t, values, colours=[colour], labels=[label], linestyle=dash)
    balance = trajectory.energy_balance_error()
    known = len(t) > 0 and np.all(np.isfinite(balance))
    ax.set(title=f"energy\n(T + V − W kept within {np.max(balance):.1g} J)" if known else "energy",
           ylabel=f"kinetic T ({' + '.join(parts)}), work done W,\npotential V (J)")
    legend(ax)
    level = _peak(energy) or 0.0
    note = _rounding_note("kinetic energy change", energy - energy[0], "J", level, "the energy")
    if note and level > 0.0:
        ax.set_ylim(0.0, 2.0 * level)                    # flat: the noise does not show
    _rounding_remark(ax, note)


def _closure_panel(ax, system, trajectory) -> None:
    """Largest closure error over arms (log): position (m), orientation (rad), overall."""
    ax.set_title("grasp closure error")
    if not system.has_payload or system.n_arms < 2:
        why = "no payload" if not system.has_payload else "one arm"
        notice(ax, f"{why}: no closed chain, nothing to close")
        return
    ce = np.abs(trajectory.closure_error)
    t = trajectory.t
    plot_log(ax, t, ce[:, :, 3:].max(axis=(1, 2)), colours=[XYZ_COLOURS[2]],
             labels=["position (m)"])
    plot_log(ax, t, ce[:, :, :3].max(axis=(1, 2)), colours=[XYZ_COLOURS[0]],
             labels=["orientation (rad)"])
    worst = np.nanmax(trajectory.closure_error_norm(), initial=0.0)
    ax.set(title=f"grasp closure error (max {worst:.2g})",
           ylabel="largest over arms (m or rad)")
    legend(ax)
    _rounding_remark(ax, _rounding_note("closure error", ce, "m or rad") if _peak(ce) else "")


# -- forces -------------------------------------------------------------------------------
def _squeeze_directions(system, trajectory):
    """(T, m, 3) unit vectors from each EE origin to the payload COM, world; None for an arm
    whose grasp sits at the COM."""
    g = np.asarray(system.model.arms["grasp_p"], float)               # (m, 3) payload frame
    length = _norm(g)
    R = trajectory.payload_pose[:, :3, :3]
    u = -np.einsum("tij,mj->tmi", R, g / np.where(length > 1e-9, length, 1.0)[:, None])
    return u, length > 1e-9


def _internal_note(system, what: str, magnitude, unit: str, scale: float) -> str:
    """Why an internal-wrench panel shows no curve ('' when it should show one).

    One arm has no internal wrench at all (one grasp cannot squeeze anything). With several
    arms, an internal ``what`` at rounding level of ``scale`` (the largest end-effector
    wrench component) is floating-point rounding, not a load.
    """
    if system.n_arms < 2:
        return f"one arm: no internal {what}"
    return _rounding_note(f"internal {what}", magnitude, unit, scale, "the end-effector wrench")


def forces_figure(system, trajectory) -> Figure:
    """End-effector force and moment norms per arm, and the internal (squeeze) force and
    internal moment; an internal panel that would show only rounding (or, for one arm,
    nothing at all) says so instead of drawing it."""
    check_trajectory(system, trajectory)
    if not system.has_payload:
        return not_applicable(system, trajectory, "end-effector forces",
                              "no payload: no end-effector wrenches on a held object")
    t = trajectory.t
    names = [f"arm '{a}'" for a in system.arm_names]
    ee, internal = trajectory.ee_wrenches, trajectory.internal_wrenches
    u, along = _squeeze_directions(system, trajectory)
    squeeze = np.where(along[None, :], np.einsum("tmi,tmi->tm", internal[:, :, 3:], u),
                       _norm(internal[:, :, 3:]))
    scale = max(1.0, _peak(ee) or 0.0)
    with style():
        fig, axes = new_figure(2, 2)
        panels = (
            (axes[0, 0], _norm(ee[:, :, 3:]), "EE force on the payload", "|f| (N)", ""),
            (axes[0, 1], _norm(ee[:, :, :3]), "EE moment on the payload",
             "|n| about the EE origin (N·m)", ""),
            (axes[1, 0], squeeze, "internal (squeeze) force",
             "f$_{int}$ toward payload COM (N, + squeezes)",
             _internal_note(system, "force", _norm(internal[:, :, 3:]), "N", scale)),
            (axes[1, 1], _norm(internal[:, :, :3]), "internal moment", "|n$_{int}$| (N·m)",
             _internal_note(system, "moment", _norm(internal[:, :, :3]), "N·m", scale)),
        )
        widths = np.linspace(2.6, 1.8, system.n_arms) if system.n_arms > 1 else [1.6]
        for ax, values, title, ylabel, note in panels:
            ax.set_title(title)
            if note:
                notice(ax, note)
                continue
            for j, name in enumerate(names):   # dashed and thinner on top: equal arms all show
                plot_series(ax, t, values[:, j], labels=[name], lw=widths[j],
                            ls=ARM_DASHES[j % len(ARM_DASHES)],
                            colours=[ARM_COLOURS[j % len(ARM_COLOURS)]])
            ax.set_ylabel(ylabel)
            legend(ax)
        if axes[1, 0].axison:
            axes[1, 0].axhline(0.0, color="#777777", lw=0.9, zorder=1.8)   # under the curves
        return finish_figure(fig, axes, system, trajectory,
                             "end-effector wrenches [n; f] (world frame)")


# -- torques ------------------------------------------------------------------------------
def torques_figure(system, trajectory) -> Figure:
    """Joint torques per arm with finite effort limits dashed (top), and the fraction of
    the limit used (bottom, %; zoomed in when far from every limit)."""
    check_trajectory(system, trajectory)
    t = trajectory.t
    limits = np.asarray(system.model.bodies["effort_limit"], float)
    with style():
        fig, axes = new_figure(2, system.n_arms)
        for j, arm in enumerate(system.arm_names):
            s = system.joint_slice(j)
            groups = _joint_panel(axes[0, j], t, trajectory.tau[:, s], system, j, "effort",
                                  "torque τ")
            short = np.array([name.split("/", 1)[-1] for name in system.joint_names[s]])
            for ax, mask, factor, unit in groups:
                _effort_limits(ax, trajectory.tau[:, s][:, mask] * factor,
                               limits[s][mask] * factor, short[mask], unit)
            axes[0, j].set_title(f"arm '{arm}' — joint torques τ")
            _utilisation_panel(axes[1, j], t, trajectory.tau[:, s], limits[s])
            axes[1, j].set_title(f"arm '{arm}' — effort used |τ| / τ_max")
        _joint_legend(fig, system)
        return finish_figure(fig, axes, system, trajectory, "joint torques")


def _effort_limits(ax, tau, limit, names, unit: str) -> None:
    """Grey dashed ±limit lines, one per distinct finite limit near the data, each named
    with its joints; a note for limits far outside the plotted range."""
    peak = np.nanmax(np.abs(tau), initial=0.0)
    finite = np.isfinite(limit)
    shown = finite & (limit <= 2.5 * max(peak, 1e-12))
    for value in np.unique(limit[shown]):
        joints = ", ".join(n for n, lim in zip(names, limit) if lim == value)
        for sign in (1.0, -1.0):
            ax.axhline(sign * value, color=LIMIT_COLOUR, lw=1.2, ls=(0, (5, 3)))
        ax.annotate(f"±{value:g} {unit}: {joints}", (0.005, value), xycoords=("axes fraction",
                    "data"), xytext=(0, 2), textcoords="offset points", fontsize=9.5,
                    color=LIMIT_COLOUR, va="bottom",
                    bbox=dict(facecolor="white", alpha=0.8, edgecolor="none", pad=1.0))
    hidden = np.unique(limit[finite & ~shown])
    if hidden.size:
        ax.text(0.995, 0.015, "off scale: limits ±" + ", ±".join(f"{v:g}" for v in hidden)
                + f" {unit}", transform=ax.transAxes, ha="right", va="bottom", fontsize=9.5,
                color=LIMIT_COLOUR)


def _utilisation_panel(ax, t, tau, limit) -> None:
    """|τ| / τ_max in % for the joints with a finite effort limit, with a 100 % line; a run
    that stays under ``ZOOM_UTILISATION`` % is zoomed onto its curves and says so instead."""
    finite = np.isfinite(limit)
    if not finite.any():
        notice(ax, "no effort limits in the model")
        return
    idx = np.flatnonzero(finite)
    used = 100.0 * np.abs(tau[:, finite]) / limit[finite]
    plot_series(ax, t, used, colours=[JOINT_COLOURS[i % len(JOINT_COLOURS)] for i in idx])
    peak = _peak(used) or 0.0
    ax.set_ylabel("effort used (% of limit)")
    if 0.0 < peak < ZOOM_UTILISATION:        # far from every limit: zoom onto the curves
        ax.set_ylim(0.0, 1.15 * peak)
        ax.text(0.995, 0.985, f"peak {peak:.2g} % — the 100 % limit is off scale",
                transform=ax.transAxes, ha="right", va="top", fontsize=9.5,
                color=LIMIT_COLOUR)
        return
    ax.axhline(100.0, color=FAULT_COLOUR, lw=1.4, ls="--")
    ax.set_ylim(0.0, max(110.0, 1.05 * peak))


# -- all plots ----------------------------------------------------------------------------
_PLOTS = (
    ("joints.png", joints_figure, lambda s: True),
    ("base.png", base_figure, lambda s: not s.fixed_base),
    ("payload_tracking.png", payload_tracking_figure, lambda s: s.has_payload),
    ("momentum_closure.png", momentum_closure_figure, lambda s: True),
    ("forces.png", forces_figure, lambda s: s.has_payload),
    ("torques.png", torques_figure, lambda s: True),
)


def save_plots(system, trajectory, out_dir: str | Path) -> list[Path]:
    """Write the plots that apply to ``system`` as PNG files in ``out_dir``, atomically.

    Files: ``joints.png``, ``base.png`` (floating base only), ``payload_tracking.png``
    (with a payload), ``momentum_closure.png``, ``forces.png`` (with a payload),
    ``torques.png``. Returns the paths written, in that order.
    """
    check_trajectory(system, trajectory)
    out = Path(out_dir)
    return [save_png(make(system, trajectory), out / name)
            for name, make, applies in _PLOTS if applies(system)]
