"""List the kernel lines that break the rules of ``coopdyn._jit``.

1. no slice assignment from an array (``a[:3] = b``, ``X[k] = x``): Numba compiles a
   formatted shape-error message for each and links it into every caller;
2. no ``@`` (BLAS) on small blocks: :mod:`coopdyn.spatial.linalg3` has the products;
3. no array chosen by a condition inside a loop (``X0 if p < 0 else X[p]``): an array variable
   defined in two places of one loop pays an incref and a decref on every pass. A value
   carried on purpose from one pass to the next is marked ``# kernel_lint: carried``.

It walks the typed IR of every kernel that ``coopdyn compile`` reaches, so it compiles from
an empty cache (a temporary ``NUMBA_CACHE_DIR``): about two minutes on two cores. Prints
``file:line rule`` per finding and exits 1 if there is any.

    .venv/bin/python benchmarks/kernel_lint.py
"""

from __future__ import annotations

import importlib
import linecache
import operator
import os
import pkgutil
import subprocess
import sys
import tempfile


def _findings():
    from numba.core import ir, types
    from numba.core.analysis import compute_cfg_from_blocks
    from numba.core.registry import CPUDispatcher

    import coopdyn
    from coopdyn.cli import compile as jobs

    for job in jobs.JOBS:
        job()
    found = set()
    linted = 0
    for info in pkgutil.walk_packages(coopdyn.__path__, "coopdyn."):
        if info.name.endswith("__main__"):
            continue
        for obj in vars(importlib.import_module(info.name)).values():
            if not isinstance(obj, CPUDispatcher):
                continue
            for cres in obj.overloads.values():
                ann = cres.type_annotation
                linted += bool(getattr(ann, "blocks", None))
                found.update(_chosen_arrays(ann, compute_cfg_from_blocks, ir, types))
                for block in getattr(ann, "blocks", {}).values():
                    for stmt in block.body:
                        where = f"{stmt.loc.filename.split('src/')[-1]}:{stmt.loc.line}"
                        if isinstance(stmt, (ir.SetItem, ir.StaticSetItem)) and isinstance(
                                ann.typemap.get(stmt.value.name), types.Array):
                            found.add(f"{where} slice assignment from an array")
                        value = stmt.value if isinstance(stmt, ir.Assign) else None
                        if (isinstance(value, ir.Expr) and value.op in ("binop", "inplace_binop")
                                and value.fn in (operator.matmul, operator.imatmul)):
                            found.add(f"{where} @ (BLAS)")
    if not linted:
        found.add("no kernel had typed IR to lint (loaded from a cache?)")
    return sorted(found)


def _chosen_arrays(ann, compute_cfg, ir, types):
    """Rule 3: array variables defined twice by one line inside a loop (a conditional choice;
    a value carried from one pass to the next is defined on different lines)."""
    blocks = getattr(ann, "blocks", None)
    if not blocks:
        return set()
    found = set()
    for loop in compute_cfg(blocks).loops().values():
        defs = {}
        for label in loop.body:
            for stmt in blocks[label].body:
                if isinstance(stmt, ir.Assign) and isinstance(
                        ann.typemap.get(stmt.target.name), types.Array):
                    defs.setdefault(stmt.target.name, []).append(stmt.loc)
        for locs in defs.values():
            lines = [(loc.filename, loc.line) for loc in locs]
            for file, line in set(lines):
                if lines.count((file, line)) > 1 and not _allowed(file, line):
                    found.add(f"{file.split('src/')[-1]}:{line} array chosen by a condition "
                              "in a loop")
    return found


def _allowed(file, line):
    """A value deliberately carried between passes is marked ``# kernel_lint: carried`` on its
    line or the line above."""
    return any("kernel_lint: carried" in linecache.getline(file, k) for k in (line - 1, line))


_CHILD = "COOPDYN_KERNEL_LINT_CHILD"
"""Set in the child process that lints. Typed IR exists only for fresh compiles, so the lint
always runs with a new, empty ``NUMBA_CACHE_DIR``, even where the user has set one (a warm
cache gave "no findings" without looking at a single kernel)."""


def main() -> int:
    if os.environ.get(_CHILD) != "1":
        with tempfile.TemporaryDirectory() as cache:
            env = dict(os.environ, NUMBA_CACHE_DIR=cache, **{_CHILD: "1"})
            return subprocess.run([sys.executable, __file__], env=env).returncode
    found = _findings()
    print("\n".join(found) if found else "no findings")
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
