"""Count Numba's reference-counting calls in one evaluation of a kernel, by calling function.

Reference counting was the largest single cost in the forward-dynamics kernel (a third of
its time under ``perf``): each array argument of a compiled call and each view chosen by a
condition in a loop costs an ``NRT_incref`` and an ``NRT_decref``. This script shows where
they are. It needs ``gdb`` (it is not part of the tests):

    .venv/bin/python benchmarks/refcounts.py            # forward_dynamics kernel
    .venv/bin/python benchmarks/refcounts.py inverse    # inverse_dynamics kernel
    .venv/bin/python benchmarks/refcounts.py step       # one RK4 step with projection

It runs itself under gdb: the child compiles a one-call loop around the kernel, writes the
address of every function of that loop's module, stops, and gdb then breaks on
``NRT_incref``/``NRT_decref`` and attributes each hit to the function holding its return
address. Prints ``calls function`` per function and the total.
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import tempfile

HERE = os.path.abspath(__file__)


def _child(kind: str, table: str) -> None:
    """Compile the loop, write the function table, and stop twice around one evaluation."""
    import numba
    import numpy as np

    sys.path.insert(0, os.path.dirname(os.path.dirname(HERE)))
    import coopdyn as cd
    from benchmarks.systems import closed_state
    from coopdyn.algorithms import constrained, forward, inverse
    from coopdyn.simulation import integrators
    from coopdyn.simulation.engine import pack_state

    system = cd.examples.load()
    m = system.model
    n, n_arms = m.n_joints, m.n_arms
    x = pack_state(closed_state(system))
    model = (m.bodies, m.arms, m.system)
    if kind == "forward":
        args = (x, np.zeros(n), np.zeros(6), np.zeros(0),
                np.empty(constrained.forward_layout(n, n_arms)))

        @numba.njit
        def once(bodies, arms, sys_, x, tau, fb, extra, out):
            forward.forward_state_into(bodies, arms, sys_, x, tau, fb, extra, out)
    elif kind == "inverse":
        args = (x, np.zeros(n), np.zeros(6), np.zeros(6), np.zeros((0, 6)),
                np.empty(inverse.inverse_layout(n, n_arms)))

        @numba.njit
        def once(bodies, arms, sys_, x, qdd, ab, fb, f_int, out):
            inverse.inverse_state_into(bodies, arms, sys_, x, qdd, ab, True, fb, f_int, out)
    else:
        args = (x, np.zeros(n), np.zeros(6), np.zeros(0), np.zeros((0, 6)))

        @numba.njit
        def once(bodies, arms, sys_, x, tau, fb, wt, wv):
            integrators.rk4_step(bodies, arms, sys_, x, 0.0, 1e-3, tau, fb, wt, wv, 0, 0.0, 0.0,
                                 True, 1e-12, 1e-6, False)
    once(*model, *args)
    library = once.overloads[once.signatures[0]].library
    rows = []
    for fn in library._final_module.functions:
        if not fn.is_declaration:
            address = library.get_pointer_to_function(fn.name)
            if address:
                rows.append((address, re.sub(r"B\d+v\d+B\d+.*$", "", fn.name)))
    with open(table, "w") as fh:
        fh.writelines(f"{a} {name}\n" for a, name in sorted(rows))
    os.kill(os.getpid(), signal.SIGTRAP)     # gdb sets its breakpoints here
    once(*model, *args)
    os.kill(os.getpid(), signal.SIGTRAP)     # and reports here


def _gdb(table: str) -> None:
    """The gdb side: count the hits per calling function between the two stops."""
    import bisect
    import collections

    import gdb  # noqa: F401  (only inside gdb)

    gdb.execute("set pagination off")
    gdb.execute("handle SIGTRAP stop nopass")
    gdb.execute("run")
    rows = [line.split() for line in open(table)]
    starts = [int(a) for a, _ in rows]
    names = [name for _, name in rows]
    counts = collections.Counter()

    class Hit(gdb.Breakpoint):
        def stop(self):
            sp = int(gdb.parse_and_eval("$sp"))
            ret = int.from_bytes(bytes(gdb.selected_inferior().read_memory(sp, 8)), "little")
            k = bisect.bisect_right(starts, ret) - 1
            counts[names[k] if k >= 0 else "?"] += 1
            return False

    for address, name in zip(starts, names):
        if name in ("NRT_incref", "NRT_decref"):
            Hit(f"*{address}", internal=True)
    gdb.execute("continue")
    for name, c in counts.most_common():
        print(f"{c:5d} {re.sub(r'^_ZN[0-9]*', '', name)}")
    print(f"{sum(counts.values()):5d} total")
    gdb.execute("kill")


def main() -> int:
    kind = (sys.argv[1:] or ["forward"])[0]
    if kind not in ("forward", "inverse", "step"):
        print("usage: refcounts.py [forward|inverse|step]", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory() as tmp:
        table = os.path.join(tmp, "functions.txt")
        env = dict(os.environ, COOPDYN_REFCOUNT_TABLE=table)
        script = os.path.join(tmp, "gdb_side.py")
        with open(script, "w") as fh:
            fh.write(f"import sys; sys.argv = [{HERE!r}]\nexec(open({HERE!r}).read())\n")
        cmd = ["gdb", "-q", "-batch", "-x", script, "--args", sys.executable, HERE, "--child",
               kind]
        out = subprocess.run(cmd, env=env, capture_output=True, text=True)
        lines = [line for line in out.stdout.splitlines() if re.match(r"^\s*\d+ \S", line)]
        print("\n".join(lines) if lines else out.stdout + out.stderr)
        return 0 if lines else 1


if __name__ == "__main__":
    table = os.environ.get("COOPDYN_REFCOUNT_TABLE")
    if table and "--child" in sys.argv:
        _child(sys.argv[sys.argv.index("--child") + 1], table)
    elif table:
        _gdb(table)
    else:
        sys.exit(main())
