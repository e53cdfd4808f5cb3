"""Run a scenario and write its results folder.

Files (each written atomically, so a reader never sees half a file):

- ``trajectory.npz``: the whole :class:`~coopdyn.Trajectory` (:meth:`~coopdyn.Trajectory.load`);
- ``trajectory.csv``: one row per saved instant, columns named by joint and arm;
- ``summary.json``: the summary table's numbers, the run, the scenario and the system;
- the PNG plots of :func:`coopdyn.viz.save_plots`; ``animation.gif`` (:func:`coopdyn.viz.animate`).

A faulted or interrupted run writes the same files for the part that was computed. The
plots and the animation are drawn in two processes when the machine has two cores or more.
Ctrl-C while the files are written stops after the file being written; ``summary.json``
is written again last and lists the files the folder holds. Files of an earlier run that
this run did not write (by coopdyn's own file names, :data:`OWNED`) are removed; other
files are never touched.
"""

from __future__ import annotations

import json
import multiprocessing
import os
import signal
import threading
import traceback
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Iterator

import coopdyn as cd
from coopdyn.cli.scenario import Scenario, scenario_settings
from coopdyn.cli.summary import Summary, summarize
from coopdyn.io import WriteError, atomic_write_text, temporary_names

GIF_NAME = "animation.gif"
DATA_NAMES = {"npz": "trajectory.npz", "csv": "trajectory.csv", "summary": "summary.json"}
PLOT_NAMES = ("joints.png", "base.png", "payload_tracking.png", "momentum_closure.png",
              "forces.png", "torques.png")           # what coopdyn.viz.save_plots may write
OWNED = (*DATA_NAMES.values(), *PLOT_NAMES, GIF_NAME)  # the file names a run owns


@dataclass(frozen=True, eq=False)
class RunResult:
    """A finished (or faulted, or interrupted) run: its trajectory, summary and files."""

    scenario: Scenario
    trajectory: cd.Trajectory
    summary: Summary
    out_dir: Path
    files: tuple[Path, ...]
    removed: tuple[str, ...] = ()       # stale files of an earlier run, removed
    interrupted: bool = False           # Ctrl-C while writing: the later files were skipped


def simulate_scenario(scenario: Scenario, progress: Callable[[float], None] | None = None
                      ) -> cd.Trajectory:
    """:func:`coopdyn.simulate` with the scenario's system, state, controller and settings.

    Ctrl-C stops the run between two control periods: the trajectory so far comes back
    with status ``"interrupted"``; so it does, with status ``"error"``, when the controller
    raises.
    """
    with deferred_interrupt() as check:
        def report(fraction: float) -> None:
            check()
            if progress is not None:
                progress(fraction)

        try:
            return cd.simulate(scenario.system, scenario.state, controller=scenario.controller,
                               base_wrench=scenario.base_wrench, progress=report,
                               **scenario.settings)
        except Exception as err:
            # the controller raised at some state (a gain that overflows, say): a fault of
            # the run, whose rows so far are kept, not an internal error
            if getattr(err, "trajectory", None) is None:
                raise
            return err.trajectory


@contextmanager
def deferred_interrupt() -> Iterator[Callable[[], None]]:
    """Inside the block Ctrl-C only sets a flag; the yielded ``check()`` raises
    KeyboardInterrupt at a point of our choosing.

    A KeyboardInterrupt raised while a compiled kernel runs surfaces as a SystemError
    from the kernel's dispatcher, which :func:`coopdyn.simulate` does not recognise as an
    interrupt; raised from the progress callback, it is caught and the run returns.
    """
    if threading.current_thread() is not threading.main_thread():
        yield lambda: None
        return
    pressed: list[int] = []
    previous = signal.signal(signal.SIGINT, lambda signum, frame: pressed.append(signum))

    def check() -> None:
        if pressed:
            raise KeyboardInterrupt

    try:
        yield check
    finally:
        signal.signal(signal.SIGINT, previous)


def run_scenario(scenario: Scenario, out_dir: str | Path,
                 progress: Callable[[float], None] | None = None) -> RunResult:
    """Simulate ``scenario`` and write its results into ``out_dir``."""
    traj = simulate_scenario(scenario, progress)
    return write_results(scenario, traj, out_dir)


def write_results(scenario: Scenario, traj: cd.Trajectory, out_dir: str | Path,
                  written: list[Path] | None = None) -> RunResult:
    """Write the files the scenario asks for (``outputs.files``) into ``out_dir``.

    The data files and ``summary.json`` come first, the pictures last; ``summary.json`` is
    rewritten at the end when the list of files changed. Ctrl-C takes effect between two
    files: the rest are skipped. ``written`` (if given) receives each path as it is written.
    """
    out = Path(out_dir)
    wanted = set(scenario.spec.outputs.files)
    summary = summarize(scenario, traj)
    files: list[Path] = [] if written is None else written
    stopped = False
    if wanted:
        out.mkdir(parents=True, exist_ok=True)
    try:
        with deferred_interrupt() as check:
            for write in _writers(scenario, traj, summary, out, wanted):
                files += write(files)
                try:
                    check()
                except KeyboardInterrupt:
                    stopped = True
                    break
    finally:
        summary_json = out / DATA_NAMES["summary"]
        if summary_json in files and files[-1] != summary_json:   # list the pictures too
            write_summary(summary_json, scenario, summary, files)
        removed = remove_stale(out, files) if wanted else ()
    return RunResult(scenario=scenario, trajectory=traj, summary=summary, out_dir=out,
                     files=tuple(files), removed=removed, interrupted=stopped)


def _writers(scenario, traj, summary, out: Path, wanted: set) -> list[Callable]:
    """``write(files so far) -> [paths written]`` per step: the data files, then the pictures."""
    system = scenario.system
    save = {
        "npz": lambda path, files: traj.save(path),
        "csv": lambda path, files: traj.to_csv(path, joint_names=system.joint_names,
                                               arm_names=system.arm_names),
        "summary": lambda path, files: write_summary(path, scenario, summary, files),
    }

    def data_file(key: str) -> Callable[[list[Path]], list[Path]]:
        def write(files: list[Path]) -> list[Path]:
            path = out / DATA_NAMES[key]
            save[key](path, files + [path])
            return [path]
        return write

    def pictures(files: list[Path]) -> list[Path]:
        try:
            return _pictures(scenario, traj, out, wanted)
        except Exception as err:      # the pictures drawn before the failure are kept, listed
            files += [p for paths in getattr(err, "finished", ()) for p in paths]
            raise

    steps = [data_file(key) for key in DATA_NAMES if key in wanted]
    if wanted & {"plots", "gif"}:
        steps.append(pictures)
    return steps


def remove_stale(out: Path, files: list[Path]) -> tuple[str, ...]:
    """Remove the files named in :data:`OWNED` that are in ``out`` but not in ``files``, and
    the temporary files a killed run left of any of them (not reported: never results)."""
    keep = {p.name for p in files}
    stale = tuple(name for name in OWNED if name not in keep and (out / name).is_file())
    for name in stale:
        (out / name).unlink()
    for name in OWNED:
        for leftover in out.glob(temporary_names(name)):
            leftover.unlink(missing_ok=True)
    return stale


# -- pictures ------------------------------------------------------------------------------
def _pictures(scenario: Scenario, traj: cd.Trajectory, out: Path, wanted: set) -> list[Path]:
    """The plots and the GIF, side by side in a forked process when there are two cores."""
    if len(traj) == 0:
        return []
    from coopdyn import viz   # matplotlib loads only when pictures are wanted

    system, gif = scenario.system, scenario.spec.outputs.gif
    tasks: list[Callable[[], list[Path]]] = []
    if "plots" in wanted:
        tasks.append(lambda: viz.save_plots(system, traj, out))
    if "gif" in wanted:
        tasks.append(lambda: [viz.animate(system, traj, out / GIF_NAME, fps=gif.fps,
                                          max_frames=gif.frames, dpi=gif.dpi,
                                          **gif.view_kwargs())])
    return [p for paths in run_side_by_side(tasks) for p in paths]


def run_side_by_side(tasks: list[Callable[[], list[Path]]]) -> list[list[Path]]:
    """Run ``tasks``: the first here, the others in forked processes when cores allow.

    A fork shares everything already loaded (no re-import, nothing pickled but the
    result). The children only draw: they must not call parallel (OpenMP) kernels, which
    are not fork-safe. An exception in a child is raised here as a RuntimeError (its
    traceback is attached as a note, shown with ``--debug``). The exception raised carries
    the results of the tasks that finished as its ``finished`` attribute.
    """
    results: list[list[Path]] = []
    if len(tasks) < 2 or _cores() < 2 or "fork" not in multiprocessing.get_all_start_methods():
        for task in tasks:
            results.append(_finishing(task, results))
        return results
    ctx = multiprocessing.get_context("fork")
    children = []
    for task in tasks[1:]:
        receive, send = ctx.Pipe(duplex=False)
        child = ctx.Process(target=_child, args=(task, send), daemon=True)
        child.start()
        send.close()
        children.append((child, receive))
    results.append(_finishing(tasks[0], results))
    for child, receive in children:
        try:
            status, value = receive.recv()
        except EOFError:
            status, value = "error", ("the worker process died", "")
        child.join()
        if status == "write-error":
            err = WriteError(*value)
        elif status == "error":
            err = RuntimeError(f"drawing failed in a worker process: {value[0]}")
            err.add_note(value[1])
        else:
            results.append(value)
            continue
        err.finished = results
        raise err
    return results


def _finishing(task: Callable[[], list[Path]], finished: list[list[Path]]) -> list[Path]:
    """``task()``; an exception it raises carries ``finished`` (the results so far)."""
    try:
        return task()
    except Exception as err:
        err.finished = finished
        raise


def _cores() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:      # not on Linux
        return os.cpu_count() or 1


def _child(task, send) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)   # the parent decides what Ctrl-C does
    try:
        send.send(("ok", task()))
    except WriteError as err:      # a file it could not write: named, as in the parent
        send.send(("write-error", (err.errno, err.strerror, err.filename)))
    except BaseException as err:   # noqa: BLE001 - everything goes back to the parent
        send.send(("error", (f"{type(err).__name__}: {err}", traceback.format_exc())))
    finally:
        send.close()
        os._exit(0)


# -- summary.json ----------------------------------------------------------------------------
def system_facts(system: cd.System) -> dict:
    """Name, file, sizes and masses (kg) of ``system``."""
    masses = arm_masses(system)
    payload = system.description.payload
    return {"name": system.name, "file": system.source, "arms": list(system.arm_names),
            "joints": list(system.joint_names), "fixed_base": system.fixed_base,
            "base_mass": None if system.fixed_base else system.description.base.mass,
            "arm_masses": masses, "payload_mass": None if payload is None else payload.mass,
            "total_mass": system.total_mass}


def arm_masses(system: cd.System) -> dict[str, float]:
    """Mass (kg) of each arm's moving links."""
    m = system.model.bodies["mass"]
    return {a: float(m[system.joint_slice(a)].sum()) for a in system.arm_names}


def write_summary(path: Path, scenario: Scenario, summary: Summary, files: list[Path]) -> None:
    """``summary.json``: coopdyn version, scenario, system, run facts, metrics, files."""
    doc = {"coopdyn": cd.__version__,
           "scenario": {"name": scenario.name, "title": scenario.title, "file": scenario.source,
                        "settings": scenario_settings(scenario)},
           "system": system_facts(scenario.system), **summary.as_dict(),
           "files": [p.name for p in files]}
    atomic_write_text(path, json.dumps(doc, indent=2, ensure_ascii=False) + "\n")


__all__ = ["DATA_NAMES", "GIF_NAME", "OWNED", "PLOT_NAMES", "RunResult", "arm_masses",
           "deferred_interrupt", "remove_stale", "run_scenario", "run_side_by_side",
           "simulate_scenario", "system_facts", "write_results", "write_summary"]
