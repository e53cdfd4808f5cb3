"""The ``coopdyn`` command line: ``run``, ``check``, ``compile`` and ``info`` (Typer, Rich).

Exit codes:

- 0: success;
- 1: an internal error (a bug: please report it with the ``--debug`` traceback);
- 2: bad input: a model or scenario file (or an option) that is wrong, one line
  ``file: field: problem``; ``check`` also when the grasps do not close;
- 3: the run faulted (status ``nan``, ``closure``, ``singular`` or ``diverged``): the
  diagnostic is printed and the results of the part computed are written;
- 4: a result file could not be written (disk full, no permission): the table is printed,
  then the file is named;
- 130: interrupted (Ctrl-C): the results computed so far are written.
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from contextlib import contextmanager, nullcontext
from pathlib import Path
from typing import Annotated, Iterator, Optional

import typer
from rich.console import Console
from rich.progress import BarColumn, Progress, TaskProgressColumn, TextColumn, TimeElapsedColumn
from rich.table import Table

EXIT_OK, EXIT_INTERNAL, EXIT_INPUT, EXIT_FAULT, EXIT_OUTPUT, EXIT_INTERRUPTED = 0, 1, 2, 3, 4, 130

app = typer.Typer(name="coopdyn", add_completion=False, no_args_is_help=True,
                  pretty_exceptions_enable=False, rich_markup_mode=None,
                  context_settings={"help_option_names": ["-h", "--help"]},
                  help="Co-operating arms on a floating base holding one payload: simulate "
                       "scenarios, check model files.",
                  epilog="Exit codes: 0 ok, 1 internal error, 2 bad input, 3 the run "
                         "faulted, 4 a result file could not be written, 130 interrupted.")

DebugOption = Annotated[bool, typer.Option("--debug", help="Show the full traceback of an error.")]
_state: dict = {"debug": False, "written": []}   # written: the files of this run so far
_WIDE = 100_000   # the width off a terminal (pipes, CI logs): lines are never wrapped


def _console(err: bool) -> Console:
    """Text lines are never wrapped by us (soft wrap); tables fit a terminal's width."""
    console = Console(stderr=err, highlight=False, soft_wrap=True)
    if not console.is_terminal:
        console.width = _WIDE
    return console


def stdout() -> Console:
    return _console(False)


def stderr() -> Console:
    return _console(True)


def show(console: Console, *renderables) -> None:
    """Print tables and reports: fitted to a terminal; off one, without the trailing
    spaces Rich pads table rows with."""
    if console.is_terminal:
        console.print(*renderables, soft_wrap=False)
        return
    with console.capture() as captured:
        console.print(*renderables)
    lines = [line.rstrip() for line in captured.get().splitlines()]
    console.file.write("".join(line + "\n" for line in lines))


@contextmanager
def compile_notice(console: Console) -> Iterator[None]:
    """Say so, once, when a kernel is missing from the on-disk cache and compiles now."""
    from numba.core import event

    class Notice(event.Listener):
        told = False

        def on_start(self, ev) -> None:
            if not self.told:
                self.told = True
                console.print("compiling kernels on first use (a minute or two, once; "
                              "`coopdyn compile` does it ahead of time)", style="dim",
                              markup=False)

        def on_end(self, ev) -> None:
            pass

    with event.install_listener("numba:compile", Notice()):
        yield


@contextmanager
def guarded(debug: bool) -> Iterator[None]:
    """Turn every error into one line on stderr and an exit code (``--debug``: traceback too)."""
    from coopdyn.io import WriteError
    from coopdyn.model.errors import ModelError

    try:
        yield
    except (typer.Exit, typer.Abort):
        raise
    except ModelError as err:
        _fail(err.line(), EXIT_INPUT, debug, more=err.more)
    except WriteError as err:
        _fail(f"cannot write {err.filename}: {err.strerror}", EXIT_OUTPUT, debug)
    except OSError as err:
        where = f"{err.filename}: " if err.filename else ""
        _fail(f"{where}{err.strerror or err}", EXIT_INPUT, debug)
    except KeyboardInterrupt:
        _fail(_interrupted(), EXIT_INTERRUPTED, debug)
    except SystemError as err:   # Ctrl-C inside a compiled kernel surfaces as a SystemError
        if not isinstance(err.__context__, KeyboardInterrupt):
            _fail(f"internal error: SystemError: {err}", EXIT_INTERNAL, debug)
        _fail(_interrupted(), EXIT_INTERRUPTED, debug)
    except Exception as err:  # noqa: BLE001 - the last resort: one line, no traceback
        _fail(f"internal error: {type(err).__name__}: {err}", EXIT_INTERNAL, debug)


def _interrupted() -> str:
    if not _state["written"]:
        return "interrupted before any file was written"
    return "interrupted; the files written so far are complete"


def _fail(line: str, code: int, debug: bool, more=()) -> None:
    err = stderr()
    debug = debug or _state["debug"]
    if debug:
        traceback.print_exc()
        for extra in more:
            err.print(f"  also: {extra.line()}", markup=False)
    hint = " (--debug shows the traceback)" if code == EXIT_INTERNAL and not debug else ""
    err.print(f"error: {' '.join(line.split())}{hint}", markup=False, style="bold red")
    raise typer.Exit(code)


def _version(value: bool) -> None:
    if value:
        from coopdyn import __version__
        print(f"coopdyn {__version__}")
        raise typer.Exit()


@app.callback()
def _root(debug: DebugOption = False,
          version: Annotated[bool, typer.Option("--version", callback=_version, is_eager=True,
                                                help="Print the version and exit.")] = False):
    _state["debug"] = debug
    _state["written"] = []


# -- run ---------------------------------------------------------------------------------
@contextmanager
def _progress_bar(duration: float, enabled: bool):
    """A Rich progress bar over simulated time; yields the ``progress(fraction)`` callback."""
    columns = [TextColumn("simulating"), BarColumn(), TaskProgressColumn(),
               TextColumn("t = {task.completed:.2f} / {task.total:g} s"), TimeElapsedColumn()]
    with Progress(*columns, console=stderr(), transient=True, disable=not enabled) as bar:
        task = bar.add_task("run", total=duration)
        yield lambda fraction: bar.update(task, completed=fraction * duration)


@app.command()
def run(scenario: Annotated[Optional[str], typer.Argument(
            help="Scenario file, or the name of an embedded scenario (coopdyn info lists "
                 "them). Default: the dual-arm free-floating servicer transfer.",
            show_default=False)] = None,
        out: Annotated[Optional[str], typer.Option(
            "--out", "-o", help="Results folder [default: ./results/<scenario name>/].",
            show_default=False)] = None,
        duration: Annotated[Optional[float], typer.Option(
            help="Override simulation.duration (s); a whole number of steps dt.",
            show_default=False)] = None,
        progress: Annotated[bool, typer.Option(help="Show a progress bar.")] = True,
        debug: DebugOption = False) -> None:
    """Simulate a scenario, print its summary and write its results folder."""
    with guarded(debug), compile_notice(stderr()):
        from coopdyn.cli.run import simulate_scenario, write_results
        from coopdyn.cli.scenario import load_scenario
        from coopdyn.cli.summary import status_line, summarize, system_line, table
        from coopdyn.io import WriteError

        s = load_scenario(scenario, duration=duration)
        folder = results_folder(out, s)
        err = stderr()
        err.print(f"{s.title}: {system_line(s.system)}, {s.base_mode}, {s.duration:g} s",
                  markup=False)
        for warning in s.warnings:
            err.print(f"warning: {warning}", style="yellow", markup=False)
        live = progress and err.is_terminal
        with _progress_bar(s.duration, live) as report:
            traj = simulate_scenario(s, report)
        console = stdout()
        try:
            with err.status(f"writing {folder}/") if live else nullcontext():
                result = write_results(s, traj, folder, _state["written"])
        except WriteError:             # the table still shows what the run computed
            show(console, table(summarize(s, traj)))
            raise
        show(console, table(result.summary))
        console.print(status_line(result.summary), markup=False)
        console.print(results_line(result), markup=False)
        if result.removed:
            n = len(result.removed)
            console.print(f"removed {n} stale output{'s' if n > 1 else ''} of an earlier run: "
                          f"{', '.join(result.removed)}", markup=False)
        _end_of_run(result)


def results_folder(out: str | None, s) -> Path:
    """The ``--out`` folder (default ``results/<name>``), checked and created before the run
    (not created when the scenario writes no file)."""
    from coopdyn.model.errors import ModelError
    from coopdyn.model.schema import user_path

    if out is not None and not out.strip():
        raise ModelError("empty path", field="--out")
    folder = user_path(out, field="--out") if out is not None else Path("results") / s.name
    if folder.exists() and not folder.is_dir():
        raise ModelError(f"{folder} is a file, not a directory", field="--out")
    if not s.spec.outputs.files:
        return folder
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        raise ModelError(f"cannot create {folder}: {err.strerror or err}", field="--out") from None
    if not os.access(folder, os.W_OK | os.X_OK):
        raise ModelError(f"cannot write into {folder}: permission denied", field="--out")
    return folder


def results_line(result) -> str:
    """Where the files are and which they are."""
    if not result.files:
        why = "" if result.scenario.spec.outputs.files else " (outputs.files is empty)"
        return f"results: no file written{why}"
    return f"results: {result.out_dir}/ ({', '.join(p.name for p in result.files)})"


def _end_of_run(result) -> None:
    traj = result.trajectory
    if result.interrupted:
        stderr().print("interrupted while writing the results; summary.json lists the files "
                       "written", style="bold yellow", markup=False)
        raise typer.Exit(EXIT_INTERRUPTED)
    if traj.status == "interrupted":
        stderr().print(f"interrupted: {traj.message}; the results so far are written",
                       style="bold yellow", markup=False)
        raise typer.Exit(EXIT_INTERRUPTED)
    if not traj.ok:
        stderr().print(f"fault ({traj.status}): {traj.message}", style="bold red", markup=False)
        raise typer.Exit(EXIT_FAULT)


# -- check -------------------------------------------------------------------------------
@app.command()
def check(file: Annotated[str, typer.Argument(
              help="A model or scenario file (YAML or JSON), or the name of a shipped "
                   "scenario or example model (coopdyn info lists them).",
              show_default=False)],
          debug: DebugOption = False) -> None:
    """Validate a model or scenario file and summarise it (exit 2 on any problem)."""
    with guarded(debug), compile_notice(stderr()):
        from coopdyn.cli.check import check_file, render

        report = check_file(file)
        console = stdout()
        show(console, render(report))
        if report.problem is not None:
            raise report.problem
        console.print(f"ok: {report.path} is a valid {report.kind}", style="bold green",
                      markup=False)


# -- compile -----------------------------------------------------------------------------
@app.command("compile")
def compile_(jobs: Annotated[Optional[int], typer.Option(
                 "--jobs", "-j", min=1, help="Worker processes [default: one per core].",
                 show_default=False)] = None,
             debug: DebugOption = False) -> None:
    """Compile every kernel into the on-disk cache now (make does this once at install)."""
    with guarded(debug):
        from coopdyn.cli.compile import compile_kernels

        start = time.perf_counter()
        with stderr().status("compiling the kernels (a minute or two on an empty cache)"):
            timings = compile_kernels(jobs)
        parts = ", ".join(f"{name} {seconds:.1f} s" for name, seconds in timings)
        from coopdyn._jit import cache_location
        from coopdyn.spatial.rotation import skew
        stdout().print(f"kernels cached in {time.perf_counter() - start:.1f} s ({parts}), "
                       f"in {cache_location(skew)}", markup=False)


# -- info --------------------------------------------------------------------------------
@app.command()
def info(debug: DebugOption = False) -> None:
    """Print the version, the shipped example models and scenarios, and where they are."""
    with guarded(debug):
        import coopdyn as cd
        from coopdyn import scenarios

        console = stdout()
        console.print(f"coopdyn {cd.__version__} (Python {sys.version.split()[0]}) at "
                      f"{Path(cd.__file__).parent}", markup=False)
        _listing(console, "example models", cd.examples.directory(), cd.examples.names())
        _listing(console, "example scenarios", scenarios.directory(), scenarios.names(),
                 default=scenarios.DEFAULT)
        docs = Path(cd.__file__).parents[2] / "docs" / "scenarios.md"   # in a source checkout
        console.print("run one: coopdyn run <scenario name or file>; check a file: coopdyn "
                      "check <file or name>; the scenario schema: "
                      + (str(docs) if docs.is_file() else "docs/scenarios.md of coopdyn's source"),
                      markup=False)


def _listing(console: Console, what: str, folder: Path, names, default: str | None = None):
    """The files of ``folder`` by name, each with its title (or model name)."""
    from coopdyn.model.schema import read_document

    console.print(f"{what} in {folder}/", markup=False, style="bold")
    t = Table(show_header=False, box=None, padding=(0, 1, 0, 2))
    t.add_column("name", no_wrap=True)
    t.add_column("title", style="dim")
    for name in names:
        doc = read_document(folder / f"{name}.yaml")
        t.add_row(name + (" (default)" if name == default else ""),
                  str(doc.get("title") or doc.get("name") or ""))
    show(console, t)


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``coopdyn`` command: returns the exit code (130 on a Ctrl-C that no
    command caught, with one line ``interrupted`` where it reaches us; 2 and one ``error:``
    line for a bad option or argument, as for a bad file)."""
    try:
        code = app(args=argv, prog_name="coopdyn", standalone_mode=False)
    except typer.TyperException as err:      # the parser's: a bad option or argument
        ctx = getattr(err, "ctx", None)
        where = ctx.command_path if ctx is not None else "coopdyn"
        message = err.format_message() if hasattr(err, "format_message") else str(err)
        if type(err).__name__ == "NoArgsIsHelpError":     # no command at all: the help
            print(message, file=sys.stderr)
        else:
            stderr().print(f"error: {' '.join(message.split())} ('{where} -h' for help)",
                           markup=False, style="bold red")
        return EXIT_INPUT
    except SystemExit as exit_:
        return exit_.code if isinstance(exit_.code, int) else (0 if exit_.code is None else 1)
    except (KeyboardInterrupt, typer.Abort):
        print("interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    return code if isinstance(code, int) else EXIT_OK


__all__ = ["EXIT_FAULT", "EXIT_INPUT", "EXIT_INTERNAL", "EXIT_INTERRUPTED", "EXIT_OK", "app",
           "main"]
